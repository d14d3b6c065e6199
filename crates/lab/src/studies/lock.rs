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
use crate::config::{AgentConfig, ExperimentConfig, Initiative as ConfigInitiative, LockLearner, TeacherConfig};
use crate::runner::{CurveSpec, SeedResult, Study};
use crate::studies::apprenticeship::{
    effort_curve, initiative, insert_effort_and_final_fraction, insert_effort_curve, insert_protocol_counts,
    insert_valid_traces, step_grid, valid_traces_curve,
};
use help_domains::combination_lock::{
    CombinationLock, LockConfig, LockStart, DEFAULT_STEP_REWARD, DEFAULT_UNLOCK_REWARD,
};
use help_mdp::apprenticeship::{self, Judge, Judgement, ProtocolConfig};
use help_mdp::{
    rng_from_seed, Discount, Environment, Episode, EvaluationSet, Evaluator, MdpError, NoTeacher, PolicyReport, Rng,
    Teacher, Trace, TraceRequest, Transition,
};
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
    /// Whether some arm takes the agent's initiative: then every conjunction arm reports its
    /// human effort (and, with `protocol.effort_curve_max`, the figure `optimal_by_effort`).
    asking: bool,
    effort_grid: Option<Vec<f64>>,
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
                (AgentConfig::LockConjunction { learner, .. }, TeacherConfig::None | TeacherConfig::Optimal) => {
                    LockAgent::new(n, conjunction_learner(*learner, relevant)).map_err(|e| fail(e.to_string()))?;
                    if arm.initiative != ConfigInitiative::Teacher && !matches!(arm.teacher, TeacherConfig::Optimal) {
                        return Err(fail("an asking agent needs teacher = { type = \"optimal\" } to ask".into()));
                    }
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
            asking: config.arms.iter().any(|a| a.initiative != ConfigInitiative::Teacher),
            effort_grid: (protocol.effort_curve_max > 0)
                .then(|| (0..=protocol.effort_curve_max).map(|e| e as f64).collect()),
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

    /// Algorithm 1 (the one [`apprenticeship::Protocol`]) with a closed-form agent, teacher and
    /// judge, under the arm's initiative.
    fn run_conjunction(
        &self,
        arm: usize,
        lock: &CombinationLock,
        learner: LockLearner,
        safe_cost: Option<f64>,
        seed: u64,
    ) -> anyhow::Result<SeedResult> {
        let size = self.sizes[arm];
        let mut agent = LockAgent::new(size.n, conjunction_learner(learner, size.relevant))?;
        if let Some(cost) = safe_cost {
            agent = agent.with_safe_cost(cost);
        }
        let judge = LockJudge::new(lock, self.gamma, self.epsilon);
        let mut teacher: Box<dyn Teacher> = match self.config.arms[arm].teacher {
            TeacherConfig::Optimal => Box::new(LockTeacher {
                lock,
                gamma: self.gamma,
                epsilon: self.epsilon,
                horizon: self.protocol.horizon,
                tried: Default::default(),
            }),
            _ => Box::new(NoTeacher),
        };
        let mut rng = rng_from_seed(seed);
        let outcome = apprenticeship::run_judged(
            lock,
            &mut agent,
            teacher.as_mut(),
            &judge,
            &self.protocol,
            initiative(self.config.arms[arm].initiative),
            &[],
            &mut rng,
        )?;
        let budget = self.protocol.max_agent_steps as f64;
        let mut result = SeedResult { seed, reached: outcome.steps_to_optimal.is_some(), ..Default::default() };
        insert_protocol_counts(&mut result, &outcome, budget, &self.grid);
        let first_open = outcome.records.iter().find(|r| r.ended).map(|r| r.agent_steps as f64);
        result.insert_to_event("steps_to_first_open", first_open, budget);
        if let Some(n) = agent.n_dont_know() {
            result.metrics.insert("dont_knows".into(), n as f64);
        }
        if let Some(n) = agent.n_mistakes() {
            result.metrics.insert("mb_mistakes".into(), n as f64);
        }
        // An experiment that compares initiatives reports the human effort and its figure.
        if self.asking {
            insert_effort_and_final_fraction(&mut result, &outcome);
            if let Some(grid) = &self.effort_grid {
                insert_effort_curve(&mut result, &outcome, grid);
            }
        }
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

/// The truth of a lock as a conjunction over its tumbler bits.
fn truth_of(lock: &CombinationLock) -> Conjunction {
    Conjunction {
        positive: lock.required_bits() & lock.relevant_mask(),
        negative: lock.relevant_mask() & !lock.required_bits(),
    }
}

/// The closed-form judge of a [`LockAgent`] on a flip lock: its greedy policy is optimal from
/// every start exactly when it [`LockAgent::knows`] the combination, its value from a start is
/// [`LockAgent::policy_value`], V* is [`CombinationLock::optimal_value`], and the evaluation set
/// is every one of the `2^n` settings (the starts are uniform). The fraction of starts optimal
/// is [`LockAgent::fraction_optimal`] (NaN where it is too costly to count); the mean regret is
/// not computed (NaN).
struct LockJudge<'a> {
    lock: &'a CombinationLock,
    truth: Conjunction,
    gamma: Discount,
    epsilon: f64,
    states: Vec<usize>,
}

/// The [`LockJudge`]'s memo: the value of the agent's policy at the episode's start (taken when
/// it began), and the last judgement with the agent's [`LockAgent::changes`] then.
#[derive(Debug, Default)]
struct LockMemo {
    at_start: Option<(usize, f64)>,
    last: Option<(usize, PolicyReport)>,
}

impl<'a> LockJudge<'a> {
    fn new(lock: &'a CombinationLock, gamma: Discount, epsilon: f64) -> Self {
        Self { lock, truth: truth_of(lock), gamma, epsilon, states: (0..lock.n_states()).collect() }
    }

    fn value(&self, agent: &LockAgent, state: usize) -> f64 {
        agent.policy_value(state as u64, &self.truth, self.gamma.get(), DEFAULT_STEP_REWARD, DEFAULT_UNLOCK_REWARD)
    }
}

impl Judge<LockAgent> for LockJudge<'_> {
    type Memo = LockMemo;

    fn states(&self) -> &[usize] {
        &self.states
    }

    fn in_set(&self, state: usize) -> bool {
        state < self.states.len()
    }

    fn n_states(&self) -> usize {
        self.states.len()
    }

    fn gamma(&self) -> f64 {
        self.gamma.get()
    }

    fn epsilon(&self) -> f64 {
        self.epsilon
    }

    fn check_transition(&self, t: &Transition) -> Result<(), MdpError> {
        let o = self.lock.outcome(t.state, t.action).map_err(|e| MdpError::BadParameter {
            name: "transition",
            value: e.to_string(),
            expected: "a step of the lock",
        })?;
        if o.next_state == t.next_state && o.terminal == t.terminal && (o.reward - t.reward).abs() <= 1e-9 {
            Ok(())
        } else {
            Err(MdpError::BadParameter {
                name: "transition",
                value: format!("{} --{}--> {} (reward {})", t.state, t.action, t.next_state, t.reward),
                expected: "a transition the true dynamics can produce",
            })
        }
    }

    fn judge(&self, memo: &mut LockMemo, agent: &LockAgent, probes: &[usize]) -> Result<Judgement, MdpError> {
        let report = match memo.last {
            Some((changes, report)) if changes == agent.changes() => report,
            _ => {
                let optimal = agent.knows(&self.truth);
                let fraction_optimal = agent
                    .fraction_optimal(&self.truth, self.gamma.get(), DEFAULT_STEP_REWARD, DEFAULT_UNLOCK_REWARD)
                    .unwrap_or(f64::NAN);
                let report = PolicyReport { optimal, fraction_optimal, mean_regret: f64::NAN };
                memo.last = Some((agent.changes(), report));
                report
            }
        };
        let optimal_on_probes =
            probes.iter().all(|&s| self.value(agent, s) >= self.lock.optimal_value(s, self.gamma) - self.epsilon);
        Ok(Judgement { report, optimal_on_probes })
    }

    fn begin_episode(&self, memo: &mut LockMemo, agent: &LockAgent, start: usize) {
        memo.at_start = Some((start, self.value(agent, start)));
    }

    fn value_at_episode_start(&self, memo: &mut LockMemo, agent: &LockAgent, state: usize) -> Result<f64, MdpError> {
        Ok(match memo.at_start {
            Some((start, value)) if start == state => value,
            _ => self.value(agent, state),
        })
    }

    fn value_now(&self, _memo: &mut LockMemo, agent: &LockAgent, state: usize) -> Result<f64, MdpError> {
        Ok(self.value(agent, state))
    }
}

/// The optimal teacher of a flip lock, in closed form: the test of value on each episode (a
/// step whose Q* is more than epsilon below V* calls for a trace), and a trace that flips the
/// wrong relevant tumblers from the start, lowest first, and unlocks. Asked, it declines when
/// the agent's plan from the start, followed in thought, opens the lock within the horizon with
/// no such mistake; it gives its trace from that start or, when it may choose, from the start
/// whose trace covers the most pairs the learner cannot predict (the agent's start on ties).
struct LockTeacher<'a> {
    lock: &'a CombinationLock,
    gamma: Discount,
    epsilon: f64,
    horizon: usize,
    /// The settings it has seen the lock tried in (in episodes it reviewed or watched, and its
    /// own traces):
    /// what a person could know of what the agent was shown; it never reads the learner.
    tried: std::collections::HashSet<usize>,
}

impl LockTeacher<'_> {
    /// Notes the settings the unlock was tried in.
    fn remember(&mut self, episode: &Episode) {
        let unlock = self.lock.unlock_action();
        self.tried.extend(episode.transitions.iter().filter(|t| t.action == unlock).map(|t| t.state));
    }

    fn q_star(&self, state: usize, action: usize) -> f64 {
        match self.lock.outcome(state, action) {
            Ok(o) if o.terminal => o.reward,
            Ok(o) => o.reward + self.gamma.get() * self.lock.optimal_value(o.next_state, self.gamma),
            Err(_) => f64::NEG_INFINITY,
        }
    }

    fn mistake(&self, t: &Transition) -> bool {
        self.q_star(t.state, t.action)
            < self.lock.optimal_value(t.state, self.gamma) - self.epsilon - help_mdp::TIE_TOLERANCE
    }

    fn demonstrate(&self, start: usize, env: &dyn Environment, rng: &mut Rng) -> Trace {
        let mut trace = Episode::new(start);
        let mut state = start;
        loop {
            let t = env.step(state, self.lock.optimal_action(state), rng);
            trace.transitions.push(t);
            if t.terminal {
                return trace;
            }
            state = t.next_state;
        }
    }
}

impl Teacher for LockTeacher<'_> {
    /// Remembers where the agent tried the lock in an episode it played on its own (shown
    /// between questions, as the studio shows a person).
    fn watch(&mut self, episode: &Episode) {
        self.remember(episode);
    }

    fn review(&mut self, episode: &Episode, env: &dyn Environment, rng: &mut Rng) -> Option<Trace> {
        self.remember(episode);
        let trace =
            episode.transitions.iter().any(|t| self.mistake(t)).then(|| self.demonstrate(episode.start, env, rng));
        if let Some(t) = &trace {
            self.remember(t);
        }
        trace
    }

    fn policy_value(&self, state: usize) -> Option<f64> {
        Some(self.lock.optimal_value(state, self.gamma))
    }

    fn answer(&mut self, question: &TraceRequest<'_>, env: &dyn Environment, rng: &mut Rng) -> Option<Trace> {
        let mut state = question.start;
        for _ in 0..self.horizon {
            let t = env.step(state, question.policy.action(state), rng);
            if self.mistake(&t) {
                break;
            }
            if t.terminal {
                return None;
            }
            state = t.next_state;
        }
        let start = if question.may_choose_start {
            // A trace's only pair a lock learner may not predict is its last, the unlock: the
            // teacher prefers a start whose unlock it has not seen tried (not the learner's
            // `can_predict`, which no person sees).
            let uncovered = |s: usize| {
                let opened_at = (s & !(self.lock.relevant_mask() as usize)) | self.lock.required_bits() as usize;
                usize::from(!self.tried.contains(&opened_at))
            };
            let mut best = (uncovered(question.start), question.start);
            for &s in question.starts.iter().filter(|&&s| s != question.start) {
                let n = uncovered(s);
                if n > best.0 {
                    best = (n, s);
                }
            }
            best.1
        } else {
            question.start
        };
        let trace = self.demonstrate(start, env, rng);
        self.remember(&trace);
        Some(trace)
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
            AgentConfig::LockConjunction { learner, safe_cost } => {
                self.run_conjunction(arm, &lock, learner, safe_cost, seed)
            }
            AgentConfig::Rmax { m, rmax } => self.run_rmax(lock, m, rmax, seed),
            _ => unreachable!("checked in LockStudy::new"),
        }
    }

    fn curves(&self) -> Vec<CurveSpec> {
        let mut curves = vec![valid_traces_curve(&self.config.name, &self.grid)];
        if let (true, Some(grid)) = (self.asking, &self.effort_grid) {
            curves.push(effort_curve(&self.config.name, grid));
        }
        curves
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-arm study of a 6-tumbler lock with 2 relevant, for the teacher's tests.
    pub(super) fn study_for_teacher() -> LockStudy {
        study("[[arms]]\nname = \"a\"\nagent = { type = \"lock-conjunction\", learner = \"mb\" }\nteacher = { type = \"optimal\" }\ndomain = { name = \"lock\", gamma = 0.95, n = 6, k = 2 }\n")
    }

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

    fn asking_study() -> LockStudy {
        let source = crate::registry::find("lock-asking").unwrap().source;
        let sets = ["protocol.max_agent_steps=3000".to_string()];
        LockStudy::new(&ExperimentConfig::parse(source, "lock-asking", false, &sets).unwrap()).unwrap()
    }

    /// Once the learner knows the combination (the greedy policy is optimal from every start)
    /// an asking arm asks no more: the human effort at the end is the effort when it became
    /// optimal. And every arm's counts add up: traces + episodes reviewed + questions.
    #[test]
    fn an_asking_lock_agent_never_asks_once_it_knows_and_the_counts_add_up() {
        let s = asking_study();
        let names = s.arm_names();
        let mut asked_and_learned = 0;
        for (arm, name) in names.iter().enumerate() {
            for seed in 0..4 {
                let r = s.run_seed(arm, seed).unwrap();
                let m = &r.metrics;
                assert_eq!(
                    m["human_effort"],
                    m["traces"] + m["episodes_reviewed"] + m["questions"],
                    "{name}, seed {seed}: {m:?}"
                );
                assert!(m["questions_declined"] <= m["questions"]);
                let asks = s.config.arms[arm].initiative != ConfigInitiative::Teacher;
                if asks && r.reached {
                    asked_and_learned += 1;
                    assert_eq!(
                        m["human_effort"], m["human_effort_to_optimal"],
                        "{name}, seed {seed}: asked after knowing"
                    );
                }
                if !asks {
                    assert_eq!(m["questions"], 0.0, "{name}: the teacher's initiative asks nothing");
                }
            }
        }
        assert!(asked_and_learned >= 8, "the blend and the optimistic asker learn the lock: {asked_and_learned}");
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

#[cfg(test)]
mod pinned {
    use super::*;

    /// The lock through the one `Protocol` gives exactly the numbers the lock study's own
    /// closed-form loop gave before it (pinned from that loop, seeds 1 and 2, a 10-tumbler lock
    /// with 3 relevant): a change in the protocol's order of events or counts would move them.
    #[test]
    fn the_lock_through_the_machine_gives_the_closed_form_loops_numbers() {
        let arms = "[[arms]]\nname = \"mb+t\"\nagent = { type = \"lock-conjunction\", learner = \"mb\" }\n\
                    teacher = { type = \"optimal\" }\ndomain = { name = \"lock\", gamma = 0.95, n = 10, k = 3 }\n\
                    [[arms]]\nname = \"kwik+t\"\nagent = { type = \"lock-conjunction\", learner = \"kwik-to-mbp\" }\n\
                    teacher = { type = \"optimal\" }\ndomain = { name = \"lock\", gamma = 0.95, n = 10, k = 3 }\n\
                    [[arms]]\nname = \"kwik\"\nagent = { type = \"lock-conjunction\", learner = \"kwik-optimistic\" }\n\
                    domain = { name = \"lock\", gamma = 0.95, n = 10, k = 3 }\n\
                    [[arms]]\nname = \"mb\"\nagent = { type = \"lock-conjunction\", learner = \"mb\" }\n\
                    domain = { name = \"lock\", gamma = 0.95, n = 10, k = 3 }\n";
        let source = format!(
            "name = \"t\"\ntitle = \"t\"\ndescription = \"t\"\nkind = \"lock\"\nseeds = 1\n\
             [domain]\nname = \"lock\"\ngamma = 0.95\n\
             [protocol]\nhorizon = 60\nmax_agent_steps = 20000\nmax_episodes = 20000\nepsilon = 0.01\n{arms}"
        );
        let s = LockStudy::new(&ExperimentConfig::parse(&source, "t", false, &[]).unwrap()).unwrap();
        // (arm, seed): episodes, steps_to_first_open, steps_to_optimal, traces, teacher_steps,
        // and the learner's own count (mb_mistakes or dont_knows).
        let pinned: [((usize, u64), [f64; 6]); 8] = [
            ((0, 1), [7937.0, 68.0, 76.0, 4.0, 12.0, 4.0]),
            ((0, 2), [7959.0, 67.0, 71.0, 3.0, 6.0, 3.0]),
            ((1, 1), [7937.0, 68.0, 76.0, 4.0, 12.0, 10.0]),
            ((1, 2), [7959.0, 67.0, 71.0, 3.0, 6.0, 7.0]),
            ((2, 1), [7956.0, 17.0, 34.0, 0.0, 0.0, 16.0]),
            ((2, 2), [7961.0, 53.0, 61.0, 0.0, 0.0, 31.0]),
            ((3, 1), [3283.0, 210.0, 20000.0, 0.0, 0.0, 1.0]),
            ((3, 2), [3341.0, 77.0, 20000.0, 0.0, 0.0, 1.0]),
        ];
        for ((arm, seed), expected) in pinned {
            let r = s.run_seed(arm, seed).unwrap();
            let own = r.metrics.get("mb_mistakes").or(r.metrics.get("dont_knows")).copied().unwrap();
            let got = ["episodes", "steps_to_first_open", "steps_to_optimal", "traces", "teacher_steps"]
                .map(|k| r.metrics[k]);
            assert_eq!([got[0], got[1], got[2], got[3], got[4], own], expected, "arm {arm}, seed {seed}");
            assert_eq!(r.metrics["valid_traces"], r.metrics["traces"], "every trace beat the agent");
            assert_eq!(r.reached, arm != 3, "arm {arm}, seed {seed}");
        }
    }
}

#[cfg(test)]
mod teacher_tests {
    use super::*;
    use help_mdp::{rng_from_seed, Policy};

    /// Choosing the start, the lock teacher prefers one whose unlock it has not seen tried, and
    /// never reads the learner's `can_predict`.
    #[test]
    fn the_lock_teacher_chooses_a_start_by_what_it_has_seen_tried() {
        let study = super::tests::study_for_teacher();
        let lock = study.lock(study.sizes[0], 0).unwrap();
        let mut teacher = LockTeacher {
            lock: &lock,
            gamma: study.gamma,
            epsilon: study.epsilon,
            horizon: 100,
            tried: Default::default(),
        };
        let starts: Vec<usize> = (0..lock.n_states()).collect();
        // A plan that never unlocks: a mistake the teacher answers.
        let flip = Policy::new(vec![0; lock.n_states()]);
        let knows_all = |_: usize, _: usize| true;
        let asked = 0;
        let question = TraceRequest {
            start: asked,
            policy: &flip,
            may_choose_start: true,
            starts: &starts,
            can_predict: &knows_all,
        };
        let mut rng = rng_from_seed(1);
        let first = teacher.answer(&question, &lock, &mut rng).unwrap();
        assert_eq!(first.start, asked, "nothing tried yet: every start ties, the agent's is kept");
        let opened = |t: &Trace| t.transitions.last().map(|t| t.state).unwrap();
        let second = teacher.answer(&question, &lock, &mut rng).unwrap();
        assert_ne!(opened(&second), opened(&first), "the next trace opens the lock in a setting not yet seen");
        let knows_nothing = |_: usize, _: usize| false;
        let q2 = TraceRequest { can_predict: &knows_nothing, ..question };
        let mut other = LockTeacher {
            lock: &lock,
            gamma: study.gamma,
            epsilon: study.epsilon,
            horizon: 100,
            tried: Default::default(),
        };
        assert_eq!(other.answer(&q2, &lock, &mut rng_from_seed(1)).unwrap().start, asked, "the learner is not read");
    }
}
