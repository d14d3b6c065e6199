//! Taxi speed probe: our side of `bench/taxi/compare_gymnasium.sh` (DESIGN section 9, "Benchmarks").
//!
//! Measures, in one run,
//! (a) `Taxi::step` steps per second (help-domains) over a long random-action walk that resets
//!     on termination or after 200 steps (Taxi-v3's time limit), the same loop the Python side
//!     runs against Gymnasium; the actions are pre-generated, the reset draws use the seeded RNG;
//! (b) value-iteration seconds per synchronous sweep on the classic Taxi MDP for a FIXED number
//!     of sweeps (no early stop), so numpy can do exactly the same work. `help_mdp::value_iteration`
//!     cannot be asked for that (on Taxi it reaches residual 0 within a few dozen sweeps and
//!     stops), so this times the sweeps it runs, `help_mdp::ValueSweeper::sweep`, called
//!     `--sweeps` times (`vi_seconds_per_sweep`, the headline number; the compile step, once per
//!     solve, is timed apart as `vi_compile_seconds`). It checks the values against a plain loop
//!     doing the same Jacobi backup (`max_a sum_o p (r + [not terminal] gamma V[s'])`) over the
//!     MDP's own outcome slices, which must agree bit for bit, and reports that loop's time too
//!     (`vi_outcome_slices_seconds_per_sweep`), and `value_iteration`'s own time to convergence
//!     (`library_vi_seconds_per_sweep`).
//!
//! It writes the Taxi table to the path given as its first argument, in the schema of
//! `helplab export-mdp` (`{"n_states","n_actions","transitions":[[s,a,[[p,s2,r,terminal],..]],..],..}`),
//! so numpy uses the identical table, and prints one JSON object on stdout.
//!
//! Usage: `cargo run --release -p helplab --example taxi_speed -- TABLE.json
//! [--steps N] [--sweeps N] [--reps N] [--gamma G]`

use std::hint::black_box;
use std::time::Instant;

use anyhow::{bail, Context};
use help_domains::taxi::{Taxi, TaxiMap};
use help_mdp::{
    rng_from_seed, value_iteration, Discount, Environment, Outcome, TabularMdp, ValueIterationConfig, ValueSweeper,
};
use serde_json::json;

/// Taxi-v3's time limit: an episode is cut (and the walk resets) after this many steps.
const TIME_LIMIT: usize = 200;
/// Length of the pre-generated action buffer the walk cycles through (a power of two).
const ACTION_BUFFER: usize = 1 << 20;

/// What the command line asked for.
struct Args {
    table: String,
    steps: usize,
    sweeps: usize,
    reps: usize,
    gamma: f64,
}

/// Parses `TABLE.json [--steps N] [--sweeps N] [--reps N] [--gamma G]`.
fn parse_args() -> anyhow::Result<Args> {
    let mut args = std::env::args().skip(1);
    let mut parsed = Args { table: String::new(), steps: 10_000_000, sweeps: 1000, reps: 5, gamma: 0.95 };
    while let Some(arg) = args.next() {
        let mut value = |name: &str| args.next().with_context(|| format!("{name} needs a value"));
        match arg.as_str() {
            "--steps" => parsed.steps = value("--steps")?.parse().context("--steps wants a whole number")?,
            "--sweeps" => parsed.sweeps = value("--sweeps")?.parse().context("--sweeps wants a whole number")?,
            "--reps" => parsed.reps = value("--reps")?.parse().context("--reps wants a whole number")?,
            "--gamma" => parsed.gamma = value("--gamma")?.parse().context("--gamma wants a number in [0, 1)")?,
            flag if flag.starts_with("--") => {
                bail!("unknown option {flag}; try TABLE.json [--steps N] [--sweeps N] [--reps N] [--gamma G]")
            }
            path if parsed.table.is_empty() => parsed.table = path.to_string(),
            extra => bail!("unexpected argument {extra}; give one output path for the table"),
        }
    }
    if parsed.table.is_empty() {
        bail!("usage: taxi_speed TABLE.json [--steps N] [--sweeps N] [--reps N] [--gamma G]");
    }
    if parsed.steps == 0 || parsed.sweeps == 0 || parsed.reps == 0 {
        bail!("--steps, --sweeps and --reps must be at least 1");
    }
    Ok(parsed)
}

/// SplitMix64, to pre-generate the walk's actions cheaply and deterministically.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The result of one timed walk.
struct Walk {
    seconds: f64,
    episodes: usize,
    total_reward: f64,
}

/// `steps` steps of a random walk with resets on termination or truncation.
fn random_walk(taxi: &Taxi, actions: &[u8], steps: usize, seed: u64) -> Walk {
    let mut rng = rng_from_seed(seed);
    let mask = actions.len() - 1;
    let started = Instant::now();
    let mut state = taxi.reset(&mut rng);
    let mut length = 0;
    let mut episodes = 1;
    let mut total_reward = 0.0;
    for i in 0..steps {
        let action = usize::from(actions[i & mask]);
        let transition = taxi.step(state, action, &mut rng);
        total_reward += transition.reward;
        length += 1;
        if transition.terminal || length == TIME_LIMIT {
            state = taxi.reset(&mut rng);
            length = 0;
            episodes += 1;
        } else {
            state = transition.next_state;
        }
    }
    let seconds = started.elapsed().as_secs_f64();
    Walk { seconds, episodes: black_box(episodes), total_reward: black_box(total_reward) }
}

/// The one-step lookahead of help-mdp's `backup`: `sum_o p (r + [not terminal] gamma V[s'])`.
#[inline]
fn backup(outcomes: &[Outcome], values: &[f64], gamma: f64) -> f64 {
    outcomes
        .iter()
        .map(|o| {
            let future = if o.terminal { 0.0 } else { gamma * values[o.next_state] };
            o.probability * (o.reward + future)
        })
        .sum()
}

/// Exactly `sweeps` synchronous Bellman optimality sweeps from V = 0 (the backup written out, no
/// early stop) over the MDP's own outcome lists, borrowed once per pair before the clock starts
/// (`pairs[s * n_actions + a] = mdp.outcomes(s, a)`); returns the values. The reference
/// `ValueSweeper` must match bit for bit.
fn fixed_sweeps(pairs: &[&[Outcome]], n_states: usize, n_actions: usize, gamma: f64, sweeps: usize) -> Vec<f64> {
    let mut values = vec![0.0; n_states];
    let mut next = vec![0.0; n_states];
    for _ in 0..sweeps {
        for (slot, row) in next.iter_mut().zip(pairs.chunks_exact(n_actions)) {
            let mut best = f64::NEG_INFINITY;
            for outcomes in row {
                best = best.max(backup(outcomes, &values, gamma));
            }
            *slot = best;
        }
        std::mem::swap(&mut values, &mut next);
        black_box(&values);
    }
    values
}

/// The table in `helplab export-mdp`'s schema.
fn table_json(taxi: &Taxi, mdp: &TabularMdp, gamma: f64) -> serde_json::Value {
    let mut transitions = Vec::with_capacity(mdp.n_states() * mdp.n_actions());
    for s in 0..mdp.n_states() {
        for a in 0..mdp.n_actions() {
            let outcomes: Vec<_> =
                mdp.outcomes(s, a).iter().map(|o| json!([o.probability, o.next_state, o.reward, o.terminal])).collect();
            transitions.push(json!([s, a, outcomes]));
        }
    }
    let actions: Vec<_> = (0..taxi.n_actions()).map(|a| taxi.action_name(a)).collect();
    json!({
        "domain": "taxi",
        "n_states": mdp.n_states(),
        "n_actions": mdp.n_actions(),
        "actions": actions,
        "gamma": gamma,
        "start_states": mdp.start_states(),
        "transitions": transitions,
    })
}

fn main() -> anyhow::Result<()> {
    let args = parse_args()?;
    let taxi = Taxi::new(TaxiMap::classic());
    let mdp = taxi.tabular_mdp();
    let discount = Discount::new(args.gamma).context("--gamma must lie in [0, 1]")?;

    let table = table_json(&taxi, &mdp, args.gamma);
    std::fs::write(&args.table, serde_json::to_string(&table)?)
        .with_context(|| format!("cannot write the table to {}", args.table))?;

    // (a) steps per second, best of `reps` walks.
    let mut action_seed = 2024_u64;
    let actions: Vec<u8> =
        (0..ACTION_BUFFER).map(|_| (splitmix64(&mut action_seed) % taxi.n_actions() as u64) as u8).collect();
    let walks: Vec<Walk> = (0..args.reps).map(|rep| random_walk(&taxi, &actions, args.steps, rep as u64)).collect();
    let best_walk = walks.iter().map(|w| w.seconds).fold(f64::INFINITY, f64::min);

    // (b) fixed-sweep value iteration, best of `reps`: the library's sweep, then a plain loop.
    let (n_states, n_actions) = (mdp.n_states(), mdp.n_actions());
    let mut values = Vec::new();
    let mut best_vi = f64::INFINITY;
    let mut best_compile = f64::INFINITY;
    for _ in 0..args.reps {
        let started = Instant::now();
        let mut sweeper = ValueSweeper::new(black_box(&mdp), discount).context("Taxi fits a ValueSweeper")?;
        best_compile = best_compile.min(started.elapsed().as_secs_f64());
        let started = Instant::now();
        for _ in 0..args.sweeps {
            black_box(sweeper.sweep());
        }
        best_vi = best_vi.min(started.elapsed().as_secs_f64());
        values = sweeper.values().to_vec();
    }
    let pairs: Vec<&[Outcome]> =
        (0..n_states * n_actions).map(|pair| mdp.outcomes(pair / n_actions, pair % n_actions)).collect();
    let mut best_slices = f64::INFINITY;
    for _ in 0..args.reps {
        let started = Instant::now();
        let slice_values = fixed_sweeps(black_box(&pairs), n_states, n_actions, args.gamma, args.sweeps);
        best_slices = best_slices.min(started.elapsed().as_secs_f64());
        if slice_values != values {
            bail!("ValueSweeper and the plain loop over outcome slices disagree; this is a bug in help-mdp");
        }
    }
    // Cross-check against the library's value iteration (to its default tolerance 1e-10).
    let mut best_lib = f64::INFINITY;
    let mut solution = None;
    for _ in 0..args.reps {
        let started = Instant::now();
        let solved = value_iteration(black_box(&mdp), &ValueIterationConfig::new(discount))
            .context("value iteration did not converge on Taxi")?;
        best_lib = best_lib.min(started.elapsed().as_secs_f64());
        solution = Some(solved);
    }
    let solution = solution.context("at least one repetition ran")?;
    let max_diff = values.iter().zip(&solution.values).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    if max_diff > 1e-8 {
        bail!("the fixed-sweep loop ended {max_diff:e} away from value_iteration; raise --sweeps");
    }
    let starts = mdp.start_states();
    let v_start_mean = starts.iter().map(|&s| values[s]).sum::<f64>() / starts.len() as f64;

    let report = json!({
        "steps_per_second": args.steps as f64 / best_walk,
        "steps": args.steps,
        "episodes": walks[0].episodes,
        "total_reward": walks[0].total_reward,
        "vi_seconds_per_sweep": best_vi / args.sweeps as f64,
        "vi_sweeps": args.sweeps,
        "vi_method": "help_mdp::ValueSweeper::sweep (what value_iteration runs), fixed sweeps, no early stop",
        "vi_compile_seconds": best_compile,
        "vi_outcome_slices_seconds_per_sweep": best_slices / args.sweeps as f64,
        "v_start_mean": v_start_mean,
        "library_vi_seconds": best_lib,
        "library_vi_seconds_per_sweep": best_lib / solution.sweeps as f64,
        "library_vi_sweeps": solution.sweeps,
        "library_vi_max_diff": max_diff,
        "reps": args.reps,
        "gamma": args.gamma,
    });
    println!("{report}");
    Ok(())
}
