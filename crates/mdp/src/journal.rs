//! A learner that can be saved: [`JournaledAgent`] keeps, beside the learner, every call that
//! changed it, and [`JournaledAgent::replay`] gives them to a learner built from the same
//! settings (what Python's pickling of a used agent does).
//!
//! The learners have no serialized form, and their state (counts, models, plans, the views of
//! the domain they share) is theirs to shape. Each is a deterministic function of its
//! settings and of the calls it got: `observe`, `learn_from_trace`, `end_episode`, and `act`,
//! which may change a plan (the lock agent's target) but never from the generator's draws. So a
//! replay of the calls into a learner built from the same constructor call gives the same
//! learner, whatever it keeps. A pickle is then as large as the experience (a few tens of bytes
//! per step) and unpickling takes as long as the learning did, without the environment.

use crate::{rng_from_seed, Agent, Episode, Policy, Rng, Trace, Transition};

/// Why a journal could not be replayed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JournalError {
    /// The bytes are not a journal of a learner of these sizes; the message says where.
    #[error("not a learner's journal: {0}")]
    Corrupt(String),
    /// The learner to replay into has had calls already (their number).
    #[error("replay into a new learner: this one has had {0} calls")]
    NotFresh(usize),
    /// `keep_going` said to stop.
    #[error("the replay was interrupted")]
    Interrupted,
}

/// One call that changed the learner.
#[derive(Debug, Clone, PartialEq)]
enum Call {
    Act(usize),
    Observe(Transition),
    LearnFromTrace(Trace),
    EndEpisode,
}

/// A learner and the calls it has had, in order.
pub struct JournaledAgent {
    agent: Box<dyn Agent + Send>,
    calls: Vec<Call>,
}

impl JournaledAgent {
    /// `agent`, with no calls yet.
    pub fn new(agent: Box<dyn Agent + Send>) -> Self {
        Self { agent, calls: Vec::new() }
    }

    /// Whether the learner has had no call that could change it.
    pub fn is_fresh(&self) -> bool {
        self.calls.is_empty()
    }

    /// The calls as bytes: per call a tag byte (0 act, 1 observe, 2 trace, 3 end of episode)
    /// then its numbers, little-endian, each index and length as a u64, a reward as an f64 and
    /// `terminal` as one byte.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.calls.len() * 34);
        let transition = |out: &mut Vec<u8>, t: &Transition| {
            for index in [t.state, t.action, t.next_state] {
                out.extend_from_slice(&(index as u64).to_le_bytes());
            }
            out.extend_from_slice(&t.reward.to_le_bytes());
            out.push(u8::from(t.terminal));
        };
        for call in &self.calls {
            match call {
                Call::Act(state) => {
                    out.push(0);
                    out.extend_from_slice(&(*state as u64).to_le_bytes());
                }
                Call::Observe(t) => {
                    out.push(1);
                    transition(&mut out, t);
                }
                Call::LearnFromTrace(trace) => {
                    out.push(2);
                    out.extend_from_slice(&(trace.start as u64).to_le_bytes());
                    out.extend_from_slice(&(trace.transitions.len() as u64).to_le_bytes());
                    for t in &trace.transitions {
                        transition(&mut out, t);
                    }
                }
                Call::EndEpisode => out.push(3),
            }
        }
        out
    }

    /// Gives the learner (just built from the settings the journal's learner was built from, with
    /// no calls yet) the calls in `bytes` ([`JournaledAgent::to_bytes`]'s), checking each index
    /// against the sizes. `keep_going` is asked every 4096 calls, so a long replay can be stopped.
    ///
    /// # Errors
    /// [`JournalError::NotFresh`] if the learner has had calls already;
    /// [`JournalError::Corrupt`] for bytes that end inside a call, an unknown tag, an index out
    /// of range or a reward that is not finite; [`JournalError::Interrupted`] when `keep_going`
    /// returns false. The learner then holds the calls replayed before the error.
    pub fn replay(
        &mut self,
        bytes: &[u8],
        n_states: usize,
        n_actions: usize,
        keep_going: &mut dyn FnMut() -> bool,
    ) -> Result<(), JournalError> {
        if !self.is_fresh() {
            return Err(JournalError::NotFresh(self.calls.len()));
        }
        let mut reader = Reader { bytes, at: 0, n_states, n_actions };
        // act's choice never matters to what the learner keeps, so any generator will do.
        let mut rng = rng_from_seed(0);
        while reader.at < bytes.len() {
            if self.calls.len().is_multiple_of(4096) && !keep_going() {
                return Err(JournalError::Interrupted);
            }
            let tag = reader.byte()?;
            match tag {
                0 => {
                    let state = reader.index(n_states, "state")?;
                    self.act(state, &mut rng);
                }
                1 => {
                    let t = reader.transition()?;
                    self.observe(&t);
                }
                2 => {
                    let start = reader.index(n_states, "state")?;
                    let len = reader.u64()?;
                    // Each transition takes 33 bytes: a length beyond what is left is corrupt.
                    if len > ((bytes.len() - reader.at) / 33) as u64 {
                        return Err(JournalError::Corrupt(format!(
                            "a trace of {len} steps at byte {} is longer than the data",
                            reader.at
                        )));
                    }
                    let mut trace = Episode::new(start);
                    for _ in 0..len {
                        trace.transitions.push(reader.transition()?);
                    }
                    self.learn_from_trace(&trace);
                }
                3 => self.end_episode(),
                other => {
                    return Err(JournalError::Corrupt(format!("unknown call tag {other} at byte {}", reader.at - 1)))
                }
            }
        }
        Ok(())
    }
}

/// Reads [`JournaledAgent::to_bytes`]'s numbers in order.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    n_states: usize,
    n_actions: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], JournalError> {
        let end = self.at + N;
        let chunk = self
            .bytes
            .get(self.at..end)
            .ok_or_else(|| JournalError::Corrupt(format!("the data ends inside a call at byte {}", self.at)))?;
        self.at = end;
        Ok(chunk.try_into().expect("a slice of N bytes"))
    }

    fn byte(&mut self) -> Result<u8, JournalError> {
        Ok(self.take::<1>()?[0])
    }

    fn u64(&mut self) -> Result<u64, JournalError> {
        Ok(u64::from_le_bytes(self.take()?))
    }

    fn index(&mut self, n: usize, what: &str) -> Result<usize, JournalError> {
        let at = self.at;
        let value = self.u64()?;
        usize::try_from(value).ok().filter(|&v| v < n).ok_or_else(|| {
            JournalError::Corrupt(format!(
                "{what} {value} at byte {at} is out of range (valid: 0 to {})",
                n.saturating_sub(1)
            ))
        })
    }

    fn transition(&mut self) -> Result<Transition, JournalError> {
        let state = self.index(self.n_states, "state")?;
        let action = self.index(self.n_actions, "action")?;
        let next_state = self.index(self.n_states, "state")?;
        let at = self.at;
        let reward = f64::from_le_bytes(self.take()?);
        if !reward.is_finite() {
            return Err(JournalError::Corrupt(format!("the reward at byte {at} is {reward}, not finite")));
        }
        let terminal = match self.byte()? {
            0 => false,
            1 => true,
            other => {
                return Err(JournalError::Corrupt(format!(
                    "terminal flag {other} at byte {} is neither 0 nor 1",
                    self.at - 1
                )))
            }
        };
        Ok(Transition { state, action, reward, next_state, terminal })
    }
}

impl Agent for JournaledAgent {
    fn act(&mut self, state: usize, rng: &mut Rng) -> usize {
        self.calls.push(Call::Act(state));
        self.agent.act(state, rng)
    }

    fn observe(&mut self, transition: &Transition) {
        self.calls.push(Call::Observe(*transition));
        self.agent.observe(transition);
    }

    fn learn_from_trace(&mut self, trace: &Trace) {
        self.calls.push(Call::LearnFromTrace(trace.clone()));
        self.agent.learn_from_trace(trace);
    }

    fn end_episode(&mut self) {
        self.calls.push(Call::EndEpisode);
        self.agent.end_episode();
    }

    fn greedy_policy(&self) -> Policy {
        self.agent.greedy_policy()
    }

    fn can_predict(&self, state: usize, action: usize) -> Option<bool> {
        self.agent.can_predict(state, action)
    }

    fn confident_from(&self, start: usize, horizon: usize) -> Option<bool> {
        self.agent.confident_from(start, horizon)
    }

    fn likeliest_outcome(&self, state: usize, action: usize) -> Option<(usize, bool)> {
        self.agent.likeliest_outcome(state, action)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A learner that keeps every call it gets, to compare a replay with the original.
    #[derive(Default)]
    struct Tape(Vec<Call>);

    impl Agent for Tape {
        fn act(&mut self, state: usize, _rng: &mut Rng) -> usize {
            self.0.push(Call::Act(state));
            0
        }
        fn observe(&mut self, t: &Transition) {
            self.0.push(Call::Observe(*t));
        }
        fn learn_from_trace(&mut self, trace: &Trace) {
            self.0.push(Call::LearnFromTrace(trace.clone()));
        }
        fn end_episode(&mut self) {
            self.0.push(Call::EndEpisode);
        }
        fn greedy_policy(&self) -> Policy {
            Policy::new(vec![0; 4])
        }
    }

    fn t(state: usize, action: usize, reward: f64, next_state: usize, terminal: bool) -> Transition {
        Transition { state, action, reward, next_state, terminal }
    }

    fn journal() -> JournaledAgent {
        let mut j = JournaledAgent::new(Box::new(Tape::default()));
        let mut rng = rng_from_seed(1);
        j.act(2, &mut rng);
        j.observe(&t(2, 1, -0.5, 3, false));
        let mut trace = Episode::new(1);
        trace.transitions.extend([t(1, 0, 1e-300, 2, false), t(2, 2, 20.0, 3, true)]);
        j.learn_from_trace(&trace);
        j.end_episode();
        j.learn_from_trace(&Episode::new(0));
        j
    }

    #[test]
    fn a_replay_gives_the_new_learner_the_same_calls_in_the_same_order() {
        let j = journal();
        let bytes = j.to_bytes();
        let mut replayed = JournaledAgent::new(Box::new(Tape::default()));
        replayed.replay(&bytes, 4, 3, &mut || true).unwrap();
        assert_eq!(replayed.calls, j.calls);
        assert_eq!(replayed.to_bytes(), bytes);
        assert!(!replayed.is_fresh() && JournaledAgent::new(Box::new(Tape::default())).is_fresh());
    }

    #[test]
    fn corrupt_bytes_are_refused_with_where() {
        let bytes = journal().to_bytes();
        let replay = |b: &[u8], n_states: usize| {
            let mut j = JournaledAgent::new(Box::new(Tape::default()));
            j.replay(b, n_states, 3, &mut || true).err().map(|e| e.to_string()).unwrap_or_default()
        };
        assert!(replay(&bytes[..bytes.len() - 3], 4).contains("ends inside a call"));
        assert!(replay(&bytes, 3).contains("state 3 at byte"), "{}", replay(&bytes, 3));
        assert!(replay(&[9], 4).contains("unknown call tag 9 at byte 0"));
        let mut nan = vec![1];
        for index in [0u64, 0, 0] {
            nan.extend_from_slice(&index.to_le_bytes());
        }
        nan.extend_from_slice(&f64::NAN.to_le_bytes());
        nan.push(0);
        assert!(replay(&nan, 4).contains("not finite"));
        let mut long = vec![2];
        long.extend_from_slice(&0u64.to_le_bytes());
        long.extend_from_slice(&u64::MAX.to_le_bytes());
        assert!(replay(&long, 4).contains("longer than the data"));
        let mut stopped = 0;
        let mut j = JournaledAgent::new(Box::new(Tape::default()));
        let interrupted = j.replay(&bytes, 4, 3, &mut || {
            stopped += 1;
            false
        });
        assert_eq!((interrupted.err(), stopped), (Some(JournalError::Interrupted), 1));
        let mut used = journal();
        assert_eq!(used.replay(&bytes, 4, 3, &mut || true), Err(JournalError::NotFresh(5)));
    }
}
