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
    pub const HALF_DEPTH: f64 = 15.0;
    /// How much further from the robot than the start and goal the box's centre stands, in mm.
    pub const BOX_SET_BACK: f64 = 12.0;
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
        let x = rng.gen_range(145.0..155.0);
        Config {
            start: [x + rng.gen_range(-5.0..5.0), rng.gen_range(-180.0..-172.0), TABLE_Z + rng.gen_range(30.0..40.0)],
            goal: [x + rng.gen_range(-5.0..5.0), rng.gen_range(-36.0..-28.0), TABLE_Z + rng.gen_range(30.0..40.0)],
            centre: [x + BOX_SET_BACK, rng.gen_range(-124.0..-116.0)],
            height,
        }
    }

    /// One kinesthetic demonstration as a careful person gives it: the hand is lifted straight
    /// up from the start to an apex [`LIFT`] above the box's top, carried across, and lowered
    /// straight onto the goal (three minimum-jerk legs of [`human_path`], with its bow, tremor
    /// and timing variation). Lifting before moving across keeps the elbow up, so the forearm
    /// and hand links, not only the hand point, pass over the box; [`demonstrations`] checks
    /// every recording and asks again when a link comes within [`DEMONSTRATION_MARGIN`].
    pub fn demonstrate(
        id: &str,
        config: &Config,
        kinesthetic: &Kinesthetic,
        rng: &mut impl Rng,
    ) -> Result<(Demonstration, JointRecording), KinematicsError> {
        let apex = TABLE_Z + config.height + rng.gen_range(LIFT.0..LIFT.1);
        let above = |p: &[f64; 3]| vec![p[0], p[1], apex.max(p[2])];
        let waypoints = [
            Waypoint { position: config.start.to_vec(), dwell: 0.2 },
            Waypoint { position: above(&config.start), dwell: 0.0 },
            Waypoint { position: above(&config.goal), dwell: 0.0 },
            Waypoint { position: config.goal.to_vec(), dwell: 0.2 },
        ];
        let (times, path) = human_path(&waypoints, &kinesthetic.motion, rng);
        let (recording, hand) = record(&times, &path, kinesthetic, rng)?;
        let stray = hand.iter().zip(path.chunks_exact(3)).map(|(h, p)| dist3(h, p)).fold(0.0, f64::max);
        if stray > REACH_TOLERANCE {
            return Err(KinematicsError::Setting(format!(
                "the {} mm box is out of the arm's reach: carried {:.0} mm over its top, the hand strays {stray:.0} mm \
                 from the path (at most {REACH_TOLERANCE} mm)",
                config.height,
                apex - config.top()[2]
            )));
        }
        let objects = [config.start, config.top(), config.goal].concat();
        Ok((demonstration(id, times, &hand, &objects), recording))
    }

    /// How far above the box's top the careful demonstrator carries the hand, in mm (drawn
    /// uniformly per demonstration): enough for the sloping hand link and its 20 mm radius.
    pub const LIFT: (f64, f64) = (90.0, 110.0);
    /// The least clearance of the links a kept demonstration has, in mm: a demonstration
    /// whose forearm or hand comes closer to the box is given again.
    pub const DEMONSTRATION_MARGIN: f64 = 5.0;
    /// How many times the demonstrator tries one configuration before giving up.
    pub const MAX_ATTEMPTS: usize = 20;
    /// How far the recorded hand may stray from the path the person meant, in mm, before the
    /// placement is called out of reach. The arm stops a bent hand about 146 mm in front of the
    /// shoulder, so a carry bowing towards the body strays by up to about 20 mm and is kept as
    /// the arm recorded it; a box too tall to reach over strays by far more.
    pub const REACH_TOLERANCE: f64 = 40.0;

    /// One demonstration the careful demonstrator kept.
    #[derive(Debug, Clone)]
    pub struct Kept {
        /// The demonstration.
        pub demo: Demonstration,
        /// Its recorded arm's least link clearance ([`arm_clearance`]), in mm.
        pub clearance: f64,
        /// How many attempts in this placement were refused before it.
        pub refused: usize,
    }

    /// Demonstrates in `config` until the recorded forearm and hand clear the box by
    /// [`DEMONSTRATION_MARGIN`] ([`arm_clearance`] on the angles the servos read), at most
    /// [`MAX_ATTEMPTS`] times. An error when no attempt clears it, or when the recorded hand
    /// strays more than [`REACH_TOLERANCE`] from the path the person meant (the placement is
    /// out of the arm's reach).
    pub fn demonstrate_carefully(
        id: &str,
        config: &Config,
        kinesthetic: &Kinesthetic,
        rng: &mut impl Rng,
    ) -> Result<Kept, KinematicsError> {
        for refused in 0..MAX_ATTEMPTS {
            let (demo, recording) = demonstrate(id, config, kinesthetic, rng)?;
            let clearance = arm_clearance(&recording.right_arm(), config);
            if clearance >= DEMONSTRATION_MARGIN {
                return Ok(Kept { demo, clearance, refused });
            }
        }
        Err(KinematicsError::Setting(format!(
            "demonstration {id} over the {} mm box: the arm came within {DEMONSTRATION_MARGIN} mm of the box in all \
             {MAX_ATTEMPTS} attempts",
            config.height
        )))
    }

    /// The demonstrations of the obstacle task, as the careful demonstrator gave them.
    #[derive(Debug, Clone)]
    pub struct Demonstrated {
        /// The kept demonstrations.
        pub demos: Demonstrations,
        /// Each kept demonstration's placement.
        pub configs: Vec<Config>,
        /// Demonstrations given and then refused because a link came within
        /// [`DEMONSTRATION_MARGIN`] of the box (the person gave each again).
        pub refused: usize,
        /// The smallest link clearance ([`arm_clearance`]) of a kept demonstration's recorded arm, in mm.
        pub least_clearance: f64,
    }

    /// Demonstrations cycling through `heights`, `n` in all, each given by
    /// [`demonstrate_carefully`]: one whose forearm or hand comes within
    /// [`DEMONSTRATION_MARGIN`] of the box is refused and given again in the same placement.
    pub fn demonstrations(
        n: usize,
        heights: &[f64],
        kinesthetic: &Kinesthetic,
        rng: &mut impl Rng,
    ) -> Result<Demonstrated, KinematicsError> {
        if heights.is_empty() {
            return Err(KinematicsError::Setting("no training heights: give at least one".into()));
        }
        let configs: Vec<Config> = (0..n.max(1)).map(|i| random_config(heights[i % heights.len()], rng)).collect();
        let (mut demos, mut refused, mut least_clearance) = (Vec::new(), 0, f64::INFINITY);
        for (i, c) in configs.iter().enumerate() {
            let kept = demonstrate_carefully(&(i + 1).to_string(), c, kinesthetic, rng)?;
            refused += kept.refused;
            least_clearance = least_clearance.min(kept.clearance);
            demos.push(kept.demo);
        }
        let demos = Demonstrations::new(3, OBJECTS.iter().map(|s| s.to_string()).collect(), demos)
            .expect("simulated demonstrations are valid");
        Ok(Demonstrated { demos, configs, refused, least_clearance })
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
            for t in [c.object, c.target, o.start, o.goal, [o.start[0], o.start[1], o.top()[2] + obstacle::LIFT.1]] {
                let sol = kinematics::inverse(&t, None, &REST_ANGLES, &ik).unwrap();
                assert!(sol.position_error < 1.0, "{t:?}: {sol:?}");
            }
        }
    }

    #[test]
    fn obstacle_demonstrations_clear_the_box_with_the_whole_arm() {
        // The careful demonstrator lifts the hand point over every training height with room
        // to spare, and the recorded forearm and hand (as capsules) clear the box by the margin.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let given =
            obstacle::demonstrations(8, &obstacle::TRAINING_HEIGHTS, &Kinesthetic::default(), &mut rng).unwrap();
        assert!(given.least_clearance >= obstacle::DEMONSTRATION_MARGIN, "{}", given.least_clearance);
        for (d, c) in given.demos.demos().iter().zip(&given.configs) {
            let path: Vec<[f64; 3]> = d.positions.chunks(3).map(|p| [p[0], p[1], p[2]]).collect();
            let out = obstacle::evaluate(&path, c);
            assert!(out.clearance > 25.0 && out.goal_distance < 5.0, "{out:?}");
        }
    }

    #[test]
    fn a_demonstration_whose_arm_touches_the_box_is_refused() {
        // A box standing where the hand starts cannot be cleared: every attempt is refused and
        // the error names the demonstration and the height.
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut c = obstacle::random_config(50.0, &mut rng);
        c.centre = [c.start[0], c.start[1]];
        let err = obstacle::demonstrate_carefully("7", &c, &Kinesthetic::default(), &mut rng).unwrap_err();
        assert!(err.to_string().contains("demonstration 7 over the 50 mm box"), "{err}");
    }

    #[test]
    fn a_box_beyond_the_arms_reach_is_an_error_not_a_demonstration() {
        // Over a 400 mm box the hand cannot follow the lift: refused as out of reach, where the
        // arm would otherwise pass in front of the box and be kept as clearing it.
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let err = obstacle::demonstrations(1, &[400.0], &Kinesthetic::default(), &mut rng).unwrap_err();
        assert!(err.to_string().contains("out of the arm's reach"), "{err}");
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
