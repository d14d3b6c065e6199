//! The demonstration session (thesis chapter 2 with a person dragging the cursor): samples of a
//! dragged cursor make demonstrations, a learner learns the task from them, and reproductions run
//! for new object positions, with objects possibly moved while they run.
//!
//! Each demonstration has its own [`Layout`] (the cursor's start, the File and the Bin, drawn at
//! random from the session's seed so the task can only be learned relative to the objects). The
//! page samples the dragged cursor at a steady rate (`sample_dt`) and sends each sample; sample
//! times are the session's (index x `sample_dt`), never the page's clock, so a replay is exact.
//! [`DemonstrationEvent::Learn`] hands the demonstrations to a [`DemonstrationLearner`] (help-lfd's
//! task model, assembled in helplab: this crate depends only on help-mdp) and starts a reproduction
//! in a fresh layout. [`DemonstrationEvent::MoveObject`] moves the File or the Bin from a given step
//! of the running reproduction on: the reproduction is recomputed with the object at its new place
//! from that step, so its past is unchanged and the page carries on from where it was.

use super::{check_in, Budget, SessionError};
use help_mdp::{rng_from_seed, Rng};
use rand::Rng as _;

/// The two objects of the mouse task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DemoObject {
    /// The File to pick up first.
    File,
    /// The Bin to drop it in.
    Bin,
}

impl DemoObject {
    /// Index in `[file, bin]`.
    pub fn index(self) -> usize {
        match self {
            Self::File => 0,
            Self::Bin => 1,
        }
    }

    /// The lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::File => "file",
            Self::Bin => "bin",
        }
    }
}

/// Where things are: the cursor's start and the objects `[file, bin]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// The cursor's start.
    pub start: [f64; 2],
    /// The File and the Bin.
    pub objects: [[f64; 2]; 2],
}

/// One finished demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedDemonstration {
    /// Where things were.
    pub layout: Layout,
    /// The cursor's positions, one per `sample_dt`.
    pub samples: Vec<[f64; 2]>,
    /// The time between samples.
    pub sample_dt: f64,
}

/// A task model that can be reproduced (help-lfd's `TaskModel`, wrapped in helplab).
pub trait Reproducer: Send {
    /// The path from `start`, asking `objects(step)` where the File and the Bin are at each step.
    fn reproduce(
        &self,
        start: [f64; 2],
        objects: &mut dyn FnMut(usize) -> [[f64; 2]; 2],
    ) -> Result<Vec<[f64; 2]>, String>;
}

/// Learns a task from demonstrations, deterministically given `seed`.
pub trait DemonstrationLearner: Send + Sync {
    /// The learned model, or why it could not be learned.
    fn learn(&self, demos: &[RecordedDemonstration], seed: u64) -> Result<Box<dyn Reproducer>, String>;
}

/// The settings of a demonstration session.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemonstrationConfig {
    /// The canvas width, in its units (pixels).
    pub width: f64,
    /// The canvas height.
    pub height: f64,
    /// Time between two samples (> 0).
    pub sample_dt: f64,
    /// Fewest samples in a demonstration (>= 2).
    pub min_samples: usize,
    /// Most samples in a demonstration.
    pub max_samples: usize,
    /// Fewest demonstrations before learning (>= 1).
    pub min_demos: usize,
    /// The interaction budget: most demonstrations (>= `min_demos`).
    pub max_demos: usize,
    /// Most reproductions.
    pub max_reproductions: usize,
    /// Most object moves per reproduction.
    pub max_moves: usize,
    /// Objects are at least this far from each other and from the start.
    pub separation: f64,
    /// A reproduction reaches an object when it passes within this distance.
    pub reach_radius: f64,
}

impl Default for DemonstrationConfig {
    /// A 640 x 480 canvas sampled at 20 Hz; 2 to 20 demonstrations of 5 to 2,000 samples; 50
    /// reproductions with 100 moves each; objects 120 apart; reached within 25.
    fn default() -> Self {
        Self {
            width: 640.0,
            height: 480.0,
            sample_dt: 0.05,
            min_samples: 5,
            max_samples: 2_000,
            min_demos: 2,
            max_demos: 20,
            max_reproductions: 50,
            max_moves: 100,
            separation: 120.0,
            reach_radius: 25.0,
        }
    }
}

impl DemonstrationConfig {
    /// Checks every rule.
    pub fn check(&self) -> Result<(), SessionError> {
        let bad = |m: &str| Err(SessionError::Config(m.into()));
        if !(self.width.is_finite() && self.height.is_finite() && self.width >= 100.0 && self.height >= 100.0) {
            return bad("width and height must be finite and at least 100");
        }
        if !(self.sample_dt.is_finite() && self.sample_dt > 0.0) {
            return bad("sample_dt must be finite and positive");
        }
        if self.min_samples < 2 || self.max_samples < self.min_samples {
            return bad("min_samples must be at least 2 and max_samples at least min_samples");
        }
        if self.min_demos == 0 || self.max_demos < self.min_demos {
            return bad("min_demos must be at least 1 and max_demos at least min_demos");
        }
        if self.max_reproductions == 0 {
            return bad("max_reproductions must be at least 1");
        }
        let room = self.width.min(self.height) / 3.0;
        if !(self.separation.is_finite() && self.separation >= 0.0 && self.separation <= room) {
            return bad("separation must be between 0 and a third of the smaller side");
        }
        if !(self.reach_radius.is_finite() && self.reach_radius > 0.0) {
            return bad("reach_radius must be finite and positive");
        }
        Ok(())
    }
}

/// One input of the person.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DemonstrationEvent {
    /// The cursor's position at the next sample time.
    Sample {
        /// x, in `[0, width]`.
        x: f64,
        /// y, in `[0, height]`.
        y: f64,
    },
    /// The demonstration is complete.
    EndDemo,
    /// Throw the current demonstration's samples away.
    DiscardDemo,
    /// The demonstration in progress was cut off (the page reloaded, the connection was lost,
    /// the server restarted): its samples are thrown away, never joined onto the next one.
    /// Recorded by the server, not sent by the person.
    Interrupted,
    /// Learn from the demonstrations and start a reproduction.
    Learn,
    /// Move an object from `step` of the running reproduction on.
    MoveObject {
        /// Which object.
        object: DemoObject,
        /// Its new x.
        x: f64,
        /// Its new y.
        y: f64,
        /// The reproduction step from which it is there (not before the last move's).
        step: usize,
    },
    /// Another reproduction in a fresh layout.
    Reproduce,
    /// Back to demonstrating, in a fresh layout (learn again afterwards).
    Demonstrate,
    /// End the session now.
    End,
}

impl DemonstrationEvent {
    fn name(&self) -> &'static str {
        match self {
            Self::Sample { .. } => "sample",
            Self::EndDemo => "end_demo",
            Self::DiscardDemo => "discard_demo",
            Self::Interrupted => "interrupted",
            Self::Learn => "learn",
            Self::MoveObject { .. } => "move_object",
            Self::Reproduce => "reproduce",
            Self::Demonstrate => "demonstrate",
            Self::End => "end",
        }
    }
}

/// Where the session stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DemonstrationPhase {
    /// Recording demonstrations.
    Demonstrating,
    /// A reproduction is running.
    Reproducing,
    /// Nothing more is taken.
    Ended,
}

impl DemonstrationPhase {
    /// A short name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Demonstrating => "demonstrating",
            Self::Reproducing => "reproducing",
            Self::Ended => "ended",
        }
    }
}

/// An object moved during a reproduction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectMove {
    /// Which object.
    pub object: DemoObject,
    /// Where to.
    pub position: [f64; 2],
    /// From which step on.
    pub step: usize,
}

/// The session's counters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemonstrationCounters {
    /// Demonstrations given (the interactions of this study).
    pub demos: Budget,
    /// Samples in them.
    pub samples: usize,
    /// Demonstrations thrown away.
    pub discarded: usize,
    /// Demonstrations cut off by a reload, a lost connection or a restart, and thrown away.
    pub interrupted: usize,
    /// Times the model was learned.
    pub learned: usize,
    /// Reproductions started.
    pub reproductions: usize,
    /// Object moves during reproductions.
    pub moves: usize,
}

/// How one reproduction went (a point of the learning curve).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemonstrationPoint {
    /// Demonstrations the model was learned from.
    pub demos: usize,
    /// Closest approach to the File (where it was at that step).
    pub file_distance: f64,
    /// Distance from the end of the path to the Bin's final place.
    pub bin_distance: f64,
    /// Whether it reached the File and then ended at the Bin.
    pub success: bool,
    /// Objects moved while it ran.
    pub moves: usize,
}

/// Everything observable about a session, for equality checks of replays.
#[derive(Debug, Clone, PartialEq)]
pub struct DemonstrationSnapshot {
    /// The phase.
    pub phase: DemonstrationPhase,
    /// The current layout.
    pub layout: Layout,
    /// Samples of the demonstration in progress.
    pub current: Vec<[f64; 2]>,
    /// Finished demonstrations.
    pub demos: Vec<RecordedDemonstration>,
    /// The running reproduction's path.
    pub reproduction: Vec<[f64; 2]>,
    /// Its object moves.
    pub moves: Vec<ObjectMove>,
    /// The counters.
    pub counters: DemonstrationCounters,
    /// One point per reproduction (updated as objects move).
    pub curve: Vec<DemonstrationPoint>,
}

/// The demonstration session (module doc).
pub struct DemonstrationSession {
    learner: Box<dyn DemonstrationLearner>,
    model: Option<Box<dyn Reproducer>>,
    model_demos: usize,
    config: DemonstrationConfig,
    seed: u64,
    rng: Rng,
    phase: DemonstrationPhase,
    layout: Layout,
    current: Vec<[f64; 2]>,
    demos: Vec<RecordedDemonstration>,
    reproduction: Vec<[f64; 2]>,
    moves: Vec<ObjectMove>,
    counters: DemonstrationCounters,
    curve: Vec<DemonstrationPoint>,
}

impl std::fmt::Debug for DemonstrationSession {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DemonstrationSession").field("phase", &self.phase).field("counters", &self.counters).finish()
    }
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Where the objects are at `step`, given the layout and the moves (in step order).
fn objects_at(layout: &Layout, moves: &[ObjectMove], step: usize) -> [[f64; 2]; 2] {
    let mut objects = layout.objects;
    for m in moves.iter().take_while(|m| m.step <= step) {
        objects[m.object.index()] = m.position;
    }
    objects
}

impl DemonstrationSession {
    /// Builds the session, in the layout of its first demonstration.
    pub fn new(
        learner: Box<dyn DemonstrationLearner>,
        config: DemonstrationConfig,
        seed: u64,
    ) -> Result<Self, SessionError> {
        config.check()?;
        let mut rng = rng_from_seed(seed);
        let layout = Self::draw_layout(&config, &mut rng);
        Ok(Self {
            learner,
            model: None,
            model_demos: 0,
            config,
            seed,
            rng,
            phase: DemonstrationPhase::Demonstrating,
            layout,
            current: Vec::new(),
            demos: Vec::new(),
            reproduction: Vec::new(),
            moves: Vec::new(),
            counters: DemonstrationCounters {
                demos: Budget::new(Some(config.max_demos)),
                samples: 0,
                discarded: 0,
                interrupted: 0,
                learned: 0,
                reproductions: 0,
                moves: 0,
            },
            curve: Vec::new(),
        })
    }

    /// A start and two objects, uniformly in the canvas less a margin, `separation` apart.
    fn draw_layout(config: &DemonstrationConfig, rng: &mut Rng) -> Layout {
        let margin = 40.0_f64.min(config.width / 10.0);
        let point = |rng: &mut Rng| {
            [rng.gen_range(margin..config.width - margin), rng.gen_range(margin..config.height - margin)]
        };
        let mut best = None;
        for _ in 0..1_000 {
            let (s, f, b) = (point(rng), point(rng), point(rng));
            let gap = distance(s, f).min(distance(s, b)).min(distance(f, b));
            if gap >= config.separation {
                return Layout { start: s, objects: [f, b] };
            }
            if best.as_ref().is_none_or(|(g, _)| gap > *g) {
                best = Some((gap, Layout { start: s, objects: [f, b] }));
            }
        }
        best.map(|(_, l)| l).expect("at least one layout was drawn")
    }

    /// The phase.
    pub fn phase(&self) -> DemonstrationPhase {
        self.phase
    }

    /// The current layout (of the demonstration in progress or of the reproduction).
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The configuration.
    pub fn config(&self) -> &DemonstrationConfig {
        &self.config
    }

    /// The counters.
    pub fn counters(&self) -> &DemonstrationCounters {
        &self.counters
    }

    /// One point per reproduction.
    pub fn curve(&self) -> &[DemonstrationPoint] {
        &self.curve
    }

    /// The running reproduction's path.
    pub fn reproduction(&self) -> &[[f64; 2]] {
        &self.reproduction
    }

    /// Its object moves.
    pub fn moves(&self) -> &[ObjectMove] {
        &self.moves
    }

    /// Samples of the demonstration in progress.
    pub fn current(&self) -> &[[f64; 2]] {
        &self.current
    }

    /// Finished demonstrations.
    pub fn demos(&self) -> &[RecordedDemonstration] {
        &self.demos
    }

    /// Everything observable, for replay checks.
    pub fn snapshot(&self) -> DemonstrationSnapshot {
        DemonstrationSnapshot {
            phase: self.phase,
            layout: self.layout,
            current: self.current.clone(),
            demos: self.demos.clone(),
            reproduction: self.reproduction.clone(),
            moves: self.moves.clone(),
            counters: self.counters,
            curve: self.curve.clone(),
        }
    }

    fn wrong(&self, event: &DemonstrationEvent, hint: &'static str) -> SessionError {
        SessionError::WrongPhase { event: event.name(), phase: self.phase.name(), hint }
    }

    fn check_point(&self, x: f64, y: f64) -> Result<[f64; 2], SessionError> {
        check_in("x", x, 0.0, self.config.width)?;
        check_in("y", y, 0.0, self.config.height)?;
        Ok([x, y])
    }

    /// Applies one input of the person; a refused one leaves the session unchanged.
    pub fn apply(&mut self, event: &DemonstrationEvent) -> Result<(), SessionError> {
        use DemonstrationEvent as E;
        use DemonstrationPhase as P;
        match (self.phase, *event) {
            (P::Ended, _) => Err(SessionError::Ended),
            (_, E::End) => {
                self.phase = P::Ended;
                Ok(())
            }
            (P::Demonstrating, E::Sample { x, y }) => {
                let p = self.check_point(x, y)?;
                if self.current.is_empty() {
                    self.counters.demos.check()?;
                }
                if self.current.len() >= self.config.max_samples {
                    return Err(SessionError::OutOfRange {
                        what: "samples",
                        value: (self.current.len() + 1).to_string(),
                        expected: format!("at most {} per demonstration: end it", self.config.max_samples),
                    });
                }
                self.current.push(p);
                Ok(())
            }
            (P::Demonstrating, E::EndDemo) => {
                if self.current.len() < self.config.min_samples {
                    return Err(SessionError::OutOfRange {
                        what: "samples",
                        value: self.current.len().to_string(),
                        expected: format!(
                            "at least {}: drag from the start to the File, then the Bin",
                            self.config.min_samples
                        ),
                    });
                }
                let samples = std::mem::take(&mut self.current);
                self.counters.samples += samples.len();
                self.counters.demos.used += 1;
                self.demos.push(RecordedDemonstration {
                    layout: self.layout,
                    samples,
                    sample_dt: self.config.sample_dt,
                });
                self.layout = Self::draw_layout(&self.config, &mut self.rng);
                Ok(())
            }
            (P::Demonstrating, E::DiscardDemo) => {
                if self.current.is_empty() {
                    return Err(self.wrong(event, "there is nothing to discard"));
                }
                self.current.clear();
                self.counters.discarded += 1;
                Ok(())
            }
            (P::Demonstrating, E::Interrupted) => {
                if self.current.is_empty() {
                    return Err(self.wrong(event, "no demonstration is in progress"));
                }
                self.current.clear();
                self.counters.interrupted += 1;
                Ok(())
            }
            (P::Demonstrating, E::Learn) => {
                if !self.current.is_empty() {
                    return Err(self.wrong(event, "end or discard the demonstration in progress first"));
                }
                if self.demos.len() < self.config.min_demos {
                    return Err(SessionError::OutOfRange {
                        what: "demonstrations",
                        value: self.demos.len().to_string(),
                        expected: format!("at least {} before learning", self.config.min_demos),
                    });
                }
                if self.counters.reproductions >= self.config.max_reproductions {
                    return Err(SessionError::CapReached {
                        what: "reproductions in a session",
                        cap: self.config.max_reproductions,
                    });
                }
                let seed = self.seed ^ (self.demos.len() as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
                let model = self.learner.learn(&self.demos, seed).map_err(SessionError::Learner)?;
                // Check that the model reproduces before anything changes.
                let mut trial_rng = self.rng.clone();
                let layout = Self::draw_layout(&self.config, &mut trial_rng);
                let path = model.reproduce(layout.start, &mut |_| layout.objects).map_err(SessionError::Learner)?;
                self.rng = trial_rng;
                self.model = Some(model);
                self.model_demos = self.demos.len();
                self.counters.learned += 1;
                self.start_reproduction(layout, path);
                Ok(())
            }
            (P::Demonstrating, _) => Err(self.wrong(event, "drag the cursor, end the demonstration, or learn")),
            (P::Reproducing, E::MoveObject { object, x, y, step }) => {
                let position = self.check_point(x, y)?;
                let first = self.moves.last().map_or(0, |m| m.step);
                if step < first || step > self.reproduction.len() {
                    return Err(SessionError::OutOfRange {
                        what: "step",
                        value: step.to_string(),
                        expected: format!("{first} to {} (not before the last move)", self.reproduction.len()),
                    });
                }
                if self.moves.len() >= self.config.max_moves {
                    return Err(SessionError::CapReached {
                        what: "object moves in one reproduction",
                        cap: self.config.max_moves,
                    });
                }
                let mut moves = self.moves.clone();
                moves.push(ObjectMove { object, position, step });
                let model = self.model.as_ref().expect("a reproduction has a model");
                let layout = self.layout;
                let path = model
                    .reproduce(layout.start, &mut |k| objects_at(&layout, &moves, k))
                    .map_err(SessionError::Learner)?;
                self.moves = moves;
                self.reproduction = path;
                self.counters.moves += 1;
                self.score();
                Ok(())
            }
            (P::Reproducing, E::Reproduce) => {
                if self.counters.reproductions >= self.config.max_reproductions {
                    return Err(SessionError::CapReached {
                        what: "reproductions in a session",
                        cap: self.config.max_reproductions,
                    });
                }
                let mut trial_rng = self.rng.clone();
                let layout = Self::draw_layout(&self.config, &mut trial_rng);
                let model = self.model.as_ref().expect("a reproduction has a model");
                let path = model.reproduce(layout.start, &mut |_| layout.objects).map_err(SessionError::Learner)?;
                self.rng = trial_rng;
                self.start_reproduction(layout, path);
                Ok(())
            }
            (P::Reproducing, E::Demonstrate) => {
                self.counters.demos.check()?;
                self.layout = Self::draw_layout(&self.config, &mut self.rng);
                self.reproduction.clear();
                self.moves.clear();
                self.phase = P::Demonstrating;
                Ok(())
            }
            (P::Reproducing, _) => Err(self.wrong(event, "move an object, reproduce again, or demonstrate more")),
        }
    }

    fn start_reproduction(&mut self, layout: Layout, path: Vec<[f64; 2]>) {
        self.layout = layout;
        self.reproduction = path;
        self.moves.clear();
        self.counters.reproductions += 1;
        self.phase = DemonstrationPhase::Reproducing;
        self.curve.push(DemonstrationPoint {
            demos: self.model_demos,
            file_distance: f64::INFINITY,
            bin_distance: f64::INFINITY,
            success: false,
            moves: 0,
        });
        self.score();
    }

    /// Scores the running reproduction into the last point of the curve.
    fn score(&mut self) {
        let mut file_distance = f64::INFINITY;
        let mut reached_at = None;
        for (k, p) in self.reproduction.iter().enumerate() {
            let d = distance(*p, objects_at(&self.layout, &self.moves, k)[0]);
            if d < file_distance {
                file_distance = d;
            }
            if reached_at.is_none() && d <= self.config.reach_radius {
                reached_at = Some(k);
            }
        }
        let end = self.reproduction.len().saturating_sub(1);
        let bin = objects_at(&self.layout, &self.moves, usize::MAX)[1];
        let bin_distance = self.reproduction.last().map_or(f64::INFINITY, |p| distance(*p, bin));
        let success = reached_at.is_some_and(|k| k < end) && bin_distance <= self.config.reach_radius;
        if let Some(point) = self.curve.last_mut() {
            *point = DemonstrationPoint {
                demos: self.model_demos,
                file_distance,
                bin_distance,
                success,
                moves: self.moves.len(),
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stand-in model: the path goes straight to where the File is, then to where the Bin is,
    /// 20 steps each (it reads the objects at every step, as help-lfd's reproduction does).
    struct Straight;

    impl Reproducer for Straight {
        fn reproduce(
            &self,
            start: [f64; 2],
            objects: &mut dyn FnMut(usize) -> [[f64; 2]; 2],
        ) -> Result<Vec<[f64; 2]>, String> {
            let mut x = start;
            let mut path = vec![x];
            for k in 0..40 {
                let target = objects(k)[usize::from(k >= 20)];
                let left = (if k >= 20 { 40 - k } else { 20 - k }) as f64;
                x = [x[0] + (target[0] - x[0]) / left, x[1] + (target[1] - x[1]) / left];
                path.push(x);
            }
            Ok(path)
        }
    }

    struct StraightLearner;

    impl DemonstrationLearner for StraightLearner {
        fn learn(&self, demos: &[RecordedDemonstration], _seed: u64) -> Result<Box<dyn Reproducer>, String> {
            if demos.iter().any(|d| d.samples.len() > 1_000) {
                return Err("too long".into());
            }
            Ok(Box::new(Straight))
        }
    }

    fn session(seed: u64) -> DemonstrationSession {
        DemonstrationSession::new(Box::new(StraightLearner), DemonstrationConfig::default(), seed).unwrap()
    }

    fn demo(s: &mut DemonstrationSession) {
        let l = *s.layout();
        for p in [l.start, l.objects[0], l.objects[0], l.objects[1], l.objects[1]] {
            s.apply(&DemonstrationEvent::Sample { x: p[0], y: p[1] }).unwrap();
        }
        s.apply(&DemonstrationEvent::EndDemo).unwrap();
    }

    #[test]
    fn layouts_keep_objects_apart_and_inside_the_canvas() {
        let s = session(1);
        let l = s.layout();
        for p in [l.start, l.objects[0], l.objects[1]] {
            assert!((0.0..=640.0).contains(&p[0]) && (0.0..=480.0).contains(&p[1]));
        }
        assert!(distance(l.objects[0], l.objects[1]) >= 120.0);
    }

    #[test]
    fn demonstrations_then_learning_then_a_reproduction_that_adapts_to_a_moved_bin() {
        let mut s = session(2);
        demo(&mut s);
        let first = s.demos()[0].layout;
        demo(&mut s);
        assert_ne!(s.demos()[1].layout, first, "each demonstration has its own layout");
        s.apply(&DemonstrationEvent::Learn).unwrap();
        assert_eq!(s.phase(), DemonstrationPhase::Reproducing);
        assert!(s.curve()[0].success, "{:?}", s.curve()[0]);
        let before = s.reproduction().to_vec();
        s.apply(&DemonstrationEvent::MoveObject { object: DemoObject::Bin, x: 10.0, y: 10.0, step: 25 }).unwrap();
        assert_eq!(&s.reproduction()[..26], &before[..26], "the past is unchanged");
        let end = *s.reproduction().last().unwrap();
        assert!(distance(end, [10.0, 10.0]) < 1e-9);
        assert!(s.curve()[0].success && s.curve()[0].moves == 1);
        assert_eq!(s.counters().demos.used, 2);
    }

    #[test]
    fn replaying_the_same_events_rebuilds_the_same_session() {
        let run = || {
            let mut s = session(9);
            demo(&mut s);
            let _ = s.apply(&DemonstrationEvent::Learn);
            demo(&mut s);
            s.apply(&DemonstrationEvent::Learn).unwrap();
            let _ = s.apply(&DemonstrationEvent::MoveObject { object: DemoObject::File, x: 300.0, y: 200.0, step: 3 });
            let _ = s.apply(&DemonstrationEvent::MoveObject { object: DemoObject::File, x: 300.0, y: 200.0, step: 1 });
            s.apply(&DemonstrationEvent::Reproduce).unwrap();
            s.snapshot()
        };
        let a = run();
        assert_eq!(a, run());
        assert_eq!(a.counters.reproductions, 2);
        assert_eq!(a.counters.moves, 1);
    }

    #[test]
    fn bad_events_are_refused_and_change_nothing() {
        let mut s = session(3);
        let before = s.snapshot();
        for bad in [
            DemonstrationEvent::Sample { x: -1.0, y: 10.0 },
            DemonstrationEvent::Sample { x: 10.0, y: f64::NAN },
            DemonstrationEvent::EndDemo,
            DemonstrationEvent::DiscardDemo,
            DemonstrationEvent::Learn,
            DemonstrationEvent::Reproduce,
            DemonstrationEvent::MoveObject { object: DemoObject::Bin, x: 1.0, y: 1.0, step: 0 },
        ] {
            assert!(s.apply(&bad).is_err(), "{bad:?}");
            assert_eq!(s.snapshot(), before, "{bad:?}");
        }
        demo(&mut s);
        demo(&mut s);
        s.apply(&DemonstrationEvent::Learn).unwrap();
        let running = s.snapshot();
        let n = s.reproduction().len();
        assert!(s
            .apply(&DemonstrationEvent::MoveObject { object: DemoObject::Bin, x: 1.0, y: 1.0, step: n + 1 })
            .is_err());
        assert!(s.apply(&DemonstrationEvent::Sample { x: 1.0, y: 1.0 }).is_err());
        assert_eq!(s.snapshot(), running);
    }

    #[test]
    fn an_interrupted_demonstration_is_thrown_away_and_never_joined_onto_the_next() {
        let mut s = session(4);
        let l = *s.layout();
        for _ in 0..20 {
            s.apply(&DemonstrationEvent::Sample { x: l.objects[0][0], y: l.objects[0][1] }).unwrap();
        }
        s.apply(&DemonstrationEvent::Interrupted).unwrap();
        assert!(s.current().is_empty());
        let again = s.apply(&DemonstrationEvent::Interrupted).unwrap_err();
        assert!(again.to_string().contains("no demonstration"), "{again}");
        demo(&mut s);
        assert_eq!(s.demos()[0].samples.len(), 5, "only the second drag's samples");
        assert_eq!(s.demos()[0].samples[0], l.start);
        assert_eq!((s.counters().interrupted, s.counters().discarded, s.counters().demos.used), (1, 0, 1));
    }

    #[test]
    fn the_demonstration_budget_is_enforced() {
        let config = DemonstrationConfig { min_demos: 1, max_demos: 1, ..DemonstrationConfig::default() };
        let mut s = DemonstrationSession::new(Box::new(StraightLearner), config, 1).unwrap();
        demo(&mut s);
        assert_eq!(
            s.apply(&DemonstrationEvent::Sample { x: 1.0, y: 1.0 }),
            Err(SessionError::BudgetSpent { budget: 1 })
        );
        s.apply(&DemonstrationEvent::Learn).unwrap();
        assert_eq!(s.apply(&DemonstrationEvent::Demonstrate), Err(SessionError::BudgetSpent { budget: 1 }));
    }

    /// The cap on reproductions is its own, not the interaction budget (demonstrations).
    #[test]
    fn the_cap_on_reproductions_is_not_called_the_interaction_budget() {
        let config = DemonstrationConfig { min_demos: 1, max_reproductions: 1, ..DemonstrationConfig::default() };
        let mut s = DemonstrationSession::new(Box::new(StraightLearner), config, 1).unwrap();
        demo(&mut s);
        s.apply(&DemonstrationEvent::Learn).unwrap();
        let e = s.apply(&DemonstrationEvent::Reproduce).unwrap_err();
        assert_eq!(e, SessionError::CapReached { what: "reproductions in a session", cap: 1 });
        assert!(!e.to_string().contains("interaction budget"), "{e}");
    }
}
