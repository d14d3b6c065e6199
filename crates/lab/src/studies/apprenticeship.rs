//! The apprenticeship study: arms of agents (and, with the apprenticeship case study, teachers)
//! run through Algorithm 1 on a domain, measured with the one `steps_to_optimal` definition.
//!
//! Autonomous learning (`taxi-autonomous`) is this study with no teacher. Agents are built from
//! their `AgentConfig`s by `crate::learners`; every arm's agent is built once in
//! [`ApprenticeshipStudy::new`], so a bad parameter is reported before any seed runs.

use crate::bad_input::bad_input;
use crate::config::{ExperimentConfig, Initiative as ConfigInitiative, ReachedCriterion, TeacherConfig};
use crate::domains::{self, Domain};
use crate::runner::{step_function_on_grid, CurveSpec, SeedResult, Study};
use help_mdp::apprenticeship::{self, Initiative, ProtocolConfig};
use help_mdp::{rng_from_seed, Agent, Discount, EvaluationSet, Evaluator, NoTeacher, Teacher};
use help_teach::{SimulatedTeacher, TraceWhen};
use rand::seq::SliceRandom as _;
use std::sync::Arc;

/// What one arm runs on: its domain and the evaluator of that domain's true MDP.
struct ArmWorld {
    domain: Arc<Domain>,
    gamma: f64,
    evaluator: Arc<Evaluator>,
}

/// An experiment of kind `apprenticeship`, ready to run seeds.
pub struct ApprenticeshipStudy {
    config: ExperimentConfig,
    worlds: Vec<ArmWorld>,
    protocol: ProtocolConfig,
    grid: Vec<f64>,
    episode_grid: Option<Vec<f64>>,
    effort_grid: Option<Vec<f64>>,
}

impl ApprenticeshipStudy {
    /// Builds every arm's domain, solves each distinct one once, and checks that every arm's
    /// agent and teacher can be built.
    pub fn new(config: &ExperimentConfig) -> anyhow::Result<Self> {
        let (default_domain, protocol) = match (&config.domain, &config.protocol) {
            (Some(d), Some(p)) => (d, p),
            _ => {
                return Err(bad_input(format!(
                    "{}: an apprenticeship study needs [domain] and [protocol]",
                    config.name
                )))
            }
        };
        let mut solved: Vec<(String, Arc<Domain>, f64, Arc<Evaluator>)> = Vec::new();
        let mut worlds = Vec::with_capacity(config.arms.len());
        for arm in &config.arms {
            let domain_config = arm.domain.as_ref().unwrap_or(default_domain);
            let epsilon = arm.epsilon.unwrap_or(protocol.epsilon);
            let key = format!(
                "{}|{}|{}",
                domain_config.name,
                domain_config.gamma,
                toml::Value::Table(domain_config.params.clone())
            );
            // A domain is built and solved once; an arm with its own epsilon judges with a copy.
            let world = match solved.iter().find(|(k, ..)| *k == key) {
                Some((_, domain, gamma, evaluator)) => {
                    let evaluator = if evaluator.epsilon() == epsilon {
                        evaluator.clone()
                    } else {
                        Arc::new(evaluator.with_epsilon(epsilon)?)
                    };
                    ArmWorld { domain: domain.clone(), gamma: *gamma, evaluator }
                }
                None => {
                    let domain = Arc::new(domains::build(&domain_config.name, &domain_config.params)?);
                    let gamma = domain_config.gamma;
                    let discount = Discount::new(gamma).map_err(|e| bad_input(format!("{}: {e}", config.name)))?;
                    let evaluator =
                        Arc::new(Evaluator::new(domain.mdp.clone(), discount, EvaluationSet::StartStates, epsilon)?);
                    solved.push((key, domain.clone(), gamma, evaluator.clone()));
                    ArmWorld { domain, gamma, evaluator }
                }
            };
            worlds.push(world);
        }
        let study = Self {
            config: config.clone(),
            worlds,
            protocol: ProtocolConfig {
                horizon: protocol.horizon,
                max_agent_steps: protocol.max_agent_steps,
                max_episodes: protocol.max_episodes,
            },
            grid: step_grid(
                config.arms.iter().filter_map(|a| a.max_agent_steps).fold(protocol.max_agent_steps, usize::max) as f64,
                protocol.curve_points,
            ),
            episode_grid: (protocol.return_curve_episodes > 0)
                .then(|| (1..=protocol.return_curve_episodes).map(|e| e as f64).collect()),
            effort_grid: (protocol.effort_curve_max > 0)
                .then(|| (0..=protocol.effort_curve_max).map(|e| e as f64).collect()),
        };
        for world in &study.worlds {
            let n = protocol.probe_states;
            if n > world.evaluator.states().len() {
                return Err(bad_input(format!(
                    "{}: protocol.probe_states = {n}, but {} has only {} start states",
                    config.name,
                    world.domain.name,
                    world.evaluator.states().len()
                )));
            }
        }
        for (i, arm) in config.arms.iter().enumerate() {
            study.make_agent(i).map_err(|e| bad_input(format!("{}: arm {:?}: {e}", config.name, arm.name)))?;
            study.make_teacher(i, 0).map_err(|e| bad_input(format!("{}: arm {:?}: {e}", config.name, arm.name)))?;
        }
        Ok(study)
    }

    /// The protocol's limits for `arm`: its own step budget, if it has one.
    fn arm_protocol(&self, arm: usize) -> ProtocolConfig {
        let max_agent_steps = self.config.arms[arm].max_agent_steps.unwrap_or(self.protocol.max_agent_steps);
        ProtocolConfig { max_agent_steps, ..self.protocol }
    }

    fn make_agent(&self, arm: usize) -> anyhow::Result<Box<dyn Agent>> {
        let world = &self.worlds[arm];
        Ok(crate::learners::apprentice(&self.config.arms[arm].agent, &world.domain, world.gamma)?)
    }

    /// The arm's teacher for `seed` (a teacher with wrong actions draws them from stream 2 of
    /// the seed's generator, so the run's own randomness is the same as with any other teacher).
    fn make_teacher(&self, arm: usize, seed: u64) -> anyhow::Result<Box<dyn Teacher>> {
        let world = &self.worlds[arm];
        let (noise, when) = match self.config.arms[arm].teacher {
            TeacherConfig::None => return Ok(Box::new(NoTeacher)),
            TeacherConfig::Optimal | TeacherConfig::WrongActions { .. } => (0.0, TraceWhen::OnMistake),
            TeacherConfig::UntilTwoSuccesses => (0.0, TraceWhen::UntilTwoSuccesses),
            TeacherConfig::Noisy { p } => (p, TraceWhen::OnMistake),
        };
        let config =
            help_teach::TeacherConfig::new(world.evaluator.gamma(), world.evaluator.epsilon(), self.protocol.horizon)
                .with_noise(noise)
                .with_traces(when);
        config.check()?;
        if let TeacherConfig::WrongActions { fraction } = self.config.arms[arm].teacher {
            let mut rng = rng_from_seed(seed);
            rng.set_stream(2);
            return Ok(Box::new(SimulatedTeacher::with_wrong_actions(&world.domain.mdp, &config, fraction, &mut rng)?));
        }
        Ok(Box::new(SimulatedTeacher::new(&world.domain.mdp, &config)?))
    }
}

impl ApprenticeshipStudy {
    /// The seed's probe states: `protocol.probe_states` distinct start states drawn uniformly
    /// from a random stream of its own (stream 1 of the seed's generator), so the run's own
    /// randomness, and every other metric, is the same with or without probes.
    fn probes(&self, arm: usize, seed: u64) -> Vec<usize> {
        let n = self.config.protocol.as_ref().map_or(0, |p| p.probe_states);
        if n == 0 {
            return Vec::new();
        }
        let mut rng = rng_from_seed(seed);
        rng.set_stream(1);
        let starts = self.worlds[arm].evaluator.states();
        let mut probes: Vec<usize> = starts.choose_multiple(&mut rng, n).copied().collect();
        probes.sort_unstable();
        probes
    }
}

impl ApprenticeshipStudy {
    fn criterion(&self) -> ReachedCriterion {
        self.config.protocol.as_ref().map_or_else(ReachedCriterion::default, |p| p.reached)
    }
}

/// The valid-trace measures of one seed from the agent steps at which each valid trace came
/// (in order) and the agent's steps in all: `last_valid_trace_step` (0 without any),
/// `valid_traces_first_half` and `valid_traces_second_half` (those up to and after half the
/// agent's steps) and the cumulative curve `valid_traces` on `grid`.
pub(crate) fn insert_valid_traces(result: &mut SeedResult, valid_at: &[usize], agent_steps: usize, grid: &[f64]) {
    let last = valid_at.last().map_or(0.0, |&s| s as f64);
    let second_half = valid_at.iter().filter(|&&s| s > agent_steps / 2).count();
    result.metrics.insert("last_valid_trace_step".into(), last);
    result.metrics.insert("valid_traces_first_half".into(), (valid_at.len() - second_half) as f64);
    result.metrics.insert("valid_traces_second_half".into(), second_half as f64);
    let points: Vec<(f64, f64)> = valid_at.iter().enumerate().map(|(i, &s)| (s as f64, (i + 1) as f64)).collect();
    result.curves.insert("valid_traces".into(), step_function_on_grid(&points, 0.0, grid));
}

/// What every run of Algorithm 1 reports, whatever its domain: `steps_to_optimal` (capped at
/// `budget`) and `traces_to_optimal` (capped at the traces given), the counts of traces, valid
/// traces, teacher steps, agent steps and episodes, and whether the valid traces stop (thesis
/// Definition 2 and Theorem 1: [`insert_valid_traces`] on the steps at which each came).
pub(crate) fn insert_protocol_counts(
    result: &mut SeedResult,
    outcome: &apprenticeship::ProtocolOutcome,
    budget: f64,
    grid: &[f64],
) {
    result.insert_to_event("steps_to_optimal", outcome.steps_to_optimal.map(|s| s as f64), budget);
    result.insert_to_event("traces_to_optimal", outcome.traces_to_optimal.map(|t| t as f64), outcome.traces as f64);
    for (key, value) in [
        ("traces", outcome.traces),
        ("valid_traces", outcome.valid_traces),
        ("teacher_steps", outcome.teacher_steps),
        ("agent_steps", outcome.agent_steps),
        ("episodes", outcome.episodes),
    ] {
        result.metrics.insert(key.into(), value as f64);
    }
    let valid_at: Vec<usize> = outcome.records.iter().filter(|r| r.trace_valid).map(|r| r.agent_steps).collect();
    insert_valid_traces(result, &valid_at, outcome.agent_steps, grid);
}

/// The human-effort counts of one seed ([`insert_effort`]) and the fraction of start states
/// where the final greedy policy is optimal, `final_fraction_optimal`.
pub(crate) fn insert_effort_and_final_fraction(result: &mut SeedResult, outcome: &apprenticeship::ProtocolOutcome) {
    let final_fraction = outcome.records.last().map_or(outcome.initial_fraction_optimal, |r| r.fraction_optimal);
    result.metrics.insert("final_fraction_optimal".into(), final_fraction);
    insert_effort(result, &outcome.effort, outcome.human_effort_to_optimal);
}

/// The protocol's initiative for an arm's `initiative` setting.
pub(crate) fn initiative(setting: ConfigInitiative) -> Initiative {
    match setting {
        ConfigInitiative::Teacher => Initiative::Teacher,
        ConfigInitiative::Agent => Initiative::Agent,
        ConfigInitiative::TeacherChoosesStart => Initiative::AgentTeacherChoosesStart,
    }
}

/// The `optimal_by_effort` curve of one seed: the fraction of start states where the greedy
/// policy is optimal against cumulative human effort, on `grid`.
pub(crate) fn insert_effort_curve(result: &mut SeedResult, outcome: &apprenticeship::ProtocolOutcome, grid: &[f64]) {
    let points: Vec<(f64, f64)> = outcome.records.iter().map(|r| (r.human_effort as f64, r.fraction_optimal)).collect();
    result
        .curves
        .insert("optimal_by_effort".into(), step_function_on_grid(&points, outcome.initial_fraction_optimal, grid));
}

/// The human-effort counts of one seed (DESIGN section 5, each input one; `traces` is recorded
/// beside them): `trace_steps`, `episodes_reviewed`, `questions`, `questions_declined`, the total
/// `human_effort` and `human_effort_to_optimal` (capped at the total when never optimal).
pub(crate) fn insert_effort(result: &mut SeedResult, effort: &apprenticeship::HumanEffort, to_optimal: Option<usize>) {
    for (key, value) in [
        ("trace_steps", effort.trace_steps),
        ("episodes_reviewed", effort.episodes_reviewed),
        ("questions", effort.questions),
        ("questions_declined", effort.questions_declined),
        ("human_effort", effort.total()),
    ] {
        result.metrics.insert(key.into(), value as f64);
    }
    result.insert_to_event("human_effort_to_optimal", to_optimal.map(|e| e as f64), effort.total() as f64);
}

/// The figure "fraction of start states optimal against cumulative human effort" of `name`.
pub(crate) fn effort_curve(name: &str, grid: &[f64]) -> CurveSpec {
    CurveSpec {
        name: "optimal_by_effort".into(),
        title: format!("{name}: policy quality against human effort"),
        x_label: "cumulative human effort (traces + episodes reviewed + questions)".into(),
        y_label: "fraction of start states where the greedy policy is optimal".into(),
        grid: grid.to_vec(),
    }
}

/// The cumulative valid-traces curve of an experiment called `name`, on `grid`.
pub(crate) fn valid_traces_curve(name: &str, grid: &[f64]) -> CurveSpec {
    CurveSpec {
        name: "valid_traces".into(),
        title: format!("{name}: valid traces received (Definition 2: bounded)"),
        x_label: "agent steps".into(),
        y_label: "cumulative valid traces".into(),
        grid: grid.to_vec(),
    }
}

/// The step grid learning curves are sampled on: `points` evenly spaced steps from 0 to `max`,
/// joined by `points` geometrically spaced ones from 10 to `max`, so a curve reads on a linear axis
/// and, where arms learn orders of magnitude apart, on a log axis too (the early steps resolved).
pub fn step_grid(max: f64, points: usize) -> Vec<f64> {
    let points = points.max(2);
    let linear = (0..points).map(|i| max * i as f64 / (points - 1) as f64);
    let low = 10.0f64.min(max);
    let ratio = (max / low).powf(1.0 / (points - 1) as f64);
    let geometric = (0..points).map(|i| (low * ratio.powi(i as i32)).round().min(max));
    let mut grid: Vec<f64> = linear.chain(geometric).collect();
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    grid
}

impl Study for ApprenticeshipStudy {
    fn arm_names(&self) -> Vec<String> {
        self.config.arms.iter().map(|a| a.name.clone()).collect()
    }

    fn run_seed(&self, arm: usize, seed: u64) -> anyhow::Result<SeedResult> {
        let world = &self.worlds[arm];
        let mut agent = self.make_agent(arm)?;
        let mut teacher = self.make_teacher(arm, seed)?;
        let probes = self.probes(arm, seed);
        let mut rng = rng_from_seed(seed);
        let initiative = initiative(self.config.arms[arm].initiative);
        let protocol = self.arm_protocol(arm);
        let outcome = apprenticeship::run_with_initiative(
            world.domain.env.as_ref(),
            agent.as_mut(),
            teacher.as_mut(),
            &world.evaluator,
            &protocol,
            initiative,
            &probes,
            &mut rng,
        )?;
        let budget = protocol.max_agent_steps as f64;
        let mut result = SeedResult { seed, ..Default::default() };
        insert_protocol_counts(&mut result, &outcome, budget, &self.grid);
        result.insert_to_event(
            "episodes_to_optimal",
            outcome.episodes_to_optimal.map(|e| e as f64),
            outcome.episodes as f64,
        );
        insert_effort_and_final_fraction(&mut result, &outcome);
        if !probes.is_empty() {
            let on_probes = outcome.steps_to_optimal_on_probes.map(|s| s as f64);
            result.insert_to_event("steps_to_optimal_probes", on_probes, budget);
        }
        // Thesis section 3.4.2's criterion: the task completed twice in a row.
        let two_in_a_row = outcome.records.windows(2).find(|w| w[0].ended && w[1].ended).map(|w| w[1]);
        result.insert_to_event("steps_to_two_successes", two_in_a_row.map(|r| r.agent_steps as f64), budget);
        result.insert_to_event("traces_to_two_successes", two_in_a_row.map(|r| r.traces as f64), outcome.traces as f64);
        let effort = outcome.effort.total() as f64;
        result.insert_to_event("human_effort_to_two_successes", two_in_a_row.map(|r| r.human_effort as f64), effort);
        result.reached = match self.criterion() {
            ReachedCriterion::Optimal => outcome.steps_to_optimal.is_some(),
            ReachedCriterion::TwoSuccesses => two_in_a_row.is_some(),
        };
        // Values over the start states: the agent's final greedy policy, the teacher's, the optimum.
        let starts = world.evaluator.states();
        let mean_over_starts =
            |values: &dyn Fn(usize) -> f64| starts.iter().map(|&s| values(s)).sum::<f64>() / starts.len() as f64;
        let agent_values = world.evaluator.policy_values(&agent.greedy_policy())?;
        result.metrics.insert("final_value".into(), mean_over_starts(&|s| agent_values[s]));
        result.metrics.insert("optimal_value".into(), mean_over_starts(&|s| world.evaluator.optimal_values()[s]));
        if starts.iter().all(|&s| teacher.policy_value(s).is_some()) {
            let teacher_value = mean_over_starts(&|s| teacher.policy_value(s).unwrap_or(f64::NAN));
            result.metrics.insert("teacher_value".into(), teacher_value);
            // Positive when the agent ends with a better policy than its teacher (section 3.5).
            result.metrics.insert("value_over_teacher".into(), result.metrics["final_value"] - teacher_value);
        }
        if let Some(grid) = &self.episode_grid {
            let points: Vec<(f64, f64)> = outcome.records.iter().map(|r| (r.episode as f64, r.total_reward)).collect();
            let first = points.first().map_or(f64::NAN, |p| p.1);
            result.curves.insert("episode_return".into(), step_function_on_grid(&points, first, grid));
        }
        if let Some(grid) = &self.effort_grid {
            insert_effort_curve(&mut result, &outcome, grid);
        }
        let points: Vec<(f64, f64)> =
            outcome.records.iter().map(|r| (r.agent_steps as f64, r.fraction_optimal)).collect();
        result.curves.insert(
            "fraction_optimal".into(),
            step_function_on_grid(&points, outcome.initial_fraction_optimal, &self.grid),
        );
        Ok(result)
    }

    fn reached_criterion(&self, _arm: usize) -> String {
        match self.criterion() {
            ReachedCriterion::Optimal => "optimal policy".into(),
            ReachedCriterion::TwoSuccesses => "two successes in a row".into(),
        }
    }

    fn curves(&self) -> Vec<CurveSpec> {
        let mut curves = vec![
            CurveSpec {
                name: "fraction_optimal".into(),
                title: format!("{}: greedy policy quality", self.config.name),
                x_label: "agent steps".into(),
                y_label: "fraction of start states where the greedy policy is optimal".into(),
                grid: self.grid.clone(),
            },
            valid_traces_curve(&self.config.name, &self.grid),
        ];
        if let Some(grid) = &self.effort_grid {
            curves.push(effort_curve(&self.config.name, grid));
        }
        if let Some(grid) = &self.episode_grid {
            curves.push(CurveSpec {
                name: "episode_return".into(),
                title: format!("{}: return per episode", self.config.name),
                x_label: "episode".into(),
                y_label: "undiscounted return of the agent's episode".into(),
                grid: grid.clone(),
            });
        }
        curves
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_step_grid_holds_even_and_geometric_steps_in_order() {
        let grid = step_grid(20_000.0, 5);
        for even in [0.0, 5_000.0, 10_000.0, 15_000.0, 20_000.0] {
            assert!(grid.contains(&even), "{grid:?} lacks {even}");
        }
        for geometric in [10.0, 67.0, 447.0, 2_991.0] {
            assert!(grid.contains(&geometric), "{grid:?} lacks {geometric}");
        }
        assert!(grid.windows(2).all(|w| w[0] < w[1]), "sorted, no repeats: {grid:?}");
        assert_eq!(grid.len(), 9, "20,000 is in both halves once");
        assert!(step_grid(5.0, 1).iter().all(|x| x.is_finite()), "a degenerate grid has no NaN");
    }

    fn study(sets: &[&str]) -> anyhow::Result<ApprenticeshipStudy> {
        let source = crate::registry::find("taxi-apprenticeship").unwrap().source;
        let mut sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        sets.push("protocol.max_agent_steps=4000".into());
        ApprenticeshipStudy::new(&ExperimentConfig::parse(source, "taxi-apprenticeship", false, &sets)?)
    }

    #[test]
    fn probe_states_add_their_own_count_and_change_nothing_else() {
        let with = study(&["protocol.probe_states=6"]).unwrap().run_seed(0, 3).unwrap();
        let mut without = study(&["protocol.probe_states=0"]).unwrap().run_seed(0, 3).unwrap();
        let probes = with.metrics["steps_to_optimal_probes"];
        assert!(probes <= with.metrics["steps_to_optimal"], "6 of the start states are easier than all of them");
        assert!(!without.metrics.contains_key("steps_to_optimal_probes"));
        without.metrics.insert("steps_to_optimal_probes".into(), probes);
        assert_eq!(with.metrics, without.metrics, "the run itself is the same");
        let s = study(&["protocol.probe_states=6"]).unwrap();
        let drawn = s.probes(0, 3);
        assert_eq!(drawn.len(), 6);
        assert!(drawn.windows(2).all(|w| w[0] < w[1]), "distinct");
        assert!(drawn.iter().all(|p| s.worlds[0].evaluator.states().contains(p)), "start states");
        assert_ne!(drawn, s.probes(0, 4), "each seed draws its own");
    }

    #[test]
    fn an_arm_with_its_own_budget_runs_that_many_agent_steps_and_the_others_the_protocols() {
        // Arm 0 gets 1,500 steps of its own, arm 1 keeps the protocol's 4,000; both are DOORmax-
        // or MBP-Agent runs that use their whole budget in Taxi at this size.
        let s = study(&["arms.0.max_agent_steps=1500"]).unwrap();
        assert_eq!((s.arm_protocol(0).max_agent_steps, s.arm_protocol(1).max_agent_steps), (1_500, 4_000));
        let own = s.run_seed(0, 1).unwrap();
        assert!(own.metrics["agent_steps"] <= 1_500.0, "{}", own.metrics["agent_steps"]);
        let same = study(&[]).unwrap().run_seed(0, 1).unwrap();
        assert!(same.metrics["agent_steps"] > 1_500.0, "{}", same.metrics["agent_steps"]);
        let err = study(&["arms.0.max_agent_steps=0"]).err().unwrap().to_string();
        assert!(err.contains("max_agent_steps = 0"), "{err}");
    }

    #[test]
    fn more_probe_states_than_start_states_are_refused() {
        let e = study(&["protocol.probe_states=301"]).err().unwrap().to_string();
        assert!(e.contains("only 300 start states"), "{e}");
    }
}
