//! Performance against the number of human interactions, by kind, across participants: what
//! the researcher page plots and `helplab sessions aggregate` writes.
//!
//! Each session reports its learning curve as [`Progress`] points: cumulative counts of each
//! kind of interaction (traces; rewards, actions, clusters; demonstrations) and the performance
//! then (the fraction of start states where the greedy policy is optimal; for demonstrations, 1
//! if the reproduction reached the File and then the Bin). For every kind a condition used, a
//! session's performance after `x` interactions of that kind is the performance at its last
//! point with at most `x` of them (a step function, as in the experiments' curves). A session that
//! has ended keeps its final performance for larger `x`; one still running counts only up to
//! what it has used, so an unfinished session is never extrapolated. At each `x` the sessions
//! that count give the median and quartiles, and their number is reported with them.

use crate::runner::{step_function_on_grid, CurveBand, CurveSpec};
use crate::stats::Summary;
use serde::Serialize;

/// One point of a session's learning curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// Cumulative interactions so far, by kind (the same kinds, in the same order, at every point
    /// of a session).
    pub counts: Vec<(&'static str, usize)>,
    /// The performance then, in [0, 1].
    pub performance: f64,
}

/// A session as the aggregate sees it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SessionProgress {
    /// Its id in the store.
    pub session: i64,
    /// Its condition.
    pub condition: String,
    /// Its case study (apprenticeship, instruction, demonstration).
    pub study: String,
    /// Whether it has ended (its final performance then holds for larger counts).
    pub ended: bool,
    /// Its learning curve.
    pub points: Vec<Progress>,
    /// Which of its participant's sessions it is, from 1.
    pub trial: usize,
    /// The interactions it had used when it reached its goal, if it did.
    pub to_goal: Option<usize>,
    /// Its questionnaire answers: (questionnaire, item, value), in order.
    pub answers: Vec<(String, String, super::questionnaire::AnswerValue)>,
    /// Its participant's conditions in order (within subjects; empty between).
    pub order: Vec<String>,
    /// Where its condition is in `order`, from 1.
    pub position: Option<usize>,
}

impl SessionProgress {
    /// A stored session and its live (or replayed) state.
    pub fn of(row: &crate::store::SessionRow, live: &super::session::LiveSession) -> Self {
        Self {
            session: row.id,
            condition: row.condition.clone(),
            study: row.kind.clone(),
            ended: live.ended(),
            // A practice phase is logged, not counted.
            points: if live.practicing { Vec::new() } else { live.progress() },
            trial: row.trial,
            to_goal: if live.practicing { None } else { live.interactions_to_goal() },
            answers: live.answers.clone(),
            order: row.order.clone(),
            position: row.position,
        }
    }

    /// Its performance at its last point (0 before any).
    pub fn final_performance(&self) -> f64 {
        self.points.last().map_or(0.0, |p| p.performance)
    }
}

/// A condition at one position of the participants' orders (within subjects): its sessions'
/// final performance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PositionSummary {
    /// The condition.
    pub condition: String,
    /// Where it came in the order, from 1.
    pub position: usize,
    /// Its sessions there that used at least one interaction.
    pub sessions: usize,
    /// Median final performance (null when no session counts).
    pub median: Option<f64>,
    /// 25th percentile.
    pub p25: Option<f64>,
    /// 75th percentile.
    pub p75: Option<f64>,
}

/// For a within-subject design, per condition and position in the order: the sessions there
/// and the median and quartiles of their final performance (carry-over shows as a difference
/// between positions). Sessions without a position, and sessions that used no interaction, are
/// left out. Sorted by condition, then position.
pub fn by_position(sessions: &[SessionProgress]) -> Vec<PositionSummary> {
    let mut groups: std::collections::BTreeMap<(String, usize), Vec<f64>> = std::collections::BTreeMap::new();
    for s in sessions.iter().filter(|s| !s.points.is_empty()) {
        if let Some(position) = s.position {
            groups.entry((s.condition.clone(), position)).or_default().push(s.final_performance());
        }
    }
    groups
        .into_iter()
        .map(|((condition, position), values)| {
            let s = Summary::of(&values);
            PositionSummary {
                condition,
                position,
                sessions: values.len(),
                median: s.map(|s| s.median),
                p25: s.map(|s| s.p25),
                p75: s.map(|s| s.p75),
            }
        })
        .collect()
}

/// [`by_position`] as CSV: `condition,position,sessions,median,p25,p75`.
pub fn by_position_csv(rows: &[PositionSummary]) -> anyhow::Result<String> {
    let mut out = csv::Writer::from_writer(Vec::new());
    out.write_record(["condition", "position", "sessions", "median", "p25", "p75"])?;
    let cell = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
    for r in rows {
        out.write_record([
            r.condition.clone(),
            r.position.to_string(),
            r.sessions.to_string(),
            cell(r.median),
            cell(r.p25),
            cell(r.p75),
        ])?;
    }
    Ok(String::from_utf8(out.into_inner()?)?)
}

/// One condition's band on a chart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConditionBand {
    /// The condition.
    pub condition: String,
    /// Its sessions that used this kind at least once.
    pub sessions: usize,
    /// At each grid point, how many sessions count there.
    pub n: Vec<usize>,
    /// Median performance at each grid point (NaN, written as null, where no session counts).
    pub median: Vec<f64>,
    /// 25th percentile.
    pub p25: Vec<f64>,
    /// 75th percentile.
    pub p75: Vec<f64>,
}

impl ConditionBand {
    /// An empty band for `condition` with `sessions` sessions.
    fn new(condition: String, sessions: usize) -> Self {
        Self { condition, sessions, n: Vec::new(), median: Vec::new(), p25: Vec::new(), p75: Vec::new() }
    }

    /// Appends the next grid point's summary of `values` (NaN where there are none).
    fn push(&mut self, values: &[f64]) -> Option<Summary> {
        let summary = Summary::of(values);
        self.n.push(values.len());
        self.median.push(summary.map_or(f64::NAN, |s| s.median));
        self.p25.push(summary.map_or(f64::NAN, |s| s.p25));
        self.p75.push(summary.map_or(f64::NAN, |s| s.p75));
        summary
    }
}

/// One chart, a band per condition: performance against interactions of one kind in one case
/// study, or (kind `trial`) the interactions a participant needed in each of their trials.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KindChart {
    /// The case study.
    pub study: String,
    /// The kind of interaction on the x axis, or `trial`.
    pub kind: String,
    /// What the x axis counts.
    pub x_label: String,
    /// What the y axis measures.
    pub performance: &'static str,
    /// The top of the y axis (1 for performance).
    pub y_max: f64,
    /// The x values: interaction counts, or trial numbers.
    pub grid: Vec<f64>,
    /// One band per condition, in order of first appearance.
    pub conditions: Vec<ConditionBand>,
}

/// The most grid points of a chart (counts beyond are sampled evenly).
const MAX_GRID: usize = 101;

fn performance_label(study: &str) -> &'static str {
    match study {
        "demonstration" => "share of reproductions that reached the File, then the Bin",
        _ => "fraction of start states where the greedy policy is optimal",
    }
}

/// The integer counts 0..=max, or `MAX_GRID` of them evenly spread when there are more.
fn count_grid(max: usize) -> Vec<f64> {
    if max < MAX_GRID {
        (0..=max).map(|x| x as f64).collect()
    } else {
        let mut grid: Vec<f64> =
            (0..MAX_GRID).map(|i| (max as f64 * i as f64 / (MAX_GRID - 1) as f64).round()).collect();
        grid.dedup();
        grid
    }
}

fn count_of(point: &Progress, kind: &str) -> usize {
    point.counts.iter().find(|(k, _)| *k == kind).map_or(0, |(_, c)| *c)
}

/// The distinct items, in order of first appearance.
fn first_seen<T: PartialEq>(items: impl Iterator<Item = T>) -> Vec<T> {
    let mut seen = Vec::new();
    for item in items {
        if !seen.contains(&item) {
            seen.push(item);
        }
    }
    seen
}

/// The charts for `sessions`: one per case study and kind of interaction some session used, and,
/// for a case study where some participant came back for another trial, one of the interactions
/// needed against the trial number.
pub fn aggregate(sessions: &[SessionProgress]) -> Vec<KindChart> {
    let used = sessions.iter().flat_map(|s| {
        let counts = s.points.iter().flat_map(|p| p.counts.iter());
        counts.filter(|(_, count)| *count > 0).map(move |&(kind, _)| (s.study.clone(), kind))
    });
    let keys = first_seen(used);
    let mut charts: Vec<KindChart> = keys.into_iter().map(|(study, kind)| chart(sessions, &study, kind)).collect();
    let studies = first_seen(sessions.iter().filter(|s| s.trial > 1).map(|s| s.study.as_str()));
    charts.extend(studies.into_iter().map(|study| trials_chart(sessions, study)));
    charts
}

/// Interactions to the goal against the trial number (thesis figure 4.6: the same people
/// teaching again, learning how to teach). Sessions that have not reached the goal are left out;
/// `n` says how many did at each trial.
fn trials_chart(sessions: &[SessionProgress], study: &str) -> KindChart {
    let mine: Vec<&SessionProgress> = sessions.iter().filter(|s| s.study == study).collect();
    let last = mine.iter().map(|s| s.trial).max().unwrap_or(1);
    let grid: Vec<f64> = (1..=last).map(|t| t as f64).collect();
    let conditions = first_seen(mine.iter().map(|s| s.condition.clone()));
    let mut y_max: f64 = 1.0;
    let bands = conditions
        .into_iter()
        .map(|condition| {
            let of: Vec<&&SessionProgress> = mine.iter().filter(|s| s.condition == condition).collect();
            let mut band = ConditionBand::new(condition, of.len());
            for trial in 1..=last {
                let here: Vec<f64> =
                    of.iter().filter(|s| s.trial == trial).filter_map(|s| s.to_goal).map(|n| n as f64).collect();
                if let Some(s) = band.push(&here) {
                    y_max = y_max.max(s.p75);
                }
            }
            band
        })
        .collect();
    KindChart {
        study: study.to_string(),
        kind: "trial".into(),
        x_label: "trial (the participant's n-th session)".into(),
        performance: "human interactions until the goal (sessions that reached it)",
        y_max,
        grid,
        conditions: bands,
    }
}

fn chart(sessions: &[SessionProgress], study: &str, kind: &'static str) -> KindChart {
    // Only the sessions of this study that used this kind at least once.
    let used: Vec<&SessionProgress> = sessions
        .iter()
        .filter(|s| s.study == study && s.points.last().is_some_and(|p| count_of(p, kind) > 0))
        .collect();
    let max = used.iter().filter_map(|s| s.points.last()).map(|p| count_of(p, kind)).max().unwrap_or(0);
    let grid = count_grid(max);
    let conditions = first_seen(used.iter().map(|s| s.condition.clone()));
    let bands = conditions
        .into_iter()
        .map(|condition| {
            let mine: Vec<&&SessionProgress> = used.iter().filter(|s| s.condition == condition).collect();
            let values: Vec<Vec<f64>> = mine
                .iter()
                .map(|s| {
                    let steps: Vec<(f64, f64)> =
                        s.points.iter().map(|p| (count_of(p, kind) as f64, p.performance)).collect();
                    let reached = steps.last().map_or(0.0, |p| p.0);
                    let mut on_grid = step_function_on_grid(&steps, f64::NAN, &grid);
                    if !s.ended {
                        for (v, x) in on_grid.iter_mut().zip(&grid) {
                            if *x > reached {
                                *v = f64::NAN;
                            }
                        }
                    }
                    on_grid
                })
                .collect();
            let mut band = ConditionBand::new(condition, mine.len());
            for i in 0..grid.len() {
                let here: Vec<f64> = values.iter().map(|v| v[i]).filter(|v| v.is_finite()).collect();
                band.push(&here);
            }
            band
        })
        .collect();
    KindChart {
        study: study.to_string(),
        kind: kind.to_string(),
        x_label: format!("{kind} given"),
        performance: performance_label(study),
        y_max: 1.0,
        grid,
        conditions: bands,
    }
}

/// The charts as one CSV table: a row per chart, condition and grid point; `x` is the number of
/// interactions of the chart's kind given, or for kind `trial` the trial number, and `sessions`
/// how many sessions count there.
pub fn to_csv(charts: &[KindChart]) -> String {
    let mut out = String::from("study,kind,condition,x,sessions,median,p25,p75\n");
    let cell = |v: f64| if v.is_finite() { format!("{v}") } else { String::new() };
    for c in charts {
        for b in &c.conditions {
            for (i, x) in c.grid.iter().enumerate() {
                out.push_str(&format!(
                    "{},{},\"{}\",{},{},{},{},{}\n",
                    c.study,
                    c.kind,
                    b.condition.replace('"', "\"\""),
                    x,
                    b.n[i],
                    cell(b.median[i]),
                    cell(b.p25[i]),
                    cell(b.p75[i])
                ));
            }
        }
    }
    out
}

/// One chart as an SVG figure: a median line and quartile band per condition.
pub fn to_svg(chart: &KindChart) -> anyhow::Result<String> {
    let spec = CurveSpec {
        name: format!("{}-{}", chart.study, chart.kind),
        title: format!("{}: {} against {}", chart.study, chart.performance, chart.kind),
        x_label: chart.x_label.clone(),
        y_label: chart.performance.to_string(),
        grid: chart.grid.clone(),
    };
    let bands: Vec<(String, CurveBand)> = chart
        .conditions
        .iter()
        .map(|b| {
            (
                format!("{} (n = {})", b.condition, b.sessions),
                CurveBand {
                    median: b.median.clone(),
                    median_lo: Vec::new(),
                    median_hi: Vec::new(),
                    p25: b.p25.clone(),
                    p75: b.p75.clone(),
                },
            )
        })
        .collect();
    let arms: Vec<(String, &CurveBand)> = bands.iter().map(|(n, b)| (n.clone(), b)).collect();
    crate::plot::learning_curves(&spec, &arms)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn session(condition: &str, ended: bool, points: &[(usize, f64)]) -> SessionProgress {
        SessionProgress {
            session: 0,
            condition: condition.into(),
            study: "apprenticeship".into(),
            ended,
            points: points.iter().map(|&(t, p)| Progress { counts: vec![("traces", t)], performance: p }).collect(),
            trial: 1,
            to_goal: points.iter().find(|p| p.1 == 1.0).map(|p| p.0),
            answers: Vec::new(),
            order: Vec::new(),
            position: None,
        }
    }

    #[test]
    fn the_band_is_the_median_across_participants_of_each_step_function() {
        let sessions = [
            session("a", true, &[(0, 0.0), (1, 0.5), (2, 1.0)]),
            session("a", true, &[(0, 0.2), (1, 0.2), (1, 0.4), (3, 0.8)]),
            session("a", true, &[(0, 0.0), (2, 0.6)]),
        ];
        let charts = aggregate(&sessions);
        assert_eq!(charts.len(), 1);
        let c = &charts[0];
        assert_eq!((c.study.as_str(), c.kind.as_str()), ("apprenticeship", "traces"));
        assert_eq!(c.grid, vec![0.0, 1.0, 2.0, 3.0]);
        let b = &c.conditions[0];
        assert_eq!(b.sessions, 3);
        // After 1 trace: 0.5, 0.4 (the last point with one trace), 0.0 (still at its 0-trace point).
        assert_eq!(b.median, vec![0.0, 0.4, 0.6, 0.8]);
        assert_eq!(b.n, vec![3, 3, 3, 3], "ended sessions keep their final performance");
        assert_eq!(b.p25[3], 0.7);
    }

    #[test]
    fn a_running_session_is_not_extrapolated_and_unused_kinds_get_no_chart() {
        let sessions = [session("a", true, &[(0, 0.0), (4, 1.0)]), session("b", false, &[(0, 0.1), (2, 0.3)])];
        let mut silent = session("c", true, &[(0, 0.0)]);
        silent.points[0].counts.push(("rewards", 0));
        let charts = aggregate(&[sessions[0].clone(), sessions[1].clone(), silent]);
        assert_eq!(charts.len(), 1, "no session gave a reward");
        let c = &charts[0];
        let names: Vec<&str> = c.conditions.iter().map(|b| b.condition.as_str()).collect();
        assert_eq!(names, ["a", "b"], "condition c never used a trace");
        let b = &c.conditions[1];
        assert_eq!(b.n, vec![1, 1, 1, 0, 0]);
        assert!(b.median[3].is_nan());
        let csv = to_csv(&charts);
        assert!(csv.contains("apprenticeship,traces,\"b\",3,0,,,\n"), "{csv}");
        assert!(csv.contains("apprenticeship,traces,\"a\",4,1,1,1,1\n"), "{csv}");
    }

    #[test]
    fn returning_participants_get_a_chart_of_interactions_by_trial() {
        let trial = |condition: &str, trial: usize, to_goal: Option<usize>| SessionProgress {
            trial,
            to_goal,
            ..session(condition, true, &[(0, 0.0), (1, 0.5)])
        };
        let charts = aggregate(&[
            trial("a", 1, Some(6)),
            trial("a", 1, Some(4)),
            trial("a", 2, Some(3)),
            trial("a", 2, None),
            trial("b", 1, Some(9)),
        ]);
        let t = charts.iter().find(|c| c.kind == "trial").expect("a trial chart");
        assert_eq!(t.grid, vec![1.0, 2.0]);
        let a = &t.conditions[0];
        assert_eq!((a.condition.as_str(), a.sessions), ("a", 4));
        assert_eq!(a.median, vec![5.0, 3.0]);
        assert_eq!(a.n, vec![2, 1], "the session that never got there is left out");
        assert!(t.conditions[1].median[1].is_nan(), "b has no second trial");
        assert_eq!(t.y_max, 9.0);
        let once = aggregate(&[trial("a", 1, Some(6))]);
        assert!(once.iter().all(|c| c.kind != "trial"), "no one came back: no trial chart");
    }

    #[test]
    fn long_sessions_get_an_evenly_sampled_grid_that_ends_at_the_largest_count() {
        let grid = count_grid(1000);
        assert_eq!(grid.len(), MAX_GRID);
        assert_eq!((grid[0], grid[MAX_GRID - 1]), (0.0, 1000.0));
        assert!(grid.windows(2).all(|w| w[1] > w[0]));
        assert_eq!(count_grid(3), vec![0.0, 1.0, 2.0, 3.0]);
    }

    #[test]
    fn a_chart_draws_as_svg_with_each_condition_in_the_legend() {
        let charts = aggregate(&[session("taxi-mbp", true, &[(0, 0.0), (2, 1.0)])]);
        let svg = to_svg(&charts[0]).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("taxi-mbp (n = 1)"));
    }

    #[test]
    fn by_position_summarises_each_condition_where_it_came_in_the_order() {
        let placed = |condition: &str, position: Option<usize>, final_performance: f64| SessionProgress {
            order: vec!["a".into(), "b".into()],
            position,
            ..session(condition, true, &[(0, 0.0), (1, final_performance)])
        };
        let sessions = [
            placed("a", Some(1), 0.2),
            placed("a", Some(1), 0.4),
            placed("a", Some(2), 0.9),
            placed("b", Some(2), 1.0),
            placed("b", None, 0.0),
            SessionProgress { position: Some(1), ..session("b", false, &[]) },
        ];
        let rows = by_position(&sessions);
        let keyed: Vec<_> = rows.iter().map(|r| (r.condition.as_str(), r.position, r.sessions, r.median)).collect();
        // Condition a learned more when it came second (carry-over); b has one placed session
        // with interactions: the one without a position and the one that used none are left out.
        assert_eq!(keyed, vec![("a", 1, 2, Some(0.30000000000000004)), ("a", 2, 1, Some(0.9)), ("b", 2, 1, Some(1.0))]);
        let csv = by_position_csv(&rows).unwrap();
        let mut lines = csv.lines();
        assert_eq!(lines.next(), Some("condition,position,sessions,median,p25,p75"));
        assert_eq!(lines.nth(1), Some("a,2,1,0.9,0.9,0.9"));
        let quoted = by_position_csv(&by_position(&[placed("x, \"y\"", Some(1), 0.5)])).unwrap();
        assert_eq!(
            quoted.lines().nth(1),
            Some("\"x, \"\"y\"\"\",1,1,0.5,0.5,0.5"),
            "a condition's name is quoted as CSV"
        );
    }
}
