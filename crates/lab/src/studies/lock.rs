//! The combination-lock study (thesis sections 3.3.2 and 3.3.3): Algorithm 1 on a lock drawn
//! at random per seed, `n` tumblers of which `r` are relevant, episodes starting uniformly over
//! all `2^n` settings.
//!
//! Each arm names its lock by `domain = { name = "lock", n = .., k = r }`; the seed alone draws
//! the combination (stream 2 of its generator), so every arm with the same `n` and `r` meets the
//! same locks. Agents of type `lock-conjunction` (`help_rl::LockAgent`) plan in closed form and
//! are judged in closed form (their greedy policy is optimal from every start exactly when
//! `LockAgent::knows` the combination; V* is `CombinationLock::optimal_value`), so the lock needs
//! no tabular MDP and n can reach 20 and beyond. Flat R-Max (`rmax`) has no such shortcut: it
//! runs Algorithm 1 on the lock's tabular MDP with the exact evaluator, up to 16 tumblers.
//!
//! The teacher (`teacher = { type = "optimal" }`) applies the test of value after each episode:
//! a step whose Q* is more than epsilon below V* calls for a trace, which flips the wrong
//! relevant tumblers from the episode's start (lowest first) and unlocks. A trace is valid when
//! V*(s0) exceeds by more than epsilon the value of the agent's policy at the episode's start.

use crate::bad_input::bad_input;
use crate::config::{AgentConfig, ExperimentConfig, LockLearner, TeacherConfig};
use crate::runner::{CurveSpec, SeedResult, Study};
use crate::studies::apprenticeship::{insert_valid_traces, step_grid, valid_traces_curve};
use help_domains::combination_lock::{
    CombinationLock, LockConfig, LockStart, DEFAULT_STEP_REWARD, DEFAULT_UNLOCK_REWARD,
};
use help_mdp::apprenticeship::{self, ProtocolConfig};
use help_mdp::{rng_from_seed, Discount, Environment, EvaluationSet, Evaluator, NoTeacher};
use help_rl::{Conjunction, ConjunctionLearner, LockAgent, RMax, RMaxParams};

/// The most tumblers of a lock R-Max runs on (its tabular MDP and evaluator are built per seed).
pub const MAX_RMAX_TUMBLERS: usize = 16;

/// One arm's lock size.
#[derive(Debug, Clone, Copy)]
struct LockSize {
    n: usize,
    relevant: usize,
}

/// An experiment of kind `lock`, ready to run seeds.
pub struct LockStudy {
    config: ExperimentConfig,
    sizes: Vec<LockSize>,
    protocol: ProtocolConfig,
    gamma: Discount,
    epsilon: f64,
    grid: Vec<f64>,
}

fn whole(params: &toml::Table, key: &str) -> Option<usize> {
    params.get(key).and_then(|v| v.as_integer()).and_then(|v| usize::try_from(v).ok())
}

impl LockStudy {
    /// Reads every arm's lock size and checks that its agent can run on it.
    pub fn new(config: &ExperimentConfig) -> anyhow::Result<Self> {
        let (Some(domain), Some(protocol)) = (&config.domain, &config.protocol) else {
            return Err(bad_input(format!("{}: a lock study needs [domain] and [protocol]", config.name)));
        };
        let gamma = Discount::new(domain.gamma).map_err(|e| bad_input(format!("{}: {e}", config.name)))?;
        let mut sizes = Vec::with_capacity(config.arms.len());
        for arm in &config.arms {
            let fail = |why: String| bad_input(format!("{}: arm {:?}: {why}", config.name, arm.name));
            let d = arm.domain.as_ref().unwrap_or(domain);
            if d.name != "lock" || d.params.keys().any(|k| k != "n" && k != "k") {
                return Err(fail("use domain = { name = \"lock\", gamma = .., n = .., k = .. }".into()));
            }
            let n = whole(&d.params, "n").ok_or_else(|| fail("domain.n (tumblers) must be a whole number".into()))?;
            let relevant = whole(&d.params, "k").unwrap_or(n);
            LockConfig::random(n, relevant, &mut rng_from_seed(0)).map_err(|e| fail(e.to_string()))?;
            match (&arm.agent, &arm.teacher) {
                (AgentConfig::LockConjunction { learner }, TeacherConfig::None | TeacherConfig::Optimal) => {
                    LockAgent::new(n, conjunction_learner(*learner, relevant)).map_err(|e| fail(e.to_string()))?;
                }
                (AgentConfig::Rmax { .. }, TeacherConfig::None) if n <= MAX_RMAX_TUMBLERS => {}
                (AgentConfig::Rmax { .. }, TeacherConfig::None) => {
                    return Err(fail(format!(
                        "R-Max needs the lock's tabular MDP: use at most {MAX_RMAX_TUMBLERS} tumblers"
                    )))
                }
                _ => {
                    return Err(fail(
                        "a lock study runs lock-conjunction agents (no teacher or the optimal one) and autonomous rmax"
                            .into(),
                    ))
                }
            }
            sizes.push(LockSize { n, relevant });
        }
        Ok(Self {
            config: config.clone(),
            sizes,
            protocol: ProtocolConfig {
                horizon: protocol.horizon,
                max_agent_steps: protocol.max_agent_steps,
                max_episodes: protocol.max_episodes,
            },
            gamma,
            epsilon: protocol.epsilon,
            grid: step_grid(protocol.max_agent_steps as f64, protocol.curve_points),
        })
    }

    /// The seed's lock for `size`: combination from stream 2 of the seed, uniform starts.
    fn lock(&self, size: LockSize, seed: u64) -> anyhow::Result<CombinationLock> {
        let mut rng = rng_from_seed(seed);
        rng.set_stream(2);
        let mut config = LockConfig::random(size.n, size.relevant, &mut rng)?;
        config.start = LockStart::Uniform;
        Ok(CombinationLock::new(&config)?)
    }

    /// Algorithm 1 with a closed-form agent, teacher and judge.
    fn run_conjunction(
        &self,
        arm: usize,
        lock: &CombinationLock,
        learner: LockLearner,
        seed: u64,
    ) -> anyhow::Result<SeedResult> {
        let size = self.sizes[arm];
        let taught = matches!(self.config.arms[arm].teacher, TeacherConfig::Optimal);
        let truth = Conjunction {
            positive: lock.required_bits() & lock.relevant_mask(),
            negative: lock.relevant_mask() & !lock.required_bits(),
        };
        let mut agent = LockAgent::new(size.n, conjunction_learner(learner, size.relevant))?;
        let (gamma, epsilon) = (self.gamma.get(), self.epsilon);
        let unlock = lock.unlock_action();
        let q_star = |s: usize, a: usize| -> anyhow::Result<f64> {
            let o = lock.outcome(s, a)?;
            Ok(o.reward + if o.terminal { 0.0 } else { gamma * lock.optimal_value(o.next_state, self.gamma) })
        };
        let mut rng = rng_from_seed(seed);
        let budget = self.protocol.max_agent_steps;
        let (mut steps, mut episodes, mut traces, mut teacher_steps) = (0usize, 0usize, 0usize, 0usize);
        let mut valid_at = Vec::new();
        let mut first_open = None;
        let mut to_optimal: Option<(usize, usize)> = agent.knows(&truth).then_some((0, 0));
        while steps < budget && episodes < self.protocol.max_episodes {
            let start = lock.reset(&mut rng);
            let value_at_start =
                agent.policy_value(start as u64, &truth, gamma, DEFAULT_STEP_REWARD, DEFAULT_UNLOCK_REWARD);
            let (mut state, mut mistake) = (start, false);
            for _ in 0..self.protocol.horizon {
                if steps >= budget {
                    break;
                }
                let action = agent.act(state as u64, &mut rng);
                mistake |=
                    q_star(state, action)? < lock.optimal_value(state, self.gamma) - epsilon - help_mdp::TIE_TOLERANCE;
                let outcome = lock.outcome(state, action)?;
                steps += 1;
                if action == unlock {
                    agent.observe_unlock(state as u64, outcome.terminal)?;
                }
                if outcome.terminal {
                    first_open.get_or_insert(steps);
                    break;
                }
                state = outcome.next_state;
            }
            agent.end_episode();
            episodes += 1;
            if taught && mistake {
                let mut s = start;
                while !lock.is_open(s) {
                    s = lock.outcome(s, lock.optimal_action(s))?.next_state;
                    teacher_steps += 1;
                }
                teacher_steps += 1;
                agent.observe_unlock(s as u64, true)?;
                traces += 1;
                if lock.optimal_value(start, self.gamma) - epsilon > value_at_start {
                    valid_at.push(steps);
                }
            }
            if !agent.knows(&truth) {
                to_optimal = None;
            } else if to_optimal.is_none() {
                to_optimal = Some((steps, traces));
            }
        }
        let mut result = SeedResult { seed, reached: to_optimal.is_some(), ..Default::default() };
        result.insert_to_event("steps_to_optimal", to_optimal.map(|t| t.0 as f64), budget as f64);
        result.insert_to_event("traces_to_optimal", to_optimal.map(|t| t.1 as f64), traces as f64);
        result.insert_to_event("steps_to_first_open", first_open.map(|s| s as f64), budget as f64);
        for (key, value) in [
            ("traces", traces as f64),
            ("valid_traces", valid_at.len() as f64),
            ("teacher_steps", teacher_steps as f64),
            ("agent_steps", steps as f64),
            ("episodes", episodes as f64),
        ] {
            result.metrics.insert(key.into(), value);
        }
        if let Some(n) = agent.n_dont_know() {
            result.metrics.insert("dont_knows".into(), n as f64);
        }
        if let Some(n) = agent.n_mistakes() {
            result.metrics.insert("mb_mistakes".into(), n as f64);
        }
        insert_valid_traces(&mut result, &valid_at, steps, &self.grid);
        Ok(result)
    }

    /// Autonomous flat R-Max through Algorithm 1 on the lock's tabular MDP, judged exactly.
    fn run_rmax(&self, lock: CombinationLock, m: usize, rmax: f64, seed: u64) -> anyhow::Result<SeedResult> {
        let mdp = lock.tabular_mdp()?;
        let evaluator = Evaluator::new(mdp.clone(), self.gamma, EvaluationSet::StartStates, self.epsilon)?;
        let params = RMaxParams::new(mdp.n_states(), mdp.n_actions(), self.gamma.get(), rmax).m(m).check()?;
        let mut agent = RMax::new(params);
        let mut rng = rng_from_seed(seed);
        let outcome = apprenticeship::run(&lock, &mut agent, &mut NoTeacher, &evaluator, &self.protocol, &mut rng)?;
        let budget = self.protocol.max_agent_steps as f64;
        let mut result = SeedResult { seed, reached: outcome.steps_to_optimal.is_some(), ..Default::default() };
        result.insert_to_event("steps_to_optimal", outcome.steps_to_optimal.map(|s| s as f64), budget);
        let first_open = outcome.records.iter().find(|r| r.ended).map(|r| r.agent_steps as f64);
        result.insert_to_event("steps_to_first_open", first_open, budget);
        result.metrics.insert("agent_steps".into(), outcome.agent_steps as f64);
        result.metrics.insert("episodes".into(), outcome.episodes as f64);
        result.metrics.insert("traces".into(), 0.0);
        insert_valid_traces(&mut result, &[], outcome.agent_steps, &self.grid);
        Ok(result)
    }
}

/// The learner of a `lock-conjunction` agent on a lock with `relevant` relevant tumblers: the
/// KWIK learners enumerate conjunctions of at most that many literals (at least 1).
fn conjunction_learner(learner: LockLearner, relevant: usize) -> ConjunctionLearner {
    let k = relevant.max(1);
    match learner {
        LockLearner::Mb => ConjunctionLearner::Mb,
        LockLearner::KwikToMbp => ConjunctionLearner::KwikToMbp { k },
        LockLearner::KwikOptimistic => ConjunctionLearner::KwikOptimistic { k },
    }
}

impl Study for LockStudy {
    fn arm_names(&self) -> Vec<String> {
        self.config.arms.iter().map(|a| a.name.clone()).collect()
    }

    fn run_seed(&self, arm: usize, seed: u64) -> anyhow::Result<SeedResult> {
        let lock = self.lock(self.sizes[arm], seed)?;
        match self.config.arms[arm].agent {
            AgentConfig::LockConjunction { learner } => self.run_conjunction(arm, &lock, learner, seed),
            AgentConfig::Rmax { m, rmax } => self.run_rmax(lock, m, rmax, seed),
            _ => unreachable!("checked in LockStudy::new"),
        }
    }

    fn curves(&self) -> Vec<CurveSpec> {
        vec![valid_traces_curve(&self.config.name, &self.grid)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn study(arms: &str) -> LockStudy {
        let source = format!(
            "name = \"t\"\ntitle = \"t\"\ndescription = \"t\"\nkind = \"lock\"\nseeds = 1\n\
             [domain]\nname = \"lock\"\ngamma = 0.95\n\
             [protocol]\nhorizon = 60\nmax_agent_steps = 20000\nmax_episodes = 20000\nepsilon = 0.01\n{arms}"
        );
        LockStudy::new(&ExperimentConfig::parse(&source, "t", false, &[]).unwrap()).unwrap()
    }

    #[test]
    fn arms_of_one_size_meet_the_same_lock_and_each_seed_draws_its_own() {
        let s = study("[[arms]]\nname = \"a\"\nagent = { type = \"lock-conjunction\", learner = \"mb\" }\ndomain = { name = \"lock\", gamma = 0.95, n = 20, k = 4 }\n");
        let a = s.lock(s.sizes[0], 3).unwrap();
        assert_eq!(a, s.lock(s.sizes[0], 3).unwrap());
        assert_eq!(a.relevant_mask().count_ones(), 4);
        let differ = (0..5).any(|seed| s.lock(s.sizes[0], seed).unwrap().relevant_mask() != a.relevant_mask());
        assert!(differ, "seeds draw different relevant tumblers");
    }

    #[test]
    fn the_taught_mbp_agent_learns_a_20_tumbler_lock_and_the_untaught_mb_learner_does_not() {
        let arms = "[[arms]]\nname = \"taught\"\nagent = { type = \"lock-conjunction\", learner = \"mb\" }\n\
                    teacher = { type = \"optimal\" }\ndomain = { name = \"lock\", gamma = 0.95, n = 20, k = 4 }\n\
                    [[arms]]\nname = \"alone\"\nagent = { type = \"lock-conjunction\", learner = \"mb\" }\n\
                    domain = { name = \"lock\", gamma = 0.95, n = 20, k = 4 }\n";
        let s = study(arms);
        let taught = s.run_seed(0, 1).unwrap();
        assert!(taught.reached, "{:?}", taught.metrics);
        assert!(taught.metrics["traces_to_optimal"] >= 1.0);
        assert_eq!(taught.metrics["valid_traces"], taught.metrics["traces"], "every trace here beats the agent");
        let alone = s.run_seed(1, 1).unwrap();
        assert!(!alone.reached && alone.capped.contains("steps_to_optimal"));
        assert_eq!(alone.metrics["traces"], 0.0);
    }

    #[test]
    fn rmax_beyond_its_tabular_limit_is_refused() {
        let arms = "[[arms]]\nname = \"r\"\nagent = { type = \"rmax\", m = 1, rmax = 100.0 }\n\
                    domain = { name = \"lock\", gamma = 0.95, n = 20, k = 4 }\n";
        let source = format!(
            "name = \"t\"\ntitle = \"t\"\ndescription = \"t\"\nkind = \"lock\"\nseeds = 1\n\
             [domain]\nname = \"lock\"\ngamma = 0.95\n\
             [protocol]\nhorizon = 60\nmax_agent_steps = 2000\nmax_episodes = 200\nepsilon = 0.01\n{arms}"
        );
        let e = LockStudy::new(&ExperimentConfig::parse(&source, "t", false, &[]).unwrap()).err().unwrap();
        assert!(e.to_string().contains("at most 16 tumblers"), "{e}");
    }
}
