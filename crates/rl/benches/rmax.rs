//! Benchmarks of R-Max's planning cost on a Taxi-sized (500 states x 6 actions) deterministic
//! MDP built here, without domain code: the cost of making every pair known (one replan each)
//! and of a whole autonomous run. Inputs are built outside the timed loops; seeds are fixed.

// criterion's macros generate undocumented public functions.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use help_mdp::apprenticeship::{run, ProtocolConfig};
use help_mdp::{
    rng_from_seed, Agent, Discount, Environment, EvaluationSet, Evaluator, NoTeacher, TabularEnvironment, TabularMdp,
    TabularMdpBuilder, Transition,
};
use help_rl::{RMax, RMaxParams};
use rand::seq::SliceRandom;

/// 25 cells of a 5x5 grid times 20 modes; actions 0-3 move, 4 advances the mode where the cell
/// matches it, 5 ends the episode (+20) at cell 24 in mode 19; everything else costs -1 or -10.
fn taxi_sized() -> TabularMdp {
    let mut b = TabularMdpBuilder::new(500, 6);
    for s in 0..500usize {
        let (cell, mode) = (s / 20, s % 20);
        let (row, col) = (cell / 5, cell % 5);
        let moves = [
            ((row + 1).min(4), col),
            (row.saturating_sub(1), col),
            (row, (col + 1).min(4)),
            (row, col.saturating_sub(1)),
        ];
        for (a, (r, c)) in moves.into_iter().enumerate() {
            b.outcome(s, a, 1.0, (r * 5 + c) * 20 + mode, -1.0, false).unwrap();
        }
        if cell == mode % 25 && mode < 19 {
            b.outcome(s, 4, 1.0, s + 1, -1.0, false).unwrap();
        } else {
            b.outcome(s, 4, 1.0, s, -10.0, false).unwrap();
        }
        if cell == 24 && mode == 19 {
            b.outcome(s, 5, 1.0, s, 20.0, true).unwrap();
        } else {
            b.outcome(s, 5, 1.0, s, -10.0, false).unwrap();
        }
    }
    b.uniform_start(&(0..25).map(|cell| cell * 20).collect::<Vec<_>>());
    b.build().unwrap()
}

fn params() -> RMaxParams {
    RMaxParams::new(500, 6, 0.95, 20.0)
}

fn bench(c: &mut Criterion) {
    let mdp = taxi_sized();
    let env = TabularEnvironment::new(mdp.clone());
    let mut rng = rng_from_seed(1);
    let mut transitions: Vec<Transition> =
        (0..500).flat_map(|s| (0..6).map(move |a| (s, a))).map(|(s, a)| env.step(s, a, &mut rng)).collect();
    transitions.shuffle(&mut rng);
    let valid = params().check().unwrap();

    c.bench_function("rmax: 3000 replans (every pair of a 500x6 MDP becomes known)", |b| {
        b.iter(|| {
            let mut agent = RMax::new(valid.clone());
            for t in &transitions {
                agent.observe(t);
            }
            agent.n_replans()
        })
    });

    let evaluator = Evaluator::new(mdp, Discount::new(0.95).unwrap(), EvaluationSet::StartStates, 1e-6).unwrap();
    let config = ProtocolConfig { horizon: 200, max_agent_steps: 10_000, max_episodes: 1_000 };
    c.bench_function("rmax: autonomous run, 10,000 steps on a 500x6 MDP", |b| {
        b.iter(|| {
            let mut agent = RMax::new(valid.clone());
            run(&env, &mut agent, &mut NoTeacher, &evaluator, &config, &mut rng_from_seed(2)).unwrap().steps_to_optimal
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
