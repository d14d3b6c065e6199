//! Criterion benchmarks of the Taxi case study's three hot paths (DESIGN section 9, "Benchmarks"):
//!
//! - `taxi_step`: `Taxi::step` (help-domains) over a fixed, pre-generated sequence of
//!   (state, action) pairs taken from a seeded random walk;
//! - `value_iteration_taxi`: `help_mdp::value_iteration` on the classic Taxi MDP, gamma 0.95,
//!   from V = 0 to the default tolerance 1e-10;
//! - `rmax_run_taxi`: one R-Max agent (help-rl; m = 1, Rmax = 20, gamma 0.95) run for 20,000 agent
//!   steps through `help_mdp::apprenticeship::run` with `NoTeacher` and an `Evaluator` over the
//!   300 start states, horizon 200.
//!
//! Every input (the pair sequence, the MDP, the evaluator) is built outside the timed closure
//! with fixed seeds. The cross-tool comparison with Gymnasium and numpy is not here: it is
//! `bench/taxi/compare_gymnasium.sh`, which drives `examples/taxi_speed.rs`.
//! Run with `cargo bench -p helplab --bench taxi` (add `-- --quick` for a fast pass).

use criterion::{black_box, criterion_main, Criterion, Throughput};
use help_domains::taxi::{Taxi, TaxiMap};
use help_mdp::apprenticeship::{self, ProtocolConfig};
use help_mdp::{
    rng_from_seed, value_iteration, Discount, Environment, EvaluationSet, Evaluator, NoTeacher, ValueIterationConfig,
};
use help_rl::{RMax, RMaxParams};

/// Number of (state, action) pairs one `taxi_step` iteration steps through.
const N_PAIRS: usize = 4096;
/// The discount of the value-iteration and R-Max benchmarks.
const GAMMA: f64 = 0.95;
/// The agent's step budget in `rmax_run_taxi`.
const RMAX_STEPS: usize = 20_000;
/// Taxi-v3's episode length limit, used as the protocol's horizon.
const HORIZON: usize = 200;

/// SplitMix64: a tiny deterministic generator for the benchmark's random actions (helplab does
/// not depend on `rand` itself).
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A seeded random walk's (state, action) pairs, resetting on termination or after 200 steps,
/// so the benchmark visits the states an agent really sees.
fn walk_pairs(taxi: &Taxi, n: usize) -> Vec<(usize, usize)> {
    let mut rng = rng_from_seed(7);
    let mut action_seed = 11_u64;
    let mut pairs = Vec::with_capacity(n);
    let mut state = taxi.reset(&mut rng);
    let mut length = 0;
    while pairs.len() < n {
        let action = (splitmix64(&mut action_seed) % taxi.n_actions() as u64) as usize;
        pairs.push((state, action));
        let transition = taxi.step(state, action, &mut rng);
        length += 1;
        if transition.terminal || length == HORIZON {
            state = taxi.reset(&mut rng);
            length = 0;
        } else {
            state = transition.next_state;
        }
    }
    pairs
}

/// `Taxi::step` over a fixed sequence of pairs; throughput is reported per step.
fn taxi_step(c: &mut Criterion) {
    let taxi = Taxi::new(TaxiMap::classic());
    let pairs = walk_pairs(&taxi, N_PAIRS);
    let mut rng = rng_from_seed(3);
    let mut group = c.benchmark_group("taxi_step");
    group.throughput(Throughput::Elements(N_PAIRS as u64));
    group.bench_function("taxi_step", |b| {
        b.iter(|| {
            let mut total = 0.0;
            for &(state, action) in black_box(&pairs) {
                let transition = taxi.step(black_box(state), black_box(action), &mut rng);
                total += transition.reward + transition.next_state as f64;
            }
            black_box(total)
        });
    });
    group.finish();
}

/// Value iteration on the classic Taxi MDP from scratch to tolerance 1e-10.
fn value_iteration_taxi(c: &mut Criterion) {
    let mdp = Taxi::new(TaxiMap::classic()).tabular_mdp();
    let config = ValueIterationConfig::new(Discount::new(GAMMA).expect("0.95 is a valid discount"));
    c.bench_function("value_iteration_taxi", |b| {
        b.iter(|| value_iteration(black_box(&mdp), black_box(&config)).expect("Taxi converges at gamma 0.95"));
    });
}

/// One R-Max run of 20,000 agent steps on Taxi, judged after every episode.
fn rmax_run_taxi(c: &mut Criterion) {
    let taxi = Taxi::new(TaxiMap::classic());
    let gamma = Discount::new(GAMMA).expect("0.95 is a valid discount");
    let evaluator =
        Evaluator::new(taxi.tabular_mdp(), gamma, EvaluationSet::StartStates, 1e-6).expect("Taxi can be solved");
    let params =
        RMaxParams::new(taxi.n_states(), taxi.n_actions(), GAMMA, 20.0).m(1).check().expect("valid R-Max parameters");
    let config = ProtocolConfig { horizon: HORIZON, max_agent_steps: RMAX_STEPS, max_episodes: usize::MAX };
    let mut group = c.benchmark_group("rmax_run_taxi");
    group.sample_size(10);
    group.bench_function("rmax_run_taxi", |b| {
        b.iter(|| {
            let mut agent = RMax::new(params.clone());
            let mut rng = rng_from_seed(1);
            let outcome = apprenticeship::run(&taxi, &mut agent, &mut NoTeacher, &evaluator, &config, &mut rng)
                .expect("the protocol runs");
            black_box(outcome.steps_to_optimal)
        });
    });
    group.finish();
}

/// The three benchmarks in one group (what `criterion_group!` would generate, documented).
fn benches() {
    let mut c = Criterion::default().configure_from_args();
    taxi_step(&mut c);
    value_iteration_taxi(&mut c);
    rmax_run_taxi(&mut c);
}

criterion_main!(benches);
