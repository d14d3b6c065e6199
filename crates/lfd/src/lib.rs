//! help-lfd: learning by demonstration with Gaussian mixtures, the first case study of the
//! HELP thesis (chapter 2). Numerics (`kmeans`, `gmm`, `bic`, `gmr`) sit under the task
//! model (`demo`, `frame`, `task`), which the simulated tasks (`tasks`, and `nao` on the arm's
//! `kinematics`) and the experiments use.
//!
//! The crate depends on no other `help-*` crate, does no I/O and draws randomness only from
//! generators handed in or seeded explicitly.
//!
//! # GMM and GMR in your own code
//!
//! Fit a mixture to samples (rows of `(t, x, ...)`), then regress the other dimensions on the
//! first: the mean and covariance of `x` at any `t`.
//!
//! ```
//! use help_lfd::{Gmr, GmmParams, Samples};
//! use rand::SeedableRng as _;
//!
//! // Three noisy copies of x = sin(2 pi t) on t in [0, 1].
//! let mut rows = Vec::new();
//! for copy in 0..3 {
//!     for i in 0..=100 {
//!         let t = i as f64 / 100.0;
//!         rows.push([t, (2.0 * std::f64::consts::PI * t).sin() + 0.02 * (copy as f64 - 1.0)]);
//!     }
//! }
//! let samples = Samples::from_rows(&rows)?;
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
//! let gmm = GmmParams::new(6).check()?.fit(&samples, &mut rng)?;
//! let gmr = Gmr::new(&gmm, &[0])?; // input: dimension 0 (t); output: the rest (x)
//! let at_quarter = gmr.predict(&[0.25])?;
//! assert!((at_quarter.mean[0] - 1.0).abs() < 0.1, "sin peaks at t = 0.25: {}", at_quarter.mean[0]);
//! assert!(at_quarter.covariance[0] > 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! `help_lfd::task::TaskModel` builds on these: one mixture per object frame, fused, and
//! reproduced for new and moving objects; or (`ModelKind::TpGmm`, `tpgmm`) one joint
//! task-parameterised mixture, multiplied per component for the objects' poses.

pub mod bic;
pub mod demo;
pub mod experiments;
pub mod frame;
pub mod gmm;
pub mod gmr;
pub mod kinematics;
pub mod kmeans;
mod linalg;
pub mod nao;
pub mod samples;
pub mod task;
pub mod tasks;
pub mod tpgmm;

pub use bic::{effective_sample_count, max_components, select_k, EffectiveSamples, KSelection};
pub use demo::{align, AlignedDemonstrations, Alignment, DemoError, Demonstration, Demonstrations, COORDINATE_LIMIT};
pub use frame::FramePose;
pub use gmm::{CovarianceType, FitInfo, GaussianMixture, GmmError, GmmParams, GmmRecord, GmmValidParams};
pub use gmr::{Gmr, GmrCovariance, GmrError, GmrOutput};
pub use kinematics::{IkParams, IkSolution, JointRecording, KinematicsError, Playback, Pose, ServoParams};
pub use kmeans::{KMeans, KMeansError, KMeansParams};
pub use samples::{Samples, SamplesError, SamplesView};
pub use task::{
    Components, FrameKind, KChoice, KeyPoint, LearnParams, ModelKind, ModelSize, MotionLimits, ObjectPositions,
    ReproduceParams, Reproduction, RunState, TaskError, TaskModel, TaskModelRecord,
};
