//! Kinematics of the Nao H25 right arm (thesis sections 2.1.1, 2.1.2 and 2.1.4, experiments
//! 4 and 5): forward kinematics of the hand's 6D pose from the five arm joints, the
//! 21-joint recording the robot's *savedemonstration* plugin writes (parsed from CSV text)
//! turned into the hand's pose trajectory, and inverse kinematics by damped least squares
//! within the joint limits, to play a Cartesian trajectory (a `task` reproduction) back on
//! the arm. `nao` builds its simulated kinesthetic demonstrations and its experiments on it.
//!
//! ## The chain and where its numbers come from
//!
//! Lengths are in millimetres, angles in radians, in the torso frame of Aldebaran's
//! documentation (x forward, y to the robot's left, z up). Link lengths are those of
//! Aldebaran's *NAO H25 links* page (documentation of NAOqi 1.x, "Masses, lengths"),
//! also used by Kofinas, Orfanoudakis & Lagoudakis, *Complete analytical forward and
//! inverse kinematics for the NAO humanoid robot* (J. Intell. Robot. Syst. 2015):
//!
//! | from | to | translation |
//! | --- | --- | --- |
//! | torso | RShoulderPitch | `(0, -98, 100)` (ShoulderOffsetY, ShoulderOffsetZ) |
//! | RShoulderRoll | RElbowYaw | `(105, -15, 0)` (UpperArmLength, ElbowOffsetY) |
//! | RElbowRoll | RWristYaw | `(55.95, 0, 0)` (LowerArmLength) |
//! | RWristYaw | hand | `(57.75, 0, -12.31)` (HandOffsetX, HandOffsetZ) |
//!
//! The joints turn about, in order: RShoulderPitch y, RShoulderRoll z, RElbowYaw x,
//! RElbowRoll z, RWristYaw x, each in the frame the previous joints left, right-handed.
//! So at zero the arm points straight forward; ShoulderPitch > 0 lowers it, ShoulderRoll
//! < 0 swings it out to the right, ElbowRoll > 0 bends the forearm towards the body. The
//! limits (same NAOqi page, "Joints", right arm) are the mirror image of the left arm's:
//!
//! | joint | range (degrees) | left arm |
//! | --- | --- | --- |
//! | RShoulderPitch | -119.5 .. 119.5 | same |
//! | RShoulderRoll | -76 .. 18 | LShoulderRoll -18 .. 76 |
//! | RElbowYaw | -119.5 .. 119.5 | same |
//! | RElbowRoll | 2 .. 88.5 | LElbowRoll -88.5 .. -2 |
//! | RWristYaw | -104.5 .. 104.5 | same |
//!
//! ## The 21-joint recording
//!
//! The thesis's robot is the 21-joint Nao (no wrists, no hands; RHipYawPitch is the same
//! motor as LHipYawPitch), and its plugin stores one row of raw servo angles per sample.
//! The joint order assumed is NAOqi's body list without hands, [`BODY_JOINTS`]. A
//! recording has no RWristYaw, so its hand pose is computed with the wrist at 0. See
//! [`JointRecording::from_csv_str`] for the accepted CSV forms.
//!
//! ## Inverse kinematics
//!
//! [`inverse`] is damped least squares (Wampler 1986; Buss, *Introduction to inverse
//! kinematics with Jacobian transpose, pseudoinverse and damped least squares*, 2004):
//! `dq = J^T (J J^T + lambda^2 I)^-1 e`, with `e` the position error and, when an
//! orientation is asked for, the rotation error (axis times angle) weighted by
//! `orientation_weight` millimetres per radian. The damping adapts as in Levenberg-Marquardt
//! (a step that does not lower the error is refused and the damping raised). Every step is
//! clamped to the joint limits, and a joint held at a limit that the step pushes further
//! out is taken out of that step, so the remaining joints do the work. A target out of
//! reach ends at the closest pose found, with its error reported, never a panic.

use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Vector3};
use thiserror::Error;

/// Distance of the shoulder from the torso along y, in mm (right arm: at `-98`).
pub const SHOULDER_OFFSET_Y: f64 = 98.0;
/// Height of the shoulder above the torso origin, in mm.
pub const SHOULDER_OFFSET_Z: f64 = 100.0;
/// Upper arm length, in mm.
pub const UPPER_ARM_LENGTH: f64 = 105.0;
/// Sideways offset of the elbow, in mm (right arm: towards `-y`).
pub const ELBOW_OFFSET_Y: f64 = 15.0;
/// Lower arm length (elbow to wrist), in mm.
pub const LOWER_ARM_LENGTH: f64 = 55.95;
/// Forward offset of the hand from the wrist, in mm.
pub const HAND_OFFSET_X: f64 = 57.75;
/// Downward offset of the hand from the wrist, in mm.
pub const HAND_OFFSET_Z: f64 = 12.31;

/// Number of joints of the arm chain.
pub const N_ARM_JOINTS: usize = 5;
/// The arm's joints, in chain order.
pub const ARM_JOINTS: [&str; N_ARM_JOINTS] =
    ["RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw"];
/// Joint limits of the right arm in degrees, `(lower, upper)`, in chain order.
pub const ARM_LIMITS_DEGREES: [(f64, f64); N_ARM_JOINTS] =
    [(-119.5, 119.5), (-76.0, 18.0), (-119.5, 119.5), (2.0, 88.5), (-104.5, 104.5)];

/// The joints of a 21-joint Nao recording, in column order (NAOqi's body list without hands).
pub const BODY_JOINTS: [&str; 21] = [
    "HeadYaw",
    "HeadPitch",
    "LShoulderPitch",
    "LShoulderRoll",
    "LElbowYaw",
    "LElbowRoll",
    "LHipYawPitch",
    "LHipRoll",
    "LHipPitch",
    "LKneePitch",
    "LAnklePitch",
    "LAnkleRoll",
    "RHipRoll",
    "RHipPitch",
    "RKneePitch",
    "RAnklePitch",
    "RAnkleRoll",
    "RShoulderPitch",
    "RShoulderRoll",
    "RElbowYaw",
    "RElbowRoll",
];

/// Column of the first right-arm joint (RShoulderPitch) in [`BODY_JOINTS`]; the next three follow.
const RIGHT_ARM_COLUMN: usize = 17;

/// Angles of the five arm joints, radians, in the order of [`ARM_JOINTS`].
pub type ArmAngles = [f64; N_ARM_JOINTS];

/// Why kinematics refused its input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum KinematicsError {
    /// A bad value in a recording, with its 1-based line and column.
    #[error("line {line}, column {column}: {problem}")]
    At {
        /// 1-based line.
        line: usize,
        /// 1-based column (field number).
        column: usize,
        /// What is wrong and what to do.
        problem: String,
    },
    /// A NaN or infinite angle or target.
    #[error("{0} is not finite: give finite angles (radians) and positions (mm)")]
    NotFinite(String),
    /// A bad inverse-kinematics setting.
    #[error("{0}")]
    Setting(String),
}

/// Joint limits in radians, `(lower, upper)`, in chain order.
pub fn arm_limits() -> [(f64, f64); N_ARM_JOINTS] {
    ARM_LIMITS_DEGREES.map(|(lo, hi)| (lo.to_radians(), hi.to_radians()))
}

/// `q` clamped into the joint limits.
pub fn clamp_to_limits(q: &ArmAngles) -> ArmAngles {
    let limits = arm_limits();
    std::array::from_fn(|i| q[i].clamp(limits[i].0, limits[i].1))
}

/// Whether every joint of `q` is within its limits (with `1e-12` rad of slack).
pub fn within_limits(q: &ArmAngles) -> bool {
    arm_limits().iter().zip(q).all(|((lo, hi), v)| *v >= lo - 1e-12 && *v <= hi + 1e-12)
}

/// The hand's 6D pose in the torso frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position in mm.
    pub position: [f64; 3],
    /// Orientation: columns are the hand frame's axes in the torso frame.
    pub rotation: Matrix3<f64>,
}

impl Pose {
    /// Roll, pitch and yaw in radians, with `rotation = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn roll_pitch_yaw(&self) -> [f64; 3] {
        let r = &self.rotation;
        [r[(2, 1)].atan2(r[(2, 2)]), (-r[(2, 0)]).clamp(-1.0, 1.0).asin(), r[(1, 0)].atan2(r[(0, 0)])]
    }

    /// The pose as 6 numbers: `x, y, z` (mm), roll, pitch, yaw (rad).
    pub fn to_6d(&self) -> [f64; 6] {
        let [roll, pitch, yaw] = self.roll_pitch_yaw();
        [self.position[0], self.position[1], self.position[2], roll, pitch, yaw]
    }
}

/// Frames along the chain: each joint's world axis and origin, and the hand's pose.
struct Chain {
    axes: [Vector3<f64>; N_ARM_JOINTS],
    origins: [Vector3<f64>; N_ARM_JOINTS],
    hand: Vector3<f64>,
    rotation: Matrix3<f64>,
}

fn chain(q: &ArmAngles) -> Chain {
    let local_axes = [Vector3::y(), Vector3::z(), Vector3::x(), Vector3::z(), Vector3::x()];
    // Translation to each joint from the previous joint's frame, then to the hand.
    let offsets = [
        Vector3::new(0.0, -SHOULDER_OFFSET_Y, SHOULDER_OFFSET_Z),
        Vector3::zeros(),
        Vector3::new(UPPER_ARM_LENGTH, -ELBOW_OFFSET_Y, 0.0),
        Vector3::zeros(),
        Vector3::new(LOWER_ARM_LENGTH, 0.0, 0.0),
    ];
    let mut rotation = Matrix3::identity();
    let mut position = Vector3::zeros();
    let mut axes = [Vector3::zeros(); N_ARM_JOINTS];
    let mut origins = [Vector3::zeros(); N_ARM_JOINTS];
    for i in 0..N_ARM_JOINTS {
        position += rotation * offsets[i];
        let axis = rotation * local_axes[i];
        axes[i] = axis;
        origins[i] = position;
        let unit = nalgebra::Unit::new_unchecked(local_axes[i]);
        rotation *= Rotation3::from_axis_angle(&unit, q[i]).matrix();
    }
    let hand = position + rotation * Vector3::new(HAND_OFFSET_X, 0.0, -HAND_OFFSET_Z);
    Chain { axes, origins, hand, rotation }
}

/// Forward kinematics: the hand's pose for the arm angles `q` (radians, chain order).
/// Limits are not applied: any finite angles give a pose.
pub fn forward(q: &ArmAngles) -> Pose {
    let c = chain(q);
    Pose { position: [c.hand[0], c.hand[1], c.hand[2]], rotation: c.rotation }
}

/// The geometric Jacobian at `q`: rows 0-2 the hand's linear velocity (mm/rad), rows 3-5
/// its angular velocity, one column per joint.
pub fn jacobian(q: &ArmAngles) -> SMatrix<f64, 6, N_ARM_JOINTS> {
    let c = chain(q);
    let mut j = SMatrix::<f64, 6, N_ARM_JOINTS>::zeros();
    for i in 0..N_ARM_JOINTS {
        let linear = c.axes[i].cross(&(c.hand - c.origins[i]));
        for r in 0..3 {
            j[(r, i)] = linear[r];
            j[(r + 3, i)] = c.axes[i][r];
        }
    }
    j
}

/// Settings of [`inverse`] and [`play_back`]; check with [`IkParams::check`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IkParams {
    /// Largest number of iterations per start (default 300: with 100, poses with two joints
    /// near their limits, e.g. q = (1.547, 0.298, 0, 1.539, 1.046), were not reached from any
    /// of the 9 starts).
    pub max_iterations: usize,
    /// Initial damping `lambda`, in mm (default 5); it adapts between `lambda / 1000` and `1000 lambda`.
    pub damping: f64,
    /// Position error, in mm, at which a solve stops (default 0.01).
    pub tolerance: f64,
    /// Weight of the rotation error, in mm per radian, when an orientation is asked for (default 50).
    pub orientation_weight: f64,
    /// Largest change of the joint vector per iteration, in radians (default 0.3).
    pub max_step: f64,
    /// Extra starts tried (fixed poses spread over the joint ranges) when the first does
    /// not reach the tolerance (default 8).
    pub restarts: usize,
    /// Keep RWristYaw at its initial value, as on the 21-joint Nao without wrists (default false).
    pub lock_wrist: bool,
}

impl Default for IkParams {
    fn default() -> Self {
        Self {
            max_iterations: 300,
            damping: 5.0,
            tolerance: 0.01,
            orientation_weight: 50.0,
            max_step: 0.3,
            restarts: 8,
            lock_wrist: false,
        }
    }
}

/// Checked inverse-kinematics settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidIkParams(IkParams);

impl IkParams {
    /// Checks every rule before solving.
    pub fn check(&self) -> Result<ValidIkParams, KinematicsError> {
        if self.max_iterations == 0 {
            return Err(KinematicsError::Setting("max_iterations must be at least 1 (300 is the default)".into()));
        }
        for (name, v, typical) in [
            ("damping", self.damping, "5"),
            ("tolerance", self.tolerance, "0.01 mm"),
            ("max_step", self.max_step, "0.3 rad"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(KinematicsError::Setting(format!(
                    "{name} must be finite and positive, got {v} ({typical} is typical)"
                )));
            }
        }
        if !(self.orientation_weight.is_finite() && self.orientation_weight >= 0.0) {
            return Err(KinematicsError::Setting(format!(
                "orientation_weight must be finite and at least 0, got {} (50 mm/rad is typical)",
                self.orientation_weight
            )));
        }
        Ok(ValidIkParams(*self))
    }
}

/// The result of one inverse-kinematics solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// The joint angles found, always within the limits.
    pub angles: ArmAngles,
    /// The hand position they give, in mm.
    pub position: [f64; 3],
    /// Distance from the target position, in mm.
    pub position_error: f64,
    /// Angle between the asked and reached orientations in radians (0 if none was asked).
    pub orientation_error: f64,
    /// Whether the position error is within the tolerance.
    pub converged: bool,
    /// Iterations used, over all starts.
    pub iterations: usize,
}

fn check_finite(what: &str, values: &[f64]) -> Result<(), KinematicsError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(KinematicsError::NotFinite(what.into()))
    }
}

/// Rotation error `log(R_target R^T)` as axis times angle.
fn rotation_error(target: &Matrix3<f64>, current: &Matrix3<f64>) -> Vector3<f64> {
    Rotation3::from_matrix(&(target * current.transpose())).scaled_axis()
}

struct Evaluated {
    error: SVector<f64, 6>,
    cost: f64,
    position_error: f64,
}

fn evaluate(q: &ArmAngles, target: &Vector3<f64>, orientation: Option<&Matrix3<f64>>, weight: f64) -> Evaluated {
    let c = chain(q);
    let ep = target - c.hand;
    let mut error = SVector::<f64, 6>::zeros();
    error.fixed_rows_mut::<3>(0).copy_from(&ep);
    if let Some(r) = orientation {
        error.fixed_rows_mut::<3>(3).copy_from(&(rotation_error(r, &c.rotation) * weight));
    }
    Evaluated { cost: error.norm_squared(), position_error: ep.norm(), error }
}

/// One damped least squares run from `start`; returns the best angles and iterations used.
fn solve_from(
    start: &ArmAngles,
    target: &Vector3<f64>,
    orientation: Option<&Matrix3<f64>>,
    p: &IkParams,
) -> (ArmAngles, Evaluated, usize) {
    let limits = arm_limits();
    let weight = p.orientation_weight;
    let rows = if orientation.is_some() { 6 } else { 3 };
    let mut q = clamp_to_limits(start);
    let mut current = evaluate(&q, target, orientation, weight);
    let mut lambda = p.damping;
    let mut iterations = 0;
    let done = |e: &Evaluated| {
        e.position_error <= p.tolerance && (orientation.is_none() || e.error.fixed_rows::<3>(3).norm() <= p.tolerance)
    };
    while iterations < p.max_iterations && !done(&current) {
        iterations += 1;
        let mut jac = jacobian(&q);
        for r in 3..6 {
            for c in 0..N_ARM_JOINTS {
                jac[(r, c)] *= if orientation.is_some() { weight } else { 0.0 };
            }
        }
        let mut active = [true; N_ARM_JOINTS];
        if p.lock_wrist {
            active[4] = false;
        }
        let mut step = SVector::<f64, N_ARM_JOINTS>::zeros();
        // Joints at a limit that the step pushes outwards sit this step out (a few passes).
        for _ in 0..N_ARM_JOINTS {
            let mut j = jac;
            for (c, on) in active.iter().enumerate() {
                if !on {
                    j.column_mut(c).fill(0.0);
                }
            }
            let jjt = j * j.transpose() + SMatrix::<f64, 6, 6>::identity() * (lambda * lambda);
            let mut e = current.error;
            if rows == 3 {
                e.fixed_rows_mut::<3>(3).fill(0.0);
            }
            step = match jjt.cholesky() {
                Some(ch) => j.transpose() * ch.solve(&e),
                None => SVector::zeros(),
            };
            let mut changed = false;
            for c in 0..N_ARM_JOINTS {
                let at_lower = q[c] <= limits[c].0 + 1e-12 && step[c] < 0.0;
                let at_upper = q[c] >= limits[c].1 - 1e-12 && step[c] > 0.0;
                if active[c] && (at_lower || at_upper) {
                    active[c] = false;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let norm = step.norm();
        if norm > p.max_step {
            step *= p.max_step / norm;
        }
        if step.norm() < 1e-12 {
            break;
        }
        let trial: ArmAngles = clamp_to_limits(&std::array::from_fn(|i| q[i] + step[i]));
        let next = evaluate(&trial, target, orientation, weight);
        if next.cost < current.cost {
            q = trial;
            current = next;
            lambda = (lambda * 0.5).max(p.damping * 1e-3);
        } else {
            lambda *= 4.0;
            if lambda > p.damping * 1e3 {
                break;
            }
        }
    }
    (q, current, iterations)
}

/// Fixed starts spread over the joint ranges (a Halton sequence over the limits box).
fn restart_pose(index: usize) -> ArmAngles {
    const PRIMES: [usize; N_ARM_JOINTS] = [2, 3, 5, 7, 11];
    let limits = arm_limits();
    std::array::from_fn(|j| {
        let (mut f, mut r, mut i) = (1.0, 0.0, index + 1);
        while i > 0 {
            f /= PRIMES[j] as f64;
            r += f * (i % PRIMES[j]) as f64;
            i /= PRIMES[j];
        }
        limits[j].0 + r * (limits[j].1 - limits[j].0)
    })
}

/// Inverse kinematics by damped least squares within the joint limits (module docs):
/// the angles nearest `initial` (as a start) whose hand reaches `target` (mm) and, if
/// given, turns the hand to `orientation`. Unreachable targets give the closest pose found
/// and its error; only non-finite input is an error.
pub fn inverse(
    target: &[f64; 3],
    orientation: Option<&Matrix3<f64>>,
    initial: &ArmAngles,
    params: &ValidIkParams,
) -> Result<IkSolution, KinematicsError> {
    let p = &params.0;
    check_finite("the IK target", target)?;
    check_finite("the initial angles", initial)?;
    if let Some(r) = orientation {
        check_finite("the target orientation", r.as_slice())?;
    }
    let t = Vector3::from(*target);
    let (mut best_q, mut best, mut iterations) = solve_from(initial, &t, orientation, p);
    for index in 0..p.restarts {
        if best.position_error <= p.tolerance {
            break;
        }
        let mut start = restart_pose(index);
        if p.lock_wrist {
            start[4] = initial[4];
        }
        let (q, e, n) = solve_from(&start, &t, orientation, p);
        iterations += n;
        if e.cost < best.cost {
            (best_q, best) = (q, e);
        }
    }
    let c = chain(&best_q);
    let orientation_error = orientation.map_or(0.0, |r| rotation_error(r, &c.rotation).norm());
    Ok(IkSolution {
        angles: best_q,
        position: [c.hand[0], c.hand[1], c.hand[2]],
        position_error: best.position_error,
        orientation_error,
        converged: best.position_error <= p.tolerance,
        iterations,
    })
}

/// A Cartesian trajectory played back on the arm.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Playback {
    /// Joint angles per point, within the limits.
    pub angles: Vec<ArmAngles>,
    /// Hand positions the angles give (forward kinematics), in mm.
    pub positions: Vec<[f64; 3]>,
    /// Distance of each reached position from its target, in mm.
    pub errors: Vec<f64>,
}

impl Playback {
    /// Mean tracking error, in mm (0 for an empty playback).
    pub fn mean_error(&self) -> f64 {
        if self.errors.is_empty() {
            0.0
        } else {
            self.errors.iter().sum::<f64>() / self.errors.len() as f64
        }
    }

    /// Largest tracking error, in mm (0 for an empty playback).
    pub fn max_error(&self) -> f64 {
        self.errors.iter().copied().fold(0.0, f64::max)
    }
}

/// Plays the hand positions `targets` (mm) back on the arm from `initial`, each solve
/// started from the previous solution so the joints move smoothly; reports the tracking
/// error of every point.
pub fn play_back(
    targets: &[[f64; 3]],
    initial: &ArmAngles,
    params: &ValidIkParams,
) -> Result<Playback, KinematicsError> {
    let mut q = clamp_to_limits(initial);
    let mut out = Playback { angles: vec![], positions: vec![], errors: vec![] };
    for target in targets {
        let sol = inverse(target, None, &q, params)?;
        q = sol.angles;
        out.angles.push(sol.angles);
        out.positions.push(sol.position);
        out.errors.push(sol.position_error);
    }
    Ok(out)
}

/// The elbow, the wrist and the hand point at `q`, in mm: the forearm runs from the elbow to
/// the wrist, the hand from the wrist to the hand point.
pub fn link_points(q: &ArmAngles) -> [[f64; 3]; 3] {
    let c = chain(q);
    let p = |v: Vector3<f64>| [v[0], v[1], v[2]];
    [p(c.origins[3]), p(c.origins[4]), p(c.hand)]
}

/// A joint servo model: the arm follows joint targets with bounded joint velocity and
/// acceleration, so execution can lag behind a fast plan. Check with [`ServoParams::check`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ServoParams {
    /// Seconds per point of the played-back path (default 0.02: the nominal 200 points of a
    /// reproduction take 4 s).
    pub step_seconds: f64,
    /// Largest joint speed per joint, rad/s (default: the Nao H25 V4 data sheet's no-load
    /// maxima, 8.27, 7.19, 8.27, 7.19 and 24.6 rad/s).
    pub max_velocity: [f64; N_ARM_JOINTS],
    /// Largest joint acceleration, rad/s^2 (default 40, assumed: the data sheet gives none).
    pub max_acceleration: f64,
    /// Position gain of the servo, 1/s (default 20: a 50 ms time constant), with the target's
    /// velocity fed forward.
    pub gain: f64,
}

impl Default for ServoParams {
    fn default() -> Self {
        Self { step_seconds: 0.02, max_velocity: [8.27, 7.19, 8.27, 7.19, 24.6], max_acceleration: 40.0, gain: 20.0 }
    }
}

impl ServoParams {
    /// Checks every value is finite and positive.
    pub fn check(&self) -> Result<(), KinematicsError> {
        let all = [self.step_seconds, self.max_acceleration, self.gain].into_iter().chain(self.max_velocity);
        if all.into_iter().any(|v| !(v.is_finite() && v > 0.0)) {
            return Err(KinematicsError::Setting(
                "servo step_seconds, max_velocity, max_acceleration and gain must be finite and positive".into(),
            ));
        }
        Ok(())
    }
}

/// Plays the hand positions `targets` back through a joint servo: each point's joint target
/// is solved by [`inverse`] (from the previous target, so the targets move smoothly), and the
/// joints follow it under `servo`'s velocity and acceleration limits within the joint limits.
/// The arm starts at rest at the first point's solution (placed at the start, as the
/// demonstrations start there). The positions are where the servoed joints put the hand; the
/// errors how far that is from each planned point, so a plan faster than the arm shows as lag.
pub fn servo_play_back(
    targets: &[[f64; 3]],
    initial: &ArmAngles,
    params: &ValidIkParams,
    servo: &ServoParams,
) -> Result<Playback, KinematicsError> {
    servo.check()?;
    let limits = arm_limits();
    let dt = servo.step_seconds;
    let mut q = match targets.first() {
        Some(first) => inverse(first, None, &clamp_to_limits(initial), params)?.angles,
        None => clamp_to_limits(initial),
    };
    let mut v = [0.0; N_ARM_JOINTS];
    let mut reference = q;
    let mut out = Playback { angles: vec![], positions: vec![], errors: vec![] };
    for (n, target) in targets.iter().enumerate() {
        let solved = inverse(target, None, &reference, params)?.angles;
        for i in 0..N_ARM_JOINTS {
            let feed_forward = if n == 0 { 0.0 } else { (solved[i] - reference[i]) / dt };
            let (vmax, amax) = (servo.max_velocity[i], servo.max_acceleration);
            let command = (feed_forward + servo.gain * (solved[i] - q[i])).clamp(-vmax, vmax);
            let a = ((command - v[i]) / dt).clamp(-amax, amax);
            v[i] = (v[i] + a * dt).clamp(-vmax, vmax);
            q[i] += v[i] * dt;
            if q[i] <= limits[i].0 || q[i] >= limits[i].1 {
                q[i] = q[i].clamp(limits[i].0, limits[i].1);
                v[i] = 0.0;
            }
        }
        reference = solved;
        let position = forward(&q).position;
        out.angles.push(q);
        out.errors.push((0..3).map(|c| (position[c] - target[c]).powi(2)).sum::<f64>().sqrt());
        out.positions.push(position);
    }
    Ok(out)
}

/// A 21-joint recording: sample times and the angles of [`BODY_JOINTS`] per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct JointRecording {
    /// Sample times in seconds, strictly increasing.
    pub times: Vec<f64>,
    /// Angles in radians, one row of 21 per sample, in the order of [`BODY_JOINTS`].
    pub angles: Vec<[f64; 21]>,
}

fn at(line: usize, column: usize, problem: impl Into<String>) -> KinematicsError {
    KinematicsError::At { line, column, problem: problem.into() }
}

impl JointRecording {
    /// Parses a recording from CSV text (comma-separated, blank lines skipped). Angles are
    /// radians. Accepted forms:
    ///
    /// * with a header row naming the columns: every name of [`BODY_JOINTS`] once, in any
    ///   order, and optionally a time column `t` or `time` (seconds); other columns are refused;
    /// * without a header, 21 values a row in the order of [`BODY_JOINTS`], or 22 with the
    ///   time first.
    ///
    /// Without a time column, sample `j` is at `j / sample_rate` seconds (the plugin
    /// records at a fixed rate). The first bad value is reported with its 1-based line and
    /// column: a value that is not a finite number, a missing or extra column, a time that
    /// does not increase, fewer than 2 samples.
    pub fn from_csv_str(text: &str, sample_rate: f64) -> Result<JointRecording, KinematicsError> {
        if !(sample_rate.is_finite() && sample_rate > 0.0) {
            return Err(KinematicsError::Setting(format!(
                "sample_rate must be finite and positive, got {sample_rate} (the plugin records at e.g. 50 Hz)"
            )));
        }
        let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l)).filter(|(_, l)| !l.trim().is_empty());
        let Some((first_line, first)) = lines.next() else {
            return Err(at(1, 1, "the recording is empty: give one row of 21 joint angles per sample"));
        };
        let first_fields: Vec<&str> = first.split(',').map(str::trim).collect();
        let is_header = first_fields.iter().any(|f| f.parse::<f64>().is_err() && !f.is_empty());
        // column_of[j] = field index of BODY_JOINTS[j]; time_column = field index of the time.
        let (column_of, time_column, width, data_start) = if is_header {
            let mut column_of = [usize::MAX; 21];
            let mut time_column = None;
            for (c, name) in first_fields.iter().enumerate() {
                if *name == "t" || *name == "time" {
                    if time_column.is_some() {
                        return Err(at(first_line, c + 1, "a second time column: keep one `t` column"));
                    }
                    time_column = Some(c);
                } else if let Some(j) = BODY_JOINTS.iter().position(|n| n == name) {
                    if column_of[j] != usize::MAX {
                        return Err(at(first_line, c + 1, format!("joint {name} is named twice: name it once")));
                    }
                    column_of[j] = c;
                } else {
                    return Err(at(
                        first_line,
                        c + 1,
                        format!("unknown column {name:?}: use `t` and the 21 joint names {BODY_JOINTS:?}"),
                    ));
                }
            }
            if let Some(j) = column_of.iter().position(|c| *c == usize::MAX) {
                return Err(at(
                    first_line,
                    first_fields.len() + 1,
                    format!("the header has no column {}: name all 21 joints", BODY_JOINTS[j]),
                ));
            }
            (column_of, time_column, first_fields.len(), None)
        } else {
            match first_fields.len() {
                    21 => (std::array::from_fn(|j| j), None, 21, Some((first_line, first))),
                    22 => (std::array::from_fn(|j| j + 1), Some(0), 22, Some((first_line, first))),
                    n => {
                        return Err(at(
                            first_line,
                            n.min(21) + 1,
                            format!(
                                "this row has {n} values: give 21 joint angles (or a time and 21 angles) per row, or a header row"
                            ),
                        ))
                    }
                }
        };
        let mut recording = JointRecording { times: vec![], angles: vec![] };
        let mut last_line = first_line;
        for (line, row) in data_start.into_iter().chain(lines) {
            last_line = line;
            let fields: Vec<&str> = row.split(',').map(str::trim).collect();
            if fields.len() < width {
                return Err(at(
                    line,
                    fields.len() + 1,
                    format!("missing column: rows have {width} values, this one {}", fields.len()),
                ));
            }
            if fields.len() > width {
                return Err(at(
                    line,
                    width + 1,
                    format!("extra column: rows have {width} values, this one {}", fields.len()),
                ));
            }
            let mut values = Vec::with_capacity(width);
            for (c, f) in fields.iter().enumerate() {
                let v: f64 = f.parse().map_err(|_| at(line, c + 1, format!("{f:?} is not a number")))?;
                if !v.is_finite() {
                    return Err(at(line, c + 1, format!("{f} is not finite: every value must be a finite number")));
                }
                values.push(v);
            }
            let t = match time_column {
                Some(c) => values[c],
                None => recording.times.len() as f64 / sample_rate,
            };
            if let Some(&previous) = recording.times.last() {
                if t <= previous {
                    return Err(at(
                        line,
                        time_column.map_or(1, |c| c + 1),
                        format!("time {t} does not increase (previous sample at {previous}): sort the samples by time"),
                    ));
                }
            }
            recording.times.push(t);
            recording.angles.push(std::array::from_fn(|j| values[column_of[j]]));
        }
        if recording.times.len() < 2 {
            return Err(at(
                last_line,
                1,
                format!("the recording has {} sample: it needs at least 2", recording.times.len()),
            ));
        }
        Ok(recording)
    }

    /// The recording as CSV with a header `t,<BODY_JOINTS>`, readable by [`JointRecording::from_csv_str`].
    pub fn to_csv_string(&self) -> String {
        let mut out = String::from("t");
        for name in BODY_JOINTS {
            out.push(',');
            out.push_str(name);
        }
        out.push('\n');
        for (t, row) in self.times.iter().zip(&self.angles) {
            out.push_str(&t.to_string());
            for v in row {
                out.push(',');
                out.push_str(&v.to_string());
            }
            out.push('\n');
        }
        out
    }

    /// The right arm's angles at each sample (RWristYaw, which a 21-joint Nao lacks, at 0).
    pub fn right_arm(&self) -> Vec<ArmAngles> {
        self.angles
            .iter()
            .map(|row| {
                let mut q = [0.0; N_ARM_JOINTS];
                q[..4].copy_from_slice(&row[RIGHT_ARM_COLUMN..RIGHT_ARM_COLUMN + 4]);
                q
            })
            .collect()
    }

    /// The hand's pose at each sample (thesis section 2.1.2, step 3).
    pub fn hand_poses(&self) -> Vec<Pose> {
        self.right_arm().iter().map(forward).collect()
    }

    /// Builds a recording from right-arm angles, the other 16 joints held at `rest` (radians,
    /// the full 21-joint row; its right-arm entries are overwritten). RWristYaw is dropped.
    pub fn from_right_arm(
        times: &[f64],
        arm: &[ArmAngles],
        rest: &[f64; 21],
    ) -> Result<JointRecording, KinematicsError> {
        if times.len() != arm.len() || times.len() < 2 {
            return Err(KinematicsError::Setting(format!(
                "{} times and {} poses: give the same number, at least 2",
                times.len(),
                arm.len()
            )));
        }
        check_finite("a time", times)?;
        check_finite("the rest pose", rest)?;
        if times.windows(2).any(|w| w[1] <= w[0]) {
            return Err(KinematicsError::Setting("times must increase strictly".into()));
        }
        let mut angles = Vec::with_capacity(arm.len());
        for q in arm {
            check_finite("an arm angle", q)?;
            let mut row = *rest;
            row[RIGHT_ARM_COLUMN..RIGHT_ARM_COLUMN + 4].copy_from_slice(&q[..4]);
            angles.push(row);
        }
        Ok(JointRecording { times: times.to_vec(), angles })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn valid() -> ValidIkParams {
        IkParams::default().check().unwrap()
    }

    #[test]
    fn zero_pose_is_the_hand_computed_position() {
        // At zero the arm points forward: x = 105 + 55.95 + 57.75, y = -98 - 15, z = 100 - 12.31.
        let p = forward(&[0.0; 5]);
        let expected = [218.7, -113.0, 87.69];
        for i in 0..3 {
            assert!((p.position[i] - expected[i]).abs() < 1e-9, "{:?}", p.position);
        }
        assert_eq!(p.roll_pitch_yaw(), [0.0, 0.0, 0.0]);
    }

    #[test]
    fn sign_conventions_match_the_nao() {
        // Pitch > 0 lowers the arm, roll < 0 swings it out to the right, elbow roll > 0 bends inwards.
        let zero = forward(&[0.0; 5]).position;
        let down = forward(&[0.5, 0.0, 0.0, 0.0, 0.0]).position;
        assert!(down[2] < zero[2] - 50.0);
        let out = forward(&[0.0, -0.5, 0.0, 0.0, 0.0]).position;
        assert!(out[1] < zero[1] - 50.0);
        let bent = forward(&[0.0, 0.0, 0.0, 1.0, 0.0]).position;
        assert!(bent[1] > zero[1] + 50.0);
        // Pitch of 90 degrees: the arm hangs straight down from the shoulder.
        let hang = forward(&[std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0, 0.0]);
        assert!((hang.position[2] - (100.0 - 218.7)).abs() < 1e-9 && (hang.position[0] + 12.31).abs() < 1e-9);
        assert!((hang.roll_pitch_yaw()[1] - std::f64::consts::FRAC_PI_2).abs() < 1e-6);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        // The analytic Jacobian's position rows agree with central differences of forward().
        let q = [0.3, -0.4, 0.7, 0.9, -0.2];
        let j = jacobian(&q);
        for c in 0..5 {
            let (mut a, mut b) = (q, q);
            a[c] += 1e-6;
            b[c] -= 1e-6;
            let (pa, pb) = (forward(&a).position, forward(&b).position);
            for r in 0..3 {
                assert!(((pa[r] - pb[r]) / 2e-6 - j[(r, c)]).abs() < 1e-4);
            }
        }
    }

    fn limited_angles() -> impl Strategy<Value = ArmAngles> {
        let l = arm_limits();
        (l[0].0..l[0].1, l[1].0..l[1].1, l[2].0..l[2].1, l[3].0..l[3].1, l[4].0..l[4].1)
            .prop_map(|(a, b, c, d, e)| [a, b, c, d, e])
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn ik_of_fk_reproduces_the_position(q in limited_angles()) {
            // IK(FK(q)) from a neutral start lands within 1 mm of FK(q), within the limits.
            let target = forward(&q).position;
            let sol = inverse(&target, None, &[0.5, -0.3, 0.0, 0.8, 0.0], &valid()).unwrap();
            prop_assert!(sol.position_error < 1.0, "{sol:?} for {q:?}");
            prop_assert!(within_limits(&sol.angles));
        }

        #[test]
        fn limits_are_never_exceeded(x in -400.0..400.0f64, y in -400.0..400.0f64, z in -400.0..400.0f64) {
            // Any target, reachable or not, yields angles within the limits and a true error.
            let sol = inverse(&[x, y, z], None, &[0.0; 5], &valid()).unwrap();
            prop_assert!(within_limits(&sol.angles));
            let p = forward(&sol.angles).position;
            let err = ((p[0] - x).powi(2) + (p[1] - y).powi(2) + (p[2] - z).powi(2)).sqrt();
            prop_assert!((err - sol.position_error).abs() < 1e-9);
        }
    }

    #[test]
    fn a_pose_with_two_joints_near_their_limits_is_reached() {
        // Found by the property test above: 100 iterations per start reached it from none of the
        // 9 starts (22.8 mm off); the default 300 does.
        let q = [1.547007790040791, 0.2984980569976814, 0.0, 1.5387589858589286, 1.0463965691551373];
        let target = forward(&q).position;
        let sol = inverse(&target, None, &[0.5, -0.3, 0.0, 0.8, 0.0], &valid()).unwrap();
        assert!(sol.converged && sol.position_error < 0.01, "{sol:?}");
        let short = IkParams { max_iterations: 100, ..IkParams::default() }.check().unwrap();
        assert!(!inverse(&target, None, &[0.5, -0.3, 0.0, 0.8, 0.0], &short).unwrap().converged);
    }

    #[test]
    fn unreachable_target_gives_the_closest_point() {
        // A target 1 m in front: the arm stretches towards it and reports the gap.
        let sol = inverse(&[1000.0, -113.0, 100.0], None, &[0.0, 0.0, 0.0, 0.5, 0.0], &valid()).unwrap();
        assert!(!sol.converged);
        assert!(within_limits(&sol.angles));
        // The hand is as far forward as it gets: about 218 mm from the torso.
        assert!(sol.position[0] > 210.0, "{sol:?}");
        assert!((sol.position_error - (1000.0 - sol.position[0])).abs() < 5.0, "{sol:?}");
    }

    #[test]
    fn orientation_is_tracked_when_asked() {
        // With an orientation weight the solve turns the hand as asked, when reachable.
        let q = [0.4, -0.2, 0.6, 0.7, 0.3];
        let goal = forward(&q);
        let sol = inverse(&goal.position, Some(&goal.rotation), &[0.0, 0.0, 0.0, 0.3, 0.0], &valid()).unwrap();
        assert!(sol.position_error < 1.0 && sol.orientation_error < 0.05, "{sol:?}");
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        // NaN targets and bad settings are refused with a message.
        assert!(matches!(
            inverse(&[f64::NAN, 0.0, 0.0], None, &[0.0; 5], &valid()),
            Err(KinematicsError::NotFinite(_))
        ));
        assert!(IkParams { damping: -1.0, ..IkParams::default() }.check().is_err());
        assert!(IkParams { max_iterations: 0, ..IkParams::default() }.check().is_err());
        assert!(IkParams { orientation_weight: f64::NAN, ..IkParams::default() }.check().is_err());
    }

    #[test]
    fn playback_tracks_a_reachable_line() {
        // A straight line in front of the robot is followed within a millimetre everywhere.
        let targets: Vec<[f64; 3]> = (0..30).map(|i| [140.0, -150.0 + 3.0 * i as f64, 40.0 + i as f64]).collect();
        let pb = play_back(&targets, &[0.5, -0.3, 0.0, 0.8, 0.0], &valid()).unwrap();
        assert_eq!(pb.errors.len(), 30);
        assert!(pb.max_error() < 1.0, "{:?}", pb.errors);
        assert!(pb.angles.iter().all(within_limits));
    }

    #[test]
    fn recording_round_trips_through_csv_and_gives_hand_poses() {
        // Written as CSV and read back, a recording has the same angles and hand poses.
        let arm = [[0.1, -0.2, 0.3, 0.4, 0.0], [0.2, -0.3, 0.4, 0.5, 0.0]];
        let rec = JointRecording::from_right_arm(&[0.0, 0.02], &arm, &[0.0; 21]).unwrap();
        let back = JointRecording::from_csv_str(&rec.to_csv_string(), 50.0).unwrap();
        assert_eq!(back, rec);
        let poses = back.hand_poses();
        assert_eq!(poses[1].position, forward(&arm[1]).position);
        assert_eq!(back.right_arm()[0], arm[0]);
    }

    #[test]
    fn headerless_rows_of_21_or_22_values() {
        // Raw plugin rows: 21 angles at a fixed rate, or a time and 21 angles.
        let row = vec!["0.1"; 21].join(",");
        let r = JointRecording::from_csv_str(&format!("{row}\n{row}\n"), 50.0).unwrap();
        assert_eq!(r.times, vec![0.0, 0.02]);
        let r = JointRecording::from_csv_str(&format!("0.5,{row}\n0.7,{row}\n"), 50.0).unwrap();
        assert_eq!(r.times, vec![0.5, 0.7]);
        assert_eq!(r.angles[0][17], 0.1);
    }

    #[test]
    fn bad_recordings_name_line_and_column() {
        // A NaN, a missing column, an unknown header name and one sample are refused with their place.
        let row = vec!["0.1"; 21].join(",");
        let mut bad = vec!["0.1"; 21];
        bad[4] = "NaN";
        let err = JointRecording::from_csv_str(&format!("{row}\n{}\n", bad.join(",")), 50.0).unwrap_err();
        assert_eq!(
            err,
            KinematicsError::At {
                line: 2,
                column: 5,
                problem: "NaN is not finite: every value must be a finite number".into()
            }
        );
        let short = vec!["0.1"; 20].join(",");
        let err = JointRecording::from_csv_str(&format!("{row}\n{short}\n"), 50.0).unwrap_err();
        assert!(matches!(err, KinematicsError::At { line: 2, column: 21, .. }), "{err}");
        let err = JointRecording::from_csv_str("t,HeadYaw,Elbow\n", 50.0).unwrap_err();
        assert!(matches!(err, KinematicsError::At { line: 1, column: 3, .. }), "{err}");
        let err = JointRecording::from_csv_str(&format!("{row}\n"), 50.0).unwrap_err();
        assert!(matches!(err, KinematicsError::At { line: 1, .. }), "{err}");
        assert!(JointRecording::from_csv_str("", 50.0).is_err());
        assert!(JointRecording::from_csv_str(&row, 0.0).is_err());
    }

    #[test]
    fn the_servo_lags_a_fast_plan_and_follows_a_slow_one() {
        // A hand path of 200 points along a 33 mm line within reach: played over 4 s (0.02 s
        // a point) the servoed hand stays within 5 mm of the plan; played 100 times faster
        // (0.04 s, 0.8 m/s), the joint acceleration limit makes it lag by more than 10 mm.
        // The wrist never moves when locked, and every joint vector is within the limits.
        let start = forward(&[0.9, -0.3, 1.5, 1.0, 0.0]).position;
        let targets: Vec<[f64; 3]> = (0..200)
            .map(|i| [start[0] + 0.15 * i as f64, start[1] - 0.05 * i as f64, start[2] + 0.05 * i as f64])
            .collect();
        let ik = IkParams { lock_wrist: true, ..IkParams::default() }.check().unwrap();
        let rest = [0.9, -0.3, 1.5, 1.0, 0.0];
        let slow = servo_play_back(&targets, &rest, &ik, &ServoParams::default()).unwrap();
        assert!(slow.max_error() < 5.0, "{}", slow.max_error());
        let fast = ServoParams { step_seconds: 0.0002, ..ServoParams::default() };
        let fast = servo_play_back(&targets, &rest, &ik, &fast).unwrap();
        assert!(fast.max_error() > 10.0, "{}", fast.max_error());
        assert!(slow.angles.iter().chain(&fast.angles).all(|q| within_limits(q) && q[4] == 0.0));
        assert!(ServoParams { gain: 0.0, ..ServoParams::default() }.check().is_err());
    }

    #[test]
    fn link_points_end_at_the_hand() {
        // The last link point is forward()'s hand; the forearm is LOWER_ARM_LENGTH long.
        let q = [0.3, -0.5, 1.0, 0.8, 0.4];
        let [elbow, wrist, hand] = link_points(&q);
        assert_eq!(hand, forward(&q).position);
        let forearm = (0..3).map(|c| (wrist[c] - elbow[c]).powi(2)).sum::<f64>().sqrt();
        assert!((forearm - LOWER_ARM_LENGTH).abs() < 1e-9, "{forearm}");
    }
}
