//! The instruction study (thesis chapter 4): Q-learning and R-Max taught by motivational,
//! directive and associative instructors while the world is paused, on the highway.
//!
//! Each arm pairs a learner with an instructor; help-mdp's instruction loop runs it for the whole
//! step budget and counts steps, collisions and interactions by kind up to the step after which
//! the greedy policy stays optimal (exact evaluation on the true MDP over the start states): to the
//! end of the run, or, with `stable_window`, for that many steps (`relapses` and
//! `fraction_optimal_after` then say what followed, and `steps_to_optimal_sensitivity` judges the
//! same records at `sensitivity_epsilon`); a seed that never gets there has those metrics marked
//! capped.
//! `mean_value_lost` averages the value the greedy policy loses over the run, which tells arms
//! apart that never reach the optimum or all reach it with the same number of interactions.

use crate::bad_input::bad_input;
use crate::config::{ExperimentConfig, HumanConfig, Initiative, InstructorConfig, TimingConfig};
use crate::domains::{self, Domain};
use crate::runner::{step_function_on_grid, CurveSpec, SeedResult, Study};
use crate::studies::apprenticeship::step_grid;
use help_mdp::instruction::{self, InstructionConfig, InstructionOutcome, InteractionCounts, RewardSource};
use help_mdp::{
    rng_from_seed, Discount, EvaluationSet, Evaluator, InstructedLearner, Instructor, InterventionKind, NoInstructor,
};
use help_teach::{
    AssociativeInstructor, AssociativeParams, DirectiveInstructor, DirectiveParams, HumanLike, MotivationalInstructor,
    MotivationalParams, OptimalQ, Timing,
};
use std::sync::Arc;

struct ArmWorld {
    domain: Arc<Domain>,
    gamma: f64,
    evaluator: Arc<Evaluator>,
    optimal: OptimalQ,
}

/// An experiment of kind `instruction`, ready to run seeds.
pub struct InstructionStudy {
    config: ExperimentConfig,
    worlds: Vec<ArmWorld>,
    grid: Vec<f64>,
    /// The human-effort axis, if the experiment draws performance against effort.
    effort_grid: Option<Vec<f64>>,
}

fn human(config: &HumanConfig) -> HumanLike {
    HumanLike {
        attention: config.attention,
        timing: match config.timing {
            TimingConfig::Early => Timing::Early,
            TimingConfig::OnTime => Timing::OnTime,
            TimingConfig::Late => Timing::Late,
        },
        error: config.error,
        fatigue: config.fatigue,
        max_error: config.max_error,
        budget: None,
    }
}

impl InstructionStudy {
    /// Builds and solves every arm's domain and checks every learner and instructor.
    pub fn new(config: &ExperimentConfig) -> anyhow::Result<Self> {
        let (default_domain, section) = match (&config.domain, &config.instruction) {
            (Some(d), Some(s)) => (d, s),
            _ => {
                return Err(bad_input(format!(
                    "{}: an instruction study needs [domain] and [instruction]",
                    config.name
                )))
            }
        };
        let mut worlds: Vec<ArmWorld> = Vec::new();
        let mut keys: Vec<String> = Vec::new();
        for arm in &config.arms {
            let d = arm.domain.as_ref().unwrap_or(default_domain);
            let key = format!("{}|{}|{}", d.name, d.gamma, toml::Value::Table(d.params.clone()));
            if let Some(i) = keys.iter().position(|k| *k == key) {
                let w = &worlds[i];
                let world = ArmWorld {
                    domain: w.domain.clone(),
                    gamma: w.gamma,
                    evaluator: w.evaluator.clone(),
                    optimal: w.optimal.clone(),
                };
                worlds.push(world);
                keys.push(key);
                continue;
            }
            let domain = Arc::new(domains::build(&d.name, &d.params)?);
            let discount = Discount::new(d.gamma).map_err(|e| bad_input(format!("{}: {e}", config.name)))?;
            let evaluator =
                Arc::new(Evaluator::new(domain.mdp.clone(), discount, EvaluationSet::StartStates, section.epsilon)?);
            let optimal = OptimalQ::new(&domain.mdp, discount)?;
            worlds.push(ArmWorld { domain, gamma: d.gamma, evaluator, optimal });
            keys.push(key);
        }
        let study = Self {
            config: config.clone(),
            worlds,
            grid: step_grid(section.max_steps as f64, section.curve_points),
            effort_grid: section.effort_axis.map(|max| step_grid(max as f64, section.curve_points)),
        };
        for (i, arm) in config.arms.iter().enumerate() {
            let check = |e: anyhow::Error| bad_input(format!("{}: arm {:?}: {e}", config.name, arm.name));
            study.make_learner(i).map_err(check)?;
            study.make_instructor(i).map_err(check)?;
        }
        Ok(study)
    }

    fn make_learner(&self, arm: usize) -> anyhow::Result<Box<dyn InstructedLearner>> {
        let world = &self.worlds[arm];
        let config = &self.config.arms[arm];
        Ok(crate::learners::instructed(&config.agent, &world.domain, world.gamma, config.veto)?)
    }

    fn make_instructor(&self, arm: usize) -> anyhow::Result<Box<dyn Instructor>> {
        let optimal = self.worlds[arm].optimal.clone();
        let epsilon = self.worlds[arm].evaluator.epsilon().max(1e-9);
        Ok(match &self.config.arms[arm].instructor {
            InstructorConfig::None => Box::new(NoInstructor),
            InstructorConfig::Motivational { punishment, praise, praise_probability, human: h } => {
                let params = MotivationalParams {
                    epsilon,
                    punishment: *punishment,
                    praise: *praise,
                    praise_probability: *praise_probability,
                    human: human(h),
                };
                Box::new(MotivationalInstructor::new(optimal, params)?)
            }
            InstructorConfig::Directive { reaction, show_negative, human: h } => Box::new(DirectiveInstructor::new(
                optimal,
                DirectiveParams { epsilon, reaction: *reaction, show_negative: *show_negative, human: human(h) },
            )?),
            InstructorConfig::Associative { human: h } => {
                Box::new(AssociativeInstructor::new(optimal, AssociativeParams { epsilon, human: human(h) })?)
            }
        })
    }

    fn loop_config(&self, arm: usize) -> anyhow::Result<InstructionConfig> {
        let section = self.config.instruction.as_ref().ok_or_else(|| anyhow::anyhow!("missing [instruction]"))?;
        let arm_config = &self.config.arms[arm];
        let mut config = InstructionConfig::new(section.max_steps);
        config.horizon = section.horizon;
        config.check_every = section.check_every;
        config.interaction_budget = arm_config.interaction_budget;
        config.is_collision = self.worlds[arm].domain.collision.clone();
        if matches!(arm_config.instructor, InstructorConfig::Motivational { .. }) {
            config.reward_source = RewardSource::Instructor;
        }
        if arm_config.initiative == Initiative::Agent {
            // The learner asks for what its instructor gives (the config checks it is one of two).
            config.initiative = instruction::Initiative::Agent(match arm_config.instructor {
                InstructorConfig::Motivational { .. } => InterventionKind::Reward,
                _ => InterventionKind::Action,
            });
        }
        Ok(config)
    }

    /// A seed's metrics and curves from the loop's outcome.
    fn seed_result(&self, seed: u64, config: &InstructionConfig, outcome: &InstructionOutcome) -> SeedResult {
        let budget = config.max_steps as f64;
        let section = self.config.instruction.as_ref().expect("checked in new");
        // Where the seed reached the optimum: the loop's "optimal at every later check", or the
        // first check after which it stayed optimal for the stated window.
        let (at, stable) = match section.stable_window {
            None => {
                let at = (|| {
                    Some(ToOptimal {
                        step: outcome.steps_to_optimal?,
                        collisions: outcome.collisions_to_optimal?,
                        counts: outcome.interactions_to_optimal?,
                        human_effort: outcome.human_effort_to_optimal?,
                    })
                })();
                (at, None)
            }
            Some(window) => {
                let stable = instruction::stable_optimum(&outcome.records, window, None);
                (stable.map(|s| ToOptimal::from(&s.at)), stable)
            }
        };
        let mut result = SeedResult { seed, reached: at.is_some(), ..Default::default() };
        result.insert_to_event("steps_to_optimal", at.map(|r| r.step as f64), budget);
        result.insert_to_event("collisions_to_optimal", at.map(|r| r.collisions as f64), outcome.collisions as f64);
        let to_optimal = at.map(|r| r.counts);
        let spent = outcome.interactions;
        type Count = fn(&InteractionCounts) -> usize;
        let kinds: [(&str, Count); 4] = [
            ("interactions_to_optimal", InteractionCounts::total),
            ("rewards_to_optimal", |c| c.rewards),
            ("actions_to_optimal", |c| c.actions),
            ("clusters_to_optimal", |c| c.clusters),
        ];
        for (key, count) in kinds {
            result.insert_to_event(key, to_optimal.as_ref().map(|c| count(c) as f64), count(&spent) as f64);
        }
        if let Some(window) = section.stable_window {
            // After the stable optimum: how often the policy relapsed, and the share of the
            // remaining steps it spent optimal (NaN for a seed that never got there).
            let (relapses, after) = stable.map_or((f64::NAN, f64::NAN), |s| (s.relapses as f64, s.fraction_after));
            result.metrics.insert("relapses".into(), relapses);
            result.metrics.insert("fraction_optimal_after".into(), after);
            // The loop's own definition, for comparison: optimal at every check to the end.
            result.insert_to_event("steps_to_final_optimum", outcome.steps_to_optimal.map(|s| s as f64), budget);
            if let Some(eps) = section.sensitivity_epsilon {
                let at = instruction::stable_optimum(&outcome.records, window, Some(eps)).map(|s| s.at.step as f64);
                result.insert_to_event("steps_to_optimal_sensitivity", at, budget);
                result.metrics.insert("reached_sensitivity".into(), if at.is_some() { 1.0 } else { 0.0 });
            }
        }
        result.metrics.insert("final_worst_loss".into(), outcome.records.last().map_or(f64::NAN, |r| r.worst_loss));
        // Human effort (DESIGN section 5): each pause the instructor made, each input, each
        // question asked (answered or declined).
        let effort = outcome.human_effort() as f64;
        result.insert_to_event("human_effort_to_optimal", at.map(|r| r.human_effort as f64), effort);
        let metrics = [
            ("human_effort", effort),
            ("instructor_pauses", outcome.instructor_pauses as f64),
            ("questions", outcome.questions as f64),
            ("declined", outcome.declined as f64),
            ("rewards", outcome.interactions.rewards as f64),
            ("actions", outcome.interactions.actions as f64),
            ("interactions", outcome.interactions.total() as f64),
            ("collisions", outcome.collisions as f64),
            ("steps", outcome.steps as f64),
            ("final_fraction_optimal", outcome.final_fraction_optimal),
            ("final_value_lost", outcome.records.last().map_or(f64::NAN, |r| -r.mean_regret)),
            ("mean_value_lost", mean_value_lost(&outcome.records, outcome.steps)),
        ];
        for (key, value) in metrics {
            result.metrics.insert(key.to_string(), value);
        }
        let points: Vec<(f64, f64)> = outcome.records.iter().map(|r| (r.step as f64, r.fraction_optimal)).collect();
        result.curves.insert(
            "fraction_optimal".into(),
            step_function_on_grid(&points, outcome.initial_fraction_optimal, &self.grid),
        );
        // The value the greedy policy loses, averaged over the start states: graded where the
        // fraction above is all or nothing (one bad reachable state spoils every start state).
        let lost: Vec<(f64, f64)> = outcome.records.iter().map(|r| (r.step as f64, -r.mean_regret)).collect();
        let first_lost = outcome.records.first().map_or(f64::NAN, |r| -r.mean_regret);
        result.curves.insert("value_lost".into(), step_function_on_grid(&lost, first_lost, &self.grid));
        let interactions: Vec<(f64, f64)> =
            outcome.records.iter().map(|r| (r.step as f64, r.interactions as f64)).collect();
        result.curves.insert("interactions".into(), step_function_on_grid(&interactions, 0.0, &self.grid));
        if let Some(grid) = &self.effort_grid {
            let by_effort: Vec<(f64, f64)> =
                outcome.records.iter().map(|r| (r.human_effort as f64, r.fraction_optimal)).collect();
            result.curves.insert(
                "fraction_optimal_by_effort".into(),
                step_function_on_grid(&by_effort, outcome.initial_fraction_optimal, grid),
            );
        }
        result
    }
}

/// Where a seed stood when it reached the optimum.
#[derive(Debug, Clone, Copy)]
struct ToOptimal {
    step: usize,
    collisions: usize,
    counts: InteractionCounts,
    human_effort: usize,
}

impl From<&instruction::CheckRecord> for ToOptimal {
    fn from(r: &instruction::CheckRecord) -> Self {
        Self { step: r.step, collisions: r.collisions, counts: r.counts, human_effort: r.human_effort }
    }
}

/// The value the greedy policy loses (mean over start states of V* - V^pi), averaged over the
/// run's steps: each check's value holds until the next one. It tells learners apart that never
/// reach the optimum, or reach it at once, and weighs how far off they are on the way.
fn mean_value_lost(records: &[instruction::CheckRecord], steps: usize) -> f64 {
    if steps == 0 {
        return records.first().map_or(f64::NAN, |r| -r.mean_regret);
    }
    let area: f64 = records.windows(2).map(|w| -w[0].mean_regret * (w[1].step - w[0].step) as f64).sum();
    area / steps as f64
}

impl Study for InstructionStudy {
    fn arm_names(&self) -> Vec<String> {
        self.config.arms.iter().map(|a| a.name.clone()).collect()
    }

    fn run_seed(&self, arm: usize, seed: u64) -> anyhow::Result<SeedResult> {
        let world = &self.worlds[arm];
        let mut learner = self.make_learner(arm)?;
        let mut instructor = self.make_instructor(arm)?;
        let config = self.loop_config(arm)?;
        let mut rng = rng_from_seed(seed);
        let outcome = instruction::run(
            world.domain.env.as_ref(),
            learner.as_mut(),
            instructor.as_mut(),
            &world.evaluator,
            &config,
            &mut rng,
        )?;
        Ok(self.seed_result(seed, &config, &outcome))
    }

    fn curves(&self) -> Vec<CurveSpec> {
        let mut specs = vec![
            CurveSpec {
                name: "fraction_optimal".into(),
                title: format!("{}: greedy policy quality", self.config.name),
                x_label: "learner steps".into(),
                y_label: "fraction of start states where the greedy policy is optimal".into(),
                grid: self.grid.clone(),
            },
            CurveSpec {
                name: "value_lost".into(),
                title: format!("{}: value the greedy policy loses", self.config.name),
                x_label: "learner steps".into(),
                y_label: "mean over start states of V*(s) - V^pi(s)".into(),
                grid: self.grid.clone(),
            },
            CurveSpec {
                name: "interactions".into(),
                title: format!("{}: instructor interactions", self.config.name),
                x_label: "learner steps".into(),
                y_label: "interactions so far".into(),
                grid: self.grid.clone(),
            },
        ];
        if let Some(grid) = &self.effort_grid {
            specs.push(CurveSpec {
                name: "fraction_optimal_by_effort".into(),
                title: format!("{}: greedy policy quality against human effort", self.config.name),
                x_label: "cumulative human effort (pauses, inputs and questions)".into(),
                y_label: "fraction of start states where the greedy policy is optimal".into(),
                grid: grid.clone(),
            });
        }
        specs
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use help_mdp::{InstructionView, Intervention};
    use help_teach::session::{
        AllowedKinds, InstructionEvent, InstructionPhase, InstructionSession, InstructionSessionConfig,
    };

    /// An instruction experiment on the two-car highway with these steps and arms.
    fn highway_experiment(max_steps: usize, arms: &str) -> ExperimentConfig {
        let source = format!(
            "name = \"h\"\ntitle = \"H\"\ndescription = \"d\"\nkind = \"instruction\"\nseeds = 1\n\
             [domain]\nname = \"highway\"\ngamma = 0.95\nn_cars = 2\n\
             [instruction]\nmax_steps = {max_steps}\nhorizon = 100\ncheck_every = 50\nepsilon = 0.001\n{arms}"
        );
        ExperimentConfig::parse(&source, "h.toml", false, &[]).unwrap()
    }

    const ONE_PROTOCOL_ARMS: &str = r#"
[[arms]]
name = "Q-learning + motivational"
agent = { type = "q-learning", alpha = 0.5, epsilon = 0.05 }
instructor = { type = "motivational" }
[[arms]]
name = "R-Max + directive, veto"
agent = { type = "rmax", m = 1, rmax = 1.0 }
instructor = { type = "directive" }
veto = true
[[arms]]
name = "Q-learning + associative, budget"
agent = { type = "q-learning", alpha = 0.5, epsilon = 0.05 }
instructor = { type = "associative" }
interaction_budget = 60
"#;

    /// Drives a studio session with a simulated instructor through the session's events: what a
    /// person does, with the instructor's answers typed in.
    fn drive_session(study: &InstructionStudy, arm: usize, seed: u64) -> instruction::InstructionOutcome {
        let world = &study.worlds[arm];
        let arm_config = &study.config.arms[arm];
        let config = study.loop_config(arm).unwrap();
        let learner =
            crate::learners::instructed(&arm_config.agent, &world.domain, world.gamma, arm_config.veto).unwrap();
        let kind = |reward, action, cluster| AllowedKinds { reward, action, cluster };
        let allowed = match arm_config.instructor {
            InstructorConfig::Motivational { .. } => kind(true, false, false),
            InstructorConfig::Directive { .. } => kind(false, true, false),
            _ => kind(false, false, true),
        };
        let session_config = InstructionSessionConfig {
            horizon: config.horizon,
            check_every: config.check_every,
            interaction_budget: config.interaction_budget,
            reward_source: config.reward_source,
            is_collision: config.is_collision.clone(),
            ..InstructionSessionConfig::new(config.max_steps, allowed)
        };
        let mut session =
            InstructionSession::new(world.domain.env.clone(), learner, world.evaluator.clone(), session_config, seed)
                .unwrap();
        let mut instructor = study.make_instructor(arm).unwrap();
        // A perfect simulated instructor draws no randomness (as a person draws none from the
        // session's generator).
        let mut unused = rng_from_seed(u64::MAX);
        while session.phase() != InstructionPhase::Ended {
            let episodes = session.counters().episodes;
            if let Some(view) = session.view() {
                if let Some(given) = instructor.intervene(&view, &mut unused) {
                    // Refused only after an episode's last step, where the loop ignores it too.
                    let refused = session.apply(&InstructionEvent::Give(given)).is_err();
                    assert!(!refused || session.phase() == InstructionPhase::EpisodeOver, "{given:?}");
                }
            }
            let next = match session.phase() {
                InstructionPhase::EpisodeOver => InstructionEvent::NextEpisode,
                _ => InstructionEvent::Advance(1),
            };
            session.apply(&next).unwrap();
            if session.counters().episodes != episodes || session.phase() == InstructionPhase::Ended {
                instructor.end_episode();
            }
        }
        session.outcome().clone()
    }

    #[test]
    fn an_asking_learner_pays_a_question_for_each_pair_it_is_unsure_of() {
        let arms = r#"
[[arms]]
name = "R-Max, directive, agent-initiated"
agent = { type = "rmax", m = 1, rmax = 1.0 }
instructor = { type = "directive" }
veto = true
initiative = "agent"
[[arms]]
name = "R-Max, motivational, agent-initiated"
agent = { type = "rmax", m = 1, rmax = 1.0 }
instructor = { type = "motivational" }
initiative = "agent"
"#;
        let study = InstructionStudy::new(&highway_experiment(3_000, arms)).unwrap();
        for arm in 0..2 {
            let m = study.run_seed(arm, 1).unwrap().metrics;
            assert!(m["questions"] > 0.0 && m["declined"] > 0.0, "arm {arm}: {m:?}");
            assert_eq!(m["instructor_pauses"], 0.0, "the instructor never pauses on its own");
            assert_eq!(m["human_effort"], m["questions"] + m["interactions"], "arm {arm}");
            assert_eq!(m["questions"] - m["declined"], m["interactions"], "one answer per answered question");
        }
    }

    #[test]
    fn a_simulated_instructor_through_the_studio_session_gets_the_library_loops_metrics() {
        let config = highway_experiment(2_000, ONE_PROTOCOL_ARMS);
        let study = InstructionStudy::new(&config).unwrap();
        for arm in 0..config.arms.len() {
            for seed in [3, 8] {
                let world = &study.worlds[arm];
                let loop_config = study.loop_config(arm).unwrap();
                let library = instruction::run(
                    world.domain.env.as_ref(),
                    study.make_learner(arm).unwrap().as_mut(),
                    study.make_instructor(arm).unwrap().as_mut(),
                    &world.evaluator,
                    &loop_config,
                    &mut rng_from_seed(seed),
                )
                .unwrap();
                let session = drive_session(&study, arm, seed);
                assert!(library.interactions.total() > 0, "arm {arm}: the instructor taught");
                // Steps, interactions by kind, collisions, steps to optimal, every check record.
                assert_eq!(session, library, "arm {arm}, seed {seed}");
                let (a, b) =
                    (study.seed_result(seed, &loop_config, &library), study.seed_result(seed, &loop_config, &session));
                assert_eq!(format!("{:?}", a.metrics), format!("{:?}", b.metrics));
            }
        }
    }

    const NEGATIVES: &str = r#"
name = "n"
title = "N"
description = "d"
kind = "instruction"
seeds = 1
[domain]
name = "highway"
gamma = 0.95
n_cars = 1
[instruction]
max_steps = 500
horizon = 100
check_every = 50
epsilon = 0.001
[[arms]]
name = "plain"
agent = { type = "q-learning", alpha = 0.5, epsilon = 0.05 }
instructor = { type = "directive" }
[[arms]]
name = "negatives"
agent = { type = "q-learning", alpha = 0.5, epsilon = 0.05 }
instructor = { type = "directive", show_negative = 1 }
"#;

    #[test]
    fn show_negative_reaches_the_directive_instructor() {
        let config = ExperimentConfig::parse(NEGATIVES, "n.toml", false, &[]).unwrap();
        let study = InstructionStudy::new(&config).unwrap();
        let q = &study.worlds[0].optimal;
        // A state where a proposal is bad and the worst action is not the best.
        let (state, proposed) = (0..q.n_states())
            .flat_map(|s| (0..q.n_actions()).map(move |a| (s, a)))
            .find(|&(s, a)| q.is_bad(s, a, 1e-3) && q.worst_action(s) != q.best_action(s))
            .unwrap();
        let view = InstructionView {
            state,
            proposed_action: proposed,
            previous: None,
            step: 0,
            episode_step: 0,
            interactions: 0,
            active_cluster: None,
        };
        let mut rng = rng_from_seed(0);
        let mut plain = study.make_instructor(0).unwrap();
        let mut negatives = study.make_instructor(1).unwrap();
        let best = Some(Intervention::Action(q.best_action(state)));
        assert_eq!(plain.intervene(&view, &mut rng), best);
        assert_eq!(negatives.intervene(&view, &mut rng), Some(Intervention::Action(q.worst_action(state))));
        assert_eq!(negatives.intervene(&view, &mut rng), best, "one negative shown, then optimal");
    }

    #[test]
    fn without_the_veto_the_directive_learner_keeps_proposing_what_it_was_steered_from() {
        let veto_first = NEGATIVES.replacen(
            "instructor = { type = \"directive\" }\n",
            "instructor = { type = \"directive\" }\nveto = true\n",
            1,
        );
        let config = ExperimentConfig::parse(&veto_first, "n.toml", false, &[]).unwrap();
        assert!(config.arms[0].veto);
        assert!(!config.arms[1].veto, "the veto is off by default (the thesis's setting)");
        let study = InstructionStudy::new(&config).unwrap();
        // Arm 1 shows one negative, then teaches as arm 0 does; only the veto differs much.
        let corrections = |arm| study.run_seed(arm, 2).unwrap().metrics["interactions"];
        let (with, without) = (corrections(0), corrections(1));
        assert!(without > 2.0 * with, "corrections: {with} with the veto, {without} without");
    }

    #[test]
    fn with_the_veto_both_learners_need_one_correction_per_bad_pair_on_the_optimal_path() {
        // The "463" of highway-directive: a property of the domain, not of the learner.
        let arms = r#"
[[arms]]
name = "Q-learning, veto"
agent = { type = "q-learning", alpha = 0.5, epsilon = 0.05 }
instructor = { type = "directive" }
veto = true
[[arms]]
name = "R-Max, veto"
agent = { type = "rmax", m = 1, rmax = 1.0 }
instructor = { type = "directive" }
veto = true
"#;
        let config = highway_experiment(12_000, arms);
        assert!(config.arms.iter().all(|a| a.veto));
        let study = InstructionStudy::new(&config).unwrap();
        let world = &study.worlds[0];
        let starts = world.domain.mdp.start_states();
        let bad = world.optimal.bad_pairs_on_optimal_path(&world.domain.mdp, &starts, world.evaluator.epsilon());
        for arm in 0..2 {
            let result = study.run_seed(arm, 0).unwrap();
            assert!(result.reached, "arm {arm} reaches the optimum");
            assert_eq!(result.metrics["actions_to_optimal"], bad as f64, "arm {arm}");
            assert_eq!(result.metrics["interactions"], bad as f64, "no correction after the optimum, arm {arm}");
            // Each correction costs the pause the instructor made and the action it gave.
            assert_eq!(result.metrics["human_effort"], 2.0 * bad as f64, "arm {arm}");
            assert_eq!(result.metrics["instructor_pauses"], bad as f64, "arm {arm}");
        }
    }
}
