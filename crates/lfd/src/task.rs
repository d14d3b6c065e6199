//! The task model of thesis section 2.1.3: constraints relative to each object, one GMM per
//! object frame, GMR per frame, product-of-Gaussians fusion, and reproduction that reads the
//! objects' positions at every step (DESIGN section 8). It builds on `demo` (aligned
//! demonstrations), `gmm`/`bic` (learning) and `gmr` (queries); `tasks` and `experiments`
//! drive it, and `helplab lfd learn|reproduce` wraps [`TaskModel::learn`] and [`TaskModel::reproduce`].
//!
//! * **Constraints**: for object n, `c_n(s) = x(s) - o_n(s)` on normalised time `s` (the
//!   thesis's translation-only frames, [`FrameKind::Translation`], the default); with
//!   [`FrameKind::Oriented`] (task-parameterised GMMs, Calinon 2016; an extension for thesis
//!   2.1.6's limitation 2) each object also has an orientation `R_n(s)` and the constraint is
//!   taken in its turned coordinates, `c_n(s) = R_n(s)^T (x(s) - o_n(s))` ([`crate::frame`]).
//! * **Learning**: per frame, a mixture on `(s, c_n)`, initialised by splitting time into K
//!   equal slices (time-based start, as Calinon 2007 does: on raw `(s, c)` data k-means would
//!   split by position, not by phase of the gesture) and refined by EM; K fixed, or chosen by
//!   BIC (the thesis's rule) or by leave-one-demonstration-out likelihood, both with the
//!   effective sample count estimated from the samples' autocorrelation and K capped so no
//!   mixture has more parameters than those samples carry.
//! * **Fusion**: frame n predicts `o_n + m_n(s)` with covariance `S_n(s)` (oriented frames:
//!   `o_n + R_n m_n(s)` with `R_n S_n(s) R_n^T`, the GMR output mapped through the frame's
//!   pose); the target is the product `S = (sum S_n^-1)^-1`, `x* = S sum S_n^-1 (o_n + m_n(s))`.
//!   At angle 0 an oriented frame gives the translation-only numbers exactly.
//! * **Reproduction**: the thesis's equation (2.3) moves by `x*_{j+1} - x_j` each step; here
//!   that step is followed through a cascaded tracker (position error to a velocity command
//!   with the target's velocity fed forward, velocity error to an acceleration command, then
//!   a bounded jerk) whose speed, acceleration and jerk are bounded, so the path has no sharp
//!   turns (thesis limitation 3); saturating the outer loops first means a limit that is hit
//!   (a moved object to catch up with) slows the approach instead of making it overshoot and
//!   oscillate. After the last time step the tracker settles on the final target (objects
//!   still read every step).
//! * **Frame precision**: each frame's GMR covariance is by default `sum h_k^2 S_k`
//!   (Calinon, Guenter & Billard 2007) rather than the moment-matched mixture covariance;
//!   see [`GmrCovariance`]. The mean is the GMR mean either way.
//! * **Key points** (an option, off by default; not in the thesis): each frame can also
//!   learn, at the start, the end and every object's landmark, what the demonstrations agree
//!   on there and how far they stray from it at other times ([`KeyPoint`]); the fusion then
//!   multiplies these Gaussians in with the GMR predictions, so a point every demonstration
//!   meets exactly is met exactly. They count the same data twice (once in the mixture, once
//!   here) and store a covariance per aligned phase: 403 numbers per key point in 2D against
//!   13 per mixture component ([`TaskModel::numbers_stored`]), where the thesis stresses a
//!   small model (2.1.3.2, 2.1.7). The default is the thesis's model, GMR per frame fused
//!   by a product of Gaussians; `mouse-task` reports the ablation.
//! * **Isotropic prior** (an option, off by default; not in the thesis): each Gaussian the
//!   fusion multiplies has its covariance `S` pulled towards the round one of the same trace
//!   by the weight of one of the `D` demonstrations, `((D - 1) S + (tr S / d) I) / D`
//!   ([`LearnParams::isotropic_prior`]), so that a direction which only two or three
//!   demonstrations happened to agree on cannot pin the product far from everything
//!   demonstrated (three straight drags; the studio learns with it).
//! * **Phase stopping**: the phase `s` the model is queried at advances more slowly while
//!   the tracker is far from the target in units of the target's own covariance
//!   ([`ReproduceParams::phase_stopping`]), so where the task is tight the reproduction waits
//!   until it meets the constraint instead of cutting the corner.

use thiserror::Error;

use crate::bic::bic;
use crate::demo::{align, AlignedDemonstrations, Alignment, DemoError, Demonstrations, COORDINATE_LIMIT};
use crate::frame::FramePose;
use crate::gmm::{GaussianMixture, GmmError, GmmParams, GmmRecord};
use crate::gmr::{Gmr, GmrCovariance, GmrError, GmrOutput};
use crate::linalg;
use crate::samples::Samples;

/// Why a task model could not be learned, loaded or reproduced.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TaskError {
    /// Bad demonstrations or alignment.
    #[error(transparent)]
    Demo(#[from] DemoError),
    /// A frame's mixture failed.
    #[error("object frame {frame:?}: {source}")]
    Gmm {
        /// The object whose frame failed.
        frame: String,
        /// Why.
        source: GmmError,
    },
    /// A frame's regression failed.
    #[error("object frame {frame:?}: {source}")]
    Gmr {
        /// The object whose frame failed.
        frame: String,
        /// Why.
        source: GmrError,
    },
    /// Demonstrations without objects.
    #[error("the demonstrations have no objects: add object columns (<object>_x,<object>_y) so constraints can be learned relative to them")]
    NoObjects,
    /// An object the model never saw.
    #[error("object {name:?} was not in the demonstrations; the model knows {known:?}")]
    UnknownObject {
        /// The name given.
        name: String,
        /// The names the model knows.
        known: Vec<String>,
    },
    /// An object of the model left without a position.
    #[error("no position given for object {0:?}: give every object the model knows")]
    MissingObject(String),
    /// A position or query of the wrong dimension.
    #[error("{what} has {got} values but the model works in {expected} dimensions")]
    WrongDimension {
        /// What was wrong.
        what: String,
        /// Dimensions of the model.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A value that is NaN or infinite.
    #[error("{0} is not finite: give finite positions")]
    NotFinite(String),
    /// A position beyond [`crate::demo::COORDINATE_LIMIT`].
    #[error(
        "{0} is out of range: coordinates must lie within ±1e9 (help_lfd::demo::COORDINATE_LIMIT); rescale the units"
    )]
    OutOfRange(String),
    /// A bad learning or reproduction setting.
    #[error("{0}")]
    Setting(String),
    /// An unreadable model file.
    #[error("the model JSON is unreadable: {0}")]
    Json(String),
    /// The `keep_going` hook of [`TaskModel::learn_until`] said no.
    #[error("learning was stopped before it finished")]
    Stopped,
    /// Recording or playing back on the Nao arm failed.
    #[error(transparent)]
    Kinematics(#[from] crate::kinematics::KinematicsError),
}

/// How many components each frame's mixture has.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Components {
    /// Exactly this many.
    Fixed(usize),
    /// BIC (the thesis's rule, 2.1.3.2, as Calinon & Billard 2008 use it): every K in
    /// `min..=max` is fitted and scored `-2 N mean_ll + p ln N` with `N` the aligned samples in
    /// `[0, 1]` and `mean_ll` their mean log-likelihood (the rest padding only repeats the end
    /// samples: it is fitted on but neither counted nor scored). The K chosen is the smallest
    /// BIC among the K allowed by the parameter cap: `p <= N_eff x (D + 1)`, with `N_eff` the
    /// effective sample count of the same `D + 1` columns (time and constraint,
    /// [`crate::bic::effective_sample_count`], [`crate::bic::max_components`]). Samples along a
    /// trajectory are near copies of their neighbours, so BIC on `N` alone favours large K; when
    /// its best K is above the cap, the cap decided ([`KChoice::cap_decided`]).
    Bic {
        /// Smallest K tried.
        min: usize,
        /// Largest K tried.
        max: usize,
    },
    /// The K in `min..=max` (under the same cap) with the highest leave-one-demonstration-out
    /// log-likelihood: fitted without one demonstration, each K scores the mean log-likelihood
    /// of that demonstration's aligned samples in `[0, 1]`, averaged over the demonstrations left
    /// out. Needs at least 2 demonstrations.
    CrossValidated {
        /// Smallest K tried.
        min: usize,
        /// Largest K tried.
        max: usize,
    },
}

/// How a frame's K was chosen, when it was ([`Components::Bic`], [`Components::CrossValidated`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct KChoice {
    /// Aligned samples of the frame in `[0, 1]` (the `N` of BIC; rest padding not counted).
    pub n_samples: usize,
    /// Effective samples of the frame's aligned `(s, c)` samples in `[0, 1]`, estimated on
    /// the same `D + 1` columns the cap counts ([`crate::bic::effective_sample_count`]).
    pub n_effective: f64,
    /// The largest K the parameter cap allows ([`crate::bic::max_components`] of `n_effective`
    /// in `D + 1` dimensions); the smallest K of the range is tried even above it.
    pub max_k: usize,
    /// Columns of the frame's samples, `D + 1` (time and constraint): the cap allows no mixture
    /// with more parameters than `n_effective x n_columns` numbers.
    pub n_columns: usize,
    /// `(K, BIC)` of every K in the range that fitted (smaller is better), above the cap too.
    pub bic: Vec<(usize, f64)>,
    /// `(K, mean held-out log-likelihood)` of every K tried (larger is better; empty with one demonstration).
    pub cross_validated: Vec<(usize, f64)>,
}

impl KChoice {
    /// The K BIC picks among those the cap allows (the smallest K scored is always allowed).
    pub fn bic_k(&self) -> Option<usize> {
        let lowest = self.bic.first()?.0;
        let allowed = self.max_k.max(lowest);
        self.bic.iter().filter(|(k, _)| *k <= allowed).min_by(|a, b| a.1.total_cmp(&b.1)).map(|(k, _)| *k)
    }

    /// The K BIC picks over the whole range, cap or no cap.
    pub fn bic_k_uncapped(&self) -> Option<usize> {
        self.bic.iter().min_by(|a, b| a.1.total_cmp(&b.1)).map(|(k, _)| *k)
    }

    /// Whether the cap, not the data, decided BIC's K: BIC's best K over the range is above it.
    pub fn cap_decided(&self) -> bool {
        self.bic_k_uncapped() > self.bic_k()
    }

    /// The K cross-validation picks.
    pub fn cross_validated_k(&self) -> Option<usize> {
        self.cross_validated.iter().max_by(|a, b| a.1.total_cmp(&b.1)).map(|(k, _)| *k)
    }
}

/// What an object frame is: a position, or a position and an orientation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum FrameKind {
    /// The thesis's frames (2.1.3): constraints `x - o_n`, objects' orientations ignored.
    #[default]
    Translation,
    /// Task-parameterised frames (Calinon 2016): constraints `R_n^T (x - o_n)` in each object's
    /// turned coordinates, and each frame's GMR output mapped back as `o_n + R_n m`,
    /// `R_n S R_n^T` before the fusion, so a model demonstrated with an object one way round
    /// follows the object when it is turned. Objects without an orientation have angle 0,
    /// where this is [`FrameKind::Translation`] exactly.
    Oriented,
}

/// Which mixture a task model learns and how its frames are combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// The thesis's model (2.1.3): one GMM per object frame, each fitted on its own, GMR per
    /// frame, then the product of the frames' GMR Gaussians.
    #[default]
    PerFrame,
    /// pbdlib's task-parameterised GMM (Calinon 2016; [`crate::tpgmm`]): one mixture whose
    /// components have a Gaussian in every frame, fitted by one EM over all frames' data; for
    /// new object poses each component's frames are multiplied into a global Gaussian, then GMR
    /// on time. K is fixed or chosen by BIC on the joint likelihood; no key points.
    TpGmm,
}

/// Settings of [`TaskModel::learn`]; check with [`LearnParams::check`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LearnParams {
    /// Temporal alignment (default: landmark registration to 100 points, which lines up the
    /// moment each demonstration meets each object, so a frame's constraint is tight at one
    /// common phase instead of being smeared over the spread of grasp times).
    pub alignment: Alignment,
    /// Components per frame (default: 3, which on the mouse task succeeded on every seed
    /// with 3 and 4 demonstrations where 8 overfitted demonstration-specific segments;
    /// K is task specific: the obstacle tasks use 8; `Components::Bic` and
    /// `Components::CrossValidated` choose it from the data instead).
    pub components: Components,
    /// EM settings (its `n_components` is ignored; defaults: at most 1000 iterations, tol 1e-9,
    /// reg_covar 1e-6). EM stops when the mean log-likelihood per sample changes by less than
    /// `tol`: at 1e-9 the fused targets of the mouse and dock tasks lie within 0.005 units of
    /// EM run on to 1e-13, against a 2-unit success radius (at the former 1e-5 they moved by
    /// up to 0.85 units: EM stopped on a plateau); the dock frames take up to about 230
    /// iterations, the mouse frames about 70.
    pub gmm: GmmParams,
    /// Rest padding (default 0.1): a demonstration starts and ends at rest, so each aligned
    /// demonstration is extended by holding its first sample over `s in [-pad, 0)` and its
    /// last over `(1, 1 + pad]`, at the same sample spacing. Without it the start and end
    /// of the task lie in the tail of the components that hold them, and GMR there mixes
    /// in components of other phases, blurring exactly the constraints that are tightest.
    pub rest_padding: f64,
    /// k-means++ starts tried besides the time-sliced one, per K (default 0: on the mouse
    /// task extra starts raise the likelihood but blur the grasp constraint).
    pub kmeans_starts: usize,
    /// Seed of those k-means starts (default 0): learning is deterministic given it.
    pub seed: u64,
    /// How each frame's GMR covariance, the precision the frame gets in the fusion, is
    /// combined from its components (default [`GmrCovariance::IndependentComponents`]:
    /// with moment matching, the tail of a broad neighbouring component, extrapolated
    /// linearly into the grasp, inflated the File frame's covariance there by 3 to 4 orders
    /// of magnitude, so the Bin frame pulled the target off the File).
    #[serde(default = "default_frame_covariance")]
    pub frame_covariance: GmrCovariance,
    /// Key-point constraints (default false: the thesis's model is the GMR of each frame
    /// alone). When on, besides its mixture each frame learns, at the task's start
    /// (`s = 0`), its end (`s = 1`) and every object's landmark (the closest approach of
    /// [`Alignment::Landmarks`]), the demonstrations' constraint there and how far they are
    /// from it at every other time; see [`KeyPoint`]. The GMR alone need not hit such a point
    /// exactly: at the end of the task the terminal rest component shares the responsibility
    /// with the component of the last stroke, whose linear-in-time mean misses the endpoint
    /// (with perfectly straight strokes and K = 3 the path ended 8.8 units from a Bin every
    /// demonstration ended exactly on). The key points cost [`KeyPoint::numbers_stored`]
    /// numbers each and reuse the data the mixture was fitted to.
    #[serde(default = "default_key_points")]
    pub key_points: bool,
    /// Translation-only frames (default, the thesis's model) or frames that turn with their
    /// objects ([`FrameKind`]).
    #[serde(default)]
    pub frame_kind: FrameKind,
    /// The thesis's model (default) or the joint TP-GMM ([`ModelKind`]); the TP-GMM uses the
    /// same alignment, padding, EM settings, start partitions and reproduction.
    #[serde(default)]
    pub model: ModelKind,
    /// A prior on the shape of every Gaussian the fusion multiplies (default false: the
    /// thesis's product of the frames' Gaussians as learned; not in the thesis). With it, each
    /// frame's GMR covariance `S` (and each key point's) enters the product as
    /// `((D - 1) S + (tr S / d) I) / D`, `D` the demonstrations and `d` the dimensions: the
    /// posterior mean of a covariance seen through `D` demonstrations under the weakest
    /// inverse-Wishart prior that has a mean (`d + 2` degrees of freedom) centred on the round
    /// covariance of the same trace. The trace (the frame's total spread) is kept, and a round
    /// covariance is unchanged, so a point every demonstration meets exactly stays exact; only
    /// the ellipse's shape is pulled towards a circle, with the weight of one demonstration
    /// (1/3 with three).
    ///
    /// Why: the product trusts each frame most across its narrowest direction, and with `D`
    /// demonstrations that direction rests on `D - 1` degrees of freedom (a precision
    /// estimated from fewer than `d + 3` samples has no finite mean). Three straight drags,
    /// two of which happen to lie on one line through an object, give that frame a
    /// covariance a few pixels wide across the line and a hundred along it; two such frames
    /// at a small angle multiply to their lines' crossing. In the studio's failing run (three
    /// real-time drags, `help-lab`'s regression test) the File frame at the end of the task
    /// was 4.3 px wide and 137 long at 63 degrees, the Bin frame 6.8 wide and 32 long at 80
    /// degrees, their centres 390 px apart: the product, and the path, ended 551 px from the
    /// Bin, 277 px above the canvas. With the prior the same frames are 56 and 14 px wide (125
    /// and 29 long) and the path ends 17 px from the Bin. It does not make a mixture hold the
    /// File where none of its components does: key points do ([`LearnParams::key_points`]); the
    /// studio learns with both, and with a frame at the cursor's start.
    #[serde(default)]
    pub isotropic_prior: bool,
}

fn default_frame_covariance() -> GmrCovariance {
    GmrCovariance::IndependentComponents
}

fn default_key_points() -> bool {
    false
}

impl Default for LearnParams {
    fn default() -> Self {
        Self {
            alignment: Alignment::Landmarks { n_points: 100 },
            components: Components::Fixed(3),
            gmm: GmmParams::new(1).max_iter(1000).tol(1e-9).reg_covar(1e-6),
            rest_padding: 0.1,
            kmeans_starts: 0,
            seed: 0,
            frame_covariance: default_frame_covariance(),
            key_points: default_key_points(),
            frame_kind: FrameKind::Translation,
            model: ModelKind::PerFrame,
            isotropic_prior: false,
        }
    }
}

/// Checked learning settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidLearnParams(LearnParams);

impl LearnParams {
    /// Checks every rule before learning.
    pub fn check(&self) -> Result<ValidLearnParams, TaskError> {
        if self.alignment.n_points() < 2 {
            return Err(TaskError::Setting("alignment n_points must be at least 2 (100 is typical)".into()));
        }
        match self.components {
            Components::Fixed(0) => return Err(TaskError::Setting("components must be at least 1".into())),
            Components::Bic { min, max } | Components::CrossValidated { min, max } => {
                if min == 0 || max < min {
                    return Err(TaskError::Setting(format!(
                        "K range {min}..={max} is empty or starts at 0: use e.g. 1..=8"
                    )));
                }
            }
            Components::Fixed(_) => {}
        }
        if !(self.rest_padding.is_finite() && (0.0..=0.5).contains(&self.rest_padding)) {
            return Err(TaskError::Setting(format!("rest_padding must be in [0, 0.5], got {}", self.rest_padding)));
        }
        self.gmm.check().map_err(|source| TaskError::Gmm { frame: "(settings)".into(), source })?;
        if !self.gmm.covariance_type.is_full() {
            return Err(TaskError::Setting(format!(
                "a task model's frames have full covariances (the thesis's model), not {}: the other covariance \
                 types are for a plain mixture (helplab gmm fit, GaussianMixture)",
                self.gmm.covariance_type
            )));
        }
        if self.model == ModelKind::TpGmm {
            if matches!(self.components, Components::CrossValidated { .. }) {
                return Err(TaskError::Setting(
                    "the TP-GMM takes a fixed number of components (e.g. 3) or K by BIC: cross-validated K is an \
                     option of the per-frame model only"
                        .into(),
                ));
            }
            if self.key_points {
                return Err(TaskError::Setting(
                    "key points are an option of the per-frame model only: learn the TP-GMM without them".into(),
                ));
            }
            if self.isotropic_prior {
                return Err(TaskError::Setting(
                    "the isotropic prior is an option of the per-frame model only: learn the TP-GMM without it".into(),
                ));
            }
        }
        Ok(ValidLearnParams(self.clone()))
    }
}

/// A point of a frame's regression curve: normalised time, mean constraint, covariance (row-major).
pub type RegressionPoint = (f64, Vec<f64>, Vec<f64>);

/// A key-point constraint of one object frame: what the demonstrations agree on at one
/// moment of the task (its start, its end, or a landmark such as the grasp of the File),
/// and how much that tells about every other moment.
///
/// At the key phase `s_k` the aligned demonstrations have constraints `c_d(s_k)` with mean
/// `m` and covariance `S` (plus `reg_covar`). At any phase `s` the frame then also predicts
/// `N(m, S + M(s))` with `M(s) = mean_d (c_d(s) - c_d(s_k))(c_d(s) - c_d(s_k))^T`, the
/// second moment of how far the demonstrations still are from their key-point constraint:
/// zero at `s_k`, growing as far as they ever move away. The fusion multiplies this
/// Gaussian in with the frames' GMR predictions, so a key point every demonstration meets
/// exactly (ending on the Bin) is met exactly, with a precision that fades in from the data
/// itself; a key point the demonstrations disagree on (where the Bin is when the File is
/// grasped) has a large `S` and adds nothing.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KeyPoint {
    /// The key phase `s_k`.
    pub phase: f64,
    /// Mean constraint `m` at the key phase.
    pub mean: Vec<f64>,
    /// `S + M(s)` (row-major `dims x dims`) at `n` evenly spaced phases in `[0, 1]`,
    /// interpolated linearly in between.
    pub covariances: Vec<Vec<f64>>,
}

impl KeyPoint {
    /// Learns the key point at aligned index `index` of frame `object`.
    fn learn(aligned: &AlignedDemonstrations, kind: FrameKind, object: usize, index: usize, reg: f64) -> KeyPoint {
        let d = aligned.dims;
        let n_demos = aligned.positions.len() as f64;
        let constraint = |demo: usize, j: usize, c: usize| {
            let mut local = [0.0; 3];
            local_constraint(aligned, kind, demo, j, object, &mut local);
            local[c]
        };
        let mut mean = vec![0.0; d];
        for demo in 0..aligned.positions.len() {
            for (c, m) in mean.iter_mut().enumerate() {
                *m += constraint(demo, index, c) / n_demos;
            }
        }
        let mut spread = vec![0.0; d * d];
        for demo in 0..aligned.positions.len() {
            for a in 0..d {
                for b in 0..d {
                    spread[a * d + b] +=
                        (constraint(demo, index, a) - mean[a]) * (constraint(demo, index, b) - mean[b]) / n_demos;
                }
            }
        }
        for a in 0..d {
            spread[a * d + a] += reg;
        }
        let covariances = (0..aligned.n_points())
            .map(|j| {
                let mut cov = spread.clone();
                for demo in 0..aligned.positions.len() {
                    for a in 0..d {
                        let ea = constraint(demo, j, a) - constraint(demo, index, a);
                        for b in 0..d {
                            let eb = constraint(demo, j, b) - constraint(demo, index, b);
                            cov[a * d + b] += ea * eb / n_demos;
                        }
                    }
                }
                cov
            })
            .collect();
        KeyPoint { phase: aligned.times[index], mean, covariances }
    }

    /// Numbers this key point stores: its phase, its mean and every covariance.
    pub fn numbers_stored(&self) -> usize {
        1 + self.mean.len() + self.covariances.iter().map(Vec::len).sum::<usize>()
    }

    /// `S + M(s)` at phase `s` (clamped to `[0, 1]`) into `out`.
    fn covariance_at(&self, s: f64, out: &mut [f64]) {
        let n = self.covariances.len();
        let x = s.clamp(0.0, 1.0) * (n - 1) as f64;
        let j = (x.floor() as usize).min(n.saturating_sub(2));
        let a = (x - j as f64).clamp(0.0, 1.0);
        let (lo, hi) = (&self.covariances[j], &self.covariances[(j + 1).min(n - 1)]);
        for (o, (l, h)) in out.iter_mut().zip(lo.iter().zip(hi)) {
            *o = (1.0 - a) * l + a * h;
        }
    }

    fn check(&self, dims: usize) -> Result<(), String> {
        if !(self.phase.is_finite() && (0.0..=1.0).contains(&self.phase)) {
            return Err(format!("key point phase {} is outside [0, 1]", self.phase));
        }
        if self.mean.len() != dims || self.mean.iter().any(|v| !v.is_finite()) {
            return Err(format!("a key point mean needs {dims} finite values"));
        }
        if self.covariances.len() < 2 {
            return Err("a key point needs covariances at 2 or more phases".into());
        }
        let mut l = [0.0; 9];
        for c in &self.covariances {
            if c.len() != dims * dims || !linalg::cholesky(c, dims, &mut l) {
                return Err(format!(
                    "a key point covariance is not a positive definite {dims}x{dims} matrix: relearn the model"
                ));
            }
        }
        Ok(())
    }
}

/// One object frame: its mixture on `(s, c_n)` and the regression on `s`.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The object this frame is relative to.
    pub object: String,
    /// The mixture on `(s, c_n)`.
    pub gmm: GaussianMixture,
    /// The regression `c_n | s`.
    pub gmr: Gmr,
    /// How K was chosen (`None` if fixed).
    pub choice: Option<KChoice>,
}

/// The JSON form of a task model (`helplab lfd learn --out MODEL.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TaskModelRecord {
    /// Position dimensions.
    pub dims: usize,
    /// Object names, in the order of `frames`.
    pub objects: Vec<String>,
    /// Typical path length of a demonstration (scales the default motion limits).
    pub motion_scale: f64,
    /// Number of demonstrations learned from.
    pub n_demonstrations: usize,
    /// Per object frame, the mixture on `(s, c)` with `s` first.
    pub frames: Vec<GmmRecord>,
    /// How each frame's GMR covariance is combined (absent in older files: moment matching).
    #[serde(default)]
    pub frame_covariance: GmrCovariance,
    /// Per object frame, its key-point constraints (absent in older files: none).
    #[serde(default)]
    pub key_points: Vec<Vec<KeyPoint>>,
    /// Whether the frames turn with their objects (absent in older files: translation only).
    /// With `Oriented` the mixtures are on the objects' turned coordinates, and reproduction
    /// reads each object's angle beside its position.
    #[serde(default)]
    pub frame_kind: FrameKind,
    /// `per-frame` (the thesis's model; absent in older files) or `tp-gmm`: with `tp-gmm` the
    /// frames' mixtures are the components of one joint mixture (the same K and weights in
    /// every frame), multiplied per component before GMR.
    #[serde(default)]
    pub model: ModelKind,
    /// Whether the fusion puts [`LearnParams::isotropic_prior`] on each frame's covariance
    /// (absent in older files, and written only when true: the thesis's product as learned).
    #[serde(default, skip_serializing_if = "is_false")]
    pub isotropic_prior: bool,
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// How many numbers a task model stores ([`TaskModel::numbers_stored`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct ModelSize {
    /// The frames' mixtures: per component a weight, a mean and a full covariance on `(s, c)`.
    pub mixtures: usize,
    /// The key points (0 unless learned with [`LearnParams::key_points`]).
    pub key_points: usize,
    /// Free parameters of the mixtures (what BIC counts): per frame `(K-1) + K D + K D (D+1) / 2`
    /// for the thesis's model, `(K-1) + J K (D + D (D+1) / 2)` for the TP-GMM (one set of
    /// priors), `D` the columns `(s, c)`; key points not counted.
    pub parameters: usize,
}

impl ModelSize {
    /// Everything stored.
    pub fn total(&self) -> usize {
        self.mixtures + self.key_points
    }
}

/// A learned task: one mixture per object frame plus what reproduction needs.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskModel {
    dims: usize,
    frames: Vec<Frame>,
    motion_scale: f64,
    n_demonstrations: usize,
    frame_covariance: GmrCovariance,
    /// Per frame, its key points (each inner list may be empty).
    key_points: Vec<Vec<KeyPoint>>,
    frame_kind: FrameKind,
    model: ModelKind,
    isotropic_prior: bool,
}

/// Positions (and orientations) of every object of a model, checked against it.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectPositions {
    dims: usize,
    /// `n_objects x dims`, in the model's object order.
    values: Vec<f64>,
    /// One angle per object in radians (0 unless given by [`ObjectPositions::with_angles`]).
    angles: Vec<f64>,
}

impl ObjectPositions {
    /// Position of object `index` (model order).
    pub fn get(&self, index: usize) -> &[f64] {
        &self.values[index * self.dims..(index + 1) * self.dims]
    }

    /// The flat buffer, `n_objects x dims`.
    pub fn as_slice(&self) -> &[f64] {
        &self.values
    }

    /// Orientation of object `index` in radians (model order).
    pub fn angle(&self, index: usize) -> f64 {
        self.angles[index]
    }

    /// Every object's orientation, in model order.
    pub fn angles(&self) -> &[f64] {
        &self.angles
    }

    /// The same positions with the objects turned by `angles` (radians, one per object in
    /// model order). A model of [`FrameKind::Translation`] ignores them.
    pub fn with_angles(mut self, angles: &[f64]) -> Result<Self, TaskError> {
        if angles.len() != self.angles.len() {
            return Err(TaskError::WrongDimension {
                what: "the object angles".into(),
                expected: self.angles.len(),
                got: angles.len(),
            });
        }
        if angles.iter().any(|a| !a.is_finite()) {
            return Err(TaskError::NotFinite("an object angle".into()));
        }
        self.angles.copy_from_slice(angles);
        Ok(self)
    }
}

/// Bounds on the reproduced motion, in workspace units per unit of normalised time
/// (the nominal reproduction lasts 1 time unit).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MotionLimits {
    /// Largest speed.
    pub max_speed: f64,
    /// Largest acceleration.
    pub max_acceleration: f64,
    /// Largest jerk.
    pub max_jerk: f64,
}

/// Settings of a reproduction; start from [`ReproduceParams::for_model`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReproduceParams {
    /// Time steps over normalised time `[0, 1]` (default 200).
    pub n_steps: usize,
    /// Bounds on speed, acceleration and jerk.
    pub limits: MotionLimits,
    /// Bandwidth of the tracker in rad per time unit (default 60): the velocity loop has
    /// this gain, the position loop a quarter of it; higher follows the target more tightly.
    pub stiffness: f64,
    /// Largest number of extra steps after `s = 1` to settle on the final target (default 100).
    pub max_settle_steps: usize,
    /// Settling ends when the distance to the final target is below this (default 0.2% of
    /// the motion scale) and the speed is below 10x this per time unit.
    pub settle_tolerance: f64,
    /// Phase stopping gain `alpha` (default 1; 0 = clock-based progression). The task's
    /// phase `s` advances by `dt / (1 + alpha e^T S^-1 e)` per step, with `e` the tracking
    /// error to the fused target and `S` its covariance (Ijspeert et al. 2002's phase
    /// stopping, with the error measured in the target's own precision): where the task is
    /// loose the phase runs at the nominal rate; where it is tight (grasping the File) and
    /// the tracker lags, the phase waits until it has caught up, so the path does not cut
    /// the corner of a constraint it must meet.
    #[serde(default = "default_phase_stopping")]
    pub phase_stopping: f64,
    /// Largest stretch of the nominal duration by phase stopping (default 4): the phase
    /// never advances slower than `dt / max_stretch`, so a reproduction takes at most
    /// `max_stretch * n_steps + max_settle_steps` steps.
    #[serde(default = "default_max_stretch")]
    pub max_stretch: f64,
}

fn default_phase_stopping() -> f64 {
    1.0
}

fn default_max_stretch() -> f64 {
    4.0
}

impl ReproduceParams {
    /// Defaults scaled to the model's demonstrations: with `L` the typical demonstrated path
    /// length, speed <= 6 L, acceleration <= 150 L, jerk <= 6000 L per time unit^k.
    pub fn for_model(model: &TaskModel) -> Self {
        let l = model.motion_scale;
        Self {
            n_steps: 200,
            limits: MotionLimits { max_speed: 6.0 * l, max_acceleration: 150.0 * l, max_jerk: 6000.0 * l },
            stiffness: 60.0,
            max_settle_steps: 100,
            settle_tolerance: 0.002 * l,
            phase_stopping: default_phase_stopping(),
            max_stretch: default_max_stretch(),
        }
    }

    fn check(&self) -> Result<(), TaskError> {
        let MotionLimits { max_speed, max_acceleration, max_jerk } = self.limits;
        for (name, v) in [
            ("max_speed", max_speed),
            ("max_acceleration", max_acceleration),
            ("max_jerk", max_jerk),
            ("stiffness", self.stiffness),
            ("settle_tolerance", self.settle_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(TaskError::Setting(format!("{name} must be finite and positive, got {v}")));
            }
        }
        if self.n_steps < 2 {
            return Err(TaskError::Setting("n_steps must be at least 2 (200 is typical)".into()));
        }
        if !(self.phase_stopping.is_finite() && self.phase_stopping >= 0.0) {
            return Err(TaskError::Setting(format!(
                "phase_stopping must be finite and at least 0 (1 is typical, 0 disables it), got {}",
                self.phase_stopping
            )));
        }
        if !(self.max_stretch.is_finite() && (1.0..=100.0).contains(&self.max_stretch)) {
            return Err(TaskError::Setting(format!(
                "max_stretch must be in [1, 100] (4 is typical), got {}",
                self.max_stretch
            )));
        }
        Ok(())
    }
}

/// What [`TaskModel::reproduce_watching`] shows the object callback at each step.
#[derive(Debug, Clone, Copy)]
pub struct RunState<'a> {
    /// The step (0 first; settling steps follow the phase's steps).
    pub step: usize,
    /// The task phase `s` in `[0, 1]` the model is queried at in this step.
    pub phase: f64,
    /// The position at this step.
    pub position: &'a [f64],
}

/// A reproduced trajectory with the targets and object positions it followed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Reproduction {
    /// Position dimensions.
    pub dims: usize,
    /// Object names.
    pub objects: Vec<String>,
    /// Clock time of each step, in nominal durations (`step / (n_steps - 1)`; beyond 1
    /// while phase stopping waits or while settling).
    pub times: Vec<f64>,
    /// Task phase `s` in `[0, 1]` of each step: the normalised time the model was queried at.
    pub phases: Vec<f64>,
    /// Positions, one per step.
    pub positions: Vec<Vec<f64>>,
    /// Fused targets `x*`, one per step.
    pub targets: Vec<Vec<f64>>,
    /// Fused target covariances (row-major), one per step.
    pub target_covariances: Vec<Vec<f64>>,
    /// Object positions read at each step (`n_objects x dims`, flat).
    pub object_positions: Vec<Vec<f64>>,
    /// Object angles read at each step (one per object, radians).
    pub object_angles: Vec<Vec<f64>>,
    /// The model's kind of frames (oriented models write the objects' angles to CSV).
    pub frame_kind: FrameKind,
    /// Whether the tracker settled on the final target within `max_settle_steps`.
    pub settled: bool,
}

impl Reproduction {
    /// CSV: `step,t,phase,x,y[,z],target_x,target_y[,target_z],target_cov_xx,target_cov_xy,...
    /// [,<object>_x,...[,<object>_angle]],settled`: per step the clock time, the task phase the
    /// model was queried at, the position, the fused target and its covariance (row-major), the
    /// objects (with their angles when the model's frames are oriented), and whether the
    /// reproduction settled on its final target ([`Reproduction::settled`], 1 or 0, the same
    /// in every row).
    pub fn to_csv_string(&self) -> String {
        let axes = &["x", "y", "z"][..self.dims];
        let mut out = String::from("step,t,phase");
        for a in axes {
            out.push_str(&format!(",{a}"));
        }
        for a in axes {
            out.push_str(&format!(",target_{a}"));
        }
        for a in axes {
            for b in axes {
                out.push_str(&format!(",target_cov_{a}{b}"));
            }
        }
        let oriented = self.frame_kind == FrameKind::Oriented;
        for o in &self.objects {
            for a in axes {
                out.push_str(&format!(",{o}_{a}"));
            }
            if oriented {
                out.push_str(&format!(",{o}_angle"));
            }
        }
        out.push_str(",settled\n");
        let settled = u8::from(self.settled);
        for j in 0..self.times.len() {
            out.push_str(&format!("{j},{},{}", self.times[j], self.phases[j]));
            let row = self.positions[j].iter().chain(&self.targets[j]).chain(&self.target_covariances[j]);
            for v in row {
                out.push_str(&format!(",{v}"));
            }
            for (o, position) in self.object_positions[j].chunks(self.dims).enumerate() {
                for v in position {
                    out.push_str(&format!(",{v}"));
                }
                if oriented {
                    out.push_str(&format!(",{}", self.object_angles[j][o]));
                }
            }
            out.push_str(&format!(",{settled}\n"));
        }
        out
    }
}

/// The constraint of aligned demonstration `demo` at sample `j` relative to object `object`,
/// into `out[..dims]`: `x - o` for [`FrameKind::Translation`], `R^T (x - o)` in the object's
/// turned coordinates for [`FrameKind::Oriented`].
fn local_constraint(
    aligned: &AlignedDemonstrations,
    kind: FrameKind,
    demo: usize,
    j: usize,
    object: usize,
    out: &mut [f64],
) {
    let d = aligned.dims;
    let n_obj = aligned.object_names.len();
    let pos = &aligned.positions[demo][j * d..(j + 1) * d];
    let obj = &aligned.objects[demo][(j * n_obj + object) * d..(j * n_obj + object + 1) * d];
    match kind {
        FrameKind::Translation => {
            for c in 0..d {
                out[c] = pos[c] - obj[c];
            }
        }
        FrameKind::Oriented => {
            FramePose::planar(obj, aligned.angles[demo][j * n_obj + object]).to_local(pos, out);
        }
    }
}

/// Builds a frame's `(s, c)` samples from aligned demonstrations, with `pad` of rest
/// padding on both ends.
pub(crate) fn frame_samples(aligned: &AlignedDemonstrations, kind: FrameKind, object: usize, pad: f64) -> Samples {
    let all: Vec<usize> = (0..aligned.positions.len()).collect();
    frame_samples_of(aligned, kind, object, pad, &all)
}

/// [`frame_samples`] of the demonstrations `demos` only.
fn frame_samples_of(
    aligned: &AlignedDemonstrations,
    kind: FrameKind,
    object: usize,
    pad: f64,
    demos: &[usize],
) -> Samples {
    let dims = aligned.dims;
    let n = aligned.n_points();
    let step = 1.0 / (n - 1) as f64;
    let n_pad = (pad / step).round() as usize;
    let mut values = Vec::with_capacity(aligned.positions.len() * (n + 2 * n_pad) * (dims + 1));
    let mut local = [0.0; 3];
    let mut push = |s: f64, demo: usize, j: usize| {
        values.push(s);
        local_constraint(aligned, kind, demo, j, object, &mut local);
        values.extend_from_slice(&local[..dims]);
    };
    for &demo in demos {
        for p in (1..=n_pad).rev() {
            push(-(p as f64) * step, demo, 0);
        }
        for (j, &s) in aligned.times.iter().enumerate() {
            push(s, demo, j);
        }
        for p in 1..=n_pad {
            push(1.0 + p as f64 * step, demo, n - 1);
        }
    }
    Samples::new(dims + 1, values).expect("aligned demonstrations are finite")
}

/// Fits one frame's mixture with K components: EM from a time-sliced start over `span`
/// (`[lo, hi]`) and from `n_starts` k-means++ partitions of the standardised data (seeded by
/// `seed`), keeping the highest mean log-likelihood. The dense clusters a pause leaves
/// (at a grasp, at the end) are what k-means on standardised data isolates best.
fn fit_frame(
    samples: &Samples,
    k: usize,
    gmm: &GmmParams,
    (lo, hi): (f64, f64),
    n_starts: usize,
    seed: u64,
    keep_going: &dyn Fn() -> bool,
) -> Result<GaussianMixture, GmmError> {
    let params = GmmParams { n_components: k, ..gmm.clone() }.check()?;
    let partitions = start_partitions(samples, k, lo, hi, n_starts, seed)?;
    let mut best: Option<GaussianMixture> = None;
    let mut first_err = None;
    for labels in partitions {
        let fitted = GaussianMixture::from_labels(samples, &labels, k, gmm.reg_covar)
            .and_then(|init| params.fit_from_until(samples, &init, keep_going));
        match fitted {
            Ok(m) => {
                let ll = m.fit_info().map_or(f64::NEG_INFINITY, |f| f.log_likelihood);
                if best.as_ref().is_none_or(|b| ll > b.fit_info().map_or(f64::NEG_INFINITY, |f| f.log_likelihood)) {
                    best = Some(m);
                }
            }
            Err(GmmError::Stopped) => return Err(GmmError::Stopped),
            Err(e) => {
                first_err.get_or_insert(e);
            }
        }
    }
    best.ok_or_else(|| first_err.unwrap_or(GmmError::ZeroInit))
}

/// The start partitions of EM with K components (shared by [`fit_frame`] and the TP-GMM):
/// time split into K equal slices over `[lo, hi]` (column 0 is `s`), then `n_starts`
/// k-means++ partitions of the standardised samples, seeded by `seed` and K.
pub(crate) fn start_partitions(
    samples: &Samples,
    k: usize,
    lo: f64,
    hi: f64,
    n_starts: usize,
    seed: u64,
) -> Result<Vec<Vec<usize>>, GmmError> {
    let mut partitions: Vec<Vec<usize>> = vec![samples
        .rows()
        .map(|r| (((r[0] - lo) / (hi - lo) * k as f64).floor().max(0.0) as usize).min(k - 1))
        .collect()];
    if n_starts > 0 {
        let means = samples.column_means();
        let sds: Vec<f64> = samples.column_variances().iter().map(|v| v.sqrt().max(1e-12)).collect();
        let standard: Vec<f64> = samples
            .rows()
            .flat_map(|r| r.iter().zip(&means).zip(&sds).map(|((v, m), s)| (v - m) / s).collect::<Vec<_>>())
            .collect();
        let standard = Samples::new(samples.n_dims(), standard).expect("finite");
        let kmeans = crate::kmeans::KMeansParams::new(k).check()?;
        let mut rng: rand_chacha::ChaCha8Rng =
            rand::SeedableRng::seed_from_u64(seed ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        for _ in 0..n_starts {
            partitions.push(kmeans.fit(&standard, &mut rng)?.labels);
        }
    }
    Ok(partitions)
}

/// Aligned sample index of each object's landmark (the demonstrations' mean time of closest
/// approach, as [`Alignment::Landmarks`] defines it) that lies strictly inside every aligned
/// demonstration. Under landmark alignment these are the lined-up landmark times; under the
/// other alignments, demonstrations that meet an object at different times give a key
/// point with a large spread, which the fusion then weighs little.
fn landmark_indices(aligned: &AlignedDemonstrations) -> Vec<usize> {
    let (d, n_obj, last) = (aligned.dims, aligned.object_names.len(), aligned.n_points() - 1);
    (0..n_obj)
        .filter_map(|o| {
            let times: Vec<f64> = aligned
                .positions
                .iter()
                .zip(&aligned.objects)
                .map(|(pos, obj)| {
                    let demo = crate::demo::Demonstration {
                        id: String::new(),
                        times: aligned.times.clone(),
                        positions: pos.clone(),
                        objects: obj.clone(),
                    };
                    crate::demo::landmark(&demo, d, n_obj, o)
                })
                .collect();
            let inside = times.iter().all(|t| (0.02..=0.98).contains(t));
            let mean = times.iter().sum::<f64>() / times.len() as f64;
            inside.then(|| ((mean * last as f64).round() as usize).min(last))
        })
        .collect()
}

/// Scores every K in `min..=max` for frame `object` by BIC (on the aligned sample count) and,
/// up to the parameter cap of the frame's effective samples, by leave-one-demonstration-out
/// log-likelihood; the likelihoods are of the aligned samples in `[0, 1]`, the fits on the
/// padded ones. A K whose fit fails is left out. Once `keep_going` says no, the scores so
/// far are returned.
#[allow(clippy::too_many_arguments)]
fn choose_k(
    aligned: &AlignedDemonstrations,
    kind: FrameKind,
    object: usize,
    pad: f64,
    min: usize,
    max: usize,
    fit: &dyn Fn(&Samples, usize) -> Result<GaussianMixture, GmmError>,
    keep_going: &dyn Fn() -> bool,
) -> KChoice {
    let n_demos = aligned.positions.len();
    let d = aligned.dims;
    // Each demonstration's (s, c) samples in [0, 1], every column the mixture models: the
    // effective count is of the same D + 1 columns the cap counts numbers of.
    let sequences: Vec<Samples> = (0..n_demos).map(|i| frame_samples_of(aligned, kind, object, 0.0, &[i])).collect();
    let n_effective = crate::bic::effective_sample_count(&sequences);
    let max_k = crate::bic::max_components(n_effective, d + 1);
    let all = frame_samples(aligned, kind, object, pad);
    let unpadded = frame_samples(aligned, kind, object, 0.0);
    let n_samples = unpadded.n_samples();
    let mut choice = KChoice { n_samples, n_effective, max_k, n_columns: d + 1, bic: vec![], cross_validated: vec![] };
    for k in min..=max.min(n_samples) {
        if !keep_going() {
            return choice;
        }
        if let Ok(m) = fit(&all, k) {
            if let Ok(ll) = m.log_likelihood(&unpadded) {
                choice.bic.push((k, bic(ll, n_samples as f64, k, d + 1)));
            }
        }
        if n_demos >= 2 && k <= max_k.max(min) {
            let mut total = 0.0;
            for held in 0..n_demos {
                if !keep_going() {
                    return choice;
                }
                let rest: Vec<usize> = (0..n_demos).filter(|&i| i != held).collect();
                let ll = fit(&frame_samples_of(aligned, kind, object, pad, &rest), k)
                    .and_then(|m| m.log_likelihood(&frame_samples_of(aligned, kind, object, 0.0, &[held])));
                total += ll.unwrap_or(f64::NEG_INFINITY);
            }
            if total.is_finite() {
                choice.cross_validated.push((k, total / n_demos as f64));
            }
        }
    }
    choice
}

/// Every frame's samples side by side, `(s, c_1, .., c_J)` (time once): what the joint
/// mixture's k-means starts and effective sample count are computed on.
fn stacked(frames: &[Samples], dims: usize) -> Samples {
    let values: Vec<f64> = (0..frames[0].n_samples())
        .flat_map(|i| {
            std::iter::once(frames[0].row(i)[0]).chain(frames.iter().flat_map(move |f| f.row(i)[1..].iter().copied()))
        })
        .collect();
    Samples::new(1 + dims * frames.len(), values).expect("aligned demonstrations are finite")
}

/// Fits the joint TP-GMM of K components ([`ModelKind::TpGmm`], [`crate::tpgmm`]) on every
/// frame's padded `(s, c_j)` samples, from the same start partitions the per-frame mixtures
/// use (time slices, and `kmeans_starts` k-means++ partitions of the [`stacked`] samples):
/// one mixture per object, sharing the weights.
fn fit_joint(
    aligned: &AlignedDemonstrations,
    params: &LearnParams,
    k: usize,
    keep_going: &dyn Fn() -> bool,
) -> Result<Vec<GaussianMixture>, GmmError> {
    let samples: Vec<Samples> = (0..aligned.object_names.len())
        .map(|o| frame_samples(aligned, params.frame_kind, o, params.rest_padding))
        .collect();
    let all = stacked(&samples, aligned.dims);
    let (lo, hi) = (-params.rest_padding, 1.0 + params.rest_padding);
    let starts = start_partitions(&all, k, lo, hi, params.kmeans_starts, params.seed)?;
    crate::tpgmm::fit(&samples, &starts, k, &params.gmm, keep_going)
}

/// Scores every K in `min..=max` of the joint TP-GMM by BIC: the mean joint log-likelihood
/// (`ln sum_k pi_k prod_j N(..)`, [`crate::tpgmm`]) of the aligned samples in `[0, 1]`, on
/// [`crate::tpgmm::n_parameters`] free parameters, the fits on the padded samples. The cap is
/// the per-frame model's, counted on the joint mixture: no more parameters than `N_eff x
/// J (D + 1)` numbers, `N_eff` the effective samples of the [`stacked`] demonstrations (with
/// one object, the cap and the scores are the per-frame model's). Returns the scores and each
/// K's fitted mixtures; a K whose fit fails is left out, and once `keep_going` says no, the
/// scores so far are returned.
fn choose_joint_k(
    aligned: &AlignedDemonstrations,
    params: &LearnParams,
    min: usize,
    max: usize,
    keep_going: &dyn Fn() -> bool,
) -> (KChoice, Vec<(usize, Vec<GaussianMixture>)>) {
    let (n_frames, d, kind) = (aligned.object_names.len(), aligned.dims, params.frame_kind);
    let sequences: Vec<Samples> = (0..aligned.positions.len())
        .map(|i| {
            let frames: Vec<Samples> = (0..n_frames).map(|o| frame_samples_of(aligned, kind, o, 0.0, &[i])).collect();
            stacked(&frames, d)
        })
        .collect();
    let n_effective = crate::bic::effective_sample_count(&sequences);
    let n_columns = n_frames * (d + 1);
    let max_k = crate::bic::max_components_by(n_effective * n_columns as f64, |k| {
        crate::tpgmm::n_parameters(k, n_frames, d + 1)
    });
    let unpadded: Vec<Samples> = (0..n_frames).map(|o| frame_samples(aligned, kind, o, 0.0)).collect();
    let n_samples = unpadded[0].n_samples();
    let mut choice = KChoice { n_samples, n_effective, max_k, n_columns, bic: vec![], cross_validated: vec![] };
    let mut fits = Vec::new();
    for k in min..=max.min(n_samples) {
        if !keep_going() {
            break;
        }
        if let Ok(mixtures) = fit_joint(aligned, params, k, keep_going) {
            let (_, ll) = crate::tpgmm::responsibilities(&mixtures, &unpadded);
            if ll.is_finite() {
                let p = crate::tpgmm::n_parameters(k, n_frames, d + 1);
                choice.bic.push((k, crate::bic::bic_of(ll, n_samples as f64, p)));
                fits.push((k, mixtures));
            }
        }
    }
    (choice, fits)
}

/// The frames of a joint TP-GMM: one per object holding its share of the mixture.
fn joint_frames(
    aligned: &AlignedDemonstrations,
    mixtures: Vec<GaussianMixture>,
    choice: Option<KChoice>,
) -> Result<Vec<Frame>, TaskError> {
    aligned
        .object_names
        .iter()
        .zip(mixtures)
        .map(|(name, gmm)| {
            let gmr = Gmr::new(&gmm, &[0]).map_err(|source| TaskError::Gmr { frame: name.clone(), source })?;
            Ok(Frame { object: name.clone(), gmm, gmr, choice: choice.clone() })
        })
        .collect()
}

/// A frame's fit stopped by the `keep_going` hook is the whole learning stopped.
fn stopped(error: TaskError) -> TaskError {
    match error {
        TaskError::Gmm { source: GmmError::Stopped, .. } => TaskError::Stopped,
        other => other,
    }
}

fn path_length(positions: &[f64], dims: usize) -> f64 {
    positions
        .chunks_exact(dims)
        .zip(positions.chunks_exact(dims).skip(1))
        .map(|(a, b)| a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum::<f64>().sqrt())
        .sum()
}

impl TaskModel {
    /// Learns a task model from demonstrations (thesis section 2.1.3).
    pub fn learn(demos: &Demonstrations, params: &ValidLearnParams) -> Result<TaskModel, TaskError> {
        Self::learn_until(demos, params, &|| true)
    }

    /// [`TaskModel::learn`], asking `keep_going` before every EM iteration and every start of
    /// every frame's fits (help-lfd's [`crate::GmmValidParams::fit_from_until`]): once it
    /// answers false, learning ends with [`TaskError::Stopped`]. Asking it changes no result.
    pub fn learn_until(
        demos: &Demonstrations,
        params: &ValidLearnParams,
        keep_going: &dyn Fn() -> bool,
    ) -> Result<TaskModel, TaskError> {
        let params = &params.0;
        if demos.object_names().is_empty() {
            return Err(TaskError::NoObjects);
        }
        let aligned = align(demos, params.alignment)?;
        let mut lengths: Vec<f64> = aligned.positions.iter().map(|p| path_length(p, aligned.dims)).collect();
        lengths.sort_by(f64::total_cmp);
        let motion_scale = lengths[lengths.len() / 2].max(1e-9);
        // Key phases: the start, the end and every landmark, as aligned sample indices.
        let last = aligned.n_points() - 1;
        // A landmark within 2% of the ends or of another key phase (the Bin, approached
        // slowly at the end) would count the same constraint twice.
        let mut key_indices = vec![0, last];
        let min_gap = (0.02 * last as f64).ceil() as usize;
        for j in landmark_indices(&aligned) {
            if key_indices.iter().all(|&k| j.abs_diff(k) > min_gap) {
                key_indices.push(j);
            }
        }
        key_indices.sort_unstable();
        // The spread at a key point every demonstration meets exactly is zero: keep it
        // positive definite with reg_covar, and at least a ten-thousandth of the motion scale.
        let key_reg = params.gmm.reg_covar.max((1e-4 * motion_scale).powi(2));
        let key_points: Vec<Vec<KeyPoint>> = (0..aligned.object_names.len())
            .map(|o| {
                if params.key_points {
                    key_indices.iter().map(|&j| KeyPoint::learn(&aligned, params.frame_kind, o, j, key_reg)).collect()
                } else {
                    Vec::new()
                }
            })
            .collect();
        // Rest padding repeats the end samples: only the aligned samples count as data.
        if let Components::Fixed(k) = params.components {
            let (n_aligned, cols) = (aligned.positions.len() * aligned.n_points(), aligned.dims + 1);
            let p = crate::bic::n_parameters(k, cols);
            if p > n_aligned * cols {
                return Err(TaskError::Setting(format!(
                    "K = {k} needs {p} parameters per frame, more than the {} numbers of the {n_aligned} aligned \
                     samples ({} demonstrations x {} points; rest padding repeats samples and does not count): \
                     use fewer components or more demonstrations",
                    n_aligned * cols,
                    aligned.positions.len(),
                    aligned.n_points()
                )));
            }
        }
        let mut frames = Vec::new();
        if params.model == ModelKind::TpGmm {
            let joint = |source| TaskError::Gmm { frame: "(joint TP-GMM)".into(), source };
            frames = match params.components {
                Components::Fixed(k) => joint_frames(
                    &aligned,
                    fit_joint(&aligned, params, k, keep_going).map_err(joint).map_err(stopped)?,
                    None,
                )?,
                Components::Bic { min, max } => {
                    let (choice, fits) = choose_joint_k(&aligned, params, min, max, keep_going);
                    if !keep_going() {
                        return Err(TaskError::Stopped);
                    }
                    let k = choice.bic_k().ok_or_else(|| joint(GmmError::ZeroComponents))?;
                    let mixtures =
                        fits.into_iter().find(|(j, _)| *j == k).map(|(_, m)| m).expect("a scored K was fitted");
                    joint_frames(&aligned, mixtures, Some(choice))?
                }
                Components::CrossValidated { .. } => unreachable!("refused by LearnParams::check"),
            };
        }
        // The thesis's model: each frame's mixture on its own.
        let per_frame = if params.model == ModelKind::PerFrame { aligned.object_names.len() } else { 0 };
        for (o, name) in aligned.object_names.iter().enumerate().take(per_frame) {
            let samples = frame_samples(&aligned, params.frame_kind, o, params.rest_padding);
            let (lo, hi) = (-params.rest_padding, 1.0 + params.rest_padding);
            let wrap = |source| TaskError::Gmm { frame: name.clone(), source };
            let fit = |samples: &Samples, k: usize| {
                fit_frame(samples, k, &params.gmm, (lo, hi), params.kmeans_starts, params.seed, keep_going)
            };
            let (gmm, choice) = match params.components {
                Components::Fixed(k) => (fit(&samples, k).map_err(wrap).map_err(stopped)?, None),
                Components::Bic { min, max } | Components::CrossValidated { min, max } => {
                    let choice =
                        choose_k(&aligned, params.frame_kind, o, params.rest_padding, min, max, &fit, keep_going);
                    if !keep_going() {
                        return Err(TaskError::Stopped);
                    }
                    let k = match params.components {
                        Components::Bic { .. } => choice.bic_k(),
                        _ => {
                            if aligned.positions.len() < 2 {
                                return Err(TaskError::Setting(
                                    "cross-validated K needs at least 2 demonstrations: give more, or a fixed K".into(),
                                ));
                            }
                            choice.cross_validated_k()
                        }
                    };
                    let k = k.ok_or_else(|| wrap(GmmError::ZeroComponents))?;
                    (fit(&samples, k).map_err(wrap).map_err(stopped)?, Some(choice))
                }
            };
            let gmr = Gmr::new(&gmm, &[0]).map_err(|source| TaskError::Gmr { frame: name.clone(), source })?;
            frames.push(Frame { object: name.clone(), gmm, gmr, choice });
        }
        Ok(TaskModel {
            dims: aligned.dims,
            frames,
            motion_scale,
            n_demonstrations: demos.len(),
            frame_covariance: params.frame_covariance,
            key_points,
            frame_kind: params.frame_kind,
            model: params.model,
            isotropic_prior: params.isotropic_prior,
        })
    }

    /// Which kind of model this is: the thesis's per-frame mixtures or the joint TP-GMM.
    pub fn model_kind(&self) -> ModelKind {
        self.model
    }

    /// Whether the frames turn with their objects.
    pub fn frame_kind(&self) -> FrameKind {
        self.frame_kind
    }

    /// Position dimensions.
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// The object frames.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// How each frame's GMR covariance is combined from its components (the band
    /// [`TaskModel::frame_regression`] returns and the precision each frame gets in the fusion).
    pub fn frame_covariance(&self) -> GmrCovariance {
        self.frame_covariance
    }

    /// The key-point constraints of frame `frame` (empty if there is no such frame or it
    /// was learned without them).
    pub fn key_points(&self, frame: usize) -> &[KeyPoint] {
        self.key_points.get(frame).map_or(&[], |k| k.as_slice())
    }

    /// The size of the model in numbers stored (thesis 2.1.3.2 and 2.1.7 stress that the
    /// model is small): the mixtures' weights, means and full covariances, and the key points
    /// if any. The motion scale and the counts are left out.
    /// The TP-GMM's weights are shared by its frames and counted once.
    pub fn numbers_stored(&self) -> ModelSize {
        let (mixtures, parameters) = match self.model {
            ModelKind::PerFrame => self.frames.iter().fold((0, 0), |(numbers, parameters), f| {
                let (k, d) = (f.gmm.n_components(), f.gmm.n_dims());
                (numbers + k * (1 + d + d * d), parameters + crate::bic::n_parameters(k, d))
            }),
            ModelKind::TpGmm => {
                let (k, d) = (self.frames[0].gmm.n_components(), self.frames[0].gmm.n_dims());
                (k + self.frames.len() * k * (d + d * d), crate::tpgmm::n_parameters(k, self.frames.len(), d))
            }
        };
        let key_points = self.key_points.iter().flatten().map(KeyPoint::numbers_stored).sum();
        ModelSize { mixtures, key_points, parameters }
    }

    /// Object names, in frame order.
    pub fn object_names(&self) -> Vec<String> {
        self.frames.iter().map(|f| f.object.clone()).collect()
    }

    /// Typical demonstrated path length.
    pub fn motion_scale(&self) -> f64 {
        self.motion_scale
    }

    /// The JSON record.
    pub fn to_record(&self) -> TaskModelRecord {
        TaskModelRecord {
            dims: self.dims,
            objects: self.object_names(),
            motion_scale: self.motion_scale,
            n_demonstrations: self.n_demonstrations,
            frames: self.frames.iter().map(|f| f.gmm.to_record()).collect(),
            frame_covariance: self.frame_covariance,
            key_points: self.key_points.clone(),
            frame_kind: self.frame_kind,
            model: self.model,
            isotropic_prior: self.isotropic_prior,
        }
    }

    /// Rebuilds a model from its record, checking it.
    pub fn from_record(record: &TaskModelRecord) -> Result<TaskModel, TaskError> {
        if !(2..=3).contains(&record.dims) {
            return Err(TaskError::Setting(format!("dims is {}: use 2 or 3", record.dims)));
        }
        if record.objects.is_empty() || record.objects.len() != record.frames.len() {
            return Err(TaskError::Setting("the model needs one frame per object and at least one object".into()));
        }
        if !(record.motion_scale.is_finite() && record.motion_scale > 0.0) {
            return Err(TaskError::Setting("motion_scale must be finite and positive".into()));
        }
        let mut frames = Vec::new();
        for (name, rec) in record.objects.iter().zip(&record.frames) {
            let gmm =
                GaussianMixture::from_record(rec).map_err(|source| TaskError::Gmm { frame: name.clone(), source })?;
            if gmm.n_dims() != record.dims + 1 {
                return Err(TaskError::WrongDimension {
                    what: format!("frame {name:?}"),
                    expected: record.dims + 1,
                    got: gmm.n_dims(),
                });
            }
            let gmr = Gmr::new(&gmm, &[0]).map_err(|source| TaskError::Gmr { frame: name.clone(), source })?;
            frames.push(Frame { object: name.clone(), gmm, gmr, choice: None });
        }
        let key_points = if record.key_points.is_empty() {
            vec![Vec::new(); frames.len()]
        } else if record.key_points.len() == frames.len() {
            for (name, points) in record.objects.iter().zip(&record.key_points) {
                for p in points {
                    p.check(record.dims).map_err(|e| TaskError::Setting(format!("object frame {name:?}: {e}")))?;
                }
            }
            record.key_points.clone()
        } else {
            return Err(TaskError::Setting(format!(
                "key_points has {} lists but the model has {} frames: give one per frame or none",
                record.key_points.len(),
                frames.len()
            )));
        };
        if record.model == ModelKind::TpGmm {
            let first = &frames[0].gmm;
            let shared = frames.iter().all(|f| {
                f.gmm.n_components() == first.n_components()
                    && f.gmm.weights().iter().zip(first.weights()).all(|(a, b)| (a - b).abs() <= 1e-9)
            });
            if !shared {
                return Err(TaskError::Setting(
                    "a tp-gmm model needs the same number of components and the same weights in every frame \
                     (one joint mixture): relearn it with `lfd learn --model tp-gmm`"
                        .into(),
                ));
            }
            if key_points.iter().any(|k| !k.is_empty()) {
                return Err(TaskError::Setting("a tp-gmm model has no key points: remove them or relearn".into()));
            }
            if record.isotropic_prior {
                return Err(TaskError::Setting(
                    "a tp-gmm model has no isotropic prior: remove isotropic_prior or relearn".into(),
                ));
            }
        }
        if record.isotropic_prior && record.n_demonstrations == 0 {
            return Err(TaskError::Setting(
                "the isotropic prior weighs the demonstrations: n_demonstrations must be at least 1".into(),
            ));
        }
        Ok(TaskModel {
            dims: record.dims,
            frames,
            motion_scale: record.motion_scale,
            n_demonstrations: record.n_demonstrations,
            frame_covariance: record.frame_covariance,
            key_points,
            frame_kind: record.frame_kind,
            model: record.model,
            isotropic_prior: record.isotropic_prior,
        })
    }

    /// The model as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.to_record()).expect("model serialises")
    }

    /// Reads a model from JSON.
    pub fn from_json(text: &str) -> Result<TaskModel, TaskError> {
        let record: TaskModelRecord = serde_json::from_str(text).map_err(|e| TaskError::Json(e.to_string()))?;
        Self::from_record(&record)
    }

    /// Checks named object positions against the model: every known object once, no unknown
    /// object, the right dimension, finite values.
    pub fn object_positions(&self, named: &[(&str, &[f64])]) -> Result<ObjectPositions, TaskError> {
        let names = self.object_names();
        let mut values = vec![f64::NAN; names.len() * self.dims];
        let mut seen = vec![false; names.len()];
        for (name, pos) in named {
            let idx = names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| TaskError::UnknownObject { name: name.to_string(), known: names.clone() })?;
            if pos.len() != self.dims {
                return Err(TaskError::WrongDimension {
                    what: format!("the position of {name:?}"),
                    expected: self.dims,
                    got: pos.len(),
                });
            }
            if pos.iter().any(|v| !v.is_finite()) {
                return Err(TaskError::NotFinite(format!("the position of {name:?}")));
            }
            if pos.iter().any(|v| v.abs() > COORDINATE_LIMIT) {
                return Err(TaskError::OutOfRange(format!("the position of {name:?}")));
            }
            if seen[idx] {
                return Err(TaskError::Setting(format!("object {name:?} is given twice: give each object once")));
            }
            values[idx * self.dims..(idx + 1) * self.dims].copy_from_slice(pos);
            seen[idx] = true;
        }
        if let Some(missing) = seen.iter().position(|s| !s) {
            return Err(TaskError::MissingObject(names[missing].clone()));
        }
        Ok(ObjectPositions { dims: self.dims, values, angles: vec![0.0; names.len()] })
    }

    /// Builds object positions from a flat buffer in model order (`n_objects x dims`).
    pub fn object_positions_flat(&self, values: &[f64]) -> Result<ObjectPositions, TaskError> {
        let expected = self.frames.len() * self.dims;
        if values.len() != expected {
            return Err(TaskError::WrongDimension { what: "the object buffer".into(), expected, got: values.len() });
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(TaskError::NotFinite("an object position".into()));
        }
        if values.iter().any(|v| v.abs() > COORDINATE_LIMIT) {
            return Err(TaskError::OutOfRange("an object position".into()));
        }
        Ok(ObjectPositions { dims: self.dims, values: values.to_vec(), angles: vec![0.0; self.frames.len()] })
    }

    /// Fused target at normalised time `s` for the given objects: writes `x*` and its
    /// covariance (row-major) into `target` and `covariance`. `outputs` holds one GMR buffer
    /// per frame (from [`TaskModel::new_buffers`]).
    pub fn fused_target(
        &self,
        s: f64,
        objects: &ObjectPositions,
        outputs: &mut [GmrOutput],
        target: &mut [f64],
        covariance: &mut [f64],
    ) -> Result<(), TaskError> {
        let d = self.dims;
        if objects.dims != d || objects.values.len() != self.frames.len() * d {
            return Err(TaskError::WrongDimension {
                what: "the object positions".into(),
                expected: d,
                got: objects.dims,
            });
        }
        if target.len() != d || covariance.len() != d * d || outputs.len() != self.frames.len() {
            return Err(TaskError::WrongDimension { what: "an output buffer".into(), expected: d, got: target.len() });
        }
        if self.model == ModelKind::TpGmm {
            return self.joint_target(s, objects, outputs, target, covariance);
        }
        let mut product = linalg::GaussianProduct::new(d);
        // A frame's prediction in the world: `o + m` and `S` for translation-only frames,
        // `o + R m` and `R S R^T` for oriented ones.
        let mut world_mean = [0.0; 3];
        let mut world_cov = [0.0; 9];
        for (n, (frame, out)) in self.frames.iter().zip(outputs.iter_mut()).enumerate() {
            frame
                .gmr
                .predict_into_with(&[s], self.frame_covariance, out)
                .map_err(|source| TaskError::Gmr { frame: frame.object.clone(), source })?;
            let o = objects.get(n);
            let pose = self.pose(objects, n);
            self.to_world(pose.as_ref(), o, &out.mean, &out.covariance, &mut world_mean, &mut world_cov);
            if self.isotropic_prior {
                isotropic_prior(&mut world_cov[..d * d], d, self.n_demonstrations);
            }
            if !product.add(&world_mean[..d], &world_cov[..d * d]) {
                return Err(TaskError::Gmr { frame: frame.object.clone(), source: GmrError::SingularInputBlock(0) });
            }
            for key in self.key_points(n) {
                let mut local_cov = [0.0; 9];
                key.covariance_at(s, &mut local_cov[..d * d]);
                self.to_world(pose.as_ref(), o, &key.mean, &local_cov[..d * d], &mut world_mean, &mut world_cov);
                if self.isotropic_prior {
                    isotropic_prior(&mut world_cov[..d * d], d, self.n_demonstrations);
                }
                if !product.add(&world_mean[..d], &world_cov[..d * d]) {
                    return Err(TaskError::Setting(format!(
                        "object frame {:?}: a key point covariance is not positive definite: relearn the model",
                        frame.object
                    )));
                }
            }
        }
        if !product.finish(target, covariance) {
            return Err(TaskError::Setting("the fused precision is singular: refit with a larger reg_covar".into()));
        }
        Ok(())
    }

    /// The joint model's target ([`ModelKind::TpGmm`], [`crate::tpgmm`]): every component's
    /// frames mapped into the world by the objects' poses and multiplied, then GMR on `s` of
    /// that global mixture, with the model's [`GmrCovariance`] rule (`outputs[0]` is the buffer).
    fn joint_target(
        &self,
        s: f64,
        objects: &ObjectPositions,
        outputs: &mut [GmrOutput],
        target: &mut [f64],
        covariance: &mut [f64],
    ) -> Result<(), TaskError> {
        let d = self.dims;
        let poses: Vec<FramePose> = (0..self.frames.len())
            .map(|n| self.pose(objects, n).unwrap_or_else(|| FramePose::planar(objects.get(n), 0.0)))
            .collect();
        let mixtures: Vec<&GaussianMixture> = self.frames.iter().map(|f| &f.gmm).collect();
        let global = crate::tpgmm::global_mixture(&mixtures, &poses)
            .map_err(|source| TaskError::Gmm { frame: "(joint product)".into(), source })?;
        let wrap = |source| TaskError::Gmr { frame: "(joint product)".into(), source };
        let gmr = Gmr::new(&global, &[0]).map_err(wrap)?;
        let out = &mut outputs[0];
        gmr.predict_into_with(&[s], self.frame_covariance, out).map_err(wrap)?;
        target[..d].copy_from_slice(&out.mean);
        covariance[..d * d].copy_from_slice(&out.covariance);
        Ok(())
    }

    /// The pose of frame `n` for `objects`: `None` for translation-only frames.
    fn pose(&self, objects: &ObjectPositions, n: usize) -> Option<FramePose> {
        match self.frame_kind {
            FrameKind::Translation => None,
            FrameKind::Oriented => Some(FramePose::planar(objects.get(n), objects.angle(n))),
        }
    }

    /// A frame's local Gaussian in the world: through `pose` if the frame is oriented, else
    /// shifted by the object's position `o` (`o + m`, `S`, as the thesis's model has it).
    fn to_world(
        &self,
        pose: Option<&FramePose>,
        o: &[f64],
        mean: &[f64],
        covariance: &[f64],
        world_mean: &mut [f64],
        world_covariance: &mut [f64],
    ) {
        let d = self.dims;
        match pose {
            Some(pose) => pose.to_world(mean, covariance, world_mean, world_covariance),
            None => {
                for j in 0..d {
                    world_mean[j] = o[j] + mean[j];
                }
                world_covariance[..d * d].copy_from_slice(&covariance[..d * d]);
            }
        }
    }

    /// One GMR output buffer per frame, for [`TaskModel::fused_target`].
    pub fn new_buffers(&self) -> Vec<GmrOutput> {
        self.frames.iter().map(|f| f.gmr.new_output()).collect()
    }

    /// Reproduces the task from `start` with objects fixed where `objects` puts them.
    pub fn reproduce(
        &self,
        params: &ReproduceParams,
        start: &[f64],
        objects: &ObjectPositions,
    ) -> Result<Reproduction, TaskError> {
        self.reproduce_with(params, start, &mut |_| objects.clone())
    }

    /// Reproduces the task from `start`, asking `objects(step)` for the objects' positions at
    /// every step (steps `0..n_steps`, then the settling steps), so an object moved during
    /// the run changes the rest of the path.
    pub fn reproduce_with(
        &self,
        params: &ReproduceParams,
        start: &[f64],
        objects: &mut dyn FnMut(usize) -> ObjectPositions,
    ) -> Result<Reproduction, TaskError> {
        self.reproduce_watching(params, start, &mut |now: &RunState| objects(now.step))
    }

    /// As [`TaskModel::reproduce_with`], but `objects` sees the run's state at each step (the
    /// step, the task phase the model is about to be queried at and the current position), so
    /// an object can be moved at a phase of the task (phase stopping stretches the clock, so
    /// a step number is no measure of how far the task has gone) or once the path has reached
    /// something.
    pub fn reproduce_watching(
        &self,
        params: &ReproduceParams,
        start: &[f64],
        objects: &mut dyn FnMut(&RunState) -> ObjectPositions,
    ) -> Result<Reproduction, TaskError> {
        params.check()?;
        let d = self.dims;
        if start.len() != d {
            return Err(TaskError::WrongDimension { what: "the start position".into(), expected: d, got: start.len() });
        }
        if start.iter().any(|v| !v.is_finite()) {
            return Err(TaskError::NotFinite("the start position".into()));
        }
        if start.iter().any(|v| v.abs() > COORDINATE_LIMIT) {
            return Err(TaskError::OutOfRange("the start position".into()));
        }
        let dt = 1.0 / (params.n_steps - 1) as f64;
        let omega = params.stiffness;
        let (kx, kv) = (omega / 4.0, omega);
        let lim = params.limits;
        let mut buffers = self.new_buffers();
        let mut x = [0.0; 3];
        x[..d].copy_from_slice(start);
        let mut v = [0.0; 3];
        let mut a = [0.0; 3];
        let mut target = vec![0.0; d];
        let mut cov = vec![0.0; d * d];
        let mut previous_target: Option<Vec<f64>> = None;
        let mut rep = Reproduction {
            dims: d,
            objects: self.object_names(),
            times: vec![],
            phases: vec![],
            positions: vec![],
            targets: vec![],
            target_covariances: vec![],
            object_positions: vec![],
            object_angles: vec![],
            frame_kind: self.frame_kind,
            settled: false,
        };
        let max_phase_steps = ((params.n_steps - 1) as f64 * params.max_stretch).ceil() as usize + 1;
        let mut s: f64 = 0.0;
        let mut phase_done_at: Option<usize> = None;
        let mut step = 0;
        loop {
            let settling = phase_done_at.is_some();
            if phase_done_at.is_some_and(|j| step >= j + params.max_settle_steps) {
                break;
            }
            let last_step = phase_done_at.is_some_and(|j| step + 1 == j + params.max_settle_steps);
            let objs = objects(&RunState { step, phase: s, position: &x[..d] });
            if objs.values.len() != self.frames.len() * d {
                return Err(TaskError::WrongDimension {
                    what: "the object positions".into(),
                    expected: self.frames.len() * d,
                    got: objs.values.len(),
                });
            }
            self.fused_target(s, &objs, &mut buffers, &mut target, &mut cov)?;
            // Record the state at this step, then move towards the target.
            rep.times.push(step as f64 * dt);
            rep.phases.push(s);
            rep.positions.push(x[..d].to_vec());
            rep.targets.push(target.clone());
            rep.target_covariances.push(cov.clone());
            rep.object_positions.push(objs.values.clone());
            rep.object_angles.push(objs.angles.clone());
            if settling {
                let dist = (0..d).map(|i| (target[i] - x[i]).powi(2)).sum::<f64>().sqrt();
                let speed = (0..d).map(|i| v[i] * v[i]).sum::<f64>().sqrt();
                if dist < params.settle_tolerance && speed < 10.0 * params.settle_tolerance {
                    rep.settled = true;
                    break;
                }
            }
            if last_step {
                break;
            }
            // Phase stopping: the error to the target in the target's own precision.
            let error: Vec<f64> = (0..d).map(|i| target[i] - x[i]).collect();
            let rate = if settling || params.phase_stopping == 0.0 {
                1.0
            } else {
                let m = mahalanobis(&cov, &error, d);
                (1.0 / (1.0 + params.phase_stopping * m)).max(1.0 / params.max_stretch)
            };
            if !settling {
                if s >= 1.0 - 1e-9 || step + 1 >= max_phase_steps {
                    phase_done_at = Some(step + 1);
                    s = 1.0;
                } else {
                    s = (s + rate * dt).min(1.0);
                }
            }
            step += 1;
            let mut target_velocity = [0.0; 3];
            if let (Some(prev), false) = (&previous_target, settling) {
                for i in 0..d {
                    target_velocity[i] = (target[i] - prev[i]) / dt;
                }
            }
            clamp_norm(&mut target_velocity[..d], lim.max_speed);
            previous_target = Some(target.clone());
            // Cascade: the position error sets a velocity command (with the target's own
            // velocity fed forward), clamped to the speed limit; the velocity error sets an
            // acceleration command, clamped; the jerk is what changes the acceleration
            // towards it, clamped. Saturating the outer loops first keeps the tracker from
            // overshooting when a limit is hit (a PD on position with a saturated
            // acceleration winds up and oscillates).
            let mut velocity_command = [0.0; 3];
            for i in 0..d {
                velocity_command[i] = target_velocity[i] + kx * (target[i] - x[i]);
            }
            clamp_norm(&mut velocity_command[..d], lim.max_speed);
            let mut acceleration_command = [0.0; 3];
            for i in 0..d {
                acceleration_command[i] = kv * (velocity_command[i] - v[i]);
            }
            clamp_norm(&mut acceleration_command[..d], lim.max_acceleration);
            let mut jerk = [0.0; 3];
            for i in 0..d {
                jerk[i] = (acceleration_command[i] - a[i]) / dt;
            }
            clamp_norm(&mut jerk[..d], lim.max_jerk);
            for i in 0..d {
                a[i] += jerk[i] * dt;
            }
            clamp_norm(&mut a[..d], lim.max_acceleration);
            for i in 0..d {
                v[i] += a[i] * dt;
            }
            clamp_norm(&mut v[..d], lim.max_speed);
            for i in 0..d {
                x[i] += v[i] * dt;
            }
        }
        Ok(rep)
    }

    /// The regression of frame `frame` at `n` evenly spaced times in `[0, 1]`: per time the
    /// mean constraint `c_n(s)` and its covariance (row-major), for plots.
    pub fn frame_regression(&self, frame: usize, n: usize) -> Result<Vec<RegressionPoint>, TaskError> {
        let f = self
            .frames
            .get(frame)
            .ok_or_else(|| TaskError::Setting(format!("no frame {frame}: the model has {}", self.frames.len())))?;
        let mut out = f.gmr.new_output();
        let n = n.max(2);
        (0..n)
            .map(|j| {
                let s = j as f64 / (n - 1) as f64;
                f.gmr
                    .predict_into_with(&[s], self.frame_covariance, &mut out)
                    .map_err(|source| TaskError::Gmr { frame: f.object.clone(), source })?;
                Ok((s, out.mean.clone(), out.covariance.clone()))
            })
            .collect()
    }
}

/// [`LearnParams::isotropic_prior`] on a covariance `S` (row-major `d x d`, in place): the
/// posterior mean `((D - 1) S + (tr S / d) I) / D` of `D` demonstrations' covariance under an
/// inverse-Wishart prior of `d + 2` degrees of freedom whose mean is `(tr S / d) I` (the
/// posterior of `IW(Psi, nu)` after a scatter `(D - 1) S` is `IW(Psi + (D - 1) S, nu + D - 1)`,
/// whose mean divides by `nu + D - 1 - d - 1 = D`). The trace is unchanged; a positive definite
/// `S` stays so. Rotation-invariant, so world or object coordinates give the same.
fn isotropic_prior(covariance: &mut [f64], d: usize, n_demonstrations: usize) {
    let n = n_demonstrations.max(1) as f64;
    let mean_variance = (0..d).map(|i| covariance[i * d + i]).sum::<f64>() / d as f64;
    for v in covariance[..d * d].iter_mut() {
        *v *= (n - 1.0) / n;
    }
    for i in 0..d {
        covariance[i * d + i] += mean_variance / n;
    }
}

/// `e^T S^-1 e` for a symmetric positive definite `S` (row-major, `d <= 3`); infinite if
/// `S` is not positive definite.
fn mahalanobis(cov: &[f64], e: &[f64], d: usize) -> f64 {
    linalg::squared_mahalanobis(&cov[..d * d], e, d, &mut [0.0; 9], &mut [0.0; 3])
}

/// Scales `v` down to norm `max` if it is longer, without overflow: where the sum of squares
/// overflows (components beyond about 1e154), the norm is taken as `m |v / m|` with `m` the
/// largest magnitude, instead of infinity (which would scale the vector to 0); in the
/// ordinary range it is the plain `sqrt(sum x^2)`, bit for bit.
fn clamp_norm(v: &mut [f64], max: f64) {
    let mut norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm.is_infinite() {
        let m = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        if !m.is_finite() {
            return;
        }
        norm = m * v.iter().map(|x| (x / m) * (x / m)).sum::<f64>().sqrt();
    }
    if norm > max {
        let scale = max / norm;
        v.iter_mut().for_each(|x| *x *= scale);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::Demonstration;

    /// Straight-line demonstrations from a start to an object "goal", with a start object.
    fn line_demos() -> Demonstrations {
        let mut demos = Vec::new();
        for (i, (sx, sy, gx, gy)) in
            [(0.0, 0.0, 50.0, 10.0), (5.0, 8.0, 58.0, 20.0), (-4.0, -5.0, 45.0, 15.0), (3.0, 3.0, 52.0, 4.0)]
                .iter()
                .enumerate()
        {
            let n = 60;
            let mut times = vec![];
            let mut pos = vec![];
            let mut obj = vec![];
            for j in 0..n {
                let s = j as f64 / (n - 1) as f64;
                // A person holds still briefly at the start and at the end.
                let u = ((s - 0.15) / 0.7).clamp(0.0, 1.0);
                let e = 10.0 * u.powi(3) - 15.0 * u.powi(4) + 6.0 * u.powi(5);
                times.push(s);
                pos.extend([sx + e * (gx - sx) + 0.05 * (j as f64).sin(), sy + e * (gy - sy)]);
                obj.extend([*sx, *sy, *gx, *gy]);
            }
            demos.push(Demonstration { id: i.to_string(), times, positions: pos, objects: obj });
        }
        Demonstrations::new(2, vec!["start".into(), "goal".into()], demos).unwrap()
    }

    /// Clean demonstrations of the mouse task as a user draws them: from a start to the
    /// File and on to the Bin, each stroke a smoothstep, no dwell anywhere.
    fn straight_stroke_demos() -> Demonstrations {
        let layouts = [
            ([10.0, 10.0], [40.0, 60.0], [80.0, 20.0]),
            ([20.0, 80.0], [50.0, 30.0], [85.0, 70.0]),
            ([80.0, 80.0], [30.0, 40.0], [15.0, 85.0]),
            ([60.0, 10.0], [70.0, 70.0], [20.0, 30.0]),
        ];
        let smooth = |u: f64| u * u * (3.0 - 2.0 * u);
        let demos = layouts
            .iter()
            .enumerate()
            .map(|(i, (start, file, bin))| {
                let n = 101;
                let (mut times, mut positions, mut objects) = (vec![], vec![], vec![]);
                for j in 0..n {
                    let t = j as f64 / (n - 1) as f64;
                    let (from, to, u): (&[f64; 2], &[f64; 2], f64) =
                        if t <= 0.5 { (start, file, smooth(2.0 * t)) } else { (file, bin, smooth(2.0 * t - 1.0)) };
                    times.push(t);
                    positions.extend((0..2).map(|c| from[c] + u * (to[c] - from[c])));
                    objects.extend([file[0], file[1], bin[0], bin[1]]);
                }
                Demonstration { id: i.to_string(), times, positions, objects }
            })
            .collect();
        Demonstrations::new(2, vec!["file".into(), "bin".into()], demos).unwrap()
    }

    /// Learns from `demos` and reproduces for the File at (30, 70), the Bin at (70, 30) and a
    /// start at (20, 20): the closest approach to the File and the final distance to the Bin.
    fn file_and_bin_misses(demos: &Demonstrations, params: &ValidLearnParams) -> (f64, f64) {
        let (file, bin, start) = ([30.0, 70.0], [70.0, 30.0], [20.0, 20.0]);
        let m = TaskModel::learn(demos, params).unwrap();
        let objs = m.object_positions(&[("file", &file), ("bin", &bin)]).unwrap();
        let rep = m.reproduce(&ReproduceParams::for_model(&m), &start, &objs).unwrap();
        let to_file =
            rep.positions.iter().map(|x| (x[0] - file[0]).hypot(x[1] - file[1])).fold(f64::INFINITY, f64::min);
        let end = rep.positions.last().unwrap();
        (to_file, (end[0] - bin[0]).hypot(end[1] - bin[1]))
    }

    #[test]
    fn straight_strokes_pass_the_file_and_end_on_the_bin() {
        // Every demonstration passes exactly over the File and ends exactly on the Bin, so
        // for new object positions the reproduction must do the same (within 2 units, the
        // task's success radius), whatever K and alignment: the GMR alone ended 8.8 units
        // from the Bin with K = 3, and K chosen by BIC missed the File by 7.4.
        let demos = straight_stroke_demos();
        let bic = Components::Bic { min: 1, max: 10 };
        for alignment in [Alignment::Landmarks { n_points: 100 }, Alignment::Resample { n_points: 100 }] {
            for components in [Components::Fixed(3), Components::Fixed(5), Components::Fixed(8), bic] {
                let p =
                    LearnParams { alignment, components, key_points: true, ..LearnParams::default() }.check().unwrap();
                let (to_file, to_bin) = file_and_bin_misses(&demos, &p);
                assert!(to_file < 2.0 && to_bin < 2.0, "{alignment:?} {components:?}: File {to_file}, Bin {to_bin}");
            }
        }
    }

    #[test]
    fn key_points_are_learned_at_the_ends_and_landmarks_and_survive_json() {
        // Straight strokes have key points at the start, the File and the end; the end key
        // point of the Bin frame is exact (zero spread) and its covariance grows away from it.
        let p = LearnParams { key_points: true, ..LearnParams::default() }.check().unwrap();
        let m = TaskModel::learn(&straight_stroke_demos(), &p).unwrap();
        let bin = m.key_points(1);
        let phases: Vec<f64> = bin.iter().map(|k| k.phase).collect();
        assert_eq!(phases.len(), 3, "{phases:?}");
        assert!(phases[0] == 0.0 && (phases[1] - 0.5).abs() < 0.02 && phases[2] == 1.0, "{phases:?}");
        let end = &bin[2];
        assert!(end.mean.iter().all(|v| v.abs() < 1e-9));
        assert!(end.covariances.last().unwrap()[0] < 1e-3 && end.covariances[50][0] > 100.0);
        let back = TaskModel::from_json(&m.to_json()).unwrap();
        for (a, b) in back.key_points(1).iter().zip(bin) {
            assert_eq!(a.phase, b.phase);
            for (ca, cb) in a.covariances.iter().flatten().zip(b.covariances.iter().flatten()) {
                assert!((ca - cb).abs() <= 1e-9 * cb.abs().max(1.0));
            }
        }
        // Off by default (the thesis's model): no key points, and the size counts the
        // mixtures alone, 2 frames x 3 components x (1 + 3 + 9) numbers.
        let off = TaskModel::learn(&straight_stroke_demos(), &LearnParams::default().check().unwrap()).unwrap();
        assert!(off.key_points(0).is_empty() && off.key_points(1).is_empty());
        assert_eq!(off.numbers_stored(), ModelSize { mixtures: 78, key_points: 0, parameters: 58 });
        // With them: 3 key points per frame, each 1 + 2 + 100 x 4 numbers.
        assert_eq!(m.numbers_stored(), ModelSize { mixtures: 78, key_points: 2 * 3 * 403, parameters: 58 });
        assert_eq!(m.numbers_stored().total(), 78 + 2418);
    }

    #[test]
    fn the_thesis_model_alone_meets_the_file_but_ends_short_of_the_bin_on_clean_strokes() {
        // Without key points (the default), the product of the frames' GMRs takes clean,
        // dwell-free strokes over the File (within the 2-unit success radius) but, with K = 3,
        // ends 2 to 10 units short of the Bin: the limitation LearnParams::key_points documents
        // (the test above shows the key points close it). How often this costs the mouse
        // task with the simulated person is what mouse-task's key-point arms measure.
        let (to_file, to_bin) = file_and_bin_misses(&straight_stroke_demos(), &LearnParams::default().check().unwrap());
        assert!(to_file < 2.0 && (2.0..10.0).contains(&to_bin), "File {to_file}, Bin {to_bin}");
    }

    fn model() -> TaskModel {
        let p = LearnParams::default().check().unwrap();
        TaskModel::learn(&line_demos(), &p).unwrap()
    }

    #[test]
    fn reaches_a_new_goal() {
        // A model of reaching must end at a goal placed where no demonstration put it.
        let m = model();
        let objs = m.object_positions(&[("start", &[10.0, 10.0]), ("goal", &[60.0, 0.0])]).unwrap();
        let rep = m.reproduce(&ReproduceParams::for_model(&m), &[10.0, 10.0], &objs).unwrap();
        let end = rep.positions.last().unwrap();
        assert!(((end[0] - 60.0).powi(2) + end[1].powi(2)).sqrt() < 1.0, "{end:?}");
        assert!(rep.settled);
    }

    #[test]
    fn unknown_missing_and_wrong_dimension_objects_are_errors() {
        // Reproduction needs exactly the model's objects in its dimension.
        let m = model();
        assert!(matches!(m.object_positions(&[("cup", &[0.0, 0.0])]), Err(TaskError::UnknownObject { .. })));
        assert!(matches!(m.object_positions(&[("start", &[0.0, 0.0])]), Err(TaskError::MissingObject(_))));
        assert!(matches!(m.object_positions(&[("start", &[0.0, 0.0, 1.0])]), Err(TaskError::WrongDimension { .. })));
        let objs = m.object_positions(&[("start", &[0.0, 0.0]), ("goal", &[1.0, 1.0])]).unwrap();
        assert!(matches!(
            m.reproduce(&ReproduceParams::for_model(&m), &[0.0], &objs),
            Err(TaskError::WrongDimension { .. })
        ));
    }

    #[test]
    fn motion_respects_the_limits() {
        // Speed and acceleration along the path never exceed the configured bounds.
        let m = model();
        let p = ReproduceParams::for_model(&m);
        let objs = m.object_positions(&[("start", &[0.0, 0.0]), ("goal", &[90.0, 90.0])]).unwrap();
        let rep = m.reproduce(&p, &[-30.0, 50.0], &objs).unwrap();
        let dt = 1.0 / (p.n_steps - 1) as f64;
        let speeds: Vec<[f64; 2]> =
            rep.positions.windows(2).map(|w| [(w[1][0] - w[0][0]) / dt, (w[1][1] - w[0][1]) / dt]).collect();
        for s in &speeds {
            assert!(s[0].hypot(s[1]) <= p.limits.max_speed * (1.0 + 1e-9));
        }
        for w in speeds.windows(2) {
            let acc = ((w[1][0] - w[0][0]) / dt).hypot((w[1][1] - w[0][1]) / dt);
            assert!(acc <= p.limits.max_acceleration * (1.0 + 1e-6), "{acc}");
        }
    }

    #[test]
    fn phase_stopping_waits_for_the_tracker_and_stays_in_range() {
        // The phase never decreases, stays in [0, 1] and ends at 1; a slow tracker (low
        // speed limit) makes phase stopping stretch the run, and it still reaches the goal.
        let m = model();
        let mut p = ReproduceParams::for_model(&m);
        p.limits.max_speed = 0.5 * m.motion_scale();
        let objs = m.object_positions(&[("start", &[0.0, 0.0]), ("goal", &[60.0, 0.0])]).unwrap();
        let rep = m.reproduce(&p, &[0.0, 0.0], &objs).unwrap();
        assert!(rep.phases.windows(2).all(|w| w[1] >= w[0]));
        assert!(rep.phases.iter().all(|s| (0.0..=1.0).contains(s)));
        assert_eq!(*rep.phases.last().unwrap(), 1.0);
        let clock = m.reproduce(&ReproduceParams { phase_stopping: 0.0, ..p }, &[0.0, 0.0], &objs).unwrap();
        let first_full = |r: &Reproduction| r.phases.iter().position(|s| *s >= 1.0).unwrap();
        assert!(first_full(&rep) > first_full(&clock), "{} {}", first_full(&rep), first_full(&clock));
        assert!(rep.positions.len() <= (p.max_stretch * p.n_steps as f64) as usize + p.max_settle_steps + 1);
        let end = rep.positions.last().unwrap();
        assert!(end[0].hypot(end[1]) > 55.0, "{end:?}");
    }

    #[test]
    fn bad_phase_stopping_settings_are_refused() {
        // Negative or NaN gains and a stretch below 1 are errors, not silent NaN paths.
        let m = model();
        let objs = m.object_positions(&[("start", &[0.0, 0.0]), ("goal", &[60.0, 0.0])]).unwrap();
        let base = ReproduceParams::for_model(&m);
        for p in [
            ReproduceParams { phase_stopping: -1.0, ..base },
            ReproduceParams { phase_stopping: f64::NAN, ..base },
            ReproduceParams { max_stretch: 0.5, ..base },
        ] {
            assert!(matches!(m.reproduce(&p, &[0.0, 0.0], &objs), Err(TaskError::Setting(_))));
        }
    }

    #[test]
    fn moving_the_goal_midway_changes_the_rest_of_the_path() {
        // Objects are read at every step: a goal moved at step 100 must be where the path ends.
        let m = model();
        let p = ReproduceParams::for_model(&m);
        let a = m.object_positions(&[("start", &[0.0, 0.0]), ("goal", &[50.0, 0.0])]).unwrap();
        let b = m.object_positions(&[("start", &[0.0, 0.0]), ("goal", &[50.0, 40.0])]).unwrap();
        let rep =
            m.reproduce_with(&p, &[0.0, 0.0], &mut |step| if step < 100 { a.clone() } else { b.clone() }).unwrap();
        let end = rep.positions.last().unwrap();
        assert!((end[1] - 40.0).abs() < 1.0, "{end:?}");
    }

    #[test]
    fn fused_product_of_identical_frames_halves_the_covariance() {
        // Two frames with identical predictions: the product has half the covariance and
        // the same mean.
        let demos = line_demos();
        let mut twin = Vec::new();
        for d in demos.demos() {
            let mut objs = Vec::new();
            for j in 0..d.times.len() {
                objs.extend_from_slice(&d.objects[j * 4 + 2..j * 4 + 4]);
                objs.extend_from_slice(&d.objects[j * 4 + 2..j * 4 + 4]);
            }
            twin.push(Demonstration { objects: objs, ..d.clone() });
        }
        let twin = Demonstrations::new(2, vec!["a".into(), "b".into()], twin).unwrap();
        let single_demos: Vec<Demonstration> = demos
            .demos()
            .iter()
            .map(|d| Demonstration {
                objects: d.objects.chunks(4).flat_map(|c| c[2..4].to_vec()).collect(),
                ..d.clone()
            })
            .collect();
        let single = Demonstrations::new(2, vec!["a".into()], single_demos).unwrap();
        let p = LearnParams { components: Components::Fixed(3), ..LearnParams::default() }.check().unwrap();
        let m2 = TaskModel::learn(&twin, &p).unwrap();
        let m1 = TaskModel::learn(&single, &p).unwrap();
        let o2 = m2.object_positions(&[("a", &[5.0, 5.0]), ("b", &[5.0, 5.0])]).unwrap();
        let o1 = m1.object_positions(&[("a", &[5.0, 5.0])]).unwrap();
        let (mut t1, mut c1, mut t2, mut c2) = (vec![0.0; 2], vec![0.0; 4], vec![0.0; 2], vec![0.0; 4]);
        m1.fused_target(0.4, &o1, &mut m1.new_buffers(), &mut t1, &mut c1).unwrap();
        m2.fused_target(0.4, &o2, &mut m2.new_buffers(), &mut t2, &mut c2).unwrap();
        for i in 0..2 {
            assert!((t1[i] - t2[i]).abs() < 1e-6);
        }
        for i in 0..4 {
            assert!((c2[i] - 0.5 * c1[i]).abs() < 1e-6 * c1[0].abs().max(1.0));
        }
    }

    #[test]
    fn json_round_trip_reproduces_the_same_path() {
        // A model written to JSON and read back reproduces the same trajectory.
        let m = model();
        let back = TaskModel::from_json(&m.to_json()).unwrap();
        let objs = m.object_positions(&[("start", &[0.0, 0.0]), ("goal", &[30.0, 30.0])]).unwrap();
        let p = ReproduceParams::for_model(&m);
        let a = m.reproduce(&p, &[0.0, 0.0], &objs).unwrap();
        let b = back.reproduce(&p, &[0.0, 0.0], &objs).unwrap();
        for (x, y) in a.positions.iter().zip(&b.positions) {
            assert!((x[0] - y[0]).abs() < 1e-6 && (x[1] - y[1]).abs() < 1e-6);
        }
        assert!(TaskModel::from_json("{").is_err());
    }

    #[test]
    fn invalid_learn_settings() {
        // An empty BIC range or zero components is refused before learning.
        let bad = LearnParams { components: Components::Bic { min: 4, max: 2 }, ..LearnParams::default() };
        assert!(bad.check().is_err());
        let bad = LearnParams { components: Components::Fixed(0), ..LearnParams::default() };
        assert!(bad.check().is_err());
    }

    #[test]
    fn a_task_models_frames_refuse_restricted_covariances_and_learning_stops_when_asked() {
        let mut p = LearnParams::default();
        p.gmm.covariance_type = crate::gmm::CovarianceType::Diag;
        let err = p.check().unwrap_err().to_string();
        assert!(err.contains("full covariances") && err.contains("diag"), "{err}");
        // A hook that says no at once: no model, TaskError::Stopped. One that always says yes
        // gives the same model as learn.
        let params = LearnParams::default().check().unwrap();
        assert_eq!(TaskModel::learn_until(&line_demos(), &params, &|| false), Err(TaskError::Stopped));
        let asked = std::cell::Cell::new(0usize);
        let yes = || {
            asked.set(asked.get() + 1);
            true
        };
        let a = TaskModel::learn_until(&line_demos(), &params, &yes).unwrap();
        assert_eq!(a, TaskModel::learn(&line_demos(), &params).unwrap());
        assert!(asked.get() > 1);
        for model in [ModelKind::TpGmm, ModelKind::PerFrame] {
            let p = LearnParams { model, ..LearnParams::default() }.check().unwrap();
            assert_eq!(TaskModel::learn_until(&line_demos(), &p, &|| false), Err(TaskError::Stopped), "{model:?}");
        }
        let bic = LearnParams { components: Components::Bic { min: 1, max: 3 }, ..LearnParams::default() };
        assert_eq!(TaskModel::learn_until(&line_demos(), &bic.check().unwrap(), &|| false), Err(TaskError::Stopped));
    }

    #[test]
    fn demonstrations_without_objects_are_refused() {
        // Without objects there is no frame to learn constraints in.
        let d = Demonstrations::new(
            2,
            vec![],
            vec![Demonstration { id: "a".into(), times: vec![0.0, 1.0], positions: vec![0.0; 4], objects: vec![] }],
        )
        .unwrap();
        assert_eq!(TaskModel::learn(&d, &LearnParams::default().check().unwrap()), Err(TaskError::NoObjects));
    }

    /// Dock demonstrations (the start unturned, the dock's heading within 10 degrees of 0).
    fn dock_demos() -> Demonstrations {
        use rand::SeedableRng as _;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        crate::tasks::dock::demonstrations(6, 10f64.to_radians(), &crate::tasks::HumanMotion::default(), &mut rng).0
    }

    /// `demos` with the whole scene turned by `angle` about the origin: every position and
    /// object position rotated, every object's angle increased by `angle`.
    fn turned_scene(demos: &Demonstrations, angle: f64) -> Demonstrations {
        let pose = FramePose::planar(&[0.0, 0.0], angle);
        let turn = |flat: &[f64]| -> Vec<f64> {
            flat.chunks(2)
                .flat_map(|p| {
                    let (mut q, mut unused) = ([0.0; 2], [0.0; 4]);
                    pose.to_world(p, &[1.0, 0.0, 0.0, 1.0], &mut q, &mut unused);
                    q
                })
                .collect()
        };
        let turned: Vec<Demonstration> = demos
            .demos()
            .iter()
            .map(|d| Demonstration { positions: turn(&d.positions), objects: turn(&d.objects), ..d.clone() })
            .collect();
        let angles = (0..demos.len()).map(|i| demos.angles(i).iter().map(|a| a + angle).collect()).collect();
        Demonstrations::new(2, demos.object_names().to_vec(), turned).unwrap().with_angles(angles).unwrap()
    }

    #[test]
    fn oriented_frames_are_equivariant_under_turning_the_whole_scene() {
        // Learned from demonstrations turned by 70 degrees and reproduced for objects turned by
        // 70 degrees from a turned start, an oriented model follows the unturned model's path
        // turned by 70 degrees, to 1e-6 units on a 100-unit screen (the demonstrations differ
        // only by rounding; the fusion, phase stopping and motion limits are rotation
        // invariant). Its local constraints do not change when the scene turns, so the model
        // learned from the unturned demonstrations does the same for the turned objects; the
        // translation-only model learned from them does not follow the turn, by several units.
        let theta = 70f64.to_radians();
        let demos = dock_demos();
        let turned = turned_scene(&demos, theta);
        let oriented =
            LearnParams { components: Components::Fixed(5), frame_kind: FrameKind::Oriented, ..LearnParams::default() };
        let (start, dock, heading) = ([15.0, 80.0], [55.0, 45.0], 0.3);
        let pose = FramePose::planar(&[0.0, 0.0], theta);
        let rotate = |p: &[f64]| {
            let (mut q, mut unused) = ([0.0; 2], [0.0; 4]);
            pose.to_world(p, &[1.0, 0.0, 0.0, 1.0], &mut q, &mut unused);
            q
        };
        let run = |learn: &LearnParams, demos: &Demonstrations, start: [f64; 2], dock: [f64; 2], angles: [f64; 2]| {
            let m = TaskModel::learn(demos, &learn.check().unwrap()).unwrap();
            let objs = m.object_positions(&[("start", &start), ("dock", &dock)]).unwrap().with_angles(&angles).unwrap();
            m.reproduce(&ReproduceParams::for_model(&m), &start, &objs).unwrap()
        };
        let furthest_from_turned = |a: &Reproduction, b: &Reproduction| {
            a.positions
                .iter()
                .zip(&b.positions)
                .map(|(p, q)| {
                    let r = rotate(p);
                    (r[0] - q[0]).hypot(r[1] - q[1])
                })
                .fold(0.0, f64::max)
        };
        let (turned_start, turned_dock, turned_angles) = (rotate(&start), rotate(&dock), [theta, heading + theta]);
        let a = run(&oriented, &demos, start, dock, [0.0, heading]);
        let b = run(&oriented, &turned, turned_start, turned_dock, turned_angles);
        assert_eq!(a.positions.len(), b.positions.len());
        let worst = furthest_from_turned(&a, &b);
        assert!(worst < 1e-6, "oriented frames: the turned reproduction strays {worst} from the turned path");
        let c = run(&oriented, &demos, turned_start, turned_dock, turned_angles);
        assert!(furthest_from_turned(&a, &c) < 1e-6);
        let translation = LearnParams { frame_kind: FrameKind::Translation, ..oriented };
        let a = run(&translation, &demos, start, dock, [0.0, heading]);
        let c = run(&translation, &demos, turned_start, turned_dock, turned_angles);
        let far = furthest_from_turned(&a, &c);
        assert!(far > 3.0, "translation-only frames do not turn with the objects: {far}");
    }

    #[test]
    fn at_angle_zero_oriented_frames_give_the_translation_only_model_exactly() {
        // Demonstrations without orientations (every angle 0) learn the same mixtures, bit for
        // bit, in both kinds of frames, and reproduce the same path, bit for bit.
        let p = LearnParams::default();
        let oriented = LearnParams { frame_kind: FrameKind::Oriented, ..p.clone() }.check().unwrap();
        let t = TaskModel::learn(&line_demos(), &p.check().unwrap()).unwrap();
        let o = TaskModel::learn(&line_demos(), &oriented).unwrap();
        assert_eq!(t.to_record().frames, o.to_record().frames);
        let objs = t.object_positions(&[("start", &[3.0, -2.0]), ("goal", &[40.0, 25.0])]).unwrap();
        let a = t.reproduce(&ReproduceParams::for_model(&t), &[3.0, -2.0], &objs).unwrap();
        let b = o.reproduce(&ReproduceParams::for_model(&o), &[3.0, -2.0], &objs).unwrap();
        assert_eq!(a.positions, b.positions);
        assert_eq!(a.target_covariances, b.target_covariances);
        // A translation-only model ignores the objects' angles.
        let turned = objs.clone().with_angles(&[1.0, -2.0]).unwrap();
        let c = t.reproduce(&ReproduceParams::for_model(&t), &[3.0, -2.0], &turned).unwrap();
        assert_eq!(a.positions, c.positions);
        // An oriented model does not: turning the goal turns the approach.
        let d = o.reproduce(&ReproduceParams::for_model(&o), &[3.0, -2.0], &turned).unwrap();
        assert_ne!(a.positions, d.positions);
    }

    #[test]
    fn the_frame_kind_survives_json_and_older_files_read_as_translation_only() {
        // An oriented model written and read back is oriented; a model file from before the
        // field existed (no "frame_kind") is the thesis's translation-only model.
        let p = LearnParams { frame_kind: FrameKind::Oriented, ..LearnParams::default() }.check().unwrap();
        let m = TaskModel::learn(&dock_demos(), &p).unwrap();
        let json = m.to_json();
        assert!(json.contains("\"frame_kind\": \"Oriented\""), "{json}");
        assert_eq!(TaskModel::from_json(&json).unwrap().frame_kind(), FrameKind::Oriented);
        let mut value: serde_json::Value = serde_json::from_str(&model().to_json()).unwrap();
        value.as_object_mut().unwrap().remove("frame_kind");
        assert_eq!(TaskModel::from_json(&value.to_string()).unwrap().frame_kind(), FrameKind::Translation);
        // Oriented reproductions write the objects' angles to CSV.
        let objs = m.object_positions(&[("start", &[10.0, 10.0]), ("dock", &[50.0, 50.0])]).unwrap();
        let rep = m.reproduce(&ReproduceParams::for_model(&m), &[10.0, 10.0], &objs.with_angles(&[0.0, 0.5]).unwrap());
        let csv = rep.unwrap().to_csv_string();
        assert!(csv.lines().next().unwrap().ends_with("start_x,start_y,start_angle,dock_x,dock_y,dock_angle,settled"));
        assert!(csv.lines().nth(1).unwrap().ends_with(",50,50,0.5,1"), "{}", csv.lines().nth(1).unwrap());
    }

    /// `n` mouse-task demonstrations and `n_tests` new configurations, seeded as `mouse-task` seeds them.
    fn mouse_task(n: usize, seed: u64, n_tests: usize) -> (Demonstrations, Vec<crate::tasks::mouse::Config>) {
        use rand::SeedableRng as _;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed.wrapping_add(n as u64 * 1000));
        let (demos, _) = crate::tasks::mouse::demonstrations(n, &crate::tasks::HumanMotion::default(), &mut rng);
        let tests = (0..n_tests).map(|_| crate::tasks::mouse::random_config(&mut rng)).collect();
        (demos, tests)
    }

    fn mouse_success_rate(model: &TaskModel, tests: &[crate::tasks::mouse::Config]) -> f64 {
        let rp = ReproduceParams::for_model(model);
        let ok = tests
            .iter()
            .filter(|c| {
                let objs = model.object_positions(&[("file", &c.file), ("bin", &c.bin)]).unwrap();
                crate::tasks::mouse::evaluate(&model.reproduce(&rp, &c.start, &objs).unwrap()).success
            })
            .count();
        ok as f64 / tests.len() as f64
    }

    #[test]
    fn bic_scores_its_whole_range_and_the_cap_counts_the_columns_it_estimated() {
        // Three mouse-task demonstrations, K by BIC over 1..=8: BIC scores every K of the range
        // (the search is what it says, not 1..=cap), on the 300 aligned samples (not the 360 with
        // rest padding); N_eff is the effective count of the same (s, c) columns the cap counts,
        // and the cap is the largest K with no more parameters than N_eff x 3 numbers.
        let (demos, _) = mouse_task(3, 0, 0);
        let p = LearnParams { components: Components::Bic { min: 1, max: 8 }, ..LearnParams::default() };
        let model = TaskModel::learn(&demos, &p.check().unwrap()).unwrap();
        let aligned = align(&demos, p.alignment).unwrap();
        for (o, frame) in model.frames().iter().enumerate() {
            let c = frame.choice.as_ref().unwrap();
            assert_eq!(c.bic.iter().map(|b| b.0).collect::<Vec<_>>(), (1..=8).collect::<Vec<_>>(), "{c:?}");
            assert_eq!((c.n_samples, c.n_columns), (300, 3));
            let sequences: Vec<Samples> =
                (0..3).map(|i| frame_samples_of(&aligned, FrameKind::Translation, o, 0.0, &[i])).collect();
            assert_eq!(c.n_effective, crate::bic::effective_sample_count(&sequences));
            let numbers = 3.0 * c.n_effective;
            assert!(crate::bic::n_parameters(c.max_k, 3) as f64 <= numbers, "{c:?}");
            assert!(crate::bic::n_parameters(c.max_k + 1, 3) as f64 > numbers, "{c:?}");
            assert_eq!(Some(frame.gmm.n_components()), c.bic_k());
            assert!(c.bic_k().unwrap() <= c.max_k);
            assert_eq!(c.cap_decided(), c.bic_k_uncapped() > c.bic_k());
        }
    }

    #[test]
    fn bic_under_its_cap_chooses_a_k_that_reproduces_the_mouse_task() {
        // With 3 and 4 demonstrations, the K BIC chooses under the cap reproduces new layouts:
        // at least 90% of 20 reach the File and then the Bin. (BIC on N_eff picked K = 2 for the
        // Bin frame on these seeds, and leave-one-out K = 1: both reproduced nothing.)
        for (n, seed) in [(3, 0), (3, 1), (4, 0), (4, 1)] {
            let (demos, tests) = mouse_task(n, seed, 20);
            let p = LearnParams { components: Components::Bic { min: 1, max: 8 }, ..LearnParams::default() };
            let model = TaskModel::learn(&demos, &p.check().unwrap()).unwrap();
            let ks: Vec<usize> = model.frames().iter().map(|f| f.gmm.n_components()).collect();
            let rate = mouse_success_rate(&model, &tests);
            assert!(rate >= 0.9, "{n} demonstrations, seed {seed}: K {ks:?} succeeds on {rate}");
        }
    }

    #[test]
    fn rest_padding_does_not_count_as_samples() {
        // One demonstration aligned to 100 points is fitted on 120 samples with the rest padding,
        // but only 100 are data: 120 components (1,199 parameters against 300 numbers) are
        // refused, and BIC scores no K above the 100 samples.
        let (one, _) = mouse_task(1, 0, 0);
        assert_eq!(one.len(), 1);
        let p = LearnParams { components: Components::Fixed(120), ..LearnParams::default() };
        let err = TaskModel::learn(&one, &p.check().unwrap()).unwrap_err().to_string();
        assert!(err.contains("300 numbers of the 100 aligned samples"), "{err}");
        let p = LearnParams { components: Components::Fixed(30), ..LearnParams::default() };
        assert!(TaskModel::learn(&one, &p.check().unwrap()).is_ok(), "K = 30 (299 parameters) fits 300 numbers");
        let p = LearnParams { components: Components::Fixed(31), ..LearnParams::default() };
        assert!(TaskModel::learn(&one, &p.check().unwrap()).is_err());
    }

    #[test]
    fn clamp_norm_does_not_overflow_and_keeps_ordinary_norms_bit_for_bit() {
        // At 1e160 the squares overflow: the old norm was infinite and scaled the vector to 0;
        // now it is clamped to length 10 along its own direction. In the ordinary range the
        // result is the plain formula's, bit for bit.
        let mut v = [1e160, -1e160];
        clamp_norm(&mut v, 10.0);
        assert!((v[0] - 10.0 / 2f64.sqrt()).abs() < 1e-12 && (v[1] + 10.0 / 2f64.sqrt()).abs() < 1e-12, "{v:?}");
        let mut w = [3.0, 4.0, 12.0];
        clamp_norm(&mut w, 6.5);
        assert_eq!(w, [3.0 * (6.5 / 13.0), 4.0 * (6.5 / 13.0), 12.0 * (6.5 / 13.0)]);
    }

    #[test]
    fn coordinates_beyond_the_limit_and_objects_given_twice_are_refused() {
        let m = model();
        let ok: &[f64] = &[50.0, 10.0];
        let far: &[f64] = &[2e9, 0.0];
        assert!(matches!(m.object_positions(&[("start", ok), ("goal", far)]), Err(TaskError::OutOfRange(_))));
        assert!(matches!(m.object_positions_flat(&[0.0, 0.0, 1e160, 0.0]), Err(TaskError::OutOfRange(_))));
        let twice = m.object_positions(&[("start", ok), ("goal", ok), ("start", ok)]).unwrap_err().to_string();
        assert!(twice.contains("given twice"), "{twice}");
        let objs = m.object_positions(&[("start", ok), ("goal", ok)]).unwrap();
        let rp = ReproduceParams::for_model(&m);
        assert!(matches!(m.reproduce(&rp, &[1e160, 0.0], &objs), Err(TaskError::OutOfRange(_))));
        assert!(m.reproduce(&rp, &[1e9, 0.0], &objs).is_ok(), "the limit itself is in range");
    }

    /// The largest distance between two models' fused targets at 51 phases, for `objects`.
    fn fused_gap(a: &TaskModel, b: &TaskModel, objects: &[(&str, &[f64])], angles: &[f64]) -> f64 {
        let (oa, ob) = (a.object_positions(objects).unwrap(), b.object_positions(objects).unwrap());
        let (oa, ob) = (oa.with_angles(angles).unwrap(), ob.with_angles(angles).unwrap());
        let (mut ba, mut bb) = (a.new_buffers(), b.new_buffers());
        let (mut ta, mut tb, mut c) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 4]);
        (0..=50)
            .map(|j| {
                let s = j as f64 / 50.0;
                a.fused_target(s, &oa, &mut ba, &mut ta, &mut c).unwrap();
                b.fused_target(s, &ob, &mut bb, &mut tb, &mut c).unwrap();
                (ta[0] - tb[0]).hypot(ta[1] - tb[1])
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn em_runs_until_tightening_its_tolerance_no_longer_moves_the_task() {
        // The default EM rule (tol 1e-9 on the mean log-likelihood, at most 1000 iterations)
        // against EM run on to 1e-13: on the mouse task (3 demonstrations) and the dock task
        // (8 demonstrations, K = 5, oriented frames) every frame converged, the fused targets
        // lie within 0.01 units of each other (against a 2-unit success radius; at the former
        // tol 1e-5 they were 0.85 and 0.51 apart on these seeds), and the mouse task's 20 new
        // layouts succeed or fail alike.
        use rand::SeedableRng as _;
        let tight = |p: &LearnParams| LearnParams { gmm: p.gmm.clone().tol(1e-13).max_iter(100_000), ..p.clone() };
        let (demos, tests) = mouse_task(3, 0, 20);
        let p = LearnParams::default();
        let (m, r) = (
            TaskModel::learn(&demos, &p.check().unwrap()).unwrap(),
            TaskModel::learn(&demos, &tight(&p).check().unwrap()).unwrap(),
        );
        assert!(m.frames().iter().all(|f| f.gmm.fit_info().unwrap().converged));
        for c in &tests {
            let gap = fused_gap(&m, &r, &[("file", &c.file), ("bin", &c.bin)], &[0.0, 0.0]);
            assert!(gap < 0.01, "mouse: fused targets {gap} apart");
        }
        let verdicts = |model: &TaskModel| {
            let rp = ReproduceParams::for_model(model);
            tests
                .iter()
                .map(|c| {
                    let objs = model.object_positions(&[("file", &c.file), ("bin", &c.bin)]).unwrap();
                    crate::tasks::mouse::evaluate(&model.reproduce(&rp, &c.start, &objs).unwrap()).success
                })
                .collect::<Vec<bool>>()
        };
        assert_eq!(verdicts(&m), verdicts(&r));
        for seed in [0, 2] {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let motion = crate::tasks::HumanMotion::default();
            let (demos, _) = crate::tasks::dock::demonstrations(8, 10f64.to_radians(), &motion, &mut rng);
            let p = LearnParams {
                components: Components::Fixed(5),
                frame_kind: FrameKind::Oriented,
                ..LearnParams::default()
            };
            let (m, r) = (
                TaskModel::learn(&demos, &p.check().unwrap()).unwrap(),
                TaskModel::learn(&demos, &tight(&p).check().unwrap()).unwrap(),
            );
            assert!(m.frames().iter().all(|f| f.gmm.fit_info().unwrap().converged));
            for angle in [0.0, 1.0, 2.5] {
                let gap = fused_gap(&m, &r, &[("start", &[20.0, 20.0]), ("dock", &[60.0, 50.0])], &[0.0, angle]);
                assert!(gap < 0.01, "dock seed {seed}, angle {angle}: fused targets {gap} apart");
            }
        }
    }

    fn tp_gmm(k: usize) -> LearnParams {
        LearnParams { model: ModelKind::TpGmm, components: Components::Fixed(k), ..LearnParams::default() }
    }

    #[test]
    fn the_joint_tp_gmm_reproduces_the_mouse_task() {
        // The joint TP-GMM with K = 4 learned from the simulated person's 3 and 4 demonstrations
        // must, for a fixed seed, reach the File and then the Bin (within 2 units each) on at
        // least 90% of 20 new layouts. (With K = 3, the per-frame model's K and about its
        // number of parameters, the joint model missed the File by 7.9 units on average on the
        // 3-demonstration seed: its three components cannot hold the start, the File and the
        // Bin phases in both frames at once; mouse-task's TP-GMM arms measure both K.)
        for (n, seed) in [(3, 0), (4, 0)] {
            let (demos, tests) = mouse_task(n, seed, 20);
            let model = TaskModel::learn(&demos, &tp_gmm(4).check().unwrap()).unwrap();
            assert_eq!(model.model_kind(), ModelKind::TpGmm);
            let rate = mouse_success_rate(&model, &tests);
            assert!(rate >= 0.9, "{n} demonstrations, seed {seed}: the TP-GMM succeeds on {rate}");
        }
    }

    #[test]
    fn with_one_frame_the_tp_gmm_is_the_per_frame_model() {
        // With a single object frame the joint EM is the frame's own EM (the product over one
        // frame is that frame's Gaussian, and GMR of it is the frame's GMR), from the same
        // time-sliced start with the same stopping rule: both models' targets must agree to 1e-6
        // at every phase. Their parameter counts agree too: (K-1) + K D + K D (D+1) / 2 either way.
        let two = line_demos();
        let demos: Vec<Demonstration> = two
            .demos()
            .iter()
            .map(|d| Demonstration {
                objects: d.objects.chunks(4).flat_map(|o| o[2..].to_vec()).collect(),
                ..d.clone()
            })
            .collect();
        let demos = Demonstrations::new(2, vec!["goal".into()], demos).unwrap();
        let per_frame = TaskModel::learn(&demos, &LearnParams::default().check().unwrap()).unwrap();
        let joint = TaskModel::learn(&demos, &tp_gmm(3).check().unwrap()).unwrap();
        assert_eq!(per_frame.numbers_stored().parameters, joint.numbers_stored().parameters);
        let objs = per_frame.object_positions(&[("goal", &[60.0, 0.0])]).unwrap();
        let (mut a, mut b) = (per_frame.new_buffers(), joint.new_buffers());
        let (mut ta, mut tb, mut ca, mut cb) = ([0.0; 2], [0.0; 2], [0.0; 4], [0.0; 4]);
        for j in 0..=50 {
            let s = j as f64 / 50.0;
            per_frame.fused_target(s, &objs, &mut a, &mut ta, &mut ca).unwrap();
            joint.fused_target(s, &objs, &mut b, &mut tb, &mut cb).unwrap();
            for (x, y) in ta.iter().chain(&ca).zip(tb.iter().chain(&cb)) {
                assert!((x - y).abs() < 1e-6 * (1.0 + x.abs()), "phase {s}: {ta:?} {ca:?} against {tb:?} {cb:?}");
            }
        }
    }

    #[test]
    fn the_tp_gmm_shares_its_weights_states_its_kind_in_json_and_counts_its_parameters() {
        // Every frame of the joint model holds the same K and weights; the JSON says
        // "model": "tp-gmm" and reads back to the same path; the count is (K-1) + J K (D + D(D+1)/2)
        // = 2 + 2 * 3 * 9 = 56 free parameters and K + J K (D + D^2) = 3 + 6 * 12 = 75 numbers;
        // a file whose frames disagree on the weights is refused.
        let m = TaskModel::learn(&line_demos(), &tp_gmm(3).check().unwrap()).unwrap();
        assert_eq!(m.frames()[0].gmm.weights(), m.frames()[1].gmm.weights());
        assert_eq!(m.numbers_stored(), ModelSize { mixtures: 75, key_points: 0, parameters: 56 });
        let json = m.to_json();
        assert!(json.contains("\"model\": \"tp-gmm\""), "{json}");
        let back = TaskModel::from_json(&json).unwrap();
        assert_eq!(back.model_kind(), ModelKind::TpGmm);
        let objs = m.object_positions(&[("start", &[10.0, 10.0]), ("goal", &[60.0, 0.0])]).unwrap();
        let rp = ReproduceParams::for_model(&m);
        let (p, q) =
            (m.reproduce(&rp, &[10.0, 10.0], &objs).unwrap(), back.reproduce(&rp, &[10.0, 10.0], &objs).unwrap());
        assert_eq!(p.positions, q.positions);
        let end = p.positions.last().unwrap();
        assert!((end[0] - 60.0).hypot(end[1]) < 1.0, "the TP-GMM reaches the new goal: {end:?}");
        // The thesis's model is `per-frame` in its file, and older files without the key read so.
        let thesis = model().to_json();
        assert!(thesis.contains("\"model\": \"per-frame\""));
        let old = thesis.replace(",\n  \"model\": \"per-frame\"", "");
        assert!(!old.contains("per-frame"));
        assert_eq!(TaskModel::from_json(&old).unwrap().model_kind(), ModelKind::PerFrame);
        let mut record = m.to_record();
        record.frames[1] = model().to_record().frames[1].clone();
        record.frames[1].weights = vec![0.2, 0.3, 0.5];
        assert!(matches!(TaskModel::from_record(&record), Err(TaskError::Setting(e)) if e.contains("same weights")));
    }

    #[test]
    fn k_means_starts_of_the_tp_gmm_on_the_stacked_data_only_raise_its_likelihood() {
        // The joint EM from the time-sliced start and 3 k-means++ partitions of the stacked
        // (s, c_start, c_goal) samples keeps the best: its likelihood is at least the time-sliced
        // start's alone, and the same seed gives the same model.
        let one = TaskModel::learn(&line_demos(), &tp_gmm(3).check().unwrap()).unwrap();
        let p = LearnParams { kmeans_starts: 3, seed: 5, ..tp_gmm(3) }.check().unwrap();
        let best = TaskModel::learn(&line_demos(), &p).unwrap();
        let ll = |m: &TaskModel| m.frames()[0].gmm.fit_info().unwrap().log_likelihood;
        assert!(ll(&best) >= ll(&one), "{} < {}", ll(&best), ll(&one));
        assert_eq!(TaskModel::learn(&line_demos(), &p).unwrap(), best);
    }

    #[test]
    fn the_tp_gmm_refuses_cross_validation_and_key_points() {
        // A joint mixture has one K: cross-validation per frame, key points and the isotropic
        // prior are the per-frame model's; BIC on the joint likelihood is the TP-GMM's too.
        let p = LearnParams { components: Components::CrossValidated { min: 1, max: 8 }, ..tp_gmm(3) };
        assert!(matches!(p.check(), Err(TaskError::Setting(e)) if e.contains("cross-validated K")));
        assert!(LearnParams { components: Components::Bic { min: 1, max: 8 }, ..tp_gmm(3) }.check().is_ok());
        let p = LearnParams { key_points: true, ..tp_gmm(3) };
        assert!(matches!(p.check(), Err(TaskError::Setting(e)) if e.contains("key points")));
        let p = LearnParams { isotropic_prior: true, ..tp_gmm(3) };
        assert!(matches!(p.check(), Err(TaskError::Setting(e)) if e.contains("isotropic prior")));
    }

    /// `line_demos` seen from the goal alone: one object frame.
    fn goal_only_demos() -> Demonstrations {
        let demos = line_demos();
        let one: Vec<Demonstration> = demos
            .demos()
            .iter()
            .map(|d| Demonstration {
                objects: d.objects.chunks_exact(4).flat_map(|o| [o[2], o[3]]).collect(),
                ..d.clone()
            })
            .collect();
        Demonstrations::new(2, vec!["goal".into()], one).unwrap()
    }

    #[test]
    fn with_one_object_the_tp_gmms_bic_is_the_per_frame_models() {
        // One frame: the joint likelihood is that frame's mixture's, so the joint BIC must
        // count the same samples, effective samples, cap and parameters as the per-frame BIC,
        // and score every K the same (the two EMs sum in different orders: 1e-9 relative).
        let demos = goal_only_demos();
        let aligned = align(&demos, LearnParams::default().alignment).unwrap();
        let params = LearnParams { components: Components::Bic { min: 1, max: 5 }, ..tp_gmm(1) };
        let (joint, fits) = choose_joint_k(&aligned, &params, 1, 5, &|| true);
        let (lo, hi) = (-params.rest_padding, 1.0 + params.rest_padding);
        let fit = |samples: &Samples, k: usize| {
            fit_frame(samples, k, &params.gmm, (lo, hi), params.kmeans_starts, params.seed, &|| true)
        };
        let per_frame = choose_k(&aligned, params.frame_kind, 0, params.rest_padding, 1, 5, &fit, &|| true);
        assert_eq!(
            (joint.n_samples, joint.n_effective, joint.max_k, joint.n_columns),
            (per_frame.n_samples, per_frame.n_effective, per_frame.max_k, per_frame.n_columns)
        );
        assert_eq!(joint.bic.len(), 5);
        assert_eq!(
            joint.bic.iter().map(|b| b.0).collect::<Vec<_>>(),
            per_frame.bic.iter().map(|b| b.0).collect::<Vec<_>>()
        );
        for ((k, a), (_, b)) in joint.bic.iter().zip(&per_frame.bic) {
            assert!((a - b).abs() <= 1e-9 * b.abs(), "K = {k}: joint BIC {a}, per-frame BIC {b}");
        }
        assert_eq!(joint.bic_k(), per_frame.bic_k());
        assert_eq!(fits.iter().map(|f| f.0).collect::<Vec<_>>(), vec![1, 2, 3, 4, 5]);
    }

    #[test]
    fn the_tp_gmm_with_k_by_bic_is_the_fixed_k_model_of_the_k_bic_picks() {
        // Two frames: BIC scores each K on the joint likelihood with J (D + 1) = 6 columns, picks
        // the smallest score under the cap, and the model is the fixed-K model of that K; both
        // frames carry the choice. A stop before the first fit stops the learning.
        let demos = line_demos();
        let bic = LearnParams { components: Components::Bic { min: 1, max: 6 }, ..tp_gmm(1) }.check().unwrap();
        let model = TaskModel::learn(&demos, &bic).unwrap();
        let choice = model.frames()[0].choice.clone().expect("BIC's choice is kept");
        assert_eq!(model.frames()[1].choice.as_ref(), Some(&choice));
        assert_eq!(choice.n_columns, 6);
        let k = choice.bic_k().unwrap();
        let best = choice.bic.iter().filter(|(j, _)| *j <= choice.max_k).min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
        assert_eq!(best.0, k);
        assert!(crate::tpgmm::n_parameters(choice.max_k, 2, 3) as f64 <= choice.n_effective * 6.0);
        assert!(crate::tpgmm::n_parameters(choice.max_k + 1, 2, 3) as f64 > choice.n_effective * 6.0);
        let fixed = TaskModel::learn(&demos, &tp_gmm(k).check().unwrap()).unwrap();
        assert_eq!(model.to_json(), fixed.to_json());
        assert!(model.frames().iter().all(|f| f.gmm.n_components() == k));
        let stopped = TaskModel::learn_until(&demos, &bic, &|| false);
        assert!(matches!(stopped, Err(TaskError::Stopped)), "{stopped:?}");
    }

    /// The three layouts (start, File, Bin) of the studio session whose reproduction ran off the
    /// canvas (help-lab's `three_real_time_drags_...` test replays its log), drawn again as
    /// the e2e test drags: 17 samples a stroke at 20 Hz, a smoothstep each, no dwell.
    fn three_studio_drags() -> Demonstrations {
        let layouts = [
            ([449.2, 141.7], [327.9, 431.2], [179.1, 170.1]),
            ([599.4, 219.5], [181.2, 331.6], [41.3, 380.5]),
            ([106.6, 219.5], [311.0, 210.9], [407.4, 439.0]),
        ];
        let demos = layouts
            .iter()
            .enumerate()
            .map(|(i, (start, file, bin))| {
                let mut positions = vec![];
                for (a, b) in [(start, file), (file, bin)] {
                    for k in 0..17 {
                        let u = k as f64 / 16.0;
                        let e = u * u * (3.0 - 2.0 * u);
                        positions.extend([a[0] + e * (b[0] - a[0]), a[1] + e * (b[1] - a[1])]);
                    }
                }
                let n = positions.len() / 2;
                Demonstration {
                    id: (i + 1).to_string(),
                    times: (0..n).map(|k| k as f64 * 0.05).collect(),
                    positions,
                    objects: (0..n).flat_map(|_| [file[0], file[1], bin[0], bin[1]]).collect(),
                }
            })
            .collect();
        Demonstrations::new(2, vec!["file".into(), "bin".into()], demos).unwrap()
    }

    /// The standard deviations of a 2 x 2 covariance along and across its major axis.
    fn major_minor_sd(c: &[f64]) -> (f64, f64) {
        let (m, r) = ((c[0] + c[3]) / 2.0, (((c[0] - c[3]) / 2.0).powi(2) + c[1] * c[1]).sqrt());
        ((m + r).sqrt(), (m - r).max(0.0).sqrt())
    }

    #[test]
    fn three_straight_drags_run_off_the_canvas_unless_the_fusion_has_the_isotropic_prior() {
        // The studio's failure: the reproduction's new layout (start, File, Bin) and the Bin
        // dragged 104 px at step 20.
        let demos = three_studio_drags();
        let (start, file, bin, moved) = ([305.6, 375.7], [480.7, 389.3], [47.2, 273.8], [119.2, 199.0]);
        let run = |params: &LearnParams, moved_at: Option<usize>| {
            let model = TaskModel::learn(&demos, &params.check().unwrap()).unwrap();
            let rep = model
                .reproduce_with(&ReproduceParams::for_model(&model), &start, &mut |k| {
                    let b = if moved_at.is_some_and(|m| k >= m) { moved } else { bin };
                    model.object_positions_flat(&[file[0], file[1], b[0], b[1]]).unwrap()
                })
                .unwrap();
            let off = rep
                .positions
                .iter()
                .map(|p| (-p[0]).max(p[0] - 640.0).max(-p[1]).max(p[1] - 480.0).max(0.0))
                .fold(0.0, f64::max);
            let file_miss =
                rep.positions.iter().map(|p| (p[0] - file[0]).hypot(p[1] - file[1])).fold(f64::MAX, f64::min);
            let end = rep.positions.last().unwrap().clone();
            (model, off, file_miss, end)
        };
        let miss = |end: &[f64], b: [f64; 2]| (end[0] - b[0]).hypot(end[1] - b[1]);

        // The thesis's model (the default, unchanged): at the end of the task each frame's GMR
        // is a thin ellipse (a straight drag is a line in each frame; two of the three carries
        // lie on one line through the File, at slopes 1.75 and 2.4), the File frame's 3.7 px
        // across and 125 along at 63 degrees, the Bin frame's 6.2 across and 38 along at 86
        // degrees, centres 390 px apart: their product is where the two lines cross, 589 px
        // from the Bin and 316 px above the canvas, and so is the path's end.
        let (model, off, _, end) = run(&LearnParams::default(), None);
        let objects = model.object_positions_flat(&[file[0], file[1], bin[0], bin[1]]).unwrap();
        let widths: Vec<(f64, f64)> = model
            .frames()
            .iter()
            .map(|f| {
                let mut out = f.gmr.new_output();
                f.gmr.predict_into_with(&[1.0], model.frame_covariance(), &mut out).unwrap();
                major_minor_sd(&out.covariance)
            })
            .collect();
        assert!(widths.iter().all(|&(major, minor)| minor < 8.0 && major > 5.0 * minor), "{widths:?}");
        let (mut target, mut cov) = ([0.0; 2], [0.0; 4]);
        model.fused_target(1.0, &objects, &mut model.new_buffers(), &mut target, &mut cov).unwrap();
        assert!(target[1] < -250.0 && miss(&target, bin) > 500.0, "the fused end {target:?}");
        assert!(off > 250.0 && miss(&end, bin) > 500.0, "off the canvas by {off}, ending at {end:?}");

        // With the prior the frames are 56 and 14 px across at the end: the path stays on the
        // canvas and ends by the Bin (the File, which no component of these K = 3 mixtures
        // holds, is still missed: key points meet it).
        let prior = LearnParams { isotropic_prior: true, ..LearnParams::default() };
        let (_, off, _, end) = run(&prior, None);
        assert!(off == 0.0 && miss(&end, bin) < 30.0, "off the canvas by {off}, ending at {end:?}");
        // The prior and key points (as the studio learns, with a third frame at the start):
        // through the File to the Bin, and on to the Bin where it was dragged.
        let studio = LearnParams { key_points: true, ..prior };
        let (_, off, file_miss, end) = run(&studio, None);
        assert!(off == 0.0 && file_miss < 2.0 && miss(&end, bin) < 2.0, "{off} {file_miss} {end:?}");
        let (_, off, _, end) = run(&studio, Some(20));
        assert!(off == 0.0 && miss(&end, moved) < 2.0, "{off} {end:?}");
        // Key points alone meet both objects but still run 297 px off the canvas on the way.
        let (_, off, _, _) = run(&LearnParams { key_points: true, ..LearnParams::default() }, None);
        assert!(off > 100.0, "{off}");
    }

    #[test]
    fn the_isotropic_prior_keeps_the_trace_and_round_covariances_and_weighs_one_demonstration() {
        // ((D - 1) S + (tr S / d) I) / D: a round S is unchanged, the trace is kept, and a thin
        // S gets a third of the mean variance across it with three demonstrations.
        let mut round = [4.0, 0.0, 0.0, 4.0];
        isotropic_prior(&mut round, 2, 3);
        assert_eq!(round, [4.0, 0.0, 0.0, 4.0]);
        let mut thin = [100.0, 0.0, 0.0, 1e-6];
        isotropic_prior(&mut thin, 2, 3);
        assert!((thin[0] + thin[3] - (100.0 + 1e-6)).abs() < 1e-9);
        assert!((thin[3] - 50.0 / 3.0).abs() < 1e-5 && (thin[0] - (200.0 / 3.0 + 50.0 / 3.0)).abs() < 1e-5, "{thin:?}");
        // One demonstration: nothing says which way, so round; in 3D the same rule.
        let mut one = [3.0, 1.0, 1.0, 1.0];
        isotropic_prior(&mut one, 2, 1);
        assert_eq!(one, [2.0, 0.0, 0.0, 2.0]);
        let mut c3 = [9.0, 1.0, 0.0, 1.0, 2.0, 0.5, 0.0, 0.5, 1.0];
        isotropic_prior(&mut c3, 3, 4);
        assert!((c3[0] + c3[4] + c3[8] - 12.0).abs() < 1e-12 && (c3[1] - 0.75).abs() < 1e-12);
    }

    #[test]
    fn the_isotropic_prior_survives_json_and_files_without_it_read_as_the_thesis_model() {
        let demos = three_studio_drags();
        let model = TaskModel::learn(&demos, &LearnParams::default().check().unwrap()).unwrap();
        assert!(!model.to_json().contains("isotropic_prior"), "the thesis's model writes what it always wrote");
        let with =
            TaskModel::learn(&demos, &LearnParams { isotropic_prior: true, ..LearnParams::default() }.check().unwrap())
                .unwrap();
        let json = with.to_json();
        assert!(json.contains("\"isotropic_prior\": true"));
        let back = TaskModel::from_json(&json).unwrap();
        assert!(back.isotropic_prior);
        let objects = with.object_positions_flat(&[480.7, 389.3, 47.2, 273.8]).unwrap();
        let params = ReproduceParams::for_model(&with);
        assert_eq!(
            back.reproduce(&params, &[305.6, 375.7], &objects).unwrap(),
            with.reproduce(&params, &[305.6, 375.7], &objects).unwrap()
        );
        assert_ne!(
            model.reproduce(&params, &[305.6, 375.7], &objects).unwrap().positions,
            with.reproduce(&params, &[305.6, 375.7], &objects).unwrap().positions
        );
        let mut record = with.to_record();
        record.n_demonstrations = 0;
        assert!(
            matches!(TaskModel::from_record(&record), Err(TaskError::Setting(e)) if e.contains("n_demonstrations"))
        );
    }
}
