//! The Nao tasks of thesis section 2.1.4 (experiments 4 and 5): kinesthetic demonstrations
//! on the right arm, simulated, and the two 3D tasks, reach-and-carry and obstacle
//! avoidance. A simulated person moves the hand like `tasks` moves the mouse (minimum-jerk
//! legs, bow, tremor, timing variation), the arm follows through `kinematics` inverse
//! kinematics, and what is kept is what the robot's plugin would store: a 21-joint
//! recording with servo noise, written to CSV text and read back. The hand positions a
//! `task` model learns from come out of that recording by forward kinematics (thesis
//! section 2.1.2, step 3), and a reproduction is played back on the arm by inverse
//! kinematics, so success is judged on where the hand really goes. `experiments` runs both.
//!
//! Units: millimetres and seconds in the torso frame of `kinematics`; the table top is at
//! [`TABLE_Z`]. The robot stands in a fixed posture ([`STANCE`]) while the person moves
//! its right arm.

use rand::Rng;
use rand_distr::{Distribution, Normal};

use crate::demo::{Demonstration, Demonstrations};
use crate::kinematics::{self, ArmAngles, IkParams, JointRecording, KinematicsError, Playback};
use crate::tasks::{human_path, HumanMotion, Waypoint};

/// Height of the table top in the torso frame, in mm.
pub const TABLE_Z: f64 = -40.0;

/// The arm's starting posture (radians, chain order): forearm raised in front of the chest.
pub const REST_ANGLES: ArmAngles = [0.9, 0.0, 1.5, 1.3, 0.0];

/// The other joints while the person moves the arm (radians, [`kinematics::BODY_JOINTS`]
/// order; close to NAOqi's `StandInit` posture). The right-arm entries are overwritten.
pub const STANCE: [f64; 21] = [
    0.0, 0.0, 1.4, 0.3, -1.39, -1.0, 0.0, 0.0, -0.45, 0.7, -0.35, 0.0, 0.0, -0.45, 0.7, -0.35, 0.0, 0.0, 0.0, 0.0, 0.0,
];

/// How the simulated kinesthetic demonstration is recorded.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Kinesthetic {
    /// The person's hand motion, in mm (default: tremor 0.3 mm, timing variation 15%, bow 6%, 50 Hz).
    pub motion: HumanMotion,
    /// Standard deviation of the servo readings, in radians (default 0.003, about 0.17 degrees).
    pub servo_noise: f64,
}

impl Default for Kinesthetic {
    fn default() -> Self {
        Self { motion: HumanMotion { tremor: 0.3, ..HumanMotion::default() }, servo_noise: 0.003 }
    }
}

fn ik_for_recording() -> kinematics::ValidIkParams {
    // The thesis's 21-joint Nao has no wrist: the recording's arm has four joints.
    IkParams { lock_wrist: true, ..IkParams::default() }.check().expect("valid IK settings")
}

/// Records a kinesthetic demonstration of the hand path `(times, flat xyz positions)`:
/// the arm follows the hand by inverse kinematics from [`REST_ANGLES`], the servos read
/// the angles with noise, and the plugin's recording is written to CSV text and parsed
/// back. Returns the recording and the hand positions it gives by forward kinematics.
pub fn record(
    times: &[f64],
    hand_path: &[f64],
    kinesthetic: &Kinesthetic,
    rng: &mut impl Rng,
) -> Result<(JointRecording, Vec<[f64; 3]>), KinematicsError> {
    let targets: Vec<[f64; 3]> = hand_path.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
    let played = kinematics::play_back(&targets, &REST_ANGLES, &ik_for_recording())?;
    let noise = Normal::new(0.0, kinesthetic.servo_noise.max(0.0)).expect("finite sd");
    let limits = kinematics::arm_limits();
    let arm: Vec<ArmAngles> = played
        .angles
        .iter()
        .map(|q| {
            let mut read = *q;
            for (i, v) in read.iter_mut().enumerate().take(4) {
                *v = (*v + noise.sample(rng)).clamp(limits[i].0, limits[i].1);
            }
            read
        })
        .collect();
    let mut stance = STANCE;
    for v in stance.iter_mut() {
        *v += noise.sample(rng);
    }
    let recording = JointRecording::from_right_arm(times, &arm, &stance)?;
    let text = recording.to_csv_string();
    let recording = JointRecording::from_csv_str(&text, kinesthetic.motion.sample_rate)?;
    let hand = recording.hand_poses().iter().map(|p| p.position).collect();
    Ok((recording, hand))
}

fn dist3(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum::<f64>().sqrt()
}

fn demonstration(id: &str, times: Vec<f64>, hand: &[[f64; 3]], objects: &[f64]) -> Demonstration {
    Demonstration {
        id: id.to_string(),
        objects: times.iter().flat_map(|_| objects.iter().copied()).collect(),
        positions: hand.iter().flat_map(|p| p.iter().copied()).collect(),
        times,
    }
}

/// Summary of a playback's tracking errors, in mm.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ErrorStats {
    /// Mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest.
    pub max: f64,
}

impl ErrorStats {
    /// Statistics of `errors` (all zero when empty).
    pub fn of(errors: &[f64]) -> ErrorStats {
        if errors.is_empty() {
            return ErrorStats { mean: 0.0, median: 0.0, p95: 0.0, max: 0.0 };
        }
        let mut sorted = errors.to_vec();
        sorted.sort_by(f64::total_cmp);
        let at = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
        ErrorStats {
            mean: errors.iter().sum::<f64>() / errors.len() as f64,
            median: at(0.5),
            p95: at(0.95),
            max: sorted[sorted.len() - 1],
        }
    }
}

/// Plays a reproduced Cartesian path back on the arm from [`REST_ANGLES`]: each point's
/// joint target by inverse kinematics (the wrist locked if `ik` says so, as on the 21-joint
/// robot), followed through the joint servo `servo` ([`kinematics::servo_play_back`]).
pub fn play_back(
    path: &[Vec<f64>],
    ik: &kinematics::ValidIkParams,
    servo: &kinematics::ServoParams,
) -> Result<Playback, KinematicsError> {
    let targets: Vec<[f64; 3]> =
        path.iter().map(|p| [p[0], p.get(1).copied().unwrap_or(0.0), p.get(2).copied().unwrap_or(0.0)]).collect();
    kinematics::servo_play_back(&targets, &REST_ANGLES, ik, servo)
}

/// Reach-and-carry (experiment 4): from [`REST_ANGLES`], reach the object on the table,
/// grasp it, carry it to the target.
pub mod reach {
    use super::*;

    /// Object names, in column order.
    pub const OBJECTS: [&str; 2] = ["object", "target"];
    /// Success distance, in mm: about half the width of the Nao's closed fingers.
    pub const SUCCESS_RADIUS: f64 = 10.0;

    /// Where the object and the target are.
    #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Config {
        /// The object (its grasp point).
        pub object: [f64; 3],
        /// Where it is to be put.
        pub target: [f64; 3],
    }

    /// The hand's start: forward kinematics of [`REST_ANGLES`].
    pub fn start() -> [f64; 3] {
        kinematics::forward(&REST_ANGLES).position
    }

    /// A random configuration: the object on the table to the right front
    /// (`x 140..175`, `y -165..-115`, 25-45 mm above the table), the target nearer the
    /// middle (`x 140..170`, `y -65..-35`, 40-60 mm above the table). The whole region is
    /// within the arm's reach.
    pub fn random_config(rng: &mut impl Rng) -> Config {
        Config {
            object: [rng.gen_range(140.0..175.0), rng.gen_range(-165.0..-115.0), TABLE_Z + rng.gen_range(25.0..45.0)],
            target: [rng.gen_range(140.0..170.0), rng.gen_range(-65.0..-35.0), TABLE_Z + rng.gen_range(40.0..60.0)],
        }
    }

    /// One kinesthetic demonstration: the person takes the hand from the start to the
    /// object (a pause to grasp), then to the target (a pause to let go).
    pub fn demonstrate(
        id: &str,
        config: &Config,
        kinesthetic: &Kinesthetic,
        rng: &mut impl Rng,
    ) -> Result<(Demonstration, JointRecording), KinematicsError> {
        let waypoints = [
            Waypoint { position: start().to_vec(), dwell: 0.2 },
            Waypoint { position: config.object.to_vec(), dwell: 0.4 },
            Waypoint { position: config.target.to_vec(), dwell: 0.3 },
        ];
        let (times, path) = human_path(&waypoints, &kinesthetic.motion, rng);
        let (recording, hand) = record(&times, &path, kinesthetic, rng)?;
        let objects = [config.object, config.target].concat();
        Ok((demonstration(id, times, &hand, &objects), recording))
    }

    /// `n` demonstrations in random configurations.
    pub fn demonstrations(
        n: usize,
        kinesthetic: &Kinesthetic,
        rng: &mut impl Rng,
    ) -> Result<(Demonstrations, Vec<Config>), KinematicsError> {
        let configs: Vec<Config> = (0..n.max(1)).map(|_| random_config(rng)).collect();
        let mut demos = Vec::new();
        for (i, c) in configs.iter().enumerate() {
            demos.push(demonstrate(&(i + 1).to_string(), c, kinesthetic, rng)?.0);
        }
        let demos = Demonstrations::new(3, OBJECTS.iter().map(|s| s.to_string()).collect(), demos)
            .expect("simulated demonstrations are valid");
        Ok((demos, configs))
    }

    /// How a path did.
    #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
    pub struct Outcome {
        /// Closest approach to the object, in mm.
        pub object_distance: f64,
        /// Distance of the final position to the target, in mm.
        pub target_distance: f64,
        /// Came within [`SUCCESS_RADIUS`] of the object, then ended within it of the target.
        pub success: bool,
    }

    /// Scores a hand path against a configuration.
    pub fn evaluate(path: &[[f64; 3]], config: &Config) -> Outcome {
        let mut object_distance = f64::INFINITY;
        let mut grasp = None;
        for (j, p) in path.iter().enumerate() {
            let d = dist3(p, &config.object);
            object_distance = object_distance.min(d);
            if d <= SUCCESS_RADIUS && grasp.is_none() {
                grasp = Some(j);
            }
        }
        let target_distance = path.last().map_or(f64::INFINITY, |p| dist3(p, &config.target));
        let success = grasp.is_some_and(|j| j + 1 < path.len()) && target_distance <= SUCCESS_RADIUS;
        Outcome { object_distance, target_distance, success }
    }
}

/// Obstacle avoidance with the right arm (experiment 5): sweep the hand from a start on
/// the right to a goal nearer the middle over a box standing on the table between them.
pub mod obstacle {
    use super::*;

    /// Object names, in column order: the start, the top centre of the box, the goal.
    pub const OBJECTS: [&str; 3] = ["start", "top", "goal"];
    /// Half the box's size along x (depth), in mm.
    pub const HALF_DEPTH: f64 = 25.0;
    /// Half the box's size along y (the sweep direction), in mm.
    pub const HALF_WIDTH: f64 = 15.0;
    /// Heights demonstrated in the thesis, in mm (5, 8, 12, 15 cm).
    pub const TRAINING_HEIGHTS: [f64; 4] = [50.0, 80.0, 120.0, 150.0];
    /// Success distance at the goal, in mm.
    pub const GOAL_RADIUS: f64 = 10.0;

    /// One placement of start, box and goal.
    #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct Config {
        /// Start of the sweep.
        pub start: [f64; 3],
        /// End of the sweep.
        pub goal: [f64; 3],
        /// Centre of the box's footprint `(x, y)`; it stands on the table.
        pub centre: [f64; 2],
        /// Height of the box above the table.
        pub height: f64,
    }

    impl Config {
        /// The box's top centre.
        pub fn top(&self) -> [f64; 3] {
            [self.centre[0], self.centre[1], TABLE_Z + self.height]
        }
    }

    /// A random placement for a box of `height` (mm).
    pub fn random_config(height: f64, rng: &mut impl Rng) -> Config {
        let x = rng.gen_range(150.0..165.0);
        Config {
            start: [x + rng.gen_range(-5.0..5.0), rng.gen_range(-170.0..-160.0), TABLE_Z + rng.gen_range(15.0..25.0)],
            goal: [x + rng.gen_range(-5.0..5.0), rng.gen_range(-50.0..-40.0), TABLE_Z + rng.gen_range(15.0..25.0)],
            centre: [x, rng.gen_range(-112.0..-98.0)],
            height,
        }
    }

    /// One kinesthetic demonstration: a single smooth sweep that lifts the hand 25-40 mm
    /// above the box's top while passing it.
    pub fn demonstrate(
        id: &str,
        config: &Config,
        kinesthetic: &Kinesthetic,
        rng: &mut impl Rng,
    ) -> Result<(Demonstration, JointRecording), KinematicsError> {
        let motion = &kinesthetic.motion;
        let apex = TABLE_Z + config.height + rng.gen_range(25.0..40.0);
        let jitter = Normal::new(0.0, motion.timing_variation.max(0.0)).expect("finite sd");
        let tremor = Normal::new(0.0, motion.tremor.max(0.0)).expect("finite sd");
        let dwell = 0.2 * (1.0 + jitter.sample(rng)).max(0.2);
        let span = dist3(&config.start, &config.goal);
        let duration = ((0.35 + span / 120.0) * (1.0 + jitter.sample(rng))).max(0.3) + 0.6;
        let total = 2.0 * dwell + duration;
        let n = (total * motion.sample_rate).ceil() as usize + 1;
        let spread = rng.gen_range(30.0..35.0);
        let (mut times, mut path) = (Vec::with_capacity(n), Vec::with_capacity(3 * n));
        for j in 0..n {
            let t = total * j as f64 / (n - 1) as f64;
            let u = ((t - dwell) / duration).clamp(0.0, 1.0);
            let e = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
            let p: Vec<f64> = (0..3).map(|c| config.start[c] + e * (config.goal[c] - config.start[c])).collect();
            let bump = (-((p[1] - config.centre[1]) / spread).powi(6)).exp();
            times.push(t);
            path.extend([
                p[0] + tremor.sample(rng),
                p[1] + tremor.sample(rng),
                p[2] + (apex - p[2]) * bump + tremor.sample(rng),
            ]);
        }
        let (recording, hand) = record(&times, &path, kinesthetic, rng)?;
        let objects = [config.start, config.top(), config.goal].concat();
        Ok((demonstration(id, times, &hand, &objects), recording))
    }

    /// Demonstrations cycling through `heights`, `n` in all.
    pub fn demonstrations(
        n: usize,
        heights: &[f64],
        kinesthetic: &Kinesthetic,
        rng: &mut impl Rng,
    ) -> Result<(Demonstrations, Vec<Config>), KinematicsError> {
        if heights.is_empty() {
            return Err(KinematicsError::Setting("no training heights: give at least one".into()));
        }
        let configs: Vec<Config> = (0..n.max(1)).map(|i| random_config(heights[i % heights.len()], rng)).collect();
        let mut demos = Vec::new();
        for (i, c) in configs.iter().enumerate() {
            demos.push(demonstrate(&(i + 1).to_string(), c, kinesthetic, rng)?.0);
        }
        let demos = Demonstrations::new(3, OBJECTS.iter().map(|s| s.to_string()).collect(), demos)
            .expect("simulated demonstrations are valid");
        Ok((demos, configs))
    }

    /// Radius of the forearm capsule (elbow to wrist), in mm (assumed from the Nao's forearm, about 50 mm across).
    pub const FOREARM_RADIUS: f64 = 25.0;
    /// Radius of the hand capsule (wrist to the hand point), in mm (assumed).
    pub const HAND_RADIUS: f64 = 20.0;

    /// Smallest signed distance to the box of the forearm and hand links, as capsules of
    /// [`FOREARM_RADIUS`] and [`HAND_RADIUS`] around their segments (each sampled at 9 points),
    /// over every joint vector of `angles`, in mm (negative: a link went through the box).
    pub fn arm_clearance(angles: &[kinematics::ArmAngles], config: &Config) -> f64 {
        let mut clearance = f64::INFINITY;
        for q in angles {
            let [elbow, wrist, hand] = kinematics::link_points(q);
            for (a, b, radius) in [(elbow, wrist, FOREARM_RADIUS), (wrist, hand, HAND_RADIUS)] {
                for i in 0..=8 {
                    let t = i as f64 / 8.0;
                    let p: Vec<f64> = (0..3).map(|c| a[c] + t * (b[c] - a[c])).collect();
                    clearance = clearance.min(signed_distance(&p, config) - radius);
                }
            }
        }
        clearance
    }

    /// Signed distance from `p` to the box (negative inside it).
    pub fn signed_distance(p: &[f64], config: &Config) -> f64 {
        let half_height = config.height / 2.0;
        let q = [
            (p[0] - config.centre[0]).abs() - HALF_DEPTH,
            (p[1] - config.centre[1]).abs() - HALF_WIDTH,
            (p[2] - (TABLE_Z + half_height)).abs() - half_height,
        ];
        let outside = q.iter().map(|v| v.max(0.0).powi(2)).sum::<f64>().sqrt();
        let inside = q[0].max(q[1]).max(q[2]).min(0.0);
        outside + inside
    }

    /// How a path did.
    #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
    pub struct Outcome {
        /// Smallest signed distance of the path to the box, in mm (negative: it went through).
        pub clearance: f64,
        /// Distance of the final position to the goal, in mm.
        pub goal_distance: f64,
        /// Cleared the box and ended within [`GOAL_RADIUS`] of the goal.
        pub success: bool,
    }

    /// Scores a hand path (each segment checked at 8 points).
    pub fn evaluate(path: &[[f64; 3]], config: &Config) -> Outcome {
        let mut clearance = path.first().map_or(f64::INFINITY, |p| signed_distance(p, config));
        for w in path.windows(2) {
            for i in 1..=8 {
                let a = i as f64 / 8.0;
                let p: Vec<f64> = (0..3).map(|c| w[0][c] + a * (w[1][c] - w[0][c])).collect();
                clearance = clearance.min(signed_distance(&p, config));
            }
        }
        let goal_distance = path.last().map_or(f64::INFINITY, |p| dist3(p, &config.goal));
        Outcome { clearance, goal_distance, success: clearance > 0.0 && goal_distance <= GOAL_RADIUS }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn recorded_demonstrations_follow_the_intended_path() {
        // The hand recovered by FK from the noisy 21-joint recording stays within a few mm
        // of the path the person meant, and passes the object.
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let c = reach::random_config(&mut rng);
        let k = Kinesthetic::default();
        let (demo, recording) = reach::demonstrate("1", &c, &k, &mut rng).unwrap();
        assert_eq!(recording.angles[0].len(), 21);
        assert_eq!(recording.times.len(), demo.times.len());
        let closest = demo.positions.chunks(3).map(|p| dist3(p, &c.object)).fold(f64::INFINITY, f64::min);
        assert!(closest < 5.0, "{closest}");
        let last = &demo.positions[demo.positions.len() - 3..];
        assert!(dist3(last, &c.target) < 5.0);
        // The other joints hold the stance (with servo noise).
        assert!((recording.angles[5][2] - STANCE[2]).abs() < 0.02);
    }

    #[test]
    fn task_regions_are_reachable() {
        // Every corner of the reach regions and the highest obstacle sweep is within 1 mm of reach.
        let ik = IkParams::default().check().unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..30 {
            let c = reach::random_config(&mut rng);
            let o = obstacle::random_config(150.0, &mut rng);
            for t in [c.object, c.target, o.start, o.goal, [o.top()[0], o.top()[1], o.top()[2] + 40.0]] {
                let sol = kinematics::inverse(&t, None, &REST_ANGLES, &ik).unwrap();
                assert!(sol.position_error < 1.0, "{t:?}: {sol:?}");
            }
        }
    }

    #[test]
    fn obstacle_demonstrations_clear_the_box() {
        // The simulated person lifts the hand over every training height, with room to spare.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (demos, configs) =
            obstacle::demonstrations(4, &obstacle::TRAINING_HEIGHTS, &Kinesthetic::default(), &mut rng).unwrap();
        for (d, c) in demos.demos().iter().zip(&configs) {
            let path: Vec<[f64; 3]> = d.positions.chunks(3).map(|p| [p[0], p[1], p[2]]).collect();
            let out = obstacle::evaluate(&path, c);
            assert!(out.clearance > 5.0 && out.goal_distance < 5.0, "{out:?}");
        }
    }

    #[test]
    fn signed_distance_of_the_box() {
        // Negative inside, the height difference straight above the top.
        let c = obstacle::Config { start: [0.0; 3], goal: [0.0; 3], centre: [150.0, -100.0], height: 100.0 };
        assert!(obstacle::signed_distance(&[150.0, -100.0, TABLE_Z + 50.0], &c) < 0.0);
        assert!((obstacle::signed_distance(&[150.0, -100.0, TABLE_Z + 130.0], &c) - 30.0).abs() < 1e-9);
    }

    #[test]
    fn error_stats() {
        // Mean, median, 95th percentile and max of a known list.
        let s = ErrorStats::of(&[1.0, 2.0, 3.0, 4.0, 10.0]);
        assert_eq!((s.mean, s.median, s.max), (4.0, 3.0, 10.0));
        assert_eq!(ErrorStats::of(&[]).max, 0.0);
    }
}
