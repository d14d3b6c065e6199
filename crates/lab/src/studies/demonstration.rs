//! The demonstration study (thesis chapter 2): help-lfd's experiments run once per seed, each
//! split into arms (numbers of demonstrations, perturbation scenarios, obstacle heights, numbers
//! of components), with the trajectory and mixture figures the thesis shows.
//!
//! A seed's whole experiment runs once (the first arm to ask computes it, the others reuse it),
//! because help-lfd computes all arms of a seed from the same demonstrations.

use crate::bad_input::bad_input;
use crate::config::ExperimentConfig;
use crate::plot::demonstration::{self as lfd_plot, Scene};
use crate::runner::{CurveSpec, RunSummary, SeedResult, Study};
use help_lfd::experiments::{
    self, ArmModel, DemoOutlierParams, DemoPlot, FramePlot, GmmComponentsParams, MousePerturbationParams,
    MouseTaskParams, NaoObstacleParams, NaoReachParams, ObstacleParams, RotatedObjectsParams, RunPlot,
};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::sync::{Arc, Mutex, OnceLock};

/// The `[demonstration]` section of an experiment file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemonstrationSection {
    /// Which help-lfd experiment: mouse-task, mouse-perturbation, obstacle-avoidance, gmm-components,
    /// demo-outlier, nao-reach, nao-obstacle, rotated-objects.
    pub experiment: String,
    /// Success rate a seed must reach to count as reached (default 0.95).
    #[serde(default = "default_target")]
    pub target_success_rate: f64,
    /// Values laid over the experiment's default parameters (help-lfd's `*Params`).
    #[serde(default)]
    pub params: toml::Table,
}

fn default_target() -> f64 {
    0.95
}

/// The experiment, with its parameters.
#[derive(Debug, Clone)]
enum Experiment {
    MouseTask(MouseTaskParams),
    Perturbation(MousePerturbationParams),
    Obstacle(ObstacleParams),
    Components(GmmComponentsParams),
    Outlier(DemoOutlierParams),
    NaoReach(NaoReachParams),
    NaoObstacle(NaoObstacleParams),
    Rotated(RotatedObjectsParams),
}

/// One arm's share of a seed's run.
#[derive(Debug, Clone)]
struct ArmOutcome {
    metrics: BTreeMap<String, f64>,
    success_rate: f64,
    scene: Scene,
}

type SeedCell = Arc<OnceLock<Result<Vec<ArmOutcome>, String>>>;

/// An experiment of kind `demonstration`.
pub struct DemonstrationStudy {
    experiment: Experiment,
    arm_names: Vec<String>,
    target: f64,
    first_seed: u64,
    name: String,
    cache: Mutex<HashMap<u64, SeedCell>>,
}

/// Lays `overrides` over the serialised defaults and reads the result back, refusing unknown keys.
fn overlay<T: Serialize + for<'de> Deserialize<'de>>(
    defaults: &T,
    overrides: &toml::Table,
    origin: &str,
) -> anyhow::Result<T> {
    let mut value = serde_json::to_value(defaults)?;
    let object = value.as_object_mut().ok_or_else(|| anyhow::anyhow!("parameters are not a table"))?;
    for (key, v) in overrides {
        if !object.contains_key(key) {
            let known: Vec<&String> = object.keys().collect();
            return Err(bad_input(format!(
                "{origin}: unknown parameter {key:?}; the parameters are {}",
                known.iter().map(|k| k.as_str()).collect::<Vec<_>>().join(", ")
            )));
        }
        object.insert(key.clone(), serde_json::to_value(v)?);
    }
    serde_json::from_value(value).map_err(|e| bad_input(format!("{origin}: {e}")))
}

impl DemonstrationStudy {
    /// Reads the section, checks the parameters and names the arms.
    pub fn new(config: &ExperimentConfig) -> anyhow::Result<Self> {
        let section = config.demonstration.as_ref().ok_or_else(|| {
            bad_input(format!("{}: a demonstration study needs a [demonstration] section", config.name))
        })?;
        if !(0.0..=1.0).contains(&section.target_success_rate) {
            return Err(bad_input(format!(
                "{}: demonstration.target_success_rate = {}: use a fraction in [0, 1]",
                config.name, section.target_success_rate
            )));
        }
        let origin = format!("{}: demonstration.params", config.name);
        let (experiment, arm_names) = match section.experiment.as_str() {
            "mouse-task" => {
                let p: MouseTaskParams = overlay(&MouseTaskParams::default(), &section.params, &origin)?;
                check_count(&origin, "n_tests", p.n_tests)?;
                if p.demonstration_counts.is_empty() || p.demonstration_counts.contains(&0) {
                    return Err(bad_input(format!("{origin}: demonstration_counts needs counts of at least 1")));
                }
                if p.tp_gmm_components.contains(&0) {
                    return Err(bad_input(format!("{origin}: tp_gmm_components has K = 0: use at least 1 component")));
                }
                let names = p.arms().into_iter().map(|(n, model)| mouse_arm_name(n, model)).collect();
                (Experiment::MouseTask(p), names)
            }
            "mouse-perturbation" => {
                let p: MousePerturbationParams = overlay(&MousePerturbationParams::default(), &section.params, &origin)?;
                check_count(&origin, "n_tests", p.n_tests)?;
                if p.demonstration_counts.is_empty() || p.demonstration_counts.contains(&0) {
                    return Err(bad_input(format!("{origin}: demonstration_counts needs counts of at least 1")));
                }
                if !(0.0..=1.0).contains(&p.file_move_phase) {
                    return Err(bad_input(format!(
                        "{origin}: file_move_phase = {}: use a phase in [0, 1]",
                        p.file_move_phase
                    )));
                }
                if p.tp_gmm_components.contains(&0) {
                    return Err(bad_input(format!("{origin}: tp_gmm_components has K = 0: use at least 1 component")));
                }
                let mut names = Vec::new();
                for n in &p.demonstration_counts {
                    for model in p.models() {
                        for (scenario, _, _) in experiments::perturbation_scenarios(p.file_move_phase) {
                            names.push(perturbation_arm_name(*n, model, scenario));
                        }
                    }
                }
                (Experiment::Perturbation(p), names)
            }
            "obstacle-avoidance" => {
                let p: ObstacleParams = overlay(&ObstacleParams::default(), &section.params, &origin)?;
                check_count(&origin, "runs_per_height", p.runs_per_height)?;
                check_count(&origin, "n_demonstrations", p.n_demonstrations)?;
                if p.test_heights.is_empty() {
                    return Err(bad_input(format!("{origin}: test_heights is empty: give at least one height")));
                }
                let names = p.test_heights.iter().map(|h| format!("height {h}")).collect();
                (Experiment::Obstacle(p), names)
            }
            "gmm-components" => {
                let p: GmmComponentsParams = overlay(&GmmComponentsParams::default(), &section.params, &origin)?;
                check_count(&origin, "n_tests", p.n_tests)?;
                if p.compared.contains(&0) {
                    return Err(bad_input(format!("{origin}: compared has K = 0: use at least 1 component")));
                }
                let mut names: Vec<String> = p.compared.iter().map(|k| format!("K={k}")).collect();
                names.push("BIC".into());
                names.push("CV".into());
                (Experiment::Components(p), names)
            }
            "demo-outlier" => {
                let p: DemoOutlierParams = overlay(&DemoOutlierParams::default(), &section.params, &origin)?;
                check_count(&origin, "n_tests", p.n_tests)?;
                check_count(&origin, "n_added", p.n_added)?;
                for (key, v) in [("detour", p.detour), ("gap_distance", p.gap_distance)] {
                    if !(v.is_finite() && v > 0.0) {
                        return Err(bad_input(format!("{origin}: {key} = {v}: use a positive distance")));
                    }
                }
                let names = experiments::DEMO_OUTLIER_ARMS.iter().map(|s| s.to_string()).collect();
                (Experiment::Outlier(p), names)
            }
            "nao-reach" => {
                let p: NaoReachParams = overlay(&NaoReachParams::default(), &section.params, &origin)?;
                check_count(&origin, "n_tests", p.n_tests)?;
                check_count(&origin, "n_demonstrations", p.n_demonstrations)?;
                (Experiment::NaoReach(p.clone()), vec![format!("{} demonstrations", p.n_demonstrations)])
            }
            "nao-obstacle" => {
                let p: NaoObstacleParams = overlay(&NaoObstacleParams::default(), &section.params, &origin)?;
                check_count(&origin, "runs_per_height", p.runs_per_height)?;
                check_count(&origin, "n_demonstrations", p.n_demonstrations)?;
                if p.test_heights.is_empty() {
                    return Err(bad_input(format!("{origin}: test_heights is empty: give at least one height")));
                }
                let names = p.test_heights.iter().map(|h| format!("box {h} mm")).collect();
                (Experiment::NaoObstacle(p), names)
            }
            "rotated-objects" => {
                let p: RotatedObjectsParams = overlay(&RotatedObjectsParams::default(), &section.params, &origin)?;
                check_count(&origin, "n_tests", p.n_tests)?;
                check_count(&origin, "n_demonstrations", p.n_demonstrations)?;
                if p.rotations_degrees.is_empty() || p.rotations_degrees.iter().any(|a| !a.is_finite()) {
                    return Err(bad_input(format!("{origin}: rotations_degrees needs at least one finite angle")));
                }
                if !(0.0..=180.0).contains(&p.demo_heading_spread_degrees) {
                    return Err(bad_input(format!(
                        "{origin}: demo_heading_spread_degrees = {}: use an angle in [0, 180]",
                        p.demo_heading_spread_degrees
                    )));
                }
                let names = experiments::ROTATED_OBJECTS_ARMS.iter().map(|(name, _, _)| name.to_string()).collect();
                (Experiment::Rotated(p), names)
            }
            other => {
                return Err(bad_input(format!(
                    "{}: demonstration.experiment = {other:?}: use mouse-task, mouse-perturbation, obstacle-avoidance, gmm-components, demo-outlier, nao-reach, nao-obstacle or rotated-objects",
                    config.name
                )))
            }
        };
        Ok(Self {
            experiment,
            arm_names,
            target: section.target_success_rate,
            first_seed: config.seed,
            name: config.name.clone(),
            cache: Mutex::new(HashMap::new()),
        })
    }

    fn seed_outcomes(&self, seed: u64) -> anyhow::Result<Vec<ArmOutcome>> {
        let cell = {
            let mut cache = self.cache.lock().map_err(|_| anyhow::anyhow!("a worker thread panicked"))?;
            cache.entry(seed).or_default().clone()
        };
        let result = cell.get_or_init(|| self.compute(seed).map_err(|e| format!("{e:#}")));
        result.clone().map_err(|e| anyhow::anyhow!(e))
    }

    fn compute(&self, seed: u64) -> anyhow::Result<Vec<ArmOutcome>> {
        let outcomes = match &self.experiment {
            Experiment::MouseTask(p) => {
                let result = experiments::mouse_task(&MouseTaskParams { seed, ..p.clone() })?;
                result
                    .arms
                    .iter()
                    .map(|arm| {
                        let mut scene = scene_of(&arm.demonstrations, &arm.runs, &["File", "Bin"]);
                        scene.frames = arm.frames.clone();
                        let mut o = outcome(&arm.file_distance, &arm.bin_distance, arm.success_rate, scene);
                        size_metrics(&mut o.metrics, &arm.model_size);
                        o
                    })
                    .collect()
            }
            Experiment::Perturbation(p) => {
                let result = experiments::mouse_perturbation(&MousePerturbationParams { seed, ..p.clone() })?;
                let mut outcomes = Vec::new();
                let per_count = result.scenarios.len() / result.demonstrations.len().max(1);
                for (i, (scenario, expected)) in result.scenarios.iter().zip(&self.arm_names).enumerate() {
                    let name = perturbation_arm_name(scenario.n_demonstrations, scenario.model, &scenario.name);
                    if &name != expected {
                        anyhow::bail!("help-lfd named a scenario {name:?} where {expected:?} was expected");
                    }
                    let demos = &result.demonstrations[i / per_count.max(1)];
                    let scene = scene_of(demos, std::slice::from_ref(&scenario.example), &["File", "Bin"]);
                    let mut o = outcome(&scenario.file_distance, &scenario.bin_distance, scenario.success_rate, scene);
                    let left: Vec<f64> = scenario.steps_after_jump.iter().flatten().map(|l| *l as f64).collect();
                    let phases: Vec<f64> = scenario.jump_phase.iter().flatten().copied().collect();
                    if !left.is_empty() {
                        o.metrics.insert("steps_after_jump_mean".into(), mean(&left));
                        o.metrics.insert("steps_after_jump_min".into(), min(&left));
                        o.metrics.insert("jump_phase_mean".into(), mean(&phases));
                    }
                    o.metrics
                        .insert("jump_rate".into(), left.len() as f64 / scenario.steps_after_jump.len().max(1) as f64);
                    size_metrics(&mut o.metrics, &scenario.model_size);
                    outcomes.push(o);
                }
                outcomes
            }
            Experiment::Obstacle(p) => {
                let result = experiments::obstacle_avoidance(&ObstacleParams { seed, ..p.clone() })?;
                result
                    .heights
                    .iter()
                    .map(|h| {
                        let mut metrics = BTreeMap::new();
                        metrics.insert("clearance_min".into(), min(&h.clearance));
                        metrics.insert("clearance_mean".into(), mean(&h.clearance));
                        metrics.insert("goal_distance_mean".into(), mean(&h.goal_distance));
                        metrics.insert("success_rate".into(), h.success_rate);
                        // 1 for a height between the lowest and the highest training wall
                        // (interpolation), 0 outside them (extrapolation).
                        let lowest = p.training_heights.iter().copied().fold(f64::INFINITY, f64::min);
                        let highest = p.training_heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                        let inside = (lowest..=highest).contains(&h.height);
                        metrics.insert("within_training_range".into(), f64::from(u8::from(inside)));
                        size_metrics(&mut metrics, &result.model_size);
                        let mut scene = scene_of(
                            &result.demonstrations,
                            std::slice::from_ref(&h.example),
                            &["start", "top", "goal"],
                        );
                        scene.walls =
                            h.example.objects_initial.get(1).map(|top| vec![(top[0], top[1])]).unwrap_or_default();
                        scene.frames = result.frames.clone();
                        ArmOutcome { metrics, success_rate: h.success_rate, scene }
                    })
                    .collect()
            }
            Experiment::Components(p) => {
                let result = experiments::gmm_components(&GmmComponentsParams { seed, ..p.clone() })?;
                result
                    .arms
                    .iter()
                    .map(|arm| {
                        let mut metrics = BTreeMap::new();
                        metrics.insert("success_rate".into(), arm.success_rate);
                        metrics.insert("file_distance_mean".into(), arm.mean_file_distance);
                        metrics.insert("bin_distance_mean".into(), arm.mean_bin_distance);
                        band_metrics(&mut metrics, &arm.band);
                        metrics
                            .insert("band_coverage_moment_matched".into(), arm.band_moment_matched.pooled_coverage());
                        metrics.insert("band_width_moment_matched".into(), arm.band_moment_matched.mean_width());
                        size_metrics(&mut metrics, &arm.model_size);
                        if arm.label == "BIC" || arm.label == "CV" {
                            // Both rules' picks and the estimate they rest on, on both arms.
                            for (i, k) in result.bic_choice.iter().enumerate() {
                                metrics.insert(format!("bic_k_frame{i}"), *k as f64);
                            }
                            for (i, k) in result.cv_choice.iter().enumerate() {
                                metrics.insert(format!("cv_k_frame{i}"), *k as f64);
                            }
                            for (i, c) in result.k_choices.iter().enumerate() {
                                metrics.insert(format!("n_effective_frame{i}"), c.n_effective);
                                metrics.insert(format!("max_k_frame{i}"), c.max_k as f64);
                                // BIC's best K over the whole range, and whether the cap decided.
                                let uncapped = c.bic_k_uncapped().unwrap_or(0);
                                metrics.insert(format!("bic_k_uncapped_frame{i}"), uncapped as f64);
                                metrics.insert(format!("cap_decided_frame{i}"), f64::from(u8::from(c.cap_decided())));
                            }
                        }
                        let mut scene = scene_of(&result.demonstrations, &[], &["File", "Bin"]);
                        scene.frames = arm.frames.clone();
                        ArmOutcome { metrics, success_rate: arm.success_rate, scene }
                    })
                    .collect()
            }
            Experiment::Outlier(p) => {
                let result = experiments::demo_outlier(&DemoOutlierParams { seed, ..p.clone() })?;
                result
                    .arms
                    .iter()
                    .map(|arm| {
                        let mut metrics = BTreeMap::new();
                        metrics.insert("success_rate".into(), arm.success_rate);
                        metrics.insert("file_distance_mean".into(), arm.mean_file_distance);
                        metrics.insert("bin_distance_mean".into(), arm.mean_bin_distance);
                        band_metrics(&mut metrics, &arm.band);
                        metrics.insert("route_distance_mean".into(), mean(&arm.route_distance));
                        metrics.insert("usual_route_distance_mean".into(), mean(&arm.usual_route_distance));
                        metrics.insert("gap_rate".into(), arm.gap_rate);
                        metrics.insert("carry_route_distance_mean".into(), mean(&arm.carry_route_distance));
                        metrics.insert("carry_gap_rate".into(), arm.carry_gap_rate);
                        size_metrics(&mut metrics, &arm.model_size);
                        let mut scene = scene_of(&arm.demonstrations, &arm.runs, &["File", "Bin"]);
                        scene.frames = arm.frames.clone();
                        ArmOutcome { metrics, success_rate: arm.success_rate, scene }
                    })
                    .collect()
            }
            Experiment::NaoReach(p) => {
                let result = experiments::nao_reach(&NaoReachParams { seed, ..p.clone() })?;
                let mut metrics = BTreeMap::new();
                metrics.insert("success_rate".into(), result.success_rate);
                metrics.insert("cartesian_success_rate".into(), result.cartesian_success_rate);
                metrics.insert("object_distance_mean".into(), mean(&result.object_distance));
                metrics.insert("target_distance_mean".into(), mean(&result.target_distance));
                metrics.insert("ik_error_mean_mm".into(), result.ik_error.mean);
                metrics.insert("ik_error_max_mm".into(), result.ik_error.max);
                size_metrics(&mut metrics, &result.model_size);
                let runs: Vec<RunPlot> = result.runs.iter().map(|r| r.reproduction.clone()).collect();
                let mut scene = scene_of(&result.demonstrations, &runs, &["object", "target"]);
                scene.frames = result.frames.clone();
                vec![ArmOutcome { metrics, success_rate: result.success_rate, scene }]
            }
            Experiment::NaoObstacle(p) => {
                let result = experiments::nao_obstacle(&NaoObstacleParams { seed, ..p.clone() })?;
                result
                    .heights
                    .iter()
                    .map(|h| {
                        let mut metrics = BTreeMap::new();
                        metrics.insert("clearance_min_mm".into(), min(&h.clearance));
                        metrics.insert("cartesian_clearance_min_mm".into(), min(&h.cartesian_clearance));
                        metrics.insert("arm_clearance_min_mm".into(), min(&h.arm_clearance));
                        metrics.insert("arm_clearance_mean_mm".into(), mean(&h.arm_clearance));
                        metrics.insert(
                            "arm_collision_rate".into(),
                            h.arm_clearance.iter().filter(|c| **c <= 0.0).count() as f64
                                / h.arm_clearance.len().max(1) as f64,
                        );
                        metrics.insert("goal_distance_mean".into(), mean(&h.goal_distance));
                        metrics.insert("success_rate".into(), h.success_rate);
                        metrics.insert("ik_error_max_mm".into(), h.ik_error.max);
                        metrics.insert("ik_error_mean_mm".into(), h.ik_error.mean);
                        metrics.insert("demonstrations_refused".into(), result.demonstrations_refused as f64);
                        metrics.insert("demonstration_arm_clearance_min_mm".into(), result.demonstration_arm_clearance);
                        size_metrics(&mut metrics, &result.model_size);
                        let mut scene = scene_of(
                            &result.demonstrations,
                            std::slice::from_ref(&h.example.reproduction),
                            &["start", "box top", "goal"],
                        );
                        scene.frames = result.frames.clone();
                        ArmOutcome { metrics, success_rate: h.success_rate, scene }
                    })
                    .collect()
            }
            Experiment::Rotated(p) => {
                let result = experiments::rotated_objects(&RotatedObjectsParams { seed, ..p.clone() })?;
                result
                    .arms
                    .iter()
                    .map(|arm| {
                        let mut metrics = BTreeMap::new();
                        let (mut successes, mut tests, mut worst) = (0usize, 0usize, f64::INFINITY);
                        for r in &arm.rotations {
                            let at = rotation_label(r.rotation_degrees);
                            metrics.insert(format!("success_rate_at_{at}"), r.success_rate);
                            metrics.insert(format!("gate_distance_mean_at_{at}"), mean(&r.gate_distance));
                            metrics.insert(format!("dock_distance_mean_at_{at}"), mean(&r.dock_distance));
                            metrics.insert(format!("approach_error_deg_mean_at_{at}"), mean(&r.approach_error_degrees));
                            successes += r.success.iter().filter(|s| **s).count();
                            tests += r.success.len();
                            worst = worst.min(r.success_rate);
                        }
                        metrics.insert("success_rate".into(), successes as f64 / tests.max(1) as f64);
                        metrics.insert("success_rate_worst_angle".into(), worst);
                        size_metrics(&mut metrics, &arm.model_size);
                        let mut scene = scene_of(&result.demonstrations, &arm.runs, &["start", "dock"]);
                        scene.objects.extend(arm.gates.iter().map(|g| ("gate".to_string(), point(g))));
                        scene.frames = arm.frames.clone();
                        ArmOutcome { metrics, success_rate: worst, scene }
                    })
                    .collect()
            }
        };
        let outcomes: Vec<ArmOutcome> = outcomes;
        if outcomes.len() != self.arm_names.len() {
            anyhow::bail!("help-lfd returned {} arms where {} were expected", outcomes.len(), self.arm_names.len());
        }
        Ok(outcomes)
    }
}

/// A mouse-task arm's name: `3 demonstrations` (the thesis's model), `3 demonstrations + key
/// points` or `3 demonstrations, TP-GMM K=4` (the joint model, our comparison).
fn mouse_arm_name(n: usize, model: ArmModel) -> String {
    format!("{n} demonstrations{}", model_suffix(model))
}

/// What an arm's name adds for its model: nothing for the thesis's.
fn model_suffix(model: ArmModel) -> String {
    match model {
        ArmModel::Thesis => String::new(),
        ArmModel::KeyPoints => " + key points".into(),
        ArmModel::TpGmm(k) => format!(", TP-GMM K={k}"),
    }
}

/// A rotation as it appears in metric names, zero-padded so the names sort by angle:
/// `000deg`, `030deg`, `135deg` (`22.5deg` for a fractional angle).
fn rotation_label(degrees: f64) -> String {
    if degrees.fract() == 0.0 && degrees >= 0.0 {
        format!("{:03}deg", degrees as i64)
    } else {
        format!("{degrees}deg")
    }
}

/// A mouse-perturbation arm's name: `3 demos: file-moved-midway` (the thesis's model) or
/// `3 demos, TP-GMM K=4: file-moved-midway`.
fn perturbation_arm_name(n: usize, model: ArmModel, scenario: &str) -> String {
    format!("{n} demos{}: {scenario}", model_suffix(model))
}

/// A model's size as metrics: `model_numbers` (everything it stores), `key_point_numbers`
/// (the key points' share) and `model_parameters` (the mixtures' free parameters, what BIC
/// counts; the TP-GMM's priors once, [`help_lfd::ModelSize::parameters`]).
fn size_metrics(metrics: &mut BTreeMap<String, f64>, size: &help_lfd::ModelSize) {
    metrics.insert("model_numbers".into(), size.total() as f64);
    metrics.insert("key_point_numbers".into(), size.key_points as f64);
    metrics.insert("model_parameters".into(), size.parameters as f64);
}

fn check_count(origin: &str, key: &str, value: usize) -> anyhow::Result<()> {
    if value == 0 {
        return Err(bad_input(format!("{origin}: {key} = 0: use at least 1")));
    }
    Ok(())
}

/// A model's band fit as metrics: pooled coverage, mean width, and both per frame.
fn band_metrics(metrics: &mut BTreeMap<String, f64>, band: &help_lfd::experiments::BandFit) {
    metrics.insert("band_coverage".into(), band.pooled_coverage());
    metrics.insert("band_width".into(), band.mean_width());
    for (i, (c, w)) in band.coverage.iter().zip(&band.width).enumerate() {
        metrics.insert(format!("band_coverage_frame{i}"), *c);
        metrics.insert(format!("band_width_frame{i}"), *w);
    }
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len().max(1) as f64
}

fn min(values: &[f64]) -> f64 {
    values.iter().copied().fold(f64::INFINITY, f64::min)
}

fn max(values: &[f64]) -> f64 {
    values.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

fn outcome(file: &[f64], bin: &[f64], success_rate: f64, scene: Scene) -> ArmOutcome {
    let mut metrics = BTreeMap::new();
    metrics.insert("success_rate".into(), success_rate);
    metrics.insert("file_distance_mean".into(), mean(file));
    metrics.insert("file_distance_max".into(), max(file));
    metrics.insert("bin_distance_mean".into(), mean(bin));
    metrics.insert("bin_distance_max".into(), max(bin));
    ArmOutcome { metrics, success_rate, scene }
}

fn point(p: &[f64]) -> (f64, f64) {
    (p.first().copied().unwrap_or(0.0), p.get(1).copied().unwrap_or(0.0))
}

fn scene_of(demos: &DemoPlot, runs: &[RunPlot], labels: &[&str]) -> Scene {
    let demonstrations = demos.paths.iter().map(|path| path.iter().map(|p| point(p)).collect()).collect();
    let reproductions = runs.iter().map(|r| r.path.iter().map(|p| point(p)).collect()).collect();
    let mut objects = Vec::new();
    for run in runs {
        for (i, (initial, last)) in run.objects_initial.iter().zip(&run.objects_final).enumerate() {
            let label = labels.get(i).copied().unwrap_or("object");
            objects.push((label.to_string(), point(initial)));
            if initial != last {
                objects.push((format!("{label} (moved)"), point(last)));
            }
        }
    }
    if runs.is_empty() {
        for demo_objects in demos.objects.iter().take(1) {
            for (i, o) in demo_objects.iter().enumerate() {
                objects.push((labels.get(i).copied().unwrap_or("object").to_string(), point(o)));
            }
        }
    }
    Scene { demonstrations, reproductions, objects, walls: Vec::new(), frames: Vec::<FramePlot>::new() }
}

impl DemonstrationStudy {
    /// `rotated-objects`' figure: success, and the gate miss behind it, against the rotation
    /// angle, per arm (medians over seeds, p25-p75 whiskers).
    fn rotation_figure(
        &self,
        params: &RotatedObjectsParams,
        summary: &RunSummary,
        out: &Path,
    ) -> anyhow::Result<(String, String)> {
        let series = |metric: &str| -> Vec<(String, Vec<crate::plot::ScalingPoint>)> {
            summary
                .arm_order
                .iter()
                .map(|arm| {
                    let points = params
                        .rotations_degrees
                        .iter()
                        .filter_map(|&degrees| {
                            let name = format!("{metric}_at_{}", rotation_label(degrees));
                            let s = summary.arms.get(arm)?.metrics.get(&name)?;
                            Some(crate::plot::ScalingPoint {
                                x: degrees,
                                median: s.median,
                                p25: s.p25,
                                p75: s.p75,
                                lower_bound: false,
                            })
                        })
                        .collect();
                    (arm.clone(), points)
                })
                .collect()
        };
        let panels = [
            lfd_plot::RotationPanel {
                y_label: "success rate (median over seeds)".into(),
                arms: series("success_rate"),
                y_range: Some((0.0, 1.05)),
                threshold: Some((self.target, format!("target {}", self.target))),
            },
            lfd_plot::RotationPanel {
                y_label: "closest approach to the gate (mean per seed)".into(),
                arms: series("gate_distance_mean"),
                y_range: None,
                threshold: Some((help_lfd::tasks::dock::GATE_RADIUS, "gate radius (success)".into())),
            },
        ];
        let title = format!("{}: success against rotation angle ({} seeds)", self.name, summary.seeds);
        let svg = lfd_plot::against_rotation(&title, &panels)?;
        let relative = format!("figures/{}-success-against-rotation.svg", summary.experiment);
        crate::files::write_atomic(&out.join(&relative), svg.as_bytes())?;
        Ok((
            "success against rotation angle: the dock turned from the way it faced in the demonstrations; per arm the median over seeds with p25-p75 whiskers, and the closest approach to the gate (success needs it within the dashed radius)".into(),
            relative,
        ))
    }
}

impl Study for DemonstrationStudy {
    fn arm_names(&self) -> Vec<String> {
        self.arm_names.clone()
    }

    // No metric here is the time to an event within a budget (each is a rate or a distance
    // over a fixed set of runs), so none is recorded with `SeedResult::insert_to_event`.
    fn run_seed(&self, arm: usize, seed: u64) -> anyhow::Result<SeedResult> {
        let outcomes = self.seed_outcomes(seed)?;
        let mine = &outcomes[arm];
        Ok(SeedResult {
            seed,
            metrics: mine.metrics.clone(),
            reached: mine.success_rate >= self.target,
            curves: BTreeMap::new(),
            capped: Default::default(),
        })
    }

    fn curves(&self) -> Vec<CurveSpec> {
        Vec::new()
    }

    fn reached_criterion(&self, arm: usize) -> String {
        let _ = arm;
        let what = match self.experiment {
            Experiment::Obstacle(_) | Experiment::NaoObstacle(_) => "runs clearing the obstacle and reaching the goal",
            Experiment::NaoReach(_) => "executed reaches of the object, then the target",
            Experiment::Rotated(_) => {
                return format!(
                    "success rate >= {} at every rotation angle (runs through the gate, then into the dock)",
                    self.target
                )
            }
            _ => "reproductions reaching the File, then the Bin",
        };
        format!("success rate >= {} ({what})", self.target)
    }

    fn extra_figures(&self, summary: &RunSummary, out: &Path) -> anyhow::Result<Vec<(String, String)>> {
        let outcomes = self.seed_outcomes(self.first_seed)?;
        let mut figures = Vec::new();
        if let Experiment::Rotated(p) = &self.experiment {
            figures.push(self.rotation_figure(p, summary, out)?);
        }
        for (arm, outcome) in self.arm_names.iter().zip(&outcomes) {
            let slug: String = arm.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '-' }).collect();
            if !outcome.scene.reproductions.is_empty() || outcome.scene.frames.is_empty() {
                let title = format!("{}: {arm} (seed {})", self.name, self.first_seed);
                let svg = lfd_plot::trajectories(&title, &outcome.scene)?;
                let relative = format!("figures/{}-{slug}-paths.svg", summary.experiment);
                crate::files::write_atomic(&out.join(&relative), svg.as_bytes())?;
                figures.push((format!("{arm}: demonstrations dashed, reproductions red, objects +"), relative));
            }
            for (i, frame) in outcome.scene.frames.iter().enumerate() {
                let title = format!("{}: {arm}, frame of {} (seed {})", self.name, frame.object, self.first_seed);
                let svg = lfd_plot::mixture(&title, frame)?;
                let relative = format!("figures/{}-{slug}-frame{i}.svg", summary.experiment);
                crate::files::write_atomic(&out.join(&relative), svg.as_bytes())?;
                figures.push((
                    format!("{arm}, constraints relative to {}: GMM components (2 sd ellipses) and the GMR mean with its 2 sd band", frame.object),
                    relative,
                ));
            }
        }
        Ok(figures)
    }
}
