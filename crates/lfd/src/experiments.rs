//! The thesis's chapter 2 experiments as pure functions: a params struct (with its seed) in,
//! a result struct out, holding the per-run metrics and everything a plot needs
//! (demonstrations, reproduced paths, objects, GMM ellipses, the GMR mean and band).
//! `helplab` runs these, writes the JSON and draws the figures; they use `tasks`, `nao`
//! (with `kinematics`), `task` and `bic`.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::demo::{align, AlignedDemonstrations, Alignment, Demonstrations};
use crate::gmr::GmrCovariance;
use crate::kinematics::{IkParams, ServoParams};
use crate::nao::{self, ErrorStats, Kinesthetic};
use crate::task::{
    Components, FrameKind, KChoice, LearnParams, ModelKind, ModelSize, ReproduceParams, TaskError, TaskModel,
};
use crate::tasks::{dock, mouse, obstacle, HumanMotion};

/// A mixture of one object frame, for drawing its ellipses and its regression.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FramePlot {
    /// The object the frame is relative to.
    pub object: String,
    /// Component weights.
    pub weights: Vec<f64>,
    /// Component means on `(s, c_1, .., c_D)`.
    pub means: Vec<Vec<f64>>,
    /// Component covariances, rows.
    pub covariances: Vec<Vec<Vec<f64>>>,
    /// Normalised times of the regression curve.
    pub regression_times: Vec<f64>,
    /// GMR mean of `c` at each time.
    pub regression_mean: Vec<Vec<f64>>,
    /// GMR standard deviation of each coordinate of `c` at each time (band = mean +- 2 sd).
    pub regression_sd: Vec<Vec<f64>>,
    /// How K was chosen, if it was (BIC and cross-validation scores, effective samples).
    pub choice: Option<KChoice>,
    /// Whether the constraints are in the object's turned coordinates ([`FrameKind::Oriented`]).
    pub oriented: bool,
}

/// Demonstrated paths (drawn dashed) with their objects.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DemoPlot {
    /// Object names.
    pub object_names: Vec<String>,
    /// One path per demonstration, a list of points.
    pub paths: Vec<Vec<Vec<f64>>>,
    /// Per demonstration, each object's position at its first sample.
    pub objects: Vec<Vec<Vec<f64>>>,
}

/// One reproduction (drawn in red) with the objects (drawn as +).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunPlot {
    /// The path.
    pub path: Vec<Vec<f64>>,
    /// Each object's position at the first step.
    pub objects_initial: Vec<Vec<f64>>,
    /// Each object's position at the last step (differs when moved during the run).
    pub objects_final: Vec<Vec<f64>>,
}

fn demo_plot(demos: &Demonstrations) -> DemoPlot {
    let dims = demos.dims();
    let n_obj = demos.object_names().len();
    DemoPlot {
        object_names: demos.object_names().to_vec(),
        paths: demos.demos().iter().map(|d| d.positions.chunks(dims).map(|p| p.to_vec()).collect()).collect(),
        objects: demos
            .demos()
            .iter()
            .map(|d| d.objects[..n_obj * dims].chunks(dims).map(|p| p.to_vec()).collect())
            .collect(),
    }
}

fn frame_plots(model: &TaskModel) -> Result<Vec<FramePlot>, TaskError> {
    let d = model.dims();
    model
        .frames()
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let rec = f.gmm.to_record();
            let curve = model.frame_regression(i, 101)?;
            Ok(FramePlot {
                object: f.object.clone(),
                weights: rec.weights,
                means: rec.means,
                covariances: rec.covariances,
                regression_times: curve.iter().map(|c| c.0).collect(),
                regression_mean: curve.iter().map(|c| c.1.clone()).collect(),
                regression_sd: curve.iter().map(|c| (0..d).map(|j| c.2[j * d + j].max(0.0).sqrt()).collect()).collect(),
                choice: f.choice.clone(),
                oriented: model.frame_kind() == FrameKind::Oriented,
            })
        })
        .collect()
}

fn run_plot(rep: &crate::task::Reproduction) -> RunPlot {
    let d = rep.dims;
    RunPlot {
        path: rep.positions.clone(),
        objects_initial: rep.object_positions[0].chunks(d).map(|p| p.to_vec()).collect(),
        objects_final: rep.object_positions.last().expect("non-empty").chunks(d).map(|p| p.to_vec()).collect(),
    }
}

/// Settings of `mouse-task` (figures 2.10 and 2.11).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MouseTaskParams {
    /// Seed of demonstrations and test configurations.
    pub seed: u64,
    /// Numbers of demonstrations compared (default `[3, 4]`).
    pub demonstration_counts: Vec<usize>,
    /// New configurations per count (default 100).
    pub n_tests: usize,
    /// Reproductions kept for the plot per count (default 3).
    pub n_plotted: usize,
    /// Learning settings (default: the thesis's model, [`LearnParams::default`], without key points).
    pub learn: LearnParams,
    /// The simulated person.
    pub motion: HumanMotion,
    /// The key-point ablation (default true): for each count, a second arm learns from the
    /// same demonstrations with [`LearnParams::key_points`] on and is tested on the same
    /// configurations.
    #[serde(default = "yes")]
    pub key_point_arms: bool,
    /// The joint TP-GMM arms ([`ModelKind::TpGmm`], our comparison, not the
    /// thesis's): for each K here and each count, an arm learns the TP-GMM with K components
    /// from the same demonstrations and is tested on the same configurations (default `[3, 4]`:
    /// K = 3 has about the thesis model's number of parameters, 56 against 58; K = 4 has 75).
    #[serde(default = "default_tp_gmm_components")]
    pub tp_gmm_components: Vec<usize>,
}

fn yes() -> bool {
    true
}

fn default_tp_gmm_components() -> Vec<usize> {
    vec![3, 4]
}

/// Which model an arm of `mouse-task` or `mouse-perturbation` learns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum ArmModel {
    /// The thesis's model ([`LearnParams`] as given).
    Thesis,
    /// The same with [`LearnParams::key_points`].
    KeyPoints,
    /// The joint TP-GMM with this many components ([`ModelKind::TpGmm`]).
    TpGmm(usize),
}

impl ArmModel {
    /// `learn` changed to this arm's model.
    pub fn learn_params(self, learn: &LearnParams) -> LearnParams {
        match self {
            ArmModel::Thesis => learn.clone(),
            ArmModel::KeyPoints => LearnParams { key_points: true, ..learn.clone() },
            ArmModel::TpGmm(k) => LearnParams {
                model: ModelKind::TpGmm,
                components: Components::Fixed(k),
                key_points: false,
                ..learn.clone()
            },
        }
    }
}

impl Default for MouseTaskParams {
    fn default() -> Self {
        Self {
            seed: 1,
            demonstration_counts: vec![3, 4],
            n_tests: 100,
            n_plotted: 3,
            learn: LearnParams::default(),
            motion: HumanMotion::default(),
            key_point_arms: true,
            tp_gmm_components: default_tp_gmm_components(),
        }
    }
}

impl MouseTaskParams {
    /// The arms in the order [`mouse_task`] returns them: `(demonstrations, model)`, every
    /// count with the thesis's model, then (with `key_point_arms`) every count with key points,
    /// then every count with the TP-GMM of each K of `tp_gmm_components`.
    pub fn arms(&self) -> Vec<(usize, ArmModel)> {
        let mut arms: Vec<(usize, ArmModel)> =
            self.demonstration_counts.iter().map(|&n| (n, ArmModel::Thesis)).collect();
        if self.key_point_arms {
            arms.extend(self.demonstration_counts.iter().map(|&n| (n, ArmModel::KeyPoints)));
        }
        for &k in &self.tp_gmm_components {
            arms.extend(self.demonstration_counts.iter().map(|&n| (n, ArmModel::TpGmm(k))));
        }
        arms
    }
}

/// Results of `mouse-task` for one number of demonstrations.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MouseArm {
    /// Demonstrations used.
    pub n_demonstrations: usize,
    /// The model the arm learned.
    pub model: ArmModel,
    /// The model's size in numbers stored ([`TaskModel::numbers_stored`]).
    pub model_size: ModelSize,
    /// Per test: closest approach to the File.
    pub file_distance: Vec<f64>,
    /// Per test: final distance to the Bin.
    pub bin_distance: Vec<f64>,
    /// Per test: success (within 2% of the width of the File, then of the Bin).
    pub success: Vec<bool>,
    /// Fraction of successes.
    pub success_rate: f64,
    /// The demonstrations.
    pub demonstrations: DemoPlot,
    /// The first few reproductions.
    pub runs: Vec<RunPlot>,
    /// Each frame's mixture and regression.
    pub frames: Vec<FramePlot>,
}

/// Results of `mouse-task`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MouseTaskResult {
    /// One arm per number of demonstrations.
    pub arms: Vec<MouseArm>,
}

/// `mouse-task`: learn from 3 and 4 demonstrations, reproduce in many new configurations;
/// with `key_point_arms`, the same demonstrations and configurations again with key points,
/// and again with the TP-GMM of each K of `tp_gmm_components`.
pub fn mouse_task(params: &MouseTaskParams) -> Result<MouseTaskResult, TaskError> {
    params.learn.check()?;
    let mut arms = Vec::new();
    for (n_demos, arm_model) in params.arms() {
        // The same seed per count in both arms: same demonstrations, same tests.
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed.wrapping_add(n_demos as u64 * 1000));
        let (demos, _) = mouse::demonstrations(n_demos, &params.motion, &mut rng);
        let tests: Vec<mouse::Config> = (0..params.n_tests).map(|_| mouse::random_config(&mut rng)).collect();
        let learn = arm_model.learn_params(&params.learn).check()?;
        let model = TaskModel::learn(&demos, &learn)?;
        let mut arm = MouseArm {
            n_demonstrations: n_demos,
            model: arm_model,
            model_size: model.numbers_stored(),
            file_distance: vec![],
            bin_distance: vec![],
            success: vec![],
            success_rate: 0.0,
            demonstrations: demo_plot(&demos),
            runs: vec![],
            frames: frame_plots(&model)?,
        };
        let tally = reproduce_tests(&model, &tests, |t, _, rep, out| {
            arm.file_distance.push(out.file_distance);
            arm.bin_distance.push(out.bin_distance);
            arm.success.push(out.success);
            if t < params.n_plotted {
                arm.runs.push(run_plot(rep));
            }
        })?;
        arm.success_rate = tally.success_rate;
        arms.push(arm);
    }
    Ok(MouseTaskResult { arms })
}

/// Settings of `mouse-perturbation` (figures 2.12 and 2.13).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MousePerturbationParams {
    /// Seed.
    pub seed: u64,
    /// Numbers of demonstrations, one set of scenarios each (default `[3, 4]`: the thesis's
    /// 3, and 4 as an extra arm).
    pub demonstration_counts: Vec<usize>,
    /// Runs per scenario (default 30), the same configurations and jumps in every scenario.
    pub n_tests: usize,
    /// Phase at which the File jumps in `file-moved-midway` (default 0.25: halfway to the
    /// File, which the landmark alignment puts near phase 0.5).
    pub file_move_phase: f64,
    /// How far objects jump, in workspace units (default 20).
    pub jump: f64,
    /// Learning settings.
    pub learn: LearnParams,
    /// The joint TP-GMM arms (our comparison, not the thesis's): for each K here, every
    /// count's scenarios again with the TP-GMM of K components, learned from the same
    /// demonstrations and run on the same configurations and jumps (default `[3, 4]`, as
    /// `mouse-task`).
    #[serde(default = "default_tp_gmm_components")]
    pub tp_gmm_components: Vec<usize>,
}

impl MousePerturbationParams {
    /// The models of each count, in order: the thesis's, then the TP-GMM of each K.
    pub fn models(&self) -> Vec<ArmModel> {
        std::iter::once(ArmModel::Thesis).chain(self.tp_gmm_components.iter().map(|&k| ArmModel::TpGmm(k))).collect()
    }
}

impl Default for MousePerturbationParams {
    fn default() -> Self {
        Self {
            seed: 2,
            demonstration_counts: vec![3, 4],
            n_tests: 30,
            file_move_phase: 0.25,
            jump: 20.0,
            learn: LearnParams::default(),
            tp_gmm_components: default_tp_gmm_components(),
        }
    }
}

/// When an object jumps in a perturbation scenario.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Trigger {
    /// At the first step whose task phase is at least this.
    Phase(f64),
    /// At the first step within [`mouse::SUCCESS_RADIUS`] of the File.
    FileReached,
    /// At the very last step of the thesis's fixed-length reproduction: the phase advances by
    /// the clock (no phase stopping) over `n_steps` steps and the run ends one step after it
    /// reaches 1 (no settling steps), so one step of motion is left after the jump.
    LastStep,
}

/// How a scenario's run is reproduced: [`Trigger::LastStep`] runs the thesis's fixed-length
/// reproduction, every other trigger the default one (phase stopping, up to
/// `max_settle_steps` settling steps after the phase reaches 1).
fn scenario_params(rp: &ReproduceParams, trigger: Trigger) -> ReproduceParams {
    match trigger {
        Trigger::LastStep => ReproduceParams { phase_stopping: 0.0, max_settle_steps: 1, ..*rp },
        _ => *rp,
    }
}

/// The perturbation scenarios, in order: name, the object that jumps (0 File, 1 Bin), and
/// when. The File jumps before it is reached (figure 2.12); the Bin jumps at phase 0.5,
/// once the File is reached, at phase 0.95, when the phase reaches 1 (with up to
/// `max_settle_steps` settling steps still to come: not the thesis's setting), and at the
/// last step of the thesis's fixed-length reproduction (figure 2.13's "very last time
/// step", [`Trigger::LastStep`]).
pub fn perturbation_scenarios(file_move_phase: f64) -> [(&'static str, usize, Trigger); 6] {
    [
        ("file-moved-midway", 0, Trigger::Phase(file_move_phase)),
        ("bin-moved-at-phase-0.5", 1, Trigger::Phase(0.5)),
        ("bin-moved-after-file", 1, Trigger::FileReached),
        ("bin-moved-at-phase-0.95", 1, Trigger::Phase(0.95)),
        ("bin-moved-at-phase-1", 1, Trigger::Phase(1.0)),
        ("bin-moved-at-the-last-step", 1, Trigger::LastStep),
    ]
}

/// One perturbation scenario's runs.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PerturbationScenario {
    /// One of [`perturbation_scenarios`]' names.
    pub name: String,
    /// Demonstrations the model learned from.
    pub n_demonstrations: usize,
    /// The model the runs reproduce.
    pub model: ArmModel,
    /// The model's size in numbers stored.
    pub model_size: ModelSize,
    /// Per run: closest approach to the File (where it was at each step).
    pub file_distance: Vec<f64>,
    /// Per run: final distance to the Bin's final position.
    pub bin_distance: Vec<f64>,
    /// Per run: success.
    pub success: Vec<bool>,
    /// Per run: the task phase at the step the object jumped (`None`: it never did, as when
    /// the File was never reached).
    pub jump_phase: Vec<Option<f64>>,
    /// Per run: steps the reproduction took after the jump, the jump's step included
    /// (`None` if it never jumped).
    pub steps_after_jump: Vec<Option<usize>>,
    /// Fraction of successes.
    pub success_rate: f64,
    /// The first run, for the figure.
    pub example: RunPlot,
}

/// Results of `mouse-perturbation`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MousePerturbationResult {
    /// The demonstrations, per count.
    pub demonstrations: Vec<DemoPlot>,
    /// Per count in order, per model of [`MousePerturbationParams::models`], every scenario of
    /// [`perturbation_scenarios`].
    pub scenarios: Vec<PerturbationScenario>,
}

/// `mouse-perturbation`: the File jumps before it is reached, or the Bin jumps at a phase
/// of the task or once the File is reached, while the reproduction reads the objects at
/// every step. The jumps are triggered by the task phase, not the step: phase stopping
/// stretches a run to 2 or 3 times its nominal steps.
pub fn mouse_perturbation(params: &MousePerturbationParams) -> Result<MousePerturbationResult, TaskError> {
    params.learn.check()?;
    if !(params.file_move_phase.is_finite() && (0.0..=1.0).contains(&params.file_move_phase)) {
        return Err(TaskError::Setting(format!("file_move_phase = {}: use a phase in [0, 1]", params.file_move_phase)));
    }
    let mut result = MousePerturbationResult { demonstrations: vec![], scenarios: vec![] };
    for &n_demos in &params.demonstration_counts {
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed.wrapping_add(n_demos as u64 * 1000));
        let (demos, _) = mouse::demonstrations(n_demos, &HumanMotion::default(), &mut rng);
        let tests: Vec<(mouse::Config, [f64; 2])> = (0..params.n_tests)
            .map(|_| {
                let c = mouse::random_config(&mut rng);
                let angle: f64 = rand::Rng::gen_range(&mut rng, 0.0..std::f64::consts::TAU);
                (c, [params.jump * angle.cos(), params.jump * angle.sin()])
            })
            .collect();
        for arm_model in params.models() {
            let model = TaskModel::learn(&demos, &arm_model.learn_params(&params.learn).check()?)?;
            let rp = ReproduceParams::for_model(&model);
            for (name, moved, trigger) in perturbation_scenarios(params.file_move_phase) {
                let mut sc = PerturbationScenario {
                    name: name.into(),
                    n_demonstrations: n_demos,
                    model: arm_model,
                    model_size: model.numbers_stored(),
                    file_distance: vec![],
                    bin_distance: vec![],
                    success: vec![],
                    jump_phase: vec![],
                    steps_after_jump: vec![],
                    success_rate: 0.0,
                    example: RunPlot { path: vec![], objects_initial: vec![], objects_final: vec![] },
                };
                for (t, (c, shift)) in tests.iter().enumerate() {
                    let mut places = [c.file, c.bin];
                    let before = model.object_positions(&[("file", &places[0]), ("bin", &places[1])])?;
                    let o = &mut places[moved];
                    *o = [(o[0] + shift[0]).clamp(5.0, 95.0), (o[1] + shift[1]).clamp(5.0, 95.0)];
                    let after = model.object_positions(&[("file", &places[0]), ("bin", &places[1])])?;
                    let mut jumped: Option<(usize, f64)> = None;
                    let rep = model.reproduce_watching(&scenario_params(&rp, trigger), &c.start, &mut |now| {
                        if jumped.is_none() {
                            let fire = match trigger {
                                Trigger::Phase(p) => now.phase >= p - 1e-12,
                                Trigger::LastStep => now.phase >= 1.0 - 1e-12,
                                Trigger::FileReached => {
                                    (now.position[0] - c.file[0]).hypot(now.position[1] - c.file[1])
                                        <= mouse::SUCCESS_RADIUS
                                }
                            };
                            if fire {
                                jumped = Some((now.step, now.phase));
                            }
                        }
                        if jumped.is_some() {
                            after.clone()
                        } else {
                            before.clone()
                        }
                    })?;
                    let out = mouse::evaluate(&rep);
                    sc.file_distance.push(out.file_distance);
                    sc.bin_distance.push(out.bin_distance);
                    sc.success.push(out.success);
                    sc.jump_phase.push(jumped.map(|(_, p)| p));
                    sc.steps_after_jump.push(jumped.map(|(j, _)| rep.positions.len() - j));
                    if t == 0 {
                        sc.example = run_plot(&rep);
                    }
                }
                sc.success_rate = sc.success.iter().filter(|s| **s).count() as f64 / params.n_tests.max(1) as f64;
                result.scenarios.push(sc);
            }
        }
        result.demonstrations.push(demo_plot(&demos));
    }
    Ok(result)
}

/// Settings of `obstacle-avoidance` (figures 2.14 and 2.15).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ObstacleParams {
    /// Seed.
    pub seed: u64,
    /// Demonstrations (default 6, cycling through the training heights).
    pub n_demonstrations: usize,
    /// Training heights (default 5, 8, 12, 15).
    pub training_heights: Vec<f64>,
    /// Untrained test heights (default 3, 6.5, 10, 13.5, 18).
    pub test_heights: Vec<f64>,
    /// Runs per test height (default 10).
    pub runs_per_height: usize,
    /// Learning settings (default: [`LearnParams::default`], landmark alignment, which
    /// lines up the moment each demonstration passes over the wall, with 8 components per
    /// frame: 3 cannot follow the bump over the wall and collided at every untrained height).
    pub learn: LearnParams,
}

impl Default for ObstacleParams {
    fn default() -> Self {
        Self {
            seed: 3,
            n_demonstrations: 6,
            training_heights: obstacle::TRAINING_HEIGHTS.to_vec(),
            test_heights: vec![3.0, 6.5, 10.0, 13.5, 18.0],
            runs_per_height: 10,
            learn: LearnParams {
                alignment: Alignment::Landmarks { n_points: 100 },
                components: Components::Fixed(8),
                ..LearnParams::default()
            },
        }
    }
}

/// Runs at one test height.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct HeightResult {
    /// Wall height.
    pub height: f64,
    /// Per run: clearance (smallest signed distance to the wall; negative = collision).
    pub clearance: Vec<f64>,
    /// Per run: final distance to the goal.
    pub goal_distance: Vec<f64>,
    /// Fraction of runs that cleared the wall and reached the goal.
    pub success_rate: f64,
    /// The first run and its wall `[x, height]`, for the figure.
    pub example: RunPlot,
}

/// Results of `obstacle-avoidance`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ObstacleResult {
    /// The demonstrations.
    pub demonstrations: DemoPlot,
    /// One entry per test height.
    pub heights: Vec<HeightResult>,
    /// Each frame's mixture and regression.
    pub frames: Vec<FramePlot>,
    /// The model's size in numbers stored.
    pub model_size: ModelSize,
}

/// `obstacle-avoidance`: train on some wall heights, test on others.
pub fn obstacle_avoidance(params: &ObstacleParams) -> Result<ObstacleResult, TaskError> {
    if params.training_heights.is_empty() {
        return Err(TaskError::Setting("training_heights is empty: give at least one height".into()));
    }
    let learn = params.learn.check()?;
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let (demos, _) =
        obstacle::demonstrations(params.n_demonstrations, &params.training_heights, &HumanMotion::default(), &mut rng);
    let model = TaskModel::learn(&demos, &learn)?;
    let rp = ReproduceParams::for_model(&model);
    let mut heights = Vec::new();
    for &h in &params.test_heights {
        let mut hr = HeightResult {
            height: h,
            clearance: vec![],
            goal_distance: vec![],
            success_rate: 0.0,
            example: RunPlot { path: vec![], objects_initial: vec![], objects_final: vec![] },
        };
        let mut ok = 0;
        for r in 0..params.runs_per_height {
            let c = obstacle::random_config(h, &mut rng);
            let objs = model.object_positions(&[("start", &c.start), ("top", &c.top()), ("goal", &c.goal)])?;
            let rep = model.reproduce(&rp, &c.start, &objs)?;
            let out = obstacle::evaluate(&rep, &c);
            hr.clearance.push(out.clearance);
            hr.goal_distance.push(out.goal_distance);
            ok += usize::from(out.success);
            if r == 0 {
                hr.example = run_plot(&rep);
            }
        }
        hr.success_rate = ok as f64 / params.runs_per_height.max(1) as f64;
        heights.push(hr);
    }
    Ok(ObstacleResult {
        demonstrations: demo_plot(&demos),
        heights,
        frames: frame_plots(&model)?,
        model_size: model.numbers_stored(),
    })
}

/// Settings of `gmm-components` (figures 2.19 and 2.20).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GmmComponentsParams {
    /// Seed.
    pub seed: u64,
    /// Demonstrations of the mouse task (default 3).
    pub n_demonstrations: usize,
    /// K values compared (default 1 to 5: the thesis's 2 and 3, and around them, so each
    /// rule's pick can be read against how every K reproduces).
    pub compared: Vec<usize>,
    /// Range the rules choose from (default 1..=8).
    pub bic_range: (usize, usize),
    /// Test configurations per K (default 30).
    pub n_tests: usize,
    /// Whether the compared models also learn key-point constraints (default false: the
    /// figures show what the mixture alone does with K; with the key points of
    /// [`LearnParams::key_points`] the File and the Bin are met at every K, K = 2 included).
    #[serde(default)]
    pub key_points: bool,
}

impl Default for GmmComponentsParams {
    fn default() -> Self {
        Self {
            seed: 4,
            n_demonstrations: 3,
            compared: vec![1, 2, 3, 4, 5],
            bic_range: (1, 8),
            n_tests: 30,
            key_points: false,
        }
    }
}

/// One K's model and performance.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ComponentsArm {
    /// K per frame (for BIC, what it chose per frame).
    pub label: String,
    /// Per frame mixture and regression (ellipses and band).
    pub frames: Vec<FramePlot>,
    /// Fraction of test configurations (new object positions) whose reproduction succeeded.
    pub success_rate: f64,
    /// Mean closest approach to the File.
    pub mean_file_distance: f64,
    /// Mean final distance to the Bin.
    pub mean_bin_distance: f64,
    /// Thesis 2.1.5's measure ([`band_fit`]): how the GMR band fits the training
    /// demonstrations, under the model's own frame covariance (the band of the figures and of
    /// the fusion).
    pub band: BandFit,
    /// The same under the moment-matched GMR covariance (the mixture's own spread).
    pub band_moment_matched: BandFit,
    /// The model's size in numbers stored.
    pub model_size: ModelSize,
}

/// Points of the time grid [`band_fit`] measures the width on (as the figures' band).
pub const BAND_GRID: usize = 101;

/// How a model's GMR bands fit its training demonstrations, per frame: coverage and width.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BandFit {
    /// Per frame, the fraction of its `(s, c)` training samples inside its band.
    pub coverage: Vec<f64>,
    /// Per frame, its band width.
    pub width: Vec<f64>,
    /// Training samples per frame.
    pub n_samples: usize,
}

impl BandFit {
    /// Coverage pooled over the frames (every frame has the same number of samples).
    pub fn pooled_coverage(&self) -> f64 {
        self.coverage.iter().sum::<f64>() / self.coverage.len().max(1) as f64
    }

    /// Width averaged over the frames.
    pub fn mean_width(&self) -> f64 {
        self.width.iter().sum::<f64>() / self.width.len().max(1) as f64
    }
}

/// The GMR band of each of `model`'s frames against the data it was fitted to (thesis
/// section 2.1.5, figures 2.19 and 2.20: does the regressed band account for the
/// demonstrations?), with the covariance combined by `rule`.
///
/// * **Samples**: frame n's training data `(s, c_n(s))` of every demonstration, aligned
///   as the model was learned (`aligned`), at the aligned times `s in [0, 1]` (the rest
///   padding outside `[0, 1]` repeats the end samples and is left out).
/// * **Coverage**: a sample is inside the band when
///   `(c - m(s))^T S(s)^-1 (c - m(s)) <= chi2_{D,0.95}` ([`crate::gmr::chi2_95`]), `m` and
///   `S` the frame's GMR mean and covariance at its time and `D` the position dimensions
///   (the band would hold 95% of samples drawn from the regression itself).
/// * **Width**: the mean over [`BAND_GRID`] evenly spaced times in `[0, 1]` of
///   `sqrt(trace S(s))`, in workspace units.
pub fn band_fit(model: &TaskModel, aligned: &AlignedDemonstrations, rule: GmrCovariance) -> Result<BandFit, TaskError> {
    let grid: Vec<Vec<f64>> = (0..BAND_GRID).map(|j| vec![j as f64 / (BAND_GRID - 1) as f64]).collect();
    let mut fit = BandFit { coverage: vec![], width: vec![], n_samples: 0 };
    for (o, frame) in model.frames().iter().enumerate() {
        let wrap = |source| TaskError::Gmr { frame: frame.object.clone(), source };
        let samples = crate::task::frame_samples(aligned, model.frame_kind(), o, 0.0);
        fit.n_samples = samples.n_samples();
        fit.coverage.push(frame.gmr.band_coverage(&samples, rule).map_err(wrap)?);
        fit.width.push(frame.gmr.band_width(&grid, rule).map_err(wrap)?);
    }
    Ok(fit)
}

/// Results of `gmm-components`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GmmComponentsResult {
    /// The demonstrations.
    pub demonstrations: DemoPlot,
    /// One arm per compared K, then the BIC choice.
    pub arms: Vec<ComponentsArm>,
    /// K chosen by BIC in each frame.
    pub bic_choice: Vec<usize>,
    /// K chosen by leave-one-demonstration-out cross-validation in each frame.
    pub cv_choice: Vec<usize>,
    /// Per frame, the scores both rules saw, the effective samples and the cap on K.
    pub k_choices: Vec<KChoice>,
}

/// How a model's reproductions did over test configurations of the mouse task.
struct Tally {
    success_rate: f64,
    mean_file_distance: f64,
    mean_bin_distance: f64,
}

/// Reproduces `model` in every test configuration, scoring each with [`mouse::evaluate`] and
/// handing each reproduction to `each` (test index, configuration, reproduction, score).
fn reproduce_tests(
    model: &TaskModel,
    tests: &[mouse::Config],
    mut each: impl FnMut(usize, &mouse::Config, &crate::task::Reproduction, &mouse::Outcome),
) -> Result<Tally, TaskError> {
    let rp = ReproduceParams::for_model(model);
    let (mut ok, mut fd, mut bd) = (0, 0.0, 0.0);
    for (t, c) in tests.iter().enumerate() {
        let objs = model.object_positions(&[("file", &c.file), ("bin", &c.bin)])?;
        let rep = model.reproduce(&rp, &c.start, &objs)?;
        let out = mouse::evaluate(&rep);
        ok += usize::from(out.success);
        fd += out.file_distance;
        bd += out.bin_distance;
        each(t, c, &rep, &out);
    }
    let n = tests.len().max(1) as f64;
    Ok(Tally { success_rate: ok as f64 / n, mean_file_distance: fd / n, mean_bin_distance: bd / n })
}

/// `gmm-components`: K = 2 against K = 3 (and what BIC picks) on the same demonstrations.
pub fn gmm_components(params: &GmmComponentsParams) -> Result<GmmComponentsResult, TaskError> {
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let (demos, _) = mouse::demonstrations(params.n_demonstrations, &HumanMotion::default(), &mut rng);
    let tests: Vec<mouse::Config> = (0..params.n_tests).map(|_| mouse::random_config(&mut rng)).collect();
    let mut choices: Vec<(String, Components)> =
        params.compared.iter().map(|&k| (format!("K={k}"), Components::Fixed(k))).collect();
    let (min, max) = params.bic_range;
    choices.push(("BIC".into(), Components::Bic { min, max }));
    choices.push(("CV".into(), Components::CrossValidated { min, max }));
    let mut arms = Vec::new();
    let mut bic_choice = Vec::new();
    let mut cv_choice = Vec::new();
    let mut k_choices = Vec::new();
    for (label, components) in choices {
        let unchecked = LearnParams { components, key_points: params.key_points, ..LearnParams::default() };
        let learn = unchecked.check()?;
        let model = TaskModel::learn(&demos, &learn)?;
        let aligned = align(&demos, unchecked.alignment)?;
        let own = band_fit(&model, &aligned, model.frame_covariance())?;
        let matched = band_fit(&model, &aligned, GmrCovariance::MomentMatched)?;
        let ks: Vec<usize> = model.frames().iter().map(|f| f.gmm.n_components()).collect();
        match components {
            Components::Bic { .. } => {
                bic_choice = ks;
                k_choices = model.frames().iter().filter_map(|f| f.choice.clone()).collect();
            }
            Components::CrossValidated { .. } => cv_choice = ks,
            Components::Fixed(_) => {}
        }
        let tally = reproduce_tests(&model, &tests, |_, _, _, _| {})?;
        arms.push(ComponentsArm {
            label,
            frames: frame_plots(&model)?,
            success_rate: tally.success_rate,
            mean_file_distance: tally.mean_file_distance,
            mean_bin_distance: tally.mean_bin_distance,
            band: own,
            band_moment_matched: matched,
            model_size: model.numbers_stored(),
        });
    }
    Ok(GmmComponentsResult { demonstrations: demo_plot(&demos), arms, bic_choice, cv_choice, k_choices })
}

/// Settings of `demo-outlier` (thesis 2.1.5, "Choice of Demonstrations", figure 2.21).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DemoOutlierParams {
    /// Seed of demonstrations and test configurations.
    pub seed: u64,
    /// The outlier's carry detour, in workspace units towards the top of the screen
    /// ([`mouse::demonstrate_detour`]; default 30, 30% of the workspace).
    pub detour: f64,
    /// Demonstrations added to the outlier set (default 3): in the gap arm with detours
    /// evenly spaced between the usual route and the outlier's (7.5, 15, 22.5 by default),
    /// in the control arm along the usual route.
    pub n_added: usize,
    /// Test configurations (new File, Bin and start), the same for every arm (default 50).
    pub n_tests: usize,
    /// Reproductions kept for the plot per arm (default 3).
    pub n_plotted: usize,
    /// A reproduction runs through a gap when some part of it is farther than this from
    /// every demonstrated route ([`mouse::route_distance`]; default 6 units, a fifth of the
    /// default detour, three success radii).
    pub gap_distance: f64,
    /// Learning settings.
    pub learn: LearnParams,
    /// The simulated person.
    pub motion: HumanMotion,
}

impl Default for DemoOutlierParams {
    fn default() -> Self {
        Self {
            seed: 7,
            detour: 30.0,
            n_added: 3,
            n_tests: 50,
            n_plotted: 3,
            gap_distance: 6.0,
            learn: LearnParams::default(),
            motion: HumanMotion::default(),
        }
    }
}

/// Arm names of `demo-outlier`, in order.
pub const DEMO_OUTLIER_ARMS: [&str; 4] =
    ["3 similar", "3 with an outlier", "outlier + 3 in the gap", "outlier + 3 similar"];

/// One set of demonstrations of `demo-outlier` and how its model did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OutlierArm {
    /// One of [`DEMO_OUTLIER_ARMS`].
    pub label: String,
    /// Carry detour of each demonstration (0: the usual route).
    pub detours: Vec<f64>,
    /// Fraction of test configurations whose reproduction reached the File, then the Bin.
    pub success_rate: f64,
    /// Mean closest approach to the File.
    pub mean_file_distance: f64,
    /// Mean final distance to the Bin.
    pub mean_bin_distance: f64,
    /// How the band fits the training samples ([`band_fit`], the model's frame covariance).
    pub band: BandFit,
    /// The model's size in numbers stored.
    pub model_size: ModelSize,
    /// Per test: [`mouse::route_distance`] of the reproduction from the routes of this arm's
    /// demonstrations (their detours) in the test configuration.
    pub route_distance: Vec<f64>,
    /// Per test: [`mouse::route_distance`] from the usual route alone.
    pub usual_route_distance: Vec<f64>,
    /// Fraction of tests whose `route_distance` exceeds `gap_distance`: the reproduction
    /// runs, somewhere, where no demonstration went.
    pub gap_rate: f64,
    /// Per test: [`mouse::carry_route_distance`] from this arm's demonstrated carries.
    pub carry_route_distance: Vec<f64>,
    /// Fraction of tests whose `carry_route_distance` exceeds `gap_distance`.
    pub carry_gap_rate: f64,
    /// The demonstrations.
    pub demonstrations: DemoPlot,
    /// The first few reproductions.
    pub runs: Vec<RunPlot>,
    /// Each frame's mixture and regression.
    pub frames: Vec<FramePlot>,
}

/// Results of `demo-outlier`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DemoOutlierResult {
    /// One per [`DEMO_OUTLIER_ARMS`].
    pub arms: Vec<OutlierArm>,
}

/// `demo-outlier`: three similar demonstrations against the same set with one carried the
/// long way round ([`mouse::demonstrate_detour`]), and that set with more demonstrations in
/// the gap between the two routes (or, as a control, more along the usual route).
///
/// Paired by construction: the arms share the first two usual demonstrations; the outlier
/// replaces the third; the gap arm adds `n_added` demonstrations with detours evenly spaced
/// strictly between 0 and the outlier's; the control arm adds `n_added` usual ones. Every
/// detoured demonstration is drawn with [`mouse::random_config_with_headroom`]; every arm is
/// tested on the same configurations.
pub fn demo_outlier(params: &DemoOutlierParams) -> Result<DemoOutlierResult, TaskError> {
    if !(params.detour.is_finite() && params.detour > 0.0) {
        return Err(TaskError::Setting(format!("detour = {}: use a positive distance", params.detour)));
    }
    if !(params.gap_distance.is_finite() && params.gap_distance > 0.0) {
        return Err(TaskError::Setting(format!("gap_distance = {}: use a positive distance", params.gap_distance)));
    }
    let unchecked = params.learn.clone();
    let learn = unchecked.check()?;
    let motion = &params.motion;
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let demo = |id: usize, detour: f64, rng: &mut ChaCha8Rng| {
        if detour == 0.0 {
            let c = mouse::random_config(rng);
            mouse::demonstrate(&id.to_string(), &c, motion, rng)
        } else {
            let c = mouse::random_config_with_headroom(detour, rng);
            mouse::demonstrate_detour(&id.to_string(), &c, detour, motion, rng)
        }
    };
    let shared: Vec<_> = (1..=2).map(|i| demo(i, 0.0, &mut rng)).collect();
    // The third demonstration and the outlier: the same configuration and the same person's
    // draws (bow, tremor, timing), one carried the usual way, one the long way round.
    let third_config = mouse::random_config_with_headroom(params.detour, &mut rng);
    let mut twin = rng.clone();
    let third = mouse::demonstrate("3", &third_config, motion, &mut rng);
    let outlier = mouse::demonstrate_detour("3", &third_config, params.detour, motion, &mut twin);
    let n = params.n_added;
    let gap: Vec<f64> = (1..=n).map(|i| params.detour * i as f64 / (n + 1) as f64).collect();
    let fillers: Vec<_> = gap.iter().enumerate().map(|(i, &d)| demo(4 + i, d, &mut rng)).collect();
    let usual: Vec<_> = (0..n).map(|i| demo(4 + i, 0.0, &mut rng)).collect();
    let tests: Vec<mouse::Config> = (0..params.n_tests).map(|_| mouse::random_config(&mut rng)).collect();

    let with = |extra: &[crate::demo::Demonstration]| {
        let mut v = shared.clone();
        v.extend_from_slice(extra);
        v
    };
    let mut outlier_gap = vec![outlier.clone()];
    outlier_gap.extend(fillers);
    let mut outlier_usual = vec![outlier.clone()];
    outlier_usual.extend(usual);
    let mut gap_detours = vec![0.0, 0.0, params.detour];
    gap_detours.extend(&gap);
    let sets = [
        (with(&[third]), vec![0.0; 3]),
        (with(std::slice::from_ref(&outlier)), vec![0.0, 0.0, params.detour]),
        (with(&outlier_gap), gap_detours),
        (with(&outlier_usual), [vec![0.0, 0.0, params.detour], vec![0.0; n]].concat()),
    ];
    let names: Vec<String> = mouse::OBJECTS.iter().map(|s| s.to_string()).collect();
    let mut arms = Vec::new();
    for ((set, detours), label) in sets.into_iter().zip(DEMO_OUTLIER_ARMS) {
        let demos = Demonstrations::new(2, names.clone(), set)?;
        let model = TaskModel::learn(&demos, &learn)?;
        let aligned = align(&demos, unchecked.alignment)?;
        let band = band_fit(&model, &aligned, model.frame_covariance())?;
        let mut distinct = detours.clone();
        distinct.sort_by(f64::total_cmp);
        distinct.dedup();
        let (mut route_distance, mut usual_route_distance, mut runs) = (vec![], vec![], vec![]);
        let mut carry_route_distance = vec![];
        let tally = reproduce_tests(&model, &tests, |t, c, rep, _| {
            route_distance.push(mouse::route_distance(&rep.positions, c, &distinct));
            usual_route_distance.push(mouse::route_distance(&rep.positions, c, &[0.0]));
            carry_route_distance.push(mouse::carry_route_distance(&rep.positions, c, &distinct));
            if t < params.n_plotted {
                runs.push(run_plot(rep));
            }
        })?;
        let n_tests = tests.len().max(1) as f64;
        let gaps = route_distance.iter().filter(|d| **d > params.gap_distance).count();
        arms.push(OutlierArm {
            label: label.to_string(),
            detours,
            success_rate: tally.success_rate,
            mean_file_distance: tally.mean_file_distance,
            mean_bin_distance: tally.mean_bin_distance,
            band,
            model_size: model.numbers_stored(),
            route_distance,
            usual_route_distance,
            gap_rate: gaps as f64 / n_tests,
            carry_gap_rate: carry_route_distance.iter().filter(|d| **d > params.gap_distance).count() as f64 / n_tests,
            carry_route_distance,
            demonstrations: demo_plot(&demos),
            runs,
            frames: frame_plots(&model)?,
        });
    }
    Ok(DemoOutlierResult { arms })
}

/// One reproduction on the Nao: the Cartesian path the model produced and the hand path
/// the arm followed when it was played back by inverse kinematics.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NaoRunPlot {
    /// The Cartesian reproduction (red) and the objects (+).
    pub reproduction: RunPlot,
    /// Hand positions reached by the arm (forward kinematics of the IK angles), in mm.
    pub hand_path: Vec<Vec<f64>>,
    /// Arm angles per point (radians, RShoulderPitch, RShoulderRoll, RElbowYaw, RElbowRoll, RWristYaw).
    pub joint_path: Vec<Vec<f64>>,
    /// IK tracking error per point, in mm.
    pub tracking_error: Vec<f64>,
}

fn nao_run_plot(rep: &crate::task::Reproduction, playback: &crate::kinematics::Playback) -> NaoRunPlot {
    NaoRunPlot {
        reproduction: run_plot(rep),
        hand_path: playback.positions.iter().map(|p| p.to_vec()).collect(),
        joint_path: playback.angles.iter().map(|q| q.to_vec()).collect(),
        tracking_error: playback.errors.clone(),
    }
}

/// Settings of `nao-reach` (figures 2.16 and 2.17).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NaoReachParams {
    /// Seed of demonstrations and test configurations.
    pub seed: u64,
    /// Kinesthetic demonstrations (default 20, as in the thesis).
    pub n_demonstrations: usize,
    /// New configurations tested (default 20).
    pub n_tests: usize,
    /// Runs kept for the plot (default 3).
    pub n_plotted: usize,
    /// Learning settings.
    pub learn: LearnParams,
    /// How the demonstrations are recorded.
    pub kinesthetic: Kinesthetic,
    /// Inverse kinematics of the playback's joint targets (default: [`IkParams::default`] with
    /// the wrist locked, as on the thesis's 21-joint robot).
    pub ik: IkParams,
    /// The joint servo the targets are played through ([`ServoParams::default`]).
    #[serde(default)]
    pub servo: ServoParams,
}

impl Default for NaoReachParams {
    fn default() -> Self {
        Self {
            seed: 5,
            n_demonstrations: 20,
            n_tests: 20,
            n_plotted: 3,
            learn: LearnParams::default(),
            kinesthetic: Kinesthetic::default(),
            ik: IkParams { lock_wrist: true, ..IkParams::default() },
            servo: ServoParams::default(),
        }
    }
}

/// Results of `nao-reach`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NaoReachResult {
    /// Per test: closest approach of the arm's hand to the object, in mm.
    pub object_distance: Vec<f64>,
    /// Per test: final distance of the arm's hand to the target, in mm.
    pub target_distance: Vec<f64>,
    /// Per test: the hand came within `nao::reach::SUCCESS_RADIUS` of the object, then ended within it of the target.
    pub success: Vec<bool>,
    /// Fraction of successes (judged on the played-back hand path).
    pub success_rate: f64,
    /// Fraction of successes of the Cartesian reproductions before playback.
    pub cartesian_success_rate: f64,
    /// Tracking error of the servoed hand against the planned path over every point of every test, in mm.
    pub ik_error: ErrorStats,
    /// The demonstrations (hand paths from the recordings).
    pub demonstrations: DemoPlot,
    /// Object positions of the demonstrations (figure 2.16's +).
    pub training_objects: Vec<Vec<f64>>,
    /// Object positions of the tests (figure 2.16's *, with `success`).
    pub test_objects: Vec<Vec<f64>>,
    /// The first few runs.
    pub runs: Vec<NaoRunPlot>,
    /// Each frame's mixture and regression.
    pub frames: Vec<FramePlot>,
    /// The model's size in numbers stored.
    pub model_size: ModelSize,
}

/// `nao-reach`: 20 kinesthetic demonstrations of reach-and-carry on the right arm, then
/// reproductions for new object and target positions, played back by inverse kinematics.
pub fn nao_reach(params: &NaoReachParams) -> Result<NaoReachResult, TaskError> {
    let learn = params.learn.check()?;
    let ik = params.ik.check()?;
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let (demos, configs) = nao::reach::demonstrations(params.n_demonstrations, &params.kinesthetic, &mut rng)?;
    let model = TaskModel::learn(&demos, &learn)?;
    let rp = ReproduceParams::for_model(&model);
    let start = nao::reach::start();
    let mut result = NaoReachResult {
        object_distance: vec![],
        target_distance: vec![],
        success: vec![],
        success_rate: 0.0,
        cartesian_success_rate: 0.0,
        ik_error: ErrorStats::of(&[]),
        demonstrations: demo_plot(&demos),
        training_objects: configs.iter().map(|c| c.object.to_vec()).collect(),
        test_objects: vec![],
        runs: vec![],
        frames: frame_plots(&model)?,
        model_size: model.numbers_stored(),
    };
    let (mut errors, mut cartesian_ok) = (Vec::new(), 0);
    for t in 0..params.n_tests {
        let c = nao::reach::random_config(&mut rng);
        let objs = model.object_positions(&[("object", &c.object), ("target", &c.target)])?;
        let rep = model.reproduce(&rp, &start, &objs)?;
        let cartesian: Vec<[f64; 3]> = rep.positions.iter().map(|p| [p[0], p[1], p[2]]).collect();
        cartesian_ok += usize::from(nao::reach::evaluate(&cartesian, &c).success);
        let playback = nao::play_back(&rep.positions, &ik, &params.servo)?;
        let out = nao::reach::evaluate(&playback.positions, &c);
        errors.extend_from_slice(&playback.errors);
        result.object_distance.push(out.object_distance);
        result.target_distance.push(out.target_distance);
        result.success.push(out.success);
        result.test_objects.push(c.object.to_vec());
        if t < params.n_plotted {
            result.runs.push(nao_run_plot(&rep, &playback));
        }
    }
    let n = params.n_tests.max(1) as f64;
    result.success_rate = result.success.iter().filter(|s| **s).count() as f64 / n;
    result.cartesian_success_rate = cartesian_ok as f64 / n;
    result.ik_error = ErrorStats::of(&errors);
    Ok(result)
}

/// Settings of `nao-obstacle` (figure 2.18).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NaoObstacleParams {
    /// Seed.
    pub seed: u64,
    /// Kinesthetic demonstrations (default 6, cycling through the training heights, as in the thesis).
    pub n_demonstrations: usize,
    /// Training heights in mm (default 50, 80, 120, 150).
    pub training_heights: Vec<f64>,
    /// Untrained test heights in mm (default 100, the thesis's test, and 65 and 135).
    pub test_heights: Vec<f64>,
    /// Runs per test height (default 10).
    pub runs_per_height: usize,
    /// Learning settings (default: [`LearnParams::default`] with plain resampling and 8
    /// components per frame; landmark alignment with 3 components, the mouse task's
    /// default, collided on every seed tried).
    pub learn: LearnParams,
    /// How the demonstrations are recorded.
    pub kinesthetic: Kinesthetic,
    /// Inverse kinematics of the playback's joint targets (default: wrist locked).
    pub ik: IkParams,
    /// The joint servo the targets are played through ([`ServoParams::default`]).
    #[serde(default)]
    pub servo: ServoParams,
}

impl Default for NaoObstacleParams {
    fn default() -> Self {
        Self {
            seed: 6,
            n_demonstrations: 6,
            training_heights: nao::obstacle::TRAINING_HEIGHTS.to_vec(),
            test_heights: vec![100.0, 65.0, 135.0],
            runs_per_height: 10,
            learn: LearnParams {
                alignment: Alignment::Resample { n_points: 100 },
                components: Components::Fixed(8),
                ..LearnParams::default()
            },
            kinesthetic: Kinesthetic::default(),
            ik: IkParams { lock_wrist: true, ..IkParams::default() },
            servo: ServoParams::default(),
        }
    }
}

/// Runs of `nao-obstacle` at one test height.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NaoHeightResult {
    /// Box height, in mm.
    pub height: f64,
    /// Per run: clearance of the arm's hand path (smallest signed distance to the box, mm; negative = collision).
    pub clearance: Vec<f64>,
    /// Per run: clearance of the Cartesian reproduction before playback, in mm.
    pub cartesian_clearance: Vec<f64>,
    /// Per run: clearance of the forearm and hand links as capsules
    /// ([`nao::obstacle::arm_clearance`]), in mm.
    pub arm_clearance: Vec<f64>,
    /// Per run: final distance of the hand to the goal, in mm.
    pub goal_distance: Vec<f64>,
    /// Per run: the hand point and the links cleared the box and the hand ended within
    /// `nao::obstacle::GOAL_RADIUS` of the goal.
    pub success: Vec<bool>,
    /// Fraction of successes.
    pub success_rate: f64,
    /// Tracking error of the servoed hand against the planned path over every point of every run at this height, in mm.
    pub ik_error: ErrorStats,
    /// The first run, for the figure.
    pub example: NaoRunPlot,
}

/// Results of `nao-obstacle`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NaoObstacleResult {
    /// The demonstrations.
    pub demonstrations: DemoPlot,
    /// Demonstrations the careful demonstrator refused and gave again because a link came
    /// within `nao::obstacle::DEMONSTRATION_MARGIN` of the box.
    pub demonstrations_refused: usize,
    /// The smallest link clearance of a kept demonstration, in mm.
    pub demonstration_arm_clearance: f64,
    /// One entry per test height.
    pub heights: Vec<NaoHeightResult>,
    /// Each frame's mixture and regression.
    pub frames: Vec<FramePlot>,
    /// The model's size in numbers stored.
    pub model_size: ModelSize,
}

/// `nao-obstacle`: train the arm over boxes of 5, 8, 12 and 15 cm, test over other heights.
pub fn nao_obstacle(params: &NaoObstacleParams) -> Result<NaoObstacleResult, TaskError> {
    if params.training_heights.is_empty() {
        return Err(TaskError::Setting("training_heights is empty: give at least one height".into()));
    }
    if let Some(h) = params.training_heights.iter().chain(&params.test_heights).find(|h| !(h.is_finite() && **h > 0.0))
    {
        return Err(TaskError::Setting(format!("box height {h} must be finite and positive (in mm)")));
    }
    let learn = params.learn.check()?;
    let ik = params.ik.check()?;
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let given = nao::obstacle::demonstrations(
        params.n_demonstrations,
        &params.training_heights,
        &params.kinesthetic,
        &mut rng,
    )?;
    let demos = given.demos;
    let model = TaskModel::learn(&demos, &learn)?;
    let rp = ReproduceParams::for_model(&model);
    let mut heights = Vec::new();
    for &h in &params.test_heights {
        let mut hr = NaoHeightResult {
            height: h,
            clearance: vec![],
            cartesian_clearance: vec![],
            arm_clearance: vec![],
            goal_distance: vec![],
            success: vec![],
            success_rate: 0.0,
            ik_error: ErrorStats::of(&[]),
            example: NaoRunPlot {
                reproduction: RunPlot { path: vec![], objects_initial: vec![], objects_final: vec![] },
                hand_path: vec![],
                joint_path: vec![],
                tracking_error: vec![],
            },
        };
        let mut errors = Vec::new();
        for r in 0..params.runs_per_height {
            let c = nao::obstacle::random_config(h, &mut rng);
            let objs = model.object_positions(&[("start", &c.start), ("top", &c.top()), ("goal", &c.goal)])?;
            let rep = model.reproduce(&rp, &c.start, &objs)?;
            let cartesian: Vec<[f64; 3]> = rep.positions.iter().map(|p| [p[0], p[1], p[2]]).collect();
            hr.cartesian_clearance.push(nao::obstacle::evaluate(&cartesian, &c).clearance);
            let playback = nao::play_back(&rep.positions, &ik, &params.servo)?;
            let out = nao::obstacle::evaluate(&playback.positions, &c);
            let arm = nao::obstacle::arm_clearance(&playback.angles, &c);
            errors.extend_from_slice(&playback.errors);
            hr.clearance.push(out.clearance);
            hr.arm_clearance.push(arm);
            hr.goal_distance.push(out.goal_distance);
            hr.success.push(out.success && arm > 0.0);
            if r == 0 {
                hr.example = nao_run_plot(&rep, &playback);
            }
        }
        hr.success_rate = hr.success.iter().filter(|s| **s).count() as f64 / params.runs_per_height.max(1) as f64;
        hr.ik_error = ErrorStats::of(&errors);
        heights.push(hr);
    }
    Ok(NaoObstacleResult {
        demonstrations: demo_plot(&demos),
        demonstrations_refused: given.refused,
        demonstration_arm_clearance: given.least_clearance,
        heights,
        frames: frame_plots(&model)?,
        model_size: model.numbers_stored(),
    })
}

/// Settings of `rotated-objects` (thesis 2.1.6, limitation 2: objects have an orientation).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RotatedObjectsParams {
    /// Seed of demonstrations and test placements.
    pub seed: u64,
    /// Demonstrations (default 8; with 5 the thesis's model missed the gate in a third of the
    /// placements even unturned, and 8 brought it above 90%).
    pub n_demonstrations: usize,
    /// The dock's heading in the demonstrations is drawn uniformly within this many degrees
    /// of 0 (default 10): the person always docks from roughly the same side.
    pub demo_heading_spread_degrees: f64,
    /// The dock is turned by each of these angles from the demonstrations' mean heading at
    /// reproduction (default 0, 30, 60, 90, 135, 180 degrees).
    pub rotations_degrees: Vec<f64>,
    /// Test placements (default 30), the same at every angle, the dock turned about its position.
    pub n_tests: usize,
    /// Reproductions kept for the figure (default 3), at `plotted_rotation_degrees`.
    pub n_plotted: usize,
    /// The rotation whose reproductions are kept for the figure (default 90).
    pub plotted_rotation_degrees: f64,
    /// Learning settings of both arms (default: the thesis's model with 5 components per
    /// frame: start, the way to the gate, the pause there, the way in, the rest in the dock);
    /// each arm sets its own `frame_kind`.
    pub learn: LearnParams,
    /// The simulated person.
    pub motion: HumanMotion,
}

impl Default for RotatedObjectsParams {
    fn default() -> Self {
        Self {
            seed: 7,
            n_demonstrations: 8,
            demo_heading_spread_degrees: 10.0,
            rotations_degrees: vec![0.0, 30.0, 60.0, 90.0, 135.0, 180.0],
            n_tests: 30,
            n_plotted: 3,
            plotted_rotation_degrees: 90.0,
            learn: LearnParams { components: Components::Fixed(5), ..LearnParams::default() },
            motion: HumanMotion::default(),
        }
    }
}

/// The arms of `rotated-objects`, in order: the thesis's translation-only frames, then
/// frames that turn with their objects (the thesis's per-frame mixtures), then the joint
/// TP-GMM on the same oriented frames (our comparison, [`ModelKind::TpGmm`], with the
/// learning settings' K).
pub const ROTATED_OBJECTS_ARMS: [(&str, FrameKind, ModelKind); 3] = [
    ("translation-only frames (thesis)", FrameKind::Translation, ModelKind::PerFrame),
    ("oriented frames, per-frame GMMs (extension)", FrameKind::Oriented, ModelKind::PerFrame),
    ("joint TP-GMM, oriented frames (ours)", FrameKind::Oriented, ModelKind::TpGmm),
];

/// One arm's runs at one rotation of the dock.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RotationResult {
    /// How far the dock was turned from the demonstrations' mean heading, in degrees.
    pub rotation_degrees: f64,
    /// Per test: closest approach to the gate.
    pub gate_distance: Vec<f64>,
    /// Per test: final distance to the dock.
    pub dock_distance: Vec<f64>,
    /// Per test: how far the way in was from straight in, in degrees.
    pub approach_error_degrees: Vec<f64>,
    /// Per test: success ([`dock::evaluate`]).
    pub success: Vec<bool>,
    /// Fraction of successes.
    pub success_rate: f64,
}

/// One arm of `rotated-objects`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RotatedArm {
    /// One of [`ROTATED_OBJECTS_ARMS`]' names.
    pub label: String,
    /// The arm's frames.
    pub frame_kind: FrameKind,
    /// One entry per rotation, in the order of `rotations_degrees`.
    pub rotations: Vec<RotationResult>,
    /// The model's size in numbers stored.
    pub model_size: ModelSize,
    /// The first reproductions at `plotted_rotation_degrees`.
    pub runs: Vec<RunPlot>,
    /// The gates of those runs (drawn with the objects).
    pub gates: Vec<Vec<f64>>,
    /// Each frame's mixture and regression (in the frame's own coordinates).
    pub frames: Vec<FramePlot>,
}

/// Results of `rotated-objects`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RotatedObjectsResult {
    /// The demonstrations (both arms learn from them).
    pub demonstrations: DemoPlot,
    /// Per demonstration, its gate (where the dock faced).
    pub demonstration_gates: Vec<Vec<f64>>,
    /// The arms, in the order of [`ROTATED_OBJECTS_ARMS`].
    pub arms: Vec<RotatedArm>,
}

/// `rotated-objects`: a person docks at an oriented object, always from roughly the same side;
/// at reproduction the dock is turned by each of `rotations_degrees`. The thesis's frames
/// (translation only) and oriented frames learn from the same demonstrations and are tested
/// on the same placements.
pub fn rotated_objects(params: &RotatedObjectsParams) -> Result<RotatedObjectsResult, TaskError> {
    if params.n_demonstrations == 0 || params.n_tests == 0 {
        return Err(TaskError::Setting("n_demonstrations and n_tests must be at least 1".into()));
    }
    if !(params.demo_heading_spread_degrees.is_finite() && (0.0..=180.0).contains(&params.demo_heading_spread_degrees))
    {
        return Err(TaskError::Setting(format!(
            "demo_heading_spread_degrees = {}: use an angle in [0, 180]",
            params.demo_heading_spread_degrees
        )));
    }
    if params.rotations_degrees.is_empty() || params.rotations_degrees.iter().any(|a| !a.is_finite()) {
        return Err(TaskError::Setting("rotations_degrees needs at least one finite angle".into()));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let (demos, configs) = dock::demonstrations(
        params.n_demonstrations,
        params.demo_heading_spread_degrees.to_radians(),
        &params.motion,
        &mut rng,
    );
    let tests: Vec<dock::Config> = (0..params.n_tests).map(|_| dock::random_config(0.0, &mut rng)).collect();
    let mut arms = Vec::new();
    for (label, frame_kind, model) in ROTATED_OBJECTS_ARMS {
        let learn = LearnParams { frame_kind, model, ..params.learn.clone() }.check()?;
        let model = TaskModel::learn(&demos, &learn)?;
        let rp = ReproduceParams::for_model(&model);
        let mut arm = RotatedArm {
            label: label.into(),
            frame_kind,
            rotations: vec![],
            model_size: model.numbers_stored(),
            runs: vec![],
            gates: vec![],
            frames: frame_plots(&model)?,
        };
        for &degrees in &params.rotations_degrees {
            let mut r = RotationResult {
                rotation_degrees: degrees,
                gate_distance: vec![],
                dock_distance: vec![],
                approach_error_degrees: vec![],
                success: vec![],
                success_rate: 0.0,
            };
            for (t, base) in tests.iter().enumerate() {
                let c = base.turned(degrees.to_radians());
                let objs = model
                    .object_positions(&[("start", &c.start), ("dock", &c.dock)])?
                    .with_angles(&[0.0, c.heading])?;
                let rep = model.reproduce(&rp, &c.start, &objs)?;
                let out = dock::evaluate(&rep.positions, &c);
                r.gate_distance.push(out.gate_distance);
                r.dock_distance.push(out.dock_distance);
                r.approach_error_degrees.push(out.approach_error_degrees);
                r.success.push(out.success);
                if degrees == params.plotted_rotation_degrees && t < params.n_plotted {
                    arm.runs.push(run_plot(&rep));
                    arm.gates.push(c.gate().to_vec());
                }
            }
            r.success_rate = r.success.iter().filter(|s| **s).count() as f64 / r.success.len() as f64;
            arm.rotations.push(r);
        }
        arms.push(arm);
    }
    Ok(RotatedObjectsResult {
        demonstrations: demo_plot(&demos),
        demonstration_gates: configs.iter().map(|c| c.gate().to_vec()).collect(),
        arms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_mouse_task_runs_and_fills_the_plot_data() {
        // A tiny run yields metrics for every test and the data for the figure.
        let p = MouseTaskParams { n_tests: 4, demonstration_counts: vec![4], ..MouseTaskParams::default() };
        let r = mouse_task(&p).unwrap();
        assert_eq!(r.arms[0].success.len(), 4);
        assert_eq!(r.arms[0].runs.len(), 3);
        assert_eq!(r.arms[0].frames.len(), 2);
        assert_eq!(r.arms[0].demonstrations.paths.len(), 4);
        // The thesis's arm, the key points, then the TP-GMM of K = 3 and 4, on the same
        // demonstrations and tests; the TP-GMM's frames share one set of weights.
        let models: Vec<ArmModel> = r.arms.iter().map(|a| a.model).collect();
        assert_eq!(models, [ArmModel::Thesis, ArmModel::KeyPoints, ArmModel::TpGmm(3), ArmModel::TpGmm(4)]);
        for arm in &r.arms {
            assert_eq!((arm.success.len(), &arm.demonstrations), (4, &r.arms[0].demonstrations));
        }
        assert_eq!(r.arms[3].frames[0].weights, r.arms[3].frames[1].weights);
        assert_eq!(r.arms.iter().map(|a| a.model_size.parameters).collect::<Vec<_>>(), [58, 58, 56, 75]);
    }

    #[test]
    fn perturbations_fire_at_their_phases_and_report_the_steps_left() {
        // Every scenario's jump fires at the phase it names (or, for the File reached, not
        // before the path is near it), the steps left after it are counted, and a jump at
        // phase 1 leaves only settling steps (at most max_settle_steps = 100) while one at
        // phase 0.5 leaves more than the one at 0.95.
        let p = MousePerturbationParams {
            n_tests: 4,
            demonstration_counts: vec![3],
            tp_gmm_components: vec![],
            ..MousePerturbationParams::default()
        };
        let r = mouse_perturbation(&p).unwrap();
        assert_eq!(r.scenarios.len(), 6);
        let median_left = |sc: &PerturbationScenario| {
            let mut v: Vec<usize> = sc.steps_after_jump.iter().flatten().copied().collect();
            v.sort_unstable();
            v[v.len() / 2]
        };
        for (sc, (name, _, trigger)) in r.scenarios.iter().zip(perturbation_scenarios(p.file_move_phase)) {
            assert_eq!(sc.name, name);
            assert_eq!(sc.steps_after_jump.len(), 4);
            for (phase, left) in sc.jump_phase.iter().zip(&sc.steps_after_jump) {
                if let (Some(phase), Trigger::Phase(at)) = (phase, trigger) {
                    assert!(*phase >= at - 1e-12 && *phase < at + 0.05, "{name}: {phase}");
                }
                assert_eq!(phase.is_some(), left.is_some());
            }
            if matches!(trigger, Trigger::Phase(_) | Trigger::LastStep) {
                assert!(sc.jump_phase.iter().all(Option::is_some), "{name}");
            }
            if trigger == Trigger::LastStep {
                // The fixed-length run records the jump's step and one more: one step of motion
                // towards the moved Bin, as the thesis's leaves.
                assert!(sc.steps_after_jump.iter().all(|l| *l == Some(2)), "{:?}", sc.steps_after_jump);
            }
        }
        let by = |n: &str| r.scenarios.iter().find(|s| s.name == n).unwrap();
        assert!(by("bin-moved-at-phase-1").steps_after_jump.iter().flatten().all(|l| *l <= 100));
        assert!(median_left(by("bin-moved-at-phase-0.5")) > median_left(by("bin-moved-at-phase-0.95")));
    }

    #[test]
    fn perturbed_runs_follow_the_moved_objects() {
        // With 4 demonstrations, when the File jumps midway or the Bin halfway through the
        // task, every run reaches the File where it is then and ends within two success radii
        // (4 units) of where the Bin is at the end (the success rates are the experiment's),
        // with the thesis's model and with the joint TP-GMM of K = 4, whose scenarios follow the
        // thesis's in order.
        let p = MousePerturbationParams {
            n_tests: 10,
            demonstration_counts: vec![4],
            tp_gmm_components: vec![4],
            ..MousePerturbationParams::default()
        };
        let r = mouse_perturbation(&p).unwrap();
        assert_eq!(r.scenarios.len(), 12);
        assert!(r.scenarios[..6].iter().all(|s| s.model == ArmModel::Thesis));
        assert!(r.scenarios[6..].iter().all(|s| s.model == ArmModel::TpGmm(4) && s.model_size.parameters == 75));
        for sc in
            r.scenarios.iter().filter(|s| ["file-moved-midway", "bin-moved-at-phase-0.5"].contains(&s.name.as_str()))
        {
            assert!(
                sc.file_distance.iter().all(|d| *d <= mouse::SUCCESS_RADIUS),
                "{}: {:?}",
                sc.name,
                sc.file_distance
            );
            assert!(
                sc.bin_distance.iter().all(|d| *d <= 2.0 * mouse::SUCCESS_RADIUS),
                "{}: {:?}",
                sc.name,
                sc.bin_distance
            );
        }
    }

    #[test]
    fn four_demonstrations_solve_the_mouse_task() {
        // The target: with 4 demonstrations at least 95% of new configurations succeed.
        let p = MouseTaskParams { n_tests: 20, demonstration_counts: vec![4], ..MouseTaskParams::default() };
        let r = mouse_task(&p).unwrap();
        assert!(r.arms[0].success_rate >= 0.95, "{} {:?}", r.arms[0].success_rate, r.arms[0].file_distance);
    }

    #[test]
    fn obstacle_paths_clear_untrained_heights() {
        // Every run at the untrained heights 6.5, 10 and 13.5 clears the wall.
        let p = ObstacleParams { test_heights: vec![6.5, 10.0, 13.5], runs_per_height: 5, ..ObstacleParams::default() };
        let r = obstacle_avoidance(&p).unwrap();
        for h in &r.heights {
            assert!(h.clearance.iter().all(|c| *c > 0.0), "{}: {:?}", h.height, h.clearance);
        }
    }

    #[test]
    fn nao_reach_runs_and_fills_the_plot_data() {
        // A small run: every test is scored on the played-back hand path, with its IK error.
        let p = NaoReachParams { n_demonstrations: 8, n_tests: 3, n_plotted: 1, ..NaoReachParams::default() };
        let r = nao_reach(&p).unwrap();
        assert_eq!(r.success.len(), 3);
        assert_eq!(r.runs.len(), 1);
        assert_eq!(r.runs[0].hand_path.len(), r.runs[0].reproduction.path.len());
        assert!(r.ik_error.max.is_finite() && r.ik_error.max >= r.ik_error.mean);
        assert_eq!(r.training_objects.len(), 8);
    }

    #[test]
    fn nao_obstacle_arm_clears_the_untrained_10_cm_box() {
        // The thesis's experiment 5, played through the servo with the wrist locked: trained on
        // 5, 8, 12 and 15 cm by a demonstrator whose whole arm clears each box, the reproduction
        // over the untrained 10 cm box keeps the hand point and the forearm and hand capsules
        // off the box and ends at the goal on every run; the servo lags the plan (by more than
        // the IK tolerance, by less than 2 cm). With the demonstrator of before, which lifted
        // only the hand point 25-40 mm over the top, the links went through the box on every run.
        let p = NaoObstacleParams { test_heights: vec![100.0], runs_per_height: 4, ..NaoObstacleParams::default() };
        let r = nao_obstacle(&p).unwrap();
        assert!(r.demonstration_arm_clearance >= nao::obstacle::DEMONSTRATION_MARGIN);
        let h = &r.heights[0];
        assert!(h.clearance.iter().all(|c| *c > 0.0), "{:?}", h.clearance);
        assert!(h.goal_distance.iter().all(|d| *d <= nao::obstacle::GOAL_RADIUS), "{:?}", h.goal_distance);
        assert!(h.ik_error.max > 0.1 && h.ik_error.max < 20.0, "{:?}", h.ik_error);
        assert!(h.arm_clearance.iter().all(|c| *c > 0.0), "{:?}", h.arm_clearance);
        assert!(h.success.iter().all(|s| *s));
    }

    #[test]
    fn nao_obstacle_rejects_bad_heights() {
        // No training height, or a negative one, is refused with a message.
        let p = NaoObstacleParams { training_heights: vec![], ..NaoObstacleParams::default() };
        assert!(nao_obstacle(&p).is_err());
        let p = NaoObstacleParams { test_heights: vec![-3.0], ..NaoObstacleParams::default() };
        assert!(nao_obstacle(&p).is_err());
    }

    #[test]
    fn gmm_components_reports_both_rules_within_the_parameter_cap() {
        // The comparison returns the fixed K, then BIC's and cross-validation's arms; each
        // rule chose per frame within the cap (no mixture with more parameters than the
        // effective samples carry), and the effective count of 3 demonstrations is estimated:
        // more than 3 (one per demonstration), far fewer than the 300 aligned samples.
        let p = GmmComponentsParams { n_tests: 3, ..GmmComponentsParams::default() };
        let r = gmm_components(&p).unwrap();
        assert_eq!(r.arms.len(), p.compared.len() + 2);
        assert_eq!((r.bic_choice.len(), r.cv_choice.len(), r.k_choices.len()), (2, 2, 2));
        for (i, choice) in r.k_choices.iter().enumerate() {
            assert!(choice.n_effective > 3.0 && choice.n_effective < 100.0, "{choice:?}");
            assert!(crate::bic::n_parameters(choice.max_k, 3) as f64 <= 3.0 * choice.n_effective || choice.max_k == 1);
            assert!(r.bic_choice[i] <= choice.max_k && r.cv_choice[i] <= choice.max_k, "{choice:?}");
            assert_eq!(Some(r.bic_choice[i]), choice.bic_k());
        }
    }

    #[test]
    fn gmm_components_measures_each_band_against_its_training_samples() {
        // Every arm reports a coverage in [0, 1] and a positive width per frame; the pooled
        // numbers are the frames' means; and sum h_k^2 S_k is never wider than the
        // moment-matched covariance (h_k^2 <= h_k, and the spread of the means adds).
        let p = GmmComponentsParams { n_tests: 1, ..GmmComponentsParams::default() };
        let r = gmm_components(&p).unwrap();
        for arm in &r.arms {
            assert_eq!(arm.band.coverage.len(), 2, "{}", arm.label);
            assert!(arm.band.coverage.iter().all(|c| (0.0..=1.0).contains(c)), "{arm:?}");
            assert!(arm.band.width.iter().all(|w| *w > 0.0 && w.is_finite()), "{arm:?}");
            let pooled = arm.band.coverage.iter().sum::<f64>() / 2.0;
            assert!((arm.band.pooled_coverage() - pooled).abs() < 1e-12);
            assert!(arm.band.mean_width() <= arm.band_moment_matched.mean_width() + 1e-12, "{}", arm.label);
        }
    }

    #[test]
    fn demo_outlier_arms_hold_the_demonstrations_they_are_named_after() {
        // Four arms, paired: the outlier replaces the third demonstration, the gap arm adds
        // detours strictly between the routes, the control adds usual ones; every test is
        // scored in every arm, and the outlier's demonstration really runs off the usual route.
        let p = DemoOutlierParams { n_tests: 2, n_plotted: 1, ..DemoOutlierParams::default() };
        let r = demo_outlier(&p).unwrap();
        let labels: Vec<&str> = r.arms.iter().map(|a| a.label.as_str()).collect();
        assert_eq!(labels, DEMO_OUTLIER_ARMS);
        assert_eq!(r.arms[0].detours, [0.0; 3]);
        assert_eq!(r.arms[1].detours, [0.0, 0.0, 30.0]);
        assert_eq!(r.arms[2].detours, [0.0, 0.0, 30.0, 7.5, 15.0, 22.5]);
        assert_eq!(r.arms[3].detours, [0.0, 0.0, 30.0, 0.0, 0.0, 0.0]);
        for arm in &r.arms {
            assert_eq!(arm.route_distance.len(), 2);
            assert_eq!(arm.demonstrations.paths.len(), arm.detours.len());
            assert!((0.0..=1.0).contains(&arm.band.pooled_coverage()) && arm.band.mean_width() > 0.0, "{}", arm.label);
            // Distance to the nearest of several routes is at most that to the usual one.
            for (d, u) in arm.route_distance.iter().zip(&arm.usual_route_distance) {
                assert!(d <= u, "{}", arm.label);
            }
        }
        let (similar, outlier) = (&r.arms[0].demonstrations, &r.arms[1].demonstrations);
        assert_eq!(similar.paths[..2], outlier.paths[..2]);
        // The outlier is the third demonstration's twin: same configuration, same start.
        assert_eq!(similar.objects[2], outlier.objects[2]);
        assert_eq!(similar.paths[2][0], outlier.paths[2][0]);
        assert_ne!(similar.paths[2], outlier.paths[2]);
        let highest = |path: &[Vec<f64>]| path.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
        let o = &outlier.objects[2];
        assert!(highest(&outlier.paths[2]) > (o[0][1] + o[1][1]) / 2.0 + 20.0);
        assert!(demo_outlier(&DemoOutlierParams { detour: 0.0, ..DemoOutlierParams::default() }).is_err());
    }

    #[test]
    fn band_fit_counts_the_aligned_samples_without_the_rest_padding() {
        // The samples measured are the aligned demonstrations' points in [0, 1] (3 x 100),
        // not the padded ones the mixture also saw; a K = 1 band covers most of them.
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let (demos, _) = mouse::demonstrations(3, &HumanMotion::default(), &mut rng);
        let learn = LearnParams { components: Components::Fixed(1), key_points: false, ..LearnParams::default() };
        let model = TaskModel::learn(&demos, &learn.check().unwrap()).unwrap();
        let aligned = align(&demos, learn.alignment).unwrap();
        let fit = band_fit(&model, &aligned, GmrCovariance::MomentMatched).unwrap();
        assert_eq!(fit.n_samples, 300);
        assert_eq!(fit.coverage.len(), 2);
        assert!(fit.pooled_coverage() > 0.5, "{fit:?}");
    }

    #[test]
    fn rotated_objects_arms_share_tests_and_agree_when_nothing_is_turned() {
        // Both arms are scored at every angle on every test; with the demonstrated docks all
        // facing exactly 0 (no spread), the arms' models are the same at rotation 0, so their
        // scores there are equal; at 90 degrees the translation-only arm misses the gate by
        // more than the oriented one.
        let p = RotatedObjectsParams {
            n_tests: 4,
            rotations_degrees: vec![0.0, 90.0],
            demo_heading_spread_degrees: 0.0,
            ..RotatedObjectsParams::default()
        };
        let r = rotated_objects(&p).unwrap();
        assert_eq!(r.arms.len(), 3);
        let (t, o, joint) = (&r.arms[0], &r.arms[1], &r.arms[2]);
        assert_eq!((t.frame_kind, o.frame_kind), (FrameKind::Translation, FrameKind::Oriented));
        // The third arm is the joint TP-GMM on oriented frames: K = 5, (K-1) + 2 K 9 = 94
        // parameters against the per-frame model's 2 (4 + 15 + 30) = 98; it follows the turned
        // dock's gate as the per-frame oriented arm does (within 1 unit at 90 degrees).
        assert_eq!(joint.frame_kind, FrameKind::Oriented);
        assert_eq!((joint.model_size.parameters, o.model_size.parameters), (94, 98));
        assert!(mean_of(&joint.rotations[1].gate_distance) < 1.0, "{:?}", joint.rotations[1].gate_distance);
        for arm in &r.arms {
            assert!(arm.rotations.iter().all(|x| x.success.len() == 4));
            assert_eq!(arm.runs.len(), 3);
        }
        assert_eq!(t.rotations[0], o.rotations[0]);
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        assert!(mean(&t.rotations[1].gate_distance) > mean(&o.rotations[1].gate_distance) + 5.0);
        assert!(rotated_objects(&RotatedObjectsParams { rotations_degrees: vec![], ..p }).is_err());
    }

    fn mean_of(v: &[f64]) -> f64 {
        v.iter().sum::<f64>() / v.len() as f64
    }
}
