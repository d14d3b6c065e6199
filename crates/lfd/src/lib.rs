//! help-lfd: learning by demonstration with Gaussian mixtures, the first case study of the
//! HELP thesis (chapter 2). Numerics (`kmeans`, `gmm`, `bic`, `gmr`) sit under the task
//! model (`demo`, `task`), which the simulated tasks (`tasks`, and `nao` on the arm's
//! `kinematics`) and the experiments use.
//!
//! The crate depends on no other `help-*` crate, does no I/O and draws randomness only from
//! generators handed in or seeded explicitly.

pub mod bic;
pub mod demo;
pub mod experiments;
pub mod gmm;
pub mod gmr;
pub mod kinematics;
pub mod kmeans;
mod linalg;
pub mod nao;
pub mod samples;
pub mod task;
pub mod tasks;

pub use bic::{select_k, EffectiveSamples, KSelection};
pub use demo::{align, AlignedDemonstrations, Alignment, DemoError, Demonstration, Demonstrations};
pub use gmm::{FitInfo, GaussianMixture, GmmError, GmmParams, GmmRecord, GmmValidParams};
pub use gmr::{Gmr, GmrCovariance, GmrError, GmrOutput};
pub use kinematics::{IkParams, IkSolution, JointRecording, KinematicsError, Playback, Pose};
pub use kmeans::{KMeans, KMeansError, KMeansParams};
pub use samples::{Samples, SamplesError};
pub use task::{
    Components, KeyPoint, LearnParams, MotionLimits, ObjectPositions, ReproduceParams, Reproduction, TaskError,
    TaskModel, TaskModelRecord,
};
