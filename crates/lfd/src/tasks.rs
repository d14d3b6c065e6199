//! Simulated demonstrators and the 2D tasks of thesis section 2.1.4: the mouse task
//! (start anywhere, go to the File, carry it to the Bin; Calinon 2007) and 2D obstacle
//! avoidance. They produce `demo::Demonstrations` for `task` and score its reproductions;
//! `nao` reuses the human motion model in 3D and `experiments` runs them all.
//!
//! ## How the simulated person moves
//!
//! A demonstration visits a list of waypoints. Each leg follows a minimum-jerk time law
//! (Flash & Hogan 1985: `10u^3 - 15u^4 + 6u^5`, the speed profile of human reaching),
//! lasting `0.35 s + distance / 120 units/s`, stretched or shrunk by a random factor
//! (timing variation, default 15%); the path bows sideways by a smooth random bump
//! (`4u(1-u)` times a normal draw of 6% of the leg length); the hand pauses at a waypoint
//! for a random dwell (a click, a grasp); every sample gets a little Gaussian tremor
//! (default 0.1 units). Samples are taken at 50 Hz. Everything is drawn from the seeded
//! generator handed in.

use rand::Rng;
use rand_distr::{Distribution, Normal};

use crate::demo::{Demonstration, Demonstrations};
use crate::task::Reproduction;

/// Parameters of the simulated person.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HumanMotion {
    /// Standard deviation of the per-sample tremor, in workspace units (default 0.1).
    pub tremor: f64,
    /// Relative standard deviation of leg durations and dwells (default 0.15).
    pub timing_variation: f64,
    /// Standard deviation of the sideways bow, as a fraction of the leg length (default 0.06).
    pub bow: f64,
    /// Sampling rate in Hz (default 50).
    pub sample_rate: f64,
}

impl Default for HumanMotion {
    fn default() -> Self {
        Self { tremor: 0.1, timing_variation: 0.15, bow: 0.06, sample_rate: 50.0 }
    }
}

/// A place the person moves to, and how long they stay there (seconds, before jitter).
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoint {
    /// Position (2 or 3 values).
    pub position: Vec<f64>,
    /// Pause on arrival, in seconds.
    pub dwell: f64,
}

fn min_jerk(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
}

/// A smooth unit vector perpendicular to `dir` (2D: the left normal; 3D: mixed with up).
fn sideways(dir: &[f64], rng: &mut impl Rng) -> Vec<f64> {
    if dir.len() == 2 {
        return vec![-dir[1], dir[0]];
    }
    let helper = if dir[2].abs() < 0.9 { [0.0, 0.0, 1.0] } else { [1.0, 0.0, 0.0] };
    let mut n = [
        dir[1] * helper[2] - dir[2] * helper[1],
        dir[2] * helper[0] - dir[0] * helper[2],
        dir[0] * helper[1] - dir[1] * helper[0],
    ];
    let angle: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
    let m = [dir[1] * n[2] - dir[2] * n[1], dir[2] * n[0] - dir[0] * n[2], dir[0] * n[1] - dir[1] * n[0]];
    for i in 0..3 {
        n[i] = n[i] * angle.cos() + m[i] * angle.sin();
    }
    let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-12);
    n.iter().map(|v| v / norm).collect()
}

/// Samples one demonstration through `waypoints` (the first is the start): times and
/// flat positions.
pub fn human_path(waypoints: &[Waypoint], motion: &HumanMotion, rng: &mut impl Rng) -> (Vec<f64>, Vec<f64>) {
    human_path_detoured(waypoints, &[], motion, rng)
}

/// [`human_path`] with a deliberate detour on some legs: leg `i` (from waypoint `i` to
/// `i + 1`) is displaced by `detours[i]` (a vector in workspace units, empty or missing for
/// none) times the same smooth bump `4e(1 - e)` as the bow, so it peaks at the leg's middle.
/// The leg lasts as long as a straight leg of length `distance + |detour|` (the longer way
/// takes longer). No detour draws nothing from `rng`: with none, this is [`human_path`].
pub fn human_path_detoured(
    waypoints: &[Waypoint],
    detours: &[Vec<f64>],
    motion: &HumanMotion,
    rng: &mut impl Rng,
) -> (Vec<f64>, Vec<f64>) {
    let dims = waypoints[0].position.len();
    let jitter = Normal::new(0.0, motion.timing_variation.max(0.0)).expect("finite sd");
    let tremor = Normal::new(0.0, motion.tremor.max(0.0)).expect("finite sd");
    let bow = Normal::new(0.0, motion.bow.max(0.0)).expect("finite sd");
    // Build a piecewise description: (start time, duration, from, to, bow vector) plus dwells.
    struct Leg {
        t0: f64,
        duration: f64,
        from: Vec<f64>,
        to: Vec<f64>,
        bow: Vec<f64>,
    }
    let mut legs = Vec::new();
    let mut t = (waypoints[0].dwell * (1.0 + jitter.sample(rng))).max(0.0);
    for (i, pair) in waypoints.windows(2).enumerate() {
        let (a, b) = (&pair[0].position, &pair[1].position);
        let dist = a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum::<f64>().sqrt();
        let detour = detours.get(i).filter(|d| d.len() == dims);
        let extra = detour.map_or(0.0, |d| d.iter().map(|v| v * v).sum::<f64>().sqrt());
        let duration = ((0.35 + (dist + extra) / 120.0) * (1.0 + jitter.sample(rng))).max(0.15);
        let dir: Vec<f64> = a.iter().zip(b).map(|(p, q)| (q - p) / dist.max(1e-12)).collect();
        let side = sideways(&dir, rng);
        let amount = bow.sample(rng) * dist;
        legs.push(Leg {
            t0: t,
            duration,
            from: a.clone(),
            to: b.clone(),
            bow: side.iter().enumerate().map(|(c, s)| s * amount + detour.map_or(0.0, |d| d[c])).collect(),
        });
        t += duration + (pair[1].dwell * (1.0 + jitter.sample(rng))).max(0.0);
    }
    let total = t;
    let n = ((total * motion.sample_rate).ceil() as usize).max(2) + 1;
    let mut times = Vec::with_capacity(n);
    let mut positions = Vec::with_capacity(n * dims);
    for j in 0..n {
        let time = total * j as f64 / (n - 1) as f64;
        times.push(time);
        // The leg in progress (or the last one finished).
        let leg = legs.iter().rev().find(|l| l.t0 <= time).unwrap_or(&legs[0]);
        let u = ((time - leg.t0) / leg.duration).clamp(0.0, 1.0);
        let e = min_jerk(u);
        let bump = 4.0 * e * (1.0 - e);
        for c in 0..dims {
            let v = leg.from[c] + e * (leg.to[c] - leg.from[c]) + bump * leg.bow[c] + tremor.sample(rng);
            positions.push(v);
        }
    }
    (times, positions)
}

fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum::<f64>().sqrt()
}

/// The mouse task on a 100 x 100 workspace.
pub mod mouse {
    use super::*;

    /// Width of the workspace (both axes span `0..WIDTH`).
    pub const WIDTH: f64 = 100.0;
    /// Success distance: 2% of the workspace width.
    pub const SUCCESS_RADIUS: f64 = 0.02 * WIDTH;
    /// Object names, in column order.
    pub const OBJECTS: [&str; 2] = ["file", "bin"];

    /// Where the mouse starts and where the File and the Bin are.
    #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Config {
        /// Mouse start.
        pub start: [f64; 2],
        /// The File.
        pub file: [f64; 2],
        /// The Bin.
        pub bin: [f64; 2],
    }

    /// A random configuration: all three inside `[10, 90]^2`, each pair at least 25 apart.
    pub fn random_config(rng: &mut impl Rng) -> Config {
        loop {
            let mut p = || [rng.gen_range(10.0..90.0), rng.gen_range(10.0..90.0)];
            let (start, file, bin) = (p(), p(), p());
            if dist2(&start, &file) >= 25.0 && dist2(&file, &bin) >= 25.0 && dist2(&start, &bin) >= 25.0 {
                return Config { start, file, bin };
            }
        }
    }

    /// One demonstration: from the start to the File (a pause to grab it), then to the Bin
    /// (a pause to drop it). The File's column holds where it was picked up.
    pub fn demonstrate(id: &str, config: &Config, motion: &HumanMotion, rng: &mut impl Rng) -> Demonstration {
        let waypoints = [
            Waypoint { position: config.start.to_vec(), dwell: 0.15 },
            Waypoint { position: config.file.to_vec(), dwell: 0.3 },
            Waypoint { position: config.bin.to_vec(), dwell: 0.3 },
        ];
        let (times, positions) = human_path(&waypoints, motion, rng);
        let objects =
            times.iter().flat_map(|_| [config.file[0], config.file[1], config.bin[0], config.bin[1]]).collect();
        Demonstration { id: id.to_string(), times, positions, objects }
    }

    /// `n` demonstrations in random configurations.
    pub fn demonstrations(n: usize, motion: &HumanMotion, rng: &mut impl Rng) -> (Demonstrations, Vec<Config>) {
        let configs: Vec<Config> = (0..n.max(1)).map(|_| random_config(rng)).collect();
        let demos =
            configs.iter().enumerate().map(|(i, c)| demonstrate(&(i + 1).to_string(), c, motion, rng)).collect();
        (
            Demonstrations::new(2, OBJECTS.iter().map(|s| s.to_string()).collect(), demos)
                .expect("simulated demonstrations are valid"),
            configs,
        )
    }

    /// The outlier's detour (`demo-outlier`, thesis 2.1.5 figure 2.21) points this way: up,
    /// towards the top of the screen, the same way in every configuration, so that in the
    /// object frames (constraints `c = x - o`) every detoured demonstration shows the same
    /// displaced route.
    pub const DETOUR_DIRECTION: [f64; 2] = [0.0, 1.0];
    /// The highest a detour may reach (the screen's edge, less a margin).
    pub const DETOUR_CEILING: f64 = 95.0;

    /// A random configuration (as [`random_config`]) whose File-to-Bin carry leaves room
    /// above its middle for a detour of `headroom` units below [`DETOUR_CEILING`].
    pub fn random_config_with_headroom(headroom: f64, rng: &mut impl Rng) -> Config {
        loop {
            let c = random_config(rng);
            if (c.file[1] + c.bin[1]) / 2.0 + headroom.max(0.0) <= DETOUR_CEILING {
                return c;
            }
        }
    }

    /// A demonstration that carries the File to the Bin the long way round: a person dragging
    /// the File up and over whatever lies between it and the Bin (another window, the icons
    /// in between), so the carry swings `detour` units towards the top of the screen
    /// ([`DETOUR_DIRECTION`]) at its middle. Otherwise the same simulated person as
    /// [`demonstrate`] (bow, tremor, timing); the approach to the File is unchanged.
    pub fn demonstrate_detour(
        id: &str,
        config: &Config,
        detour: f64,
        motion: &HumanMotion,
        rng: &mut impl Rng,
    ) -> Demonstration {
        let waypoints = [
            Waypoint { position: config.start.to_vec(), dwell: 0.15 },
            Waypoint { position: config.file.to_vec(), dwell: 0.3 },
            Waypoint { position: config.bin.to_vec(), dwell: 0.3 },
        ];
        let carry = DETOUR_DIRECTION.iter().map(|d| d * detour).collect();
        let (times, positions) = human_path_detoured(&waypoints, &[vec![], carry], motion, rng);
        let objects =
            times.iter().flat_map(|_| [config.file[0], config.file[1], config.bin[0], config.bin[1]]).collect();
        Demonstration { id: id.to_string(), times, positions, objects }
    }

    /// The noiseless route of a demonstration with carry detour `detour` (0: the usual
    /// route) in `config`, as a path of `2n + 1` points: straight from the start to the
    /// File, then the carry `file + e (bin - file) + 4e(1 - e) detour DETOUR_DIRECTION`.
    pub fn route(config: &Config, detour: f64, n: usize) -> Vec<[f64; 2]> {
        let n = n.max(1);
        let mut path = Vec::with_capacity(2 * n + 1);
        for j in 0..n {
            let e = j as f64 / n as f64;
            path.push([0, 1].map(|c| config.start[c] + e * (config.file[c] - config.start[c])));
        }
        for j in 0..=n {
            let e = j as f64 / n as f64;
            let lift = 4.0 * e * (1.0 - e) * detour;
            path.push(
                [0, 1].map(|c| config.file[c] + e * (config.bin[c] - config.file[c]) + lift * DETOUR_DIRECTION[c]),
            );
        }
        path
    }

    /// How far `positions` stray from every one of the routes with carry detours `detours`
    /// in `config`: the largest, over the points, of the distance to the nearest point of
    /// the nearest route ([`route`] with 200 points per leg). Small when the path follows
    /// one of the routes all the way; large when some part of it runs where none goes.
    pub fn route_distance(positions: &[Vec<f64>], config: &Config, detours: &[f64]) -> f64 {
        let routes: Vec<Vec<[f64; 2]>> = detours.iter().map(|&d| route(config, d, 200)).collect();
        positions
            .iter()
            .map(|p| routes.iter().flatten().map(|q| dist2(&p[0..2], q)).fold(f64::INFINITY, f64::min))
            .fold(0.0, f64::max)
    }

    /// [`route_distance`] on the carry alone: the points from the path's closest approach to
    /// the File on, against the carry legs of the routes. The approach from a new start is
    /// left out (no detour changes it, and a model's approach from a start no demonstration
    /// used strays from the straight line on its own).
    pub fn carry_route_distance(positions: &[Vec<f64>], config: &Config, detours: &[f64]) -> f64 {
        let grab = positions
            .iter()
            .enumerate()
            .min_by(|a, b| dist2(&a.1[0..2], &config.file).total_cmp(&dist2(&b.1[0..2], &config.file)))
            .map_or(0, |(j, _)| j);
        let carries: Vec<[f64; 2]> = detours.iter().flat_map(|&d| route(config, d, 200).split_off(200)).collect();
        positions[grab..]
            .iter()
            .map(|p| carries.iter().map(|q| dist2(&p[0..2], q)).fold(f64::INFINITY, f64::min))
            .fold(0.0, f64::max)
    }

    /// How a reproduction did on the mouse task.
    #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
    pub struct Outcome {
        /// Closest approach to the File (its position at each step).
        pub file_distance: f64,
        /// Distance of the final position to the Bin's final position.
        pub bin_distance: f64,
        /// The path came within [`SUCCESS_RADIUS`] of the File, then ended within it of the Bin.
        pub success: bool,
    }

    /// Scores a reproduction whose objects are `file`, `bin` in that order.
    pub fn evaluate(rep: &Reproduction) -> Outcome {
        let mut file_distance = f64::INFINITY;
        let mut file_step = None;
        for (j, (p, o)) in rep.positions.iter().zip(&rep.object_positions).enumerate() {
            let d = dist2(p, &o[0..2]);
            if d < file_distance {
                file_distance = d;
            }
            if d <= SUCCESS_RADIUS && file_step.is_none() {
                file_step = Some(j);
            }
        }
        let last = rep.positions.len() - 1;
        let bin_distance = dist2(&rep.positions[last], &rep.object_positions[last][2..4]);
        let success = file_step.is_some_and(|j| j < last) && bin_distance <= SUCCESS_RADIUS;
        Outcome { file_distance, bin_distance, success }
    }
}

/// 2D obstacle avoidance: go from a start on the left to a goal on the right over a wall.
pub mod obstacle {
    use super::*;

    /// Object names, in column order: the start, the top centre of the wall, the goal.
    pub const OBJECTS: [&str; 3] = ["start", "top", "goal"];
    /// Wall thickness.
    pub const WALL_WIDTH: f64 = 4.0;
    /// Heights demonstrated in the thesis.
    pub const TRAINING_HEIGHTS: [f64; 4] = [5.0, 8.0, 12.0, 15.0];

    /// One placement of start, wall and goal.
    #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Config {
        /// Start (on the left).
        pub start: [f64; 2],
        /// Goal (on the right).
        pub goal: [f64; 2],
        /// Horizontal centre of the wall, which stands on `y = 0`.
        pub wall_x: f64,
        /// Height of the wall.
        pub height: f64,
    }

    impl Config {
        /// The wall's top centre.
        pub fn top(&self) -> [f64; 2] {
            [self.wall_x, self.height]
        }
    }

    /// A random placement for a wall of `height`.
    pub fn random_config(height: f64, rng: &mut impl Rng) -> Config {
        Config {
            start: [rng.gen_range(2.0..12.0), rng.gen_range(0.0..4.0)],
            goal: [rng.gen_range(88.0..98.0), rng.gen_range(0.0..4.0)],
            wall_x: rng.gen_range(42.0..58.0),
            height,
        }
    }

    /// One demonstration: a single smooth sweep from start to goal that lifts to 3-5 units
    /// above the wall's top while passing it.
    pub fn demonstrate(id: &str, config: &Config, motion: &HumanMotion, rng: &mut impl Rng) -> Demonstration {
        let margin = rng.gen_range(3.0..5.0);
        let apex = config.height + margin;
        let jitter = Normal::new(0.0, motion.timing_variation.max(0.0)).expect("finite sd");
        let tremor = Normal::new(0.0, motion.tremor.max(0.0)).expect("finite sd");
        let dwell = 0.15 * (1.0 + jitter.sample(rng)).max(0.2);
        let duration = (0.35 + (config.goal[0] - config.start[0]) / 120.0) * (1.0 + jitter.sample(rng)).max(0.3) + 0.6;
        let total = 2.0 * dwell + duration;
        let n = (total * motion.sample_rate).ceil() as usize + 1;
        let spread = rng.gen_range(11.0..14.0);
        let (mut times, mut positions) = (Vec::with_capacity(n), Vec::with_capacity(2 * n));
        for j in 0..n {
            let t = total * j as f64 / (n - 1) as f64;
            let e = min_jerk((t - dwell) / duration);
            let x = config.start[0] + e * (config.goal[0] - config.start[0]);
            let base = config.start[1] + e * (config.goal[1] - config.start[1]);
            let bump = (-((x - config.wall_x) / spread).powi(4)).exp();
            let y = base + (apex - base) * bump;
            times.push(t);
            positions.extend([x + tremor.sample(rng), y + tremor.sample(rng)]);
        }
        let top = config.top();
        let objects = times
            .iter()
            .flat_map(|_| [config.start[0], config.start[1], top[0], top[1], config.goal[0], config.goal[1]])
            .collect();
        Demonstration { id: id.to_string(), times, positions, objects }
    }

    /// Demonstrations cycling through `heights`, `n` in all.
    pub fn demonstrations(
        n: usize,
        heights: &[f64],
        motion: &HumanMotion,
        rng: &mut impl Rng,
    ) -> (Demonstrations, Vec<Config>) {
        let configs: Vec<Config> =
            (0..n.max(1)).map(|i| random_config(heights[i % heights.len().max(1)], rng)).collect();
        let demos =
            configs.iter().enumerate().map(|(i, c)| demonstrate(&(i + 1).to_string(), c, motion, rng)).collect();
        (
            Demonstrations::new(2, OBJECTS.iter().map(|s| s.to_string()).collect(), demos)
                .expect("simulated demonstrations are valid"),
            configs,
        )
    }

    /// Signed distance from `p` to the wall (negative inside it).
    pub fn signed_distance(p: &[f64], config: &Config) -> f64 {
        let half = WALL_WIDTH / 2.0;
        let dx = (p[0] - config.wall_x).abs() - half;
        let dy_top = p[1] - config.height;
        let dy_bottom = -p[1];
        let dy = dy_top.max(dy_bottom);
        if dx <= 0.0 && dy <= 0.0 {
            dx.max(dy)
        } else {
            (dx.max(0.0).powi(2) + dy.max(0.0).powi(2)).sqrt()
        }
    }

    /// How a reproduction did.
    #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
    pub struct Outcome {
        /// Smallest signed distance of the path to the wall (negative: it went through).
        pub clearance: f64,
        /// Height of the path where it crosses the wall's centre line.
        pub crossing_height: f64,
        /// Distance of the final position to the goal.
        pub goal_distance: f64,
        /// Cleared the wall and ended within 2 units of the goal.
        pub success: bool,
    }

    /// Scores a reproduction (objects `start`, `top`, `goal`).
    pub fn evaluate(rep: &Reproduction, config: &Config) -> Outcome {
        let mut clearance = f64::INFINITY;
        let mut crossing_height = f64::NAN;
        for w in rep.positions.windows(2) {
            clearance = clearance.min(signed_distance(&w[0], config));
            if (w[0][0] - config.wall_x) * (w[1][0] - config.wall_x) <= 0.0 && w[1][0] != w[0][0] {
                let a = (config.wall_x - w[0][0]) / (w[1][0] - w[0][0]);
                let y = w[0][1] + a * (w[1][1] - w[0][1]);
                if crossing_height.is_nan() || y < crossing_height {
                    crossing_height = y;
                }
                if y < config.height {
                    clearance = clearance.min(y - config.height);
                }
            }
        }
        let last = rep.positions.last().expect("a reproduction has positions");
        clearance = clearance.min(signed_distance(last, config));
        let goal_distance = dist2(last, &config.goal);
        let crossing_height = if crossing_height.is_nan() { f64::NEG_INFINITY } else { crossing_height };
        Outcome { clearance, crossing_height, goal_distance, success: clearance > 0.0 && goal_distance <= 2.0 }
    }
}

/// Docking at an oriented object (the `rotated-objects` experiment): a dock has a position
/// and a heading, and is entered only from the front. The person moves from the start to the
/// dock's gate, a point [`dock::GATE_DISTANCE`] in front of it along its heading, pauses there
/// to line up, and moves straight in. Which way the dock faces is part of the task, so a model
/// demonstrated with the dock one way round must turn with it (thesis 2.1.6, limitation 2).
pub mod dock {
    use super::*;

    /// Object names, in column order: the start and the dock (only the dock has an orientation).
    pub const OBJECTS: [&str; 2] = ["start", "dock"];
    /// How far in front of the dock the gate is.
    pub const GATE_DISTANCE: f64 = 20.0;
    /// Success: the path passes within this of the gate.
    pub const GATE_RADIUS: f64 = 3.0;
    /// Success: the path ends within this of the dock.
    pub const DOCK_RADIUS: f64 = 2.0;
    /// Success: the way in is within this many degrees of straight in (not from the side or
    /// the back, as a path that overshoots the dock and comes back would be).
    pub const APPROACH_TOLERANCE_DEGREES: f64 = 30.0;

    /// A placement: where the person starts, where the dock is and which way it faces.
    #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Config {
        /// Start.
        pub start: [f64; 2],
        /// The dock's position.
        pub dock: [f64; 2],
        /// The dock's heading in radians (its opening faces this way).
        pub heading: f64,
    }

    impl Config {
        /// The gate: [`GATE_DISTANCE`] in front of the dock.
        pub fn gate(&self) -> [f64; 2] {
            [self.dock[0] + GATE_DISTANCE * self.heading.cos(), self.dock[1] + GATE_DISTANCE * self.heading.sin()]
        }

        /// The same placement with the dock turned by `angle` radians about its own position.
        pub fn turned(&self, angle: f64) -> Config {
            Config { heading: self.heading + angle, ..*self }
        }
    }

    /// A random placement with the dock's heading `heading`: the dock in `[30, 70]^2` (so the
    /// gate stays on the 100 x 100 screen whichever way it faces), the start in `[5, 95]^2` at
    /// least 35 from the dock.
    pub fn random_config(heading: f64, rng: &mut impl Rng) -> Config {
        let dock = [rng.gen_range(30.0..70.0), rng.gen_range(30.0..70.0)];
        loop {
            let start = [rng.gen_range(5.0..95.0), rng.gen_range(5.0..95.0)];
            if dist2(&start, &dock) >= 35.0 {
                return Config { start, dock, heading };
            }
        }
    }

    /// One demonstration: start, a pause at the gate, then straight in to the dock.
    pub fn demonstrate(id: &str, config: &Config, motion: &HumanMotion, rng: &mut impl Rng) -> Demonstration {
        let waypoints = [
            Waypoint { position: config.start.to_vec(), dwell: 0.15 },
            Waypoint { position: config.gate().to_vec(), dwell: 0.2 },
            Waypoint { position: config.dock.to_vec(), dwell: 0.3 },
        ];
        let (times, positions) = human_path(&waypoints, motion, rng);
        let objects =
            times.iter().flat_map(|_| [config.start[0], config.start[1], config.dock[0], config.dock[1]]).collect();
        Demonstration { id: id.to_string(), times, positions, objects }
    }

    /// `n` demonstrations with the dock's heading drawn uniformly in `[-spread, spread]`
    /// radians; the dock's angle is in the demonstrations (the start has none).
    pub fn demonstrations(
        n: usize,
        spread: f64,
        motion: &HumanMotion,
        rng: &mut impl Rng,
    ) -> (Demonstrations, Vec<Config>) {
        let configs: Vec<Config> = (0..n.max(1))
            .map(|_| {
                let heading = if spread > 0.0 { rng.gen_range(-spread..=spread) } else { 0.0 };
                random_config(heading, rng)
            })
            .collect();
        let demos: Vec<Demonstration> =
            configs.iter().enumerate().map(|(i, c)| demonstrate(&(i + 1).to_string(), c, motion, rng)).collect();
        let angles =
            demos.iter().zip(&configs).map(|(d, c)| d.times.iter().flat_map(|_| [0.0, c.heading]).collect()).collect();
        let demos = Demonstrations::new(2, OBJECTS.iter().map(|s| s.to_string()).collect(), demos)
            .and_then(|d| d.with_angles(angles))
            .expect("simulated demonstrations are valid");
        (demos, configs)
    }

    /// How a reproduction did.
    #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
    pub struct Outcome {
        /// Closest approach of the path to the gate.
        pub gate_distance: f64,
        /// Distance of the final position to the dock.
        pub dock_distance: f64,
        /// Angle in degrees between the way the path went in (from where it last was
        /// [`GATE_DISTANCE`] / 2 from the dock to its end) and straight in against the heading.
        pub approach_error_degrees: f64,
        /// Passed within [`GATE_RADIUS`] of the gate, ended within [`DOCK_RADIUS`] of the dock
        /// and went in within [`APPROACH_TOLERANCE_DEGREES`] of straight in.
        pub success: bool,
    }

    /// Scores a reproduction against `config` (the dock fixed where it puts it).
    pub fn evaluate(positions: &[Vec<f64>], config: &Config) -> Outcome {
        let gate = config.gate();
        let gate_distance = positions.iter().map(|p| dist2(&p[0..2], &gate)).fold(f64::INFINITY, f64::min);
        let last = positions.last().expect("a reproduction has positions");
        let dock_distance = dist2(&last[0..2], &config.dock);
        let entry = positions
            .iter()
            .rposition(|p| dist2(&p[0..2], &config.dock) >= GATE_DISTANCE / 2.0)
            .map_or(&positions[0], |j| &positions[j]);
        let (dx, dy) = (last[0] - entry[0], last[1] - entry[1]);
        let inward = config.heading + std::f64::consts::PI;
        let went = dy.atan2(dx);
        let error = (went - inward).sin().atan2((went - inward).cos()).abs().to_degrees();
        let success =
            gate_distance <= GATE_RADIUS && dock_distance <= DOCK_RADIUS && error <= APPROACH_TOLERANCE_DEGREES;
        Outcome { gate_distance, dock_distance, approach_error_degrees: error, success }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::{Components, LearnParams, ReproduceParams, TaskModel};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn demonstrator_is_deterministic_and_smooth() {
        // Same seed, same demonstration; consecutive samples never jump more than a few units.
        let c = mouse::Config { start: [10.0, 10.0], file: [50.0, 80.0], bin: [90.0, 20.0] };
        let m = HumanMotion::default();
        let a = mouse::demonstrate("a", &c, &m, &mut ChaCha8Rng::seed_from_u64(3));
        let b = mouse::demonstrate("a", &c, &m, &mut ChaCha8Rng::seed_from_u64(3));
        assert_eq!(a, b);
        for w in a.positions.chunks(2).collect::<Vec<_>>().windows(2) {
            assert!(dist2(w[0], w[1]) < 6.0);
        }
        let first = &a.positions[0..2];
        let last = &a.positions[a.positions.len() - 2..];
        assert!(dist2(first, &c.start) < 1.0 && dist2(last, &c.bin) < 1.0);
    }

    #[test]
    fn demonstrations_pass_the_file() {
        // The simulated person really does the task: within 1 unit of the File, ends at the Bin.
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (demos, configs) = mouse::demonstrations(4, &HumanMotion::default(), &mut rng);
        for (d, c) in demos.demos().iter().zip(&configs) {
            let closest = d.positions.chunks(2).map(|p| dist2(p, &c.file)).fold(f64::INFINITY, f64::min);
            assert!(closest < 1.0, "{closest}");
        }
    }

    #[test]
    fn four_demonstrations_solve_new_mouse_configurations() {
        // The target: with 4 demonstrations at least 95% of new configurations
        // succeed (this batch of 20; the full experiment reports the rate over 100).
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let (demos, _) = mouse::demonstrations(4, &HumanMotion::default(), &mut rng);
        let model = TaskModel::learn(&demos, &LearnParams::default().check().unwrap()).unwrap();
        let params = ReproduceParams::for_model(&model);
        let mut successes = 0;
        let trials = 20;
        for _ in 0..trials {
            let c = mouse::random_config(&mut rng);
            let objs = model.object_positions(&[("file", &c.file), ("bin", &c.bin)]).unwrap();
            let rep = model.reproduce(&params, &c.start, &objs).unwrap();
            if mouse::evaluate(&rep).success {
                successes += 1;
            }
        }
        assert!(successes * 100 >= 95 * trials, "{successes}/{trials}");
    }

    #[test]
    fn no_detour_is_the_usual_demonstrator_bit_for_bit() {
        // human_path_detoured without detours draws the same numbers as human_path.
        let c = mouse::Config { start: [10.0, 10.0], file: [50.0, 60.0], bin: [90.0, 20.0] };
        let m = HumanMotion::default();
        let usual = mouse::demonstrate("a", &c, &m, &mut ChaCha8Rng::seed_from_u64(3));
        let zero = mouse::demonstrate_detour("a", &c, 0.0, &m, &mut ChaCha8Rng::seed_from_u64(3));
        assert_eq!(usual, zero);
    }

    #[test]
    fn the_outlier_carries_the_file_the_long_way_round() {
        // A 30-unit detour lifts the middle of the carry about 30 units above the usual
        // demonstrator's, while the approach to the File, the File and the Bin stay as they were.
        let c = mouse::Config { start: [10.0, 10.0], file: [50.0, 40.0], bin: [90.0, 20.0] };
        let m = HumanMotion { bow: 0.0, ..HumanMotion::default() };
        let usual = mouse::demonstrate("a", &c, &m, &mut ChaCha8Rng::seed_from_u64(9));
        let outlier = mouse::demonstrate_detour("a", &c, 30.0, &m, &mut ChaCha8Rng::seed_from_u64(9));
        // The height of the path where it crosses the carry's middle, x = 70.
        let height_at_middle = |d: &crate::demo::Demonstration| {
            d.positions.chunks(2).min_by(|p, q| (p[0] - 70.0).abs().total_cmp(&(q[0] - 70.0).abs())).unwrap()[1]
        };
        let lift = height_at_middle(&outlier) - height_at_middle(&usual);
        assert!((lift - 30.0).abs() < 4.0, "{lift}");
        let closest = outlier.positions.chunks(2).map(|p| dist2(p, &c.file)).fold(f64::INFINITY, f64::min);
        assert!(closest < 1.0, "{closest}");
        let last = &outlier.positions[outlier.positions.len() - 2..];
        assert!(dist2(last, &c.bin) < 1.0);
        // Each path follows its own route, not the other's.
        let path = |d: &crate::demo::Demonstration| d.positions.chunks(2).map(|p| p.to_vec()).collect::<Vec<_>>();
        assert!(mouse::route_distance(&path(&outlier), &c, &[30.0]) < 3.0);
        assert!(mouse::route_distance(&path(&outlier), &c, &[0.0]) > 25.0);
        assert!(mouse::route_distance(&path(&usual), &c, &[0.0]) < 3.0);
        assert!(mouse::route_distance(&path(&usual), &c, &[0.0, 30.0]) < 3.0);
        assert!(mouse::carry_route_distance(&path(&outlier), &c, &[30.0]) < 3.0);
        assert!(mouse::carry_route_distance(&path(&outlier), &c, &[0.0]) > 25.0);
        // On the carry alone a straight approach is no help: the usual path is far from the
        // detoured carry although its approach lies on the detour route's approach.
        assert!(mouse::carry_route_distance(&path(&usual), &c, &[30.0]) > 15.0);
        // Headroom keeps the detour on the screen.
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..50 {
            let c = mouse::random_config_with_headroom(30.0, &mut rng);
            assert!((c.file[1] + c.bin[1]) / 2.0 + 30.0 <= mouse::DETOUR_CEILING);
        }
    }

    #[test]
    fn obstacle_clearance_at_an_untrained_height() {
        // Trained on walls of 5, 8, 12 and 15, the path clears a wall of 10.
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let (demos, _) = obstacle::demonstrations(6, &obstacle::TRAINING_HEIGHTS, &HumanMotion::default(), &mut rng);
        let p = LearnParams { components: Components::Fixed(5), ..LearnParams::default() };
        let model = TaskModel::learn(&demos, &p.check().unwrap()).unwrap();
        let c = obstacle::random_config(10.0, &mut rng);
        let objs = model.object_positions(&[("start", &c.start), ("top", &c.top()), ("goal", &c.goal)]).unwrap();
        let rep = model.reproduce(&ReproduceParams::for_model(&model), &c.start, &objs).unwrap();
        let out = obstacle::evaluate(&rep, &c);
        assert!(out.success, "{out:?}");
    }

    #[test]
    fn signed_distance_is_negative_inside_the_wall() {
        // Inside the wall the signed distance is negative; above it, the height difference.
        let c = obstacle::Config { start: [0.0, 0.0], goal: [100.0, 0.0], wall_x: 50.0, height: 10.0 };
        assert!(obstacle::signed_distance(&[50.0, 5.0], &c) < 0.0);
        assert!((obstacle::signed_distance(&[50.0, 13.0], &c) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn docking_succeeds_only_through_the_gate_and_from_the_front() {
        // A dock at (50, 50) facing up (90 degrees) has its gate at (50, 70). A path from the
        // left to the gate, then straight down into the dock succeeds; one that goes straight
        // in from below (through the back) misses the gate and comes in 180 degrees off.
        let c = dock::Config { start: [10.0, 70.0], dock: [50.0, 50.0], heading: std::f64::consts::FRAC_PI_2 };
        assert!((c.gate()[0] - 50.0).abs() < 1e-9 && (c.gate()[1] - 70.0).abs() < 1e-9);
        let line = |from: [f64; 2], to: [f64; 2]| {
            (0..=20).map(move |j| {
                let a = j as f64 / 20.0;
                vec![from[0] + a * (to[0] - from[0]), from[1] + a * (to[1] - from[1])]
            })
        };
        let good: Vec<Vec<f64>> = line(c.start, c.gate()).chain(line(c.gate(), c.dock)).collect();
        let out = dock::evaluate(&good, &c);
        assert!(out.success && out.gate_distance < 1e-9 && out.approach_error_degrees < 1e-6, "{out:?}");
        let back: Vec<Vec<f64>> = line(c.start, [50.0, 20.0]).chain(line([50.0, 20.0], c.dock)).collect();
        let out = dock::evaluate(&back, &c);
        assert!(
            !out.success && out.gate_distance > 15.0 && (out.approach_error_degrees - 180.0).abs() < 1e-6,
            "{out:?}"
        );
    }
}
