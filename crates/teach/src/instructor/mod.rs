//! Simulated instructors of the instruction protocol (thesis chapter 4): motivational (rewards),
//! directive (actions) and associative (cluster labels), each judging by the optimal Q* of the
//! true MDP, and each with a human-like variant (attention, early or late rewards, fatigue, a
//! budget).
//!
//! They implement [`help_mdp::Instructor`], the trait a person in the studio also implements, so
//! learners (help-rl) cannot tell them apart; the loop that asks them is
//! `help_mdp::instruction::run`. Their neighbour `teacher` holds the apprenticeship teachers.
//!
//! When the learner has the initiative it asks, and they answer through the trait's
//! [`help_mdp::Instructor::answer`], whose default is the judgement they make at a pause: the
//! directive instructor asked about a proposal gives the optimal action if it is bad and declines
//! otherwise; the motivational one asked about the last step punishes it if it was bad (or
//! praises it, as it would) and declines otherwise. Attention, errors and fatigue apply to answers
//! as to any input.
//!
//! # Judging an action
//! An action `a` in state `s` is *bad* when `Q*(s, a) < V*(s) - epsilon`; the optimal action is
//! the best one, lowest index on ties. The instructors compute Q* once ([`OptimalQ`]) from the
//! same MDP (and so the same reward) the evaluator uses.
//!
//! # Human-like behaviour ([`HumanLike`], off by default)
//! - `attention`: the probability the instructor looks at a given pause at all;
//! - `timing` (motivational only): [`Timing::Early`] judges the action *about to be taken* and its
//!   reward lands on the step just taken (people rewarded before the action, section 4.3.1.2);
//!   [`Timing::Late`] judges the step before the one just taken;
//! - errors that grow with fatigue: after `k` interactions an input is wrong with probability
//!   `min(max_error, error + fatigue * k)` (a motivational judgement has the wrong sign, a
//!   directive action or a cluster is drawn among the wrong ones);
//! - `budget`: after this many interactions the instructor stays silent.
//!
//! # Purposefully showing a negative reward (directive, `show_negative`, off by default)
//! The thesis's expert found it important to *show* the learner a negative reward, since a
//! learner steered optimally from the start never sees what is bad (section 4.3.2.2). A
//! directive instructor with `show_negative = K` directs the worst action instead of the best
//! at its first `K` interventions ([`DirectiveInstructor`] gives the rule and its reasons).
//! The motivational instructor has no such option: its every input after a bad action already
//! *is* a negative reward, and it cannot make the learner take an action, so there is nothing
//! for it to show on purpose that it does not show anyway. (Rewarding early or late, `timing`
//! above, is a different matter: human noise in when a reward comes.)
//!
//! ## Errors are per interaction, not per pause
//! The error probability is the chance that an *input the instructor gives* is wrong, never the
//! chance that silence turns into an input. The thesis's instructor "activates the interface
//! module" only "when he feels that agent has performed a suboptimal action" (section 4.3.1):
//! a person who mistypes, or names the wrong cluster, does so when speaking. So a motivational
//! instructor first decides whether to speak exactly as the optimal one does (a bad action, or
//! praise for a good one), and only then may err: the punishment becomes praise (`praise`) or
//! the praise a punishment. Errors therefore never add interactions by themselves: with error
//! probability `p`, about a share `p` of the inputs are wrong, and the count of inputs is that of
//! an error-free instructor facing the same learner. (An earlier version inverted the judgement
//! at every pause, so a 1% error rate turned 1% of the ~30,000 silent pauses at good actions
//! into punishments, whose fatigue raised the error rate further: the budget of 3,000 was spent
//! and learning destroyed.) The directive and associative instructors already erred only when
//! they gave an action or named a cluster.

mod error;
#[cfg(test)]
mod tests;

pub use error::InstructorError;

use help_mdp::{
    argmax_lowest, q_values, value_iteration, ClusterId, Discount, InstructionView, Instructor, Intervention, Question,
    Rng, TabularMdp, Transition, ValueIterationConfig,
};
use rand::Rng as _;

/// Q* and V* of the true MDP, what every simulated instructor judges by.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimalQ {
    n_states: usize,
    n_actions: usize,
    q: Vec<f64>,
    values: Vec<f64>,
}

impl OptimalQ {
    /// Solves `mdp` exactly with discount `gamma`.
    ///
    /// # Errors
    /// Value iteration did not converge (gamma = 1 on a continuing MDP).
    pub fn new(mdp: &TabularMdp, gamma: Discount) -> Result<Self, InstructorError> {
        let values = value_iteration(mdp, &ValueIterationConfig::new(gamma))?.values;
        let q = q_values(mdp, &values, gamma)?;
        Ok(Self { n_states: mdp.n_states(), n_actions: mdp.n_actions(), q, values })
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// Q*(state, action). Panics if out of range.
    pub fn q(&self, state: usize, action: usize) -> f64 {
        self.q[state * self.n_actions + action]
    }

    /// V*(state). Panics if out of range.
    pub fn value(&self, state: usize) -> f64 {
        self.values[state]
    }

    /// The optimal action, lowest index on ties. Panics if out of range.
    pub fn best_action(&self, state: usize) -> usize {
        argmax_lowest(&self.q[state * self.n_actions..(state + 1) * self.n_actions])
    }

    /// The worst action (lowest Q*), lowest index on ties. Panics if out of range.
    pub fn worst_action(&self, state: usize) -> usize {
        let row = &self.q[state * self.n_actions..(state + 1) * self.n_actions];
        let mut worst = 0;
        for (a, &q) in row.iter().enumerate() {
            if q < row[worst] {
                worst = a;
            }
        }
        worst
    }

    /// Whether `action` is worse than optimal in `state` by more than `epsilon`.
    /// (Compared with the best Q*-value of the state, so that rounding between V* and Q* never
    /// makes an optimal action look bad.)
    pub fn is_bad(&self, state: usize, action: usize, epsilon: f64) -> bool {
        let row = &self.q[state * self.n_actions..(state + 1) * self.n_actions];
        let best = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        self.q(state, action) < best - epsilon
    }

    /// The bad pairs (worse than optimal by more than `epsilon`) of the states the optimal policy
    /// ([`Self::best_action`]) reaches from `starts` in `mdp`: everything a directive instructor
    /// steering along that policy can ever correct. A learner that vetoes each corrected proposal
    /// needs at most one correction per pair, whatever its exploration; on the highway both
    /// instructed learners need exactly this many (experiment highway-directive).
    /// Panics if `mdp` is not the MDP this was solved on.
    pub fn bad_pairs_on_optimal_path(&self, mdp: &TabularMdp, starts: &[usize], epsilon: f64) -> usize {
        assert_eq!((mdp.n_states(), mdp.n_actions()), (self.n_states, self.n_actions), "another MDP");
        let mut seen = vec![false; self.n_states];
        let mut stack: Vec<usize> = Vec::new();
        for &s in starts {
            if !std::mem::replace(&mut seen[s], true) {
                stack.push(s);
            }
        }
        let mut bad = 0;
        while let Some(s) = stack.pop() {
            bad += (0..self.n_actions).filter(|&a| self.is_bad(s, a, epsilon)).count();
            for o in mdp.outcomes(s, self.best_action(s)) {
                if o.probability > 0.0 && !o.terminal && !std::mem::replace(&mut seen[o.next_state], true) {
                    stack.push(o.next_state);
                }
            }
        }
        bad
    }

    fn check_view(&self, view: &InstructionView) -> bool {
        view.state < self.n_states && view.proposed_action < self.n_actions
    }

    fn check_transition(&self, t: &Transition) -> bool {
        t.state < self.n_states && t.action < self.n_actions
    }
}

/// When a motivational instructor's judgement comes (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Timing {
    /// Judges the action about to be taken; the reward lands on the step just taken.
    Early,
    /// Judges the step just taken (the optimal instructor).
    #[default]
    OnTime,
    /// Judges the step before the one just taken.
    Late,
}

/// Human-like imperfections (module doc). The default is a perfect instructor: attention 1,
/// on time, no errors, no budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanLike {
    /// Probability of looking at a pause, in (0, 1].
    pub attention: f64,
    /// When rewards come (motivational only).
    pub timing: Timing,
    /// Error probability of the first interaction, in [0, 1].
    pub error: f64,
    /// Added to the error probability per interaction given, >= 0.
    pub fatigue: f64,
    /// The error probability never exceeds this, in [0, 1].
    pub max_error: f64,
    /// Interactions after which the instructor stays silent (`None`: no limit; 0 is refused).
    pub budget: Option<usize>,
}

impl Default for HumanLike {
    fn default() -> Self {
        Self { attention: 1.0, timing: Timing::OnTime, error: 0.0, fatigue: 0.0, max_error: 0.5, budget: None }
    }
}

impl HumanLike {
    /// An error unless every field is in its range.
    pub fn check(&self) -> Result<(), InstructorError> {
        if !(self.attention > 0.0 && self.attention <= 1.0) {
            return Err(bad("attention", self.attention, "a probability in (0, 1]; 1 is always attentive"));
        }
        check_probability("error", self.error)?;
        check_probability("max_error", self.max_error)?;
        if !(self.fatigue.is_finite() && self.fatigue >= 0.0) {
            return Err(bad("fatigue", self.fatigue, "a finite number >= 0, such as 0.001 per interaction"));
        }
        if self.budget == Some(0) {
            return Err(InstructorError::BadParameter {
                name: "budget",
                value: "0".into(),
                expected: "at least 1 interaction, or none for no limit",
            });
        }
        Ok(())
    }
}

fn bad(name: &'static str, value: f64, expected: &'static str) -> InstructorError {
    InstructorError::BadParameter { name, value: value.to_string(), expected }
}

fn check_probability(name: &'static str, value: f64) -> Result<(), InstructorError> {
    if !(0.0..=1.0).contains(&value) {
        return Err(bad(name, value, "a probability in [0, 1]"));
    }
    Ok(())
}

fn check_epsilon(epsilon: f64) -> Result<(), InstructorError> {
    if !(epsilon.is_finite() && epsilon >= 0.0) {
        return Err(bad("epsilon", epsilon, "a finite number >= 0, such as 1e-6 (use the evaluator's)"));
    }
    Ok(())
}

/// The part every instructor shares: attention, fatigue and the budget.
#[derive(Debug, Clone)]
struct Person {
    human: HumanLike,
    given: usize,
}

impl Person {
    fn new(human: HumanLike) -> Result<Self, InstructorError> {
        human.check()?;
        Ok(Self { human, given: 0 })
    }

    /// Whether the instructor looks at this pause (budget left and attentive).
    fn looks(&self, rng: &mut Rng) -> bool {
        if self.human.budget.is_some_and(|b| self.given >= b) {
            return false;
        }
        self.human.attention >= 1.0 || rng.gen::<f64>() < self.human.attention
    }

    /// Whether this interaction is a mistake.
    fn errs(&self, rng: &mut Rng) -> bool {
        let p = (self.human.error + self.human.fatigue * self.given as f64).min(self.human.max_error);
        p > 0.0 && rng.gen::<f64>() < p
    }

    fn give(&mut self, intervention: Intervention) -> Option<Intervention> {
        self.given += 1;
        Some(intervention)
    }
}

/// What a simulated instructor remembers of a run beyond its settings: with it, an instructor
/// rebuilt from the same settings carries on exactly where the first left off (Python's pickling
/// of a used `Instructor`). A field an instructor does not have is 0 or `None`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InstructorMemory {
    /// Interactions given so far (what fatigue and the budget count).
    pub given: usize,
    /// Negative examples shown so far (directive).
    pub negatives_shown: usize,
    /// Pauses left until a noticed mistake's click stops the world (directive watcher).
    pub pending: Option<usize>,
    /// The previous pause's previous transition, what a late instructor judges (motivational).
    pub before_previous: Option<Transition>,
}

/// A simulated instructor whose run can be saved and resumed.
pub trait SimulatedInstructor: Instructor {
    /// What it remembers now.
    fn memory(&self) -> InstructorMemory;

    /// Carries on from `memory` (taken from an instructor with the same settings).
    ///
    /// # Errors
    /// [`InstructorError::BadMemory`] for a state this instructor cannot be in: a field it does
    /// not have set, more interactions than its budget, more negatives than `show_negative`, a
    /// pending click later than its reaction.
    fn resume(&mut self, memory: InstructorMemory) -> Result<(), InstructorError>;
}

impl Person {
    /// Takes `given` from a memory, within the budget.
    fn resume(&mut self, given: usize) -> Result<(), InstructorError> {
        if let Some(budget) = self.human.budget.filter(|&b| given > b) {
            return Err(InstructorError::BadMemory(format!(
                "{given} interactions given, more than the budget of {budget}"
            )));
        }
        self.given = given;
        Ok(())
    }
}

/// A memory field an instructor of `kind` does not have.
fn foreign(kind: &str, field: &str) -> InstructorError {
    InstructorError::BadMemory(format!("a {kind} instructor has no {field}: the memory is another kind's"))
}

impl SimulatedInstructor for MotivationalInstructor {
    fn memory(&self) -> InstructorMemory {
        InstructorMemory { given: self.person.given, before_previous: self.before_previous, ..Default::default() }
    }

    fn resume(&mut self, memory: InstructorMemory) -> Result<(), InstructorError> {
        if memory.negatives_shown != 0 {
            return Err(foreign("motivational", "negatives shown"));
        }
        if memory.pending.is_some() {
            return Err(foreign("motivational", "pending click"));
        }
        self.person.resume(memory.given)?;
        self.before_previous = memory.before_previous;
        Ok(())
    }
}

impl SimulatedInstructor for DirectiveInstructor {
    fn memory(&self) -> InstructorMemory {
        InstructorMemory {
            given: self.person.given,
            negatives_shown: self.shown,
            pending: self.pending,
            before_previous: None,
        }
    }

    fn resume(&mut self, memory: InstructorMemory) -> Result<(), InstructorError> {
        if memory.before_previous.is_some() {
            return Err(foreign("directive", "remembered transition"));
        }
        if memory.negatives_shown > self.params.show_negative {
            return Err(InstructorError::BadMemory(format!(
                "{} negatives shown, more than show_negative = {}",
                memory.negatives_shown, self.params.show_negative
            )));
        }
        if let Some(left) = memory.pending.filter(|&left| left > self.params.reaction) {
            return Err(InstructorError::BadMemory(format!(
                "a click {left} pauses away, later than the reaction of {}",
                self.params.reaction
            )));
        }
        self.person.resume(memory.given)?;
        self.shown = memory.negatives_shown;
        self.pending = memory.pending;
        Ok(())
    }
}

impl SimulatedInstructor for AssociativeInstructor {
    fn memory(&self) -> InstructorMemory {
        InstructorMemory { given: self.person.given, ..Default::default() }
    }

    fn resume(&mut self, memory: InstructorMemory) -> Result<(), InstructorError> {
        if memory.negatives_shown != 0 || memory.pending.is_some() || memory.before_previous.is_some() {
            return Err(foreign("associative", "memory but its interactions"));
        }
        self.person.resume(memory.given)
    }
}

/// A random action other than `right` (or `right` itself with a single action).
fn wrong_action(right: usize, n_actions: usize, rng: &mut Rng) -> usize {
    if n_actions < 2 {
        return right;
    }
    let pick = rng.gen_range(0..n_actions - 1);
    if pick >= right {
        pick + 1
    } else {
        pick
    }
}

/// Settings of a [`MotivationalInstructor`]. Defaults: `epsilon = 1e-6`, `punishment = -1`,
/// `praise = 1`, `praise_probability = 0`, a perfect person.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotivationalParams {
    /// How much worse than optimal an action must be to be punished (>= 0).
    pub epsilon: f64,
    /// The reward after a bad action (finite, < 0).
    pub punishment: f64,
    /// The reward of praise (finite, >= 0).
    pub praise: f64,
    /// The probability of praising a good action, in [0, 1].
    pub praise_probability: f64,
    /// Human-like imperfections.
    pub human: HumanLike,
}

impl Default for MotivationalParams {
    fn default() -> Self {
        Self { epsilon: 1e-6, punishment: -1.0, praise: 1.0, praise_probability: 0.0, human: HumanLike::default() }
    }
}

/// The motivational instructor of section 4.3.1: after an action worse than optimal by more than
/// epsilon it gives a negative reward, after a good one sometimes praise, otherwise nothing (the
/// learner then gets the loop's default reward, 0). Run the loop with
/// `RewardSource::Instructor` so that it is the reward function.
#[derive(Debug, Clone)]
pub struct MotivationalInstructor {
    optimal: OptimalQ,
    params: MotivationalParams,
    person: Person,
    /// The previous pause's previous transition (what a late instructor judges).
    before_previous: Option<Transition>,
}

impl MotivationalInstructor {
    /// An instructor judging by `optimal`.
    ///
    /// # Errors
    /// A parameter out of range (see [`MotivationalParams`] and [`HumanLike`]).
    pub fn new(optimal: OptimalQ, params: MotivationalParams) -> Result<Self, InstructorError> {
        check_epsilon(params.epsilon)?;
        if !(params.punishment.is_finite() && params.punishment < 0.0) {
            return Err(bad("punishment", params.punishment, "a finite negative reward, such as -1"));
        }
        if !(params.praise.is_finite() && params.praise >= 0.0) {
            return Err(bad("praise", params.praise, "a finite reward >= 0, such as 1"));
        }
        check_probability("praise_probability", params.praise_probability)?;
        let person = Person::new(params.human)?;
        Ok(Self { optimal, params, person, before_previous: None })
    }

    /// Interactions given so far.
    pub fn interactions(&self) -> usize {
        self.person.given
    }
}

impl Instructor for MotivationalInstructor {
    fn intervene(&mut self, view: &InstructionView, rng: &mut Rng) -> Option<Intervention> {
        let late = std::mem::replace(&mut self.before_previous, view.previous);
        view.previous?;
        if !self.person.looks(rng) {
            return None;
        }
        let (state, action) = match self.params.human.timing {
            Timing::OnTime => view.previous.map(|t| (t.state, t.action))?,
            Timing::Early => (view.state, view.proposed_action),
            Timing::Late => late.map(|t| (t.state, t.action))?,
        };
        let judged_ok = self.optimal.check_view(view)
            && self.optimal.check_transition(&Transition {
                state,
                action,
                reward: 0.0,
                next_state: 0,
                terminal: false,
            });
        if !judged_ok {
            return None;
        }
        // Decide first whether to speak (a bad action, or praise for a good one); only an input
        // actually given can be a mistake (module doc, "Errors are per interaction").
        let is_bad = self.optimal.is_bad(state, action, self.params.epsilon);
        let praises =
            !is_bad && self.params.praise_probability > 0.0 && rng.gen::<f64>() < self.params.praise_probability;
        if !is_bad && !praises {
            return None;
        }
        let (right, wrong) = (self.params.punishment, self.params.praise);
        let reward = match (is_bad, self.person.errs(rng)) {
            (true, false) | (false, true) => right,
            (true, true) | (false, false) => wrong,
        };
        self.person.give(Intervention::Reward(reward))
    }

    fn end_episode(&mut self) {
        self.before_previous = None;
    }
}

/// Settings of a [`DirectiveInstructor`]. Defaults: `epsilon = 1e-6`, `show_negative = 0` (never
/// shows a negative on purpose), `reaction = 0`, a perfect person: the every-step overrule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirectiveParams {
    /// How much worse than optimal a proposed action must be to be overridden (>= 0).
    pub epsilon: f64,
    /// Steps between noticing a bad proposal and the world stopping ([`DirectiveInstructor`],
    /// "A watcher"): 0 steps in before the bad action; 1 or more lets it happen, and the
    /// learner meets its outcome, before the instructor's click pauses the world.
    pub reaction: usize,
    /// How many times, at its first interventions, the instructor purposefully directs the worst
    /// action instead of the best, so that the learner experiences a negative outcome (see
    /// [`DirectiveInstructor`], "Purposefully showing a negative reward"). 0 is off.
    pub show_negative: usize,
    /// Human-like imperfections (`timing` is not used).
    pub human: HumanLike,
}

impl Default for DirectiveParams {
    fn default() -> Self {
        Self { epsilon: 1e-6, reaction: 0, show_negative: 0, human: HumanLike::default() }
    }
}

/// The directive instructor of section 4.3.2: it pauses the world when it sees the learner about
/// to go wrong (an action worse than optimal by more than epsilon) and gives an action.
///
/// # A watcher, or the every-step overrule
/// The thesis's instructor watches the simulator, "steps in by clicking on the simulator
/// window", and gives the action to take; "for all states where there has been no human
/// intervention, the agent takes actions autonomously" and learns from the environment's reward
/// (section 4.3.2). Two human limits decide when that click comes:
/// - `human.attention`: the probability that the instructor notices a given bad proposal (one
///   draw per step while nothing is pending);
/// - `reaction`: the steps between noticing and the world stopping. With `reaction = r >= 1`
///   the bad action is taken (the learner receives its environment reward, a collision or a
///   step off the road) and the world stops `r` steps later; the instructor then directs the
///   best action of the state the world stopped in if the learner is about to go wrong there,
///   and otherwise lets its proposal stand (an input that changes nothing, still an
///   interaction and a pause: the cost of a late click). While a click is pending the
///   instructor notices nothing else; an episode's end cancels it.
///
/// With attention 1 and reaction 0 the instructor overrules every bad proposal before it is
/// taken, exploration included: our every-step overrule, kept as a labelled variant. A learner
/// under it never takes a bad action, so it never learns what one costs (experiment
/// highway-directive).
///
/// Asked by the learner (agent initiative), the instructor answers at once: reaction is the
/// time a watcher takes to stop a running world, and a question has stopped it already.
///
/// # Purposefully showing a negative reward (`show_negative = K`)
/// The thesis's author, teaching as a directive expert, observed (section 4.3.2.2) that "it is
/// important for the agent to be shown a negative reward ... if the agent is acting optimally
/// right from the start, it will always receive high reward. It will think that all its actions
/// are good because it doesn't have a notion of what is bad. Once the instructor purposefully
/// shows a negative reward, it allows the agent to differentiate states with good reward and
/// those with low reward." The rule implementing it: at each of its first `K` interventions the
/// instructor directs the *worst* action of the state under Q* (lowest index on ties) instead
/// of the best, so the learner takes it and receives the environment's negative reward (on the
/// highway, a collision or a step off the road where there is one); from the `K+1`-th
/// intervention on it directs the best action as usual.
///
/// *When* it steps in does not change: only before a proposed action that is bad (worse than
/// optimal by more than epsilon). So every shown negative is a clearly bad action (the worst is
/// at least as bad as the bad proposal), and the learner is never told that a good action of its
/// own was wrong: a directive override also tells the learner that the *proposed* action is
/// wrong (help-rl's learners veto it in that state), which would be false if the instructor
/// overrode a good proposal to show a crash. When the proposal is itself the worst action, the
/// instructor directs that very action ("go on, see what happens"): an input, though not an
/// override. Each shown negative is an interaction: it counts towards [`Self::interactions`],
/// the budget and the fatigue, and a human-like instructor may err in it (a random other
/// action) as in any input. [`Self::negatives_shown`] counts them.
#[derive(Debug, Clone)]
pub struct DirectiveInstructor {
    optimal: OptimalQ,
    params: DirectiveParams,
    person: Person,
    shown: usize,
    /// Pauses left until a noticed mistake's click stops the world.
    pending: Option<usize>,
}

impl DirectiveInstructor {
    /// An instructor judging by `optimal`.
    ///
    /// # Errors
    /// A parameter out of range.
    pub fn new(optimal: OptimalQ, params: DirectiveParams) -> Result<Self, InstructorError> {
        check_epsilon(params.epsilon)?;
        let person = Person::new(params.human)?;
        Ok(Self { optimal, params, person, shown: 0, pending: None })
    }

    /// Interactions given so far.
    pub fn interactions(&self) -> usize {
        self.person.given
    }

    /// Interventions so far that purposefully directed the worst action (at most `show_negative`).
    pub fn negatives_shown(&self) -> usize {
        self.shown
    }

    /// The action given with the world stopped: at a bad proposal the best action (the worst
    /// while negatives are still to be shown), at a good one the proposal itself.
    fn direct(&mut self, view: &InstructionView, rng: &mut Rng) -> Option<Intervention> {
        let target = if !self.optimal.is_bad(view.state, view.proposed_action, self.params.epsilon) {
            view.proposed_action
        } else if self.shown < self.params.show_negative {
            self.shown += 1;
            self.optimal.worst_action(view.state)
        } else {
            self.optimal.best_action(view.state)
        };
        let action = if self.person.errs(rng) { wrong_action(target, self.optimal.n_actions, rng) } else { target };
        self.person.give(Intervention::Action(action))
    }

    /// Whether the instructor notices a bad proposal at this pause.
    fn notices(&self, view: &InstructionView, rng: &mut Rng) -> bool {
        self.optimal.check_view(view)
            && self.person.looks(rng)
            && self.optimal.is_bad(view.state, view.proposed_action, self.params.epsilon)
    }
}

impl Instructor for DirectiveInstructor {
    fn intervene(&mut self, view: &InstructionView, rng: &mut Rng) -> Option<Intervention> {
        if let Some(left) = self.pending {
            if left > 1 {
                self.pending = Some(left - 1);
                return None;
            }
            self.pending = None;
            let budget_left = self.params.human.budget.is_none_or(|b| self.person.given < b);
            return (self.optimal.check_view(view) && budget_left).then(|| self.direct(view, rng)).flatten();
        }
        if !self.notices(view, rng) {
            return None;
        }
        if self.params.reaction == 0 {
            return self.direct(view, rng);
        }
        self.pending = Some(self.params.reaction);
        None
    }

    fn answer(&mut self, _question: &Question, view: &InstructionView, rng: &mut Rng) -> Option<Intervention> {
        if !self.notices(view, rng) {
            return None;
        }
        self.direct(view, rng)
    }

    fn end_episode(&mut self) {
        self.pending = None;
    }
}

/// Settings of an [`AssociativeInstructor`]. Defaults: `epsilon = 1e-6`, a perfect person.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssociativeParams {
    /// Actions within epsilon of the best are all right (>= 0).
    pub epsilon: f64,
    /// Human-like imperfections (`timing` is not used).
    pub human: HumanLike,
}

impl Default for AssociativeParams {
    fn default() -> Self {
        Self { epsilon: 1e-6, human: HumanLike::default() }
    }
}

/// The associative instructor of section 4.3.3 with continuous clustering: one cluster per
/// optimal action (cluster id = the action's index, a label the learner does not interpret); it
/// names a cluster when the active cluster's action is no longer right in the current state (or
/// none is active), and the loop links every following state to it until it names another.
#[derive(Debug, Clone)]
pub struct AssociativeInstructor {
    optimal: OptimalQ,
    params: AssociativeParams,
    person: Person,
}

impl AssociativeInstructor {
    /// An instructor judging by `optimal`.
    ///
    /// # Errors
    /// A parameter out of range.
    pub fn new(optimal: OptimalQ, params: AssociativeParams) -> Result<Self, InstructorError> {
        check_epsilon(params.epsilon)?;
        let person = Person::new(params.human)?;
        Ok(Self { optimal, params, person })
    }

    /// The number of clusters it can name (one per action): the loop's and the learner's
    /// `max_clusters` must be at least this.
    pub fn n_clusters(&self) -> usize {
        self.optimal.n_actions
    }

    /// Interactions given so far.
    pub fn interactions(&self) -> usize {
        self.person.given
    }
}

impl Instructor for AssociativeInstructor {
    fn intervene(&mut self, view: &InstructionView, rng: &mut Rng) -> Option<Intervention> {
        if !self.optimal.check_view(view) || !self.person.looks(rng) {
            return None;
        }
        let still_right =
            |c: ClusterId| c < self.optimal.n_actions && !self.optimal.is_bad(view.state, c, self.params.epsilon);
        if view.active_cluster.is_some_and(still_right) {
            return None;
        }
        let best = self.optimal.best_action(view.state);
        let cluster = if self.person.errs(rng) { wrong_action(best, self.optimal.n_actions, rng) } else { best };
        self.person.give(Intervention::Cluster(cluster))
    }
}
