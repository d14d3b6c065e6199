//! Test-only worlds with an OO-MDP view, built here so help-rl's tests need no domain crate: a
//! grid taxi (with the classic map it has Gymnasium Taxi-v3's dynamics, Cartesian y), a
//! combination lock, and an optimal simulated teacher for the apprenticeship loop.

use help_mdp::{
    apprenticeship::{run, ProtocolConfig, ProtocolOutcome},
    q_values, rng_from_seed, value_iteration, Agent, Discount, Environment, Episode, EvaluationSet, Evaluator,
    ObjectView, Rng, TabularEnvironment, TabularMdp, TabularMdpBuilder, Teacher, Trace, ValueIterationConfig,
};

/// Term bits, in Taxi's order.
pub const TOUCH_N: u64 = 1;
pub const TOUCH_S: u64 = 2;
pub const TOUCH_E: u64 = 4;
pub const TOUCH_W: u64 = 8;
pub const ON_PASSENGER: u64 = 16;
pub const ON_DESTINATION: u64 = 32;
pub const IN_TAXI: u64 = 64;
pub const ON_STAND: u64 = 128;

/// A taxi on a `width` x `height` grid; `walls_east` lists cells (x, y) with a wall on their east
/// side. Actions 0 south, 1 north, 2 east, 3 west, 4 pickup, 5 dropoff.
#[derive(Debug, Clone)]
pub struct GridTaxi {
    pub width: i64,
    pub height: i64,
    pub stands: Vec<(i64, i64)>,
    pub walls_east: Vec<(i64, i64)>,
}

impl GridTaxi {
    /// Taxi-v3's 5x5 map in Cartesian coordinates (y = 4 - row).
    pub fn classic() -> Self {
        let wall = |row: i64, col: i64| (col, 4 - row);
        Self {
            width: 5,
            height: 5,
            stands: vec![(0, 4), (4, 4), (0, 0), (3, 0)],
            walls_east: vec![wall(0, 1), wall(1, 1), wall(3, 0), wall(3, 2), wall(4, 0), wall(4, 2)],
        }
    }

    /// A 3x2 grid with two stands and one wall.
    pub fn tiny() -> Self {
        Self { width: 3, height: 2, stands: vec![(0, 0), (2, 1)], walls_east: vec![(0, 0)] }
    }

    fn n_stands(&self) -> usize {
        self.stands.len()
    }

    pub fn n_states(&self) -> usize {
        (self.width * self.height) as usize * (self.n_stands() + 1) * self.n_stands()
    }

    pub fn encode(&self, x: i64, y: i64, passenger: usize, destination: usize) -> usize {
        (((y * self.width + x) as usize) * (self.n_stands() + 1) + passenger) * self.n_stands() + destination
    }

    pub fn decode(&self, state: usize) -> (i64, i64, usize, usize) {
        let destination = state % self.n_stands();
        let rest = state / self.n_stands();
        let passenger = rest % (self.n_stands() + 1);
        let cell = (rest / (self.n_stands() + 1)) as i64;
        (cell % self.width, cell / self.width, passenger, destination)
    }

    fn stand_at(&self, x: i64, y: i64) -> Option<usize> {
        self.stands.iter().position(|&s| s == (x, y))
    }

    fn blocked(&self, x: i64, y: i64, action: usize) -> bool {
        match action {
            0 => y == 0,
            1 => y == self.height - 1,
            2 => x == self.width - 1 || self.walls_east.contains(&(x, y)),
            3 => x == 0 || self.walls_east.contains(&(x - 1, y)),
            _ => false,
        }
    }

    /// (next_state, reward, terminal).
    pub fn step(&self, state: usize, action: usize) -> (usize, f64, bool) {
        let (x, y, passenger, destination) = self.decode(state);
        let in_taxi = passenger == self.n_stands();
        let here = self.stand_at(x, y);
        match action {
            0..=3 => {
                if self.blocked(x, y, action) {
                    return (state, -1.0, false);
                }
                let (dx, dy) = [(0, -1), (0, 1), (1, 0), (-1, 0)][action];
                (self.encode(x + dx, y + dy, passenger, destination), -1.0, false)
            }
            4 => {
                if !in_taxi && here == Some(passenger) {
                    (self.encode(x, y, self.n_stands(), destination), -1.0, false)
                } else {
                    (state, -10.0, false)
                }
            }
            _ => match (in_taxi, here) {
                (true, Some(stand)) if stand == destination => (self.encode(x, y, stand, destination), 20.0, true),
                (true, Some(stand)) => (self.encode(x, y, stand, destination), -1.0, false),
                _ => (state, -10.0, false),
            },
        }
    }

    pub fn start_states(&self) -> Vec<usize> {
        (0..self.n_states())
            .filter(|&s| {
                let (_, _, p, d) = self.decode(s);
                p < self.n_stands() && p != d
            })
            .collect()
    }

    pub fn mdp(&self) -> TabularMdp {
        let mut b = TabularMdpBuilder::new(self.n_states(), 6);
        for s in 0..self.n_states() {
            for a in 0..6 {
                let (next, reward, terminal) = self.step(s, a);
                b.outcome(s, a, 1.0, next, reward, terminal).unwrap();
            }
        }
        b.uniform_start(&self.start_states());
        b.build().unwrap()
    }
}

impl ObjectView for GridTaxi {
    fn attribute_names(&self) -> Vec<String> {
        ["taxi.x", "taxi.y", "passenger.x", "passenger.y", "passenger.in_taxi", "destination.x", "destination.y"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    fn attributes(&self, state: usize) -> Vec<i64> {
        let (x, y, passenger, destination) = self.decode(state);
        let (px, py, in_taxi) = if passenger == self.n_stands() {
            (x, y, 1)
        } else {
            (self.stands[passenger].0, self.stands[passenger].1, 0)
        };
        let (dx, dy) = self.stands[destination];
        vec![x, y, px, py, in_taxi, dx, dy]
    }

    fn term_names(&self) -> Vec<String> {
        (0..8).map(|i| format!("term{i}")).collect()
    }

    fn terms(&self, state: usize) -> u64 {
        let (x, y, passenger, destination) = self.decode(state);
        let here = self.stand_at(x, y);
        let in_taxi = passenger == self.n_stands();
        let mut bits = 0;
        for (bit, on) in [
            (TOUCH_N, self.blocked(x, y, 1)),
            (TOUCH_S, self.blocked(x, y, 0)),
            (TOUCH_E, self.blocked(x, y, 2)),
            (TOUCH_W, self.blocked(x, y, 3)),
            (ON_PASSENGER, in_taxi || here == Some(passenger)),
            (ON_DESTINATION, here == Some(destination)),
            (IN_TAXI, in_taxi),
            (ON_STAND, here.is_some()),
        ] {
            if on {
                bits |= bit;
            }
        }
        bits
    }

    fn state_from_attributes(&self, a: &[i64]) -> Option<usize> {
        let &[x, y, px, py, in_taxi, dx, dy] = a else { return None };
        if !(0..self.width).contains(&x) || !(0..self.height).contains(&y) {
            return None;
        }
        let destination = self.stand_at(dx, dy)?;
        let passenger = match in_taxi {
            1 if (px, py) == (x, y) => self.n_stands(),
            0 => self.stand_at(px, py)?,
            _ => return None,
        };
        Some(self.encode(x, y, passenger, destination))
    }
}

/// A combination lock: `n` binary tumblers, action `i < n` flips tumbler `i` (-1), action `n`
/// unlocks: +`prize` and the end when every tumbler in `relevant` is 1, else -1 and nothing.
#[derive(Debug, Clone)]
pub struct Lock {
    pub n: usize,
    pub relevant: u64,
    pub prize: f64,
}

impl Lock {
    pub fn n_states(&self) -> usize {
        1 << self.n
    }

    pub fn n_actions(&self) -> usize {
        self.n + 1
    }

    pub fn mdp(&self) -> TabularMdp {
        let mut b = TabularMdpBuilder::new(self.n_states(), self.n_actions());
        for s in 0..self.n_states() {
            for a in 0..self.n {
                b.outcome(s, a, 1.0, s ^ (1 << a), -1.0, false).unwrap();
            }
            if s as u64 & self.relevant == self.relevant {
                b.outcome(s, self.n, 1.0, s, self.prize, true).unwrap();
            } else {
                b.outcome(s, self.n, 1.0, s, -1.0, false).unwrap();
            }
        }
        b.uniform_start(
            &(0..self.n_states()).filter(|&s| s as u64 & self.relevant != self.relevant).collect::<Vec<_>>(),
        );
        b.build().unwrap()
    }
}

impl ObjectView for Lock {
    fn attribute_names(&self) -> Vec<String> {
        (0..self.n).map(|i| format!("tumbler{i}")).collect()
    }
    fn attributes(&self, state: usize) -> Vec<i64> {
        (0..self.n).map(|i| ((state >> i) & 1) as i64).collect()
    }
    fn term_names(&self) -> Vec<String> {
        (0..self.n).map(|i| format!("set{i}")).collect()
    }
    fn terms(&self, state: usize) -> u64 {
        state as u64
    }
    fn state_from_attributes(&self, a: &[i64]) -> Option<usize> {
        if a.len() != self.n || a.iter().any(|&v| v != 0 && v != 1) {
            return None;
        }
        Some(a.iter().enumerate().map(|(i, &v)| (v as usize) << i).sum())
    }
}

/// The optimal teacher of thesis section 3.2.1: if the agent took an action worse than optimal
/// by more than `eps`, it gives the optimal policy's trace from the episode's start.
pub struct OptimalTeacher {
    q: Vec<f64>,
    values: Vec<f64>,
    n_actions: usize,
    horizon: usize,
    eps: f64,
}

impl OptimalTeacher {
    pub fn new(mdp: &TabularMdp, gamma: f64, horizon: usize) -> Self {
        let g = Discount::new(gamma).unwrap();
        let values = value_iteration(mdp, &ValueIterationConfig::new(g)).unwrap().values;
        let q = q_values(mdp, &values, g).unwrap();
        Self { q, values, n_actions: mdp.n_actions(), horizon, eps: 1e-6 }
    }

    fn best(&self, s: usize) -> usize {
        help_mdp::argmax_lowest(&self.q[s * self.n_actions..(s + 1) * self.n_actions])
    }
}

impl Teacher for OptimalTeacher {
    fn review(&mut self, episode: &Episode, env: &dyn Environment, rng: &mut Rng) -> Option<Trace> {
        let worse = episode
            .transitions
            .iter()
            .any(|t| self.q[t.state * self.n_actions + t.action] < self.values[t.state] - self.eps);
        if !worse && episode.ended() {
            return None;
        }
        let mut trace = Episode::new(episode.start);
        let mut s = episode.start;
        while trace.len() < self.horizon {
            let t = env.step(s, self.best(s), rng);
            trace.transitions.push(t);
            s = t.next_state;
            if t.terminal {
                break;
            }
        }
        Some(trace)
    }

    fn policy_value(&self, state: usize) -> Option<f64> {
        Some(self.values[state])
    }
}

/// Runs the apprenticeship protocol on `mdp` (all start states evaluated, epsilon 1e-6).
pub fn protocol(
    mdp: &TabularMdp,
    agent: &mut dyn Agent,
    teacher: &mut dyn Teacher,
    gamma: f64,
    config: &ProtocolConfig,
    seed: u64,
) -> ProtocolOutcome {
    let env = TabularEnvironment::new(mdp.clone());
    let evaluator =
        Evaluator::new(mdp.clone(), Discount::new(gamma).unwrap(), EvaluationSet::StartStates, 1e-6).unwrap();
    run(&env, agent, teacher, &evaluator, config, &mut rng_from_seed(seed)).unwrap()
}
