//! The experiment runner: every (arm, seed) job in parallel on a pool of worker threads that
//! take the jobs in order (of one experiment, or of several pooled, so no core waits at one
//! experiment's tail), a progress bar on a terminal, and the aggregation of DESIGN section 5
//! into a [`RunSummary`].
//!
//! A study (see `studies`) says how to run one seed of one arm; the runner knows nothing of
//! domains or learners. Results are plain data for `report` and the JSON outputs.

use crate::confidence::{self, Combine, Obs, Statistic};
use crate::config::ExperimentConfig;
use crate::stats::Summary;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Mutex, OnceLock};
use std::time::{Duration, Instant};

/// How often a run without a terminal prints a progress line.
const PROGRESS_EVERY: Duration = Duration::from_secs(15);

/// What one seed of one arm measured.
#[derive(Debug, Clone, Default, Serialize)]
pub struct SeedResult {
    /// The seed it ran with.
    pub seed: u64,
    /// Scalar metrics, e.g. `steps_to_optimal`.
    pub metrics: BTreeMap<String, f64>,
    /// Whether the arm reached its goal (e.g. an optimal policy) within its budget.
    pub reached: bool,
    /// Each curve's values on its grid (see [`CurveSpec`]).
    pub curves: BTreeMap<String, Vec<f64>>,
    /// Metrics whose value is only a lower bound: the seed ran out of budget before the event
    /// the metric counts, and the value recorded is what it had spent (e.g. the step budget).
    pub capped: std::collections::BTreeSet<String>,
}

impl SeedResult {
    /// Records `metric` as `value`, marked capped when `measured` is `None` (the event did not
    /// happen within the budget) and `value` is then the budget spent.
    pub fn insert_to_event(&mut self, metric: &str, measured: Option<f64>, budget: f64) {
        match measured {
            Some(v) => {
                self.metrics.insert(metric.to_string(), v);
            }
            None => {
                self.metrics.insert(metric.to_string(), budget);
                self.capped.insert(metric.to_string());
            }
        }
    }
}

/// A learning curve every seed reports on the same grid of x values.
#[derive(Debug, Clone, Serialize)]
pub struct CurveSpec {
    /// Key in [`SeedResult::curves`].
    pub name: String,
    /// Figure title.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// The x values.
    pub grid: Vec<f64>,
}

/// How to run one experiment's jobs; implemented per kind of study.
pub trait Study: Sync {
    /// The arms' names, in order.
    fn arm_names(&self) -> Vec<String>;
    /// Runs one seed of one arm.
    fn run_seed(&self, arm: usize, seed: u64) -> anyhow::Result<SeedResult>;
    /// The curves each seed reports.
    fn curves(&self) -> Vec<CurveSpec>;
    /// Figures particular to this study (beyond the learning curves), drawn from the summary
    /// into `out` and returned as `(caption, path relative to out)`; most studies have none.
    fn extra_figures(&self, summary: &RunSummary, out: &std::path::Path) -> anyhow::Result<Vec<(String, String)>> {
        let _ = (summary, out);
        Ok(Vec::new())
    }
    /// Markdown stating the study's findings from the summary (e.g. which thesis claims hold);
    /// most studies let the tables speak.
    fn findings(&self, summary: &RunSummary) -> String {
        let _ = summary;
        String::new()
    }
    /// What [`SeedResult::reached`] counts for `arm`, in a few words for the tables and the
    /// JSON (e.g. "optimal policy", "two successes in a row").
    fn reached_criterion(&self, arm: usize) -> String {
        let _ = arm;
        "optimal policy".into()
    }
}

/// One arm's summary: per-metric statistics and how many seeds reached the goal.
#[derive(Debug, Clone, Serialize)]
pub struct ArmSummary {
    /// Per metric, its distribution over seeds.
    #[serde(flatten)]
    pub metrics: BTreeMap<String, Summary>,
    /// Seeds that reached the goal.
    pub n_reached: usize,
    /// What `n_reached` counts (the arm's own criterion, [`Study::reached_criterion`]).
    pub reached_criterion: String,
    /// Per metric, how many seeds' values are capped by the budget (lower bounds, not
    /// measurements); metrics with none are left out.
    pub capped: BTreeMap<String, usize>,
    /// Per metric, the 95% percentile-bootstrap interval of the median over seeds
    /// (`crate::confidence`; capped seeds stay lower bounds, so an open end is `null`).
    pub median_ci95: BTreeMap<String, [Option<f64>; 2]>,
}

/// A curve's median, its interval and quartile band across seeds.
#[derive(Debug, Clone, Serialize)]
pub struct CurveBand {
    /// Median at each grid point.
    pub median: Vec<f64>,
    /// Low end of the median's 95% distribution-free interval at each grid point
    /// ([`confidence::median_order_interval`]).
    pub median_lo: Vec<f64>,
    /// High end of that interval.
    pub median_hi: Vec<f64>,
    /// 25th percentile at each grid point.
    pub p25: Vec<f64>,
    /// 75th percentile at each grid point.
    pub p75: Vec<f64>,
}

/// Everything a run produced: the summary of DESIGN section 6 plus per-seed data and curves.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// The experiment's name.
    pub experiment: String,
    /// Seeds configured per arm (each arm ran at least these).
    pub seeds: usize,
    /// Seeds each arm ran: more than `seeds` where `--seeds auto` added some.
    pub arm_seeds: BTreeMap<String, usize>,
    /// The configuration that ran (after overrides).
    pub config: ExperimentConfig,
    /// Per arm, its metric summaries (ordered by the config's arm order in `arm_order`).
    pub arms: BTreeMap<String, ArmSummary>,
    /// The arms in the configuration's order.
    pub arm_order: Vec<String>,
    /// Every seed's raw result, per arm.
    pub per_seed: BTreeMap<String, Vec<SeedResult>>,
    /// The curves' grids and labels.
    pub curve_specs: Vec<CurveSpec>,
    /// Per curve, per arm, the band across seeds.
    pub curves: BTreeMap<String, BTreeMap<String, CurveBand>>,
    /// Wall-clock seconds the run took.
    pub elapsed_seconds: f64,
}

/// How to run: threads and whether to show progress.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// Worker threads (0 = one per core).
    pub threads: usize,
    /// Show a progress bar (only honoured on a terminal).
    pub progress: bool,
}

/// One job: an arm's index and a seed.
pub type Job = (usize, u64);

/// Every job of `config` with `n_arms` arms, arm by arm, seeds in order: the order a run's
/// per-seed results are kept in, and the order a sharded run is split in.
pub fn jobs(config: &ExperimentConfig, n_arms: usize) -> Vec<Job> {
    (0..n_arms).flat_map(|arm| (0..config.seeds as u64).map(move |i| (arm, config.seed + i))).collect()
}

/// The jobs of `config` when arm `a` runs `counts[a]` seeds (its first seeds, `seed + 0..`).
pub fn jobs_for(config: &ExperimentConfig, counts: &[usize]) -> Vec<Job> {
    counts.iter().enumerate().flat_map(|(arm, &n)| (0..n as u64).map(move |i| (arm, config.seed + i))).collect()
}

/// Every job of `summary` as its per-seed results hold them, with the results.
pub fn jobs_of(summary: &RunSummary) -> Vec<(Job, SeedResult)> {
    let mut out = Vec::new();
    for (arm, name) in summary.arm_order.iter().enumerate() {
        for r in summary.per_seed.get(name).map(Vec::as_slice).unwrap_or_default() {
            out.push(((arm, r.seed), r.clone()));
        }
    }
    out
}

/// The seeds each arm of `summary` ran, in arm order.
pub fn seed_counts(summary: &RunSummary) -> Vec<usize> {
    summary.arm_order.iter().map(|name| summary.per_seed.get(name).map_or(0, Vec::len)).collect()
}

/// The jobs that grow `summary` so that arm `a` has `counts[a]` seeds (never fewer than it has):
/// its next seeds, in arm order.
pub fn extra_jobs(summary: &RunSummary, config: &ExperimentConfig, counts: &[usize]) -> Vec<Job> {
    let have = seed_counts(summary);
    have.iter()
        .zip(counts)
        .enumerate()
        .flat_map(|(arm, (&from, &to))| (from as u64..to.max(from) as u64).map(move |i| (arm, config.seed + i)))
        .collect()
}

/// `summary` with the results of `extra` jobs (from [`extra_jobs`]) added, everything aggregated
/// again, and `seconds` more of run time.
pub fn grow(
    summary: &RunSummary,
    config: &ExperimentConfig,
    study: &dyn Study,
    extra: &[Job],
    results: Vec<SeedResult>,
    seconds: f64,
) -> anyhow::Result<RunSummary> {
    let mut all = jobs_of(summary);
    all.extend(extra.iter().copied().zip(results));
    assemble(config, study, all, summary.elapsed_seconds + seconds)
}

/// Runs every arm for every seed of `config` and aggregates.
pub fn run(config: &ExperimentConfig, study: &dyn Study, options: RunOptions) -> anyhow::Result<RunSummary> {
    let started = Instant::now();
    let jobs = jobs(config, study.arm_names().len());
    let results = run_jobs(config, study, options, &jobs)?;
    assemble(config, study, jobs.into_iter().zip(results).collect(), started.elapsed().as_secs_f64())
}

/// Runs `jobs` of `config` in parallel, with progress, and returns their results in order.
pub fn run_jobs(
    config: &ExperimentConfig,
    study: &dyn Study,
    options: RunOptions,
    jobs: &[Job],
) -> anyhow::Result<Vec<SeedResult>> {
    let batch = [Batch { config, study, jobs: jobs.to_vec() }];
    let mut results = Vec::new();
    run_batches(&batch, options, &config.name, |done| {
        results = done.results;
        Ok(())
    })?;
    Ok(results)
}

/// One experiment's jobs in a pooled run ([`run_batches`]).
pub struct Batch<'a> {
    /// The experiment.
    pub config: &'a ExperimentConfig,
    /// Its study.
    pub study: &'a dyn Study,
    /// The jobs to run.
    pub jobs: Vec<Job>,
}

/// A batch whose jobs have all finished.
pub struct BatchDone {
    /// Its index in the batches given.
    pub index: usize,
    /// Its results, in its jobs' order.
    pub results: Vec<SeedResult>,
    /// Seconds from its first job's start to its last job's end (neighbouring batches share
    /// the cores at the edges of that window).
    pub seconds: f64,
}

/// Runs the jobs of every batch on one pool of `options.threads` workers, which take the jobs in
/// order (batch by batch), so a batch's last jobs run beside the next batch's first ones and no
/// core waits at a tail. `done` is called on the calling thread as each batch finishes (in the
/// order they finish, about the batches' order), while the workers go on. The first job that
/// fails stops the workers and is the error returned; so is the first error of `done`.
pub fn run_batches(
    batches: &[Batch<'_>],
    options: RunOptions,
    label: &str,
    mut done: impl FnMut(BatchDone) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let started = Instant::now();
    let order: Vec<(usize, usize)> =
        batches.iter().enumerate().flat_map(|(b, batch)| (0..batch.jobs.len()).map(move |j| (b, j))).collect();
    let total = order.len();
    let slots: Vec<Vec<Mutex<Option<anyhow::Result<SeedResult>>>>> =
        batches.iter().map(|b| b.jobs.iter().map(|_| Mutex::new(None)).collect()).collect();
    let remaining: Vec<AtomicUsize> = batches.iter().map(|b| AtomicUsize::new(b.jobs.len())).collect();
    let first_start: Vec<OnceLock<Instant>> = batches.iter().map(|_| OnceLock::new()).collect();
    let threads = match options.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    let bar = progress_bar(label, total as u64, options.progress);
    let (next, finished_jobs, stop, finished) =
        (AtomicUsize::new(0), AtomicUsize::new(0), AtomicBool::new(false), AtomicBool::new(false));
    let (sender, finished_batches) = mpsc::channel::<(usize, Instant)>();
    for (b, batch) in batches.iter().enumerate() {
        if batch.jobs.is_empty() {
            let _ = sender.send((b, Instant::now()));
        }
    }
    let outcome = std::thread::scope(|scope| {
        // Without a terminal there is no bar: a line every PROGRESS_EVERY instead.
        if options.progress && bar.is_hidden() {
            scope.spawn(|| progress_lines(label, total, &finished_jobs, &finished, started));
        }
        for _ in 0..threads.min(total) {
            let sender = sender.clone();
            let (order, slots, remaining, first_start) = (&order, &slots, &remaining, &first_start);
            let (next, finished_jobs, stop, bar) = (&next, &finished_jobs, &stop, &bar);
            scope.spawn(move || loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= total || stop.load(Ordering::Relaxed) {
                    break;
                }
                let (b, j) = order[i];
                let batch = &batches[b];
                first_start[b].get_or_init(Instant::now);
                let (arm, seed) = batch.jobs[j];
                let result = batch.study.run_seed(arm, seed).with_context(|| {
                    format!("{}: arm {:?}, seed {seed}", batch.config.name, batch.study.arm_names()[arm])
                });
                if result.is_err() {
                    stop.store(true, Ordering::Relaxed);
                }
                *slots[b][j].lock().unwrap_or_else(|e| e.into_inner()) = Some(result);
                bar.inc(1);
                finished_jobs.fetch_add(1, Ordering::Relaxed);
                if remaining[b].fetch_sub(1, Ordering::AcqRel) == 1 {
                    let _ = sender.send((b, Instant::now()));
                }
            });
        }
        drop(sender);
        let mut outcome = Ok(());
        for (b, ended) in finished_batches {
            if outcome.is_err() {
                continue;
            }
            let results: anyhow::Result<Vec<SeedResult>> = slots[b]
                .iter()
                .map(|slot| {
                    slot.lock().unwrap_or_else(|e| e.into_inner()).take().expect("every job of a finished batch")
                })
                .collect();
            let seconds = first_start[b].get().map_or(0.0, |s| ended.duration_since(*s).as_secs_f64());
            outcome = results.and_then(|results| done(BatchDone { index: b, results, seconds }));
            if outcome.is_err() {
                stop.store(true, Ordering::Relaxed);
            }
        }
        finished.store(true, Ordering::Relaxed);
        outcome
    });
    bar.finish_and_clear();
    outcome?;
    // A failed job stopped the workers before its batch finished: its error is in its slot.
    for slot in slots.into_iter().flatten() {
        if let Some(Err(e)) = slot.into_inner().unwrap_or_else(|e| e.into_inner()) {
            return Err(e);
        }
    }
    Ok(())
}

/// Aggregates the results of every job of `config` (in any order) into its summary; an error
/// names the jobs missing or given twice.
pub fn assemble(
    config: &ExperimentConfig,
    study: &dyn Study,
    mut results: Vec<(Job, SeedResult)>,
    elapsed_seconds: f64,
) -> anyhow::Result<RunSummary> {
    let arm_names = study.arm_names();
    results.sort_by_key(|(job, _)| *job);
    // Each arm runs its first seeds, at least the configured count (more after `--seeds auto`).
    let counts: Vec<usize> = (0..arm_names.len())
        .map(|arm| results.iter().filter(|((a, _), _)| *a == arm).count().max(config.seeds))
        .collect();
    let expected = jobs_for(config, &counts);
    let got: Vec<Job> = results.iter().map(|(job, _)| *job).collect();
    if got != expected {
        let missing: Vec<String> = expected
            .iter()
            .filter(|j| !got.contains(j))
            .map(|(arm, seed)| format!("{} seed {seed}", arm_names[*arm]))
            .collect();
        anyhow::bail!(
            "{}: the results do not hold every (arm, seed) exactly once ({} expected, {} given; missing: {})",
            config.name,
            expected.len(),
            got.len(),
            if missing.is_empty() { "none, some given twice or out of range".to_string() } else { missing.join(", ") }
        );
    }
    let mut per_seed: BTreeMap<String, Vec<SeedResult>> = BTreeMap::new();
    for ((arm, _), result) in results {
        per_seed.entry(arm_names[arm].clone()).or_default().push(result);
    }
    let curve_specs = study.curves();
    let mut arms = BTreeMap::new();
    let mut curves: BTreeMap<String, BTreeMap<String, CurveBand>> = BTreeMap::new();
    for (index, name) in arm_names.iter().enumerate() {
        let seeds = &per_seed[name];
        arms.insert(name.clone(), summarise_arm(name, seeds, study.reached_criterion(index)));
        for spec in &curve_specs {
            curves.entry(spec.name.clone()).or_default().insert(name.clone(), band(seeds, spec));
        }
    }
    let arm_seeds = arm_names.iter().map(|name| (name.clone(), per_seed[name].len())).collect();
    Ok(RunSummary {
        experiment: config.name.clone(),
        seeds: config.seeds,
        arm_seeds,
        config: config.clone(),
        arms,
        arm_order: arm_names,
        per_seed,
        curve_specs,
        curves,
        elapsed_seconds,
    })
}

/// One arm's summary over its seeds.
pub fn summarise_arm(arm_name: &str, seeds: &[SeedResult], reached_criterion: String) -> ArmSummary {
    let mut keys: Vec<&String> = seeds.iter().flat_map(|s| s.metrics.keys()).collect();
    keys.sort();
    keys.dedup();
    let metrics: BTreeMap<String, Summary> = keys
        .into_iter()
        .filter_map(|key| {
            let values: Vec<f64> = seeds.iter().filter_map(|s| s.metrics.get(key).copied()).collect();
            Summary::of(&values).map(|summary| (key.clone(), summary))
        })
        .collect();
    let mut capped: BTreeMap<String, usize> = BTreeMap::new();
    for key in seeds.iter().flat_map(|s| s.capped.iter()) {
        *capped.entry(key.clone()).or_default() += 1;
    }
    let median_ci95 = metrics
        .keys()
        .filter_map(|key: &String| {
            let obs: Vec<Obs> = seeds
                .iter()
                .filter_map(|s| s.metrics.get(key).map(|&v| Obs { value: v, capped: s.capped.contains(key) }))
                .collect();
            let seed = confidence::seed_of(&format!("{arm_name}/{key}"));
            let (_, ci) = confidence::bootstrap(&[&obs], false, Statistic::Median, Combine::One, 0.05, seed)?;
            Some((key.clone(), ci.ends()))
        })
        .collect();
    ArmSummary {
        metrics,
        n_reached: seeds.iter().filter(|s| s.reached).count(),
        reached_criterion,
        capped,
        median_ci95,
    }
}

fn band(seeds: &[SeedResult], spec: &CurveSpec) -> CurveBand {
    let mut out = CurveBand {
        median: Vec::new(),
        median_lo: Vec::new(),
        median_hi: Vec::new(),
        p25: Vec::new(),
        p75: Vec::new(),
    };
    for i in 0..spec.grid.len() {
        let mut column: Vec<f64> =
            seeds.iter().filter_map(|s| s.curves.get(&spec.name).and_then(|c| c.get(i)).copied()).collect();
        column.retain(|v| v.is_finite());
        column.sort_by(f64::total_cmp);
        if column.is_empty() {
            out.median.push(f64::NAN);
            out.median_lo.push(f64::NAN);
            out.median_hi.push(f64::NAN);
            out.p25.push(f64::NAN);
            out.p75.push(f64::NAN);
            continue;
        }
        out.median.push(crate::stats::quantile(&column, 0.5));
        let (lo, hi) = confidence::median_order_interval(&column, 0.05);
        out.median_lo.push(lo);
        out.median_hi.push(hi);
        out.p25.push(crate::stats::quantile(&column, 0.25));
        out.p75.push(crate::stats::quantile(&column, 0.75));
    }
    out
}

/// Prints `name: done/total runs, elapsed, ETA` to stderr every [`PROGRESS_EVERY`] until
/// `finished` is set (checked every 100 ms, so a run never waits long for this thread).
fn progress_lines(name: &str, total: usize, done: &AtomicUsize, finished: &AtomicBool, started: Instant) {
    let mut next = started + PROGRESS_EVERY;
    while !finished.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(100));
        if Instant::now() < next {
            continue;
        }
        next += PROGRESS_EVERY;
        let n = done.load(Ordering::Relaxed);
        let elapsed = started.elapsed().as_secs_f64();
        let eta = if n > 0 { format!("{:.0} s", elapsed / n as f64 * (total - n) as f64) } else { "unknown".into() };
        eprintln!("  {name}: {n}/{total} runs, {elapsed:.0} s so far, eta {eta}");
    }
}

/// A progress bar on stderr when asked for and stderr is a terminal; hidden otherwise.
pub fn progress_bar(name: &str, total: u64, show: bool) -> ProgressBar {
    use std::io::IsTerminal;
    if !show || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    let style = ProgressStyle::with_template("{msg:24} [{bar:30}] {pos}/{len} runs  {elapsed_precise} (eta {eta})")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    bar.set_style(style);
    bar.set_message(name.to_string());
    bar
}

/// Resamples a step function given as `(x, y)` points (x increasing) onto `grid`: the value at
/// a grid point is the y of the last point at or before it, or `initial` before the first.
pub fn step_function_on_grid(points: &[(f64, f64)], initial: f64, grid: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(grid.len());
    let mut next = 0;
    let mut current = initial;
    for &x in grid {
        while next < points.len() && points[next].0 <= x {
            current = points[next].1;
            next += 1;
        }
        out.push(current);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_function_holds_last_value() {
        let points = [(1.0, 0.5), (3.0, 1.0)];
        assert_eq!(step_function_on_grid(&points, 0.0, &[0.0, 1.0, 2.0, 3.0, 9.0]), vec![0.0, 0.5, 0.5, 1.0, 1.0]);
    }

    struct Fake;
    impl Study for Fake {
        fn arm_names(&self) -> Vec<String> {
            vec!["a".into(), "b".into()]
        }
        fn run_seed(&self, arm: usize, seed: u64) -> anyhow::Result<SeedResult> {
            let mut r = SeedResult { seed, reached: seed.is_multiple_of(2), ..Default::default() };
            r.metrics.insert("x".into(), (arm as f64) * 100.0 + seed as f64);
            r.curves.insert("c".into(), vec![seed as f64, 2.0 * seed as f64]);
            Ok(r)
        }
        fn curves(&self) -> Vec<CurveSpec> {
            vec![CurveSpec {
                name: "c".into(),
                title: String::new(),
                x_label: String::new(),
                y_label: String::new(),
                grid: vec![0.0, 1.0],
            }]
        }
    }

    const FAKE: &str = r#"
name = "fake"
title = "F"
description = "d"
kind = "apprenticeship"
seeds = 4
seed = 10
[domain]
name = "taxi"
gamma = 0.9
[protocol]
horizon = 1
max_agent_steps = 1
max_episodes = 1
epsilon = 0.0
[[arms]]
name = "a"
agent = { type = "rmax", m = 1, rmax = 1.0 }
"#;

    #[test]
    fn aggregates_per_arm_over_seeds() {
        let config = ExperimentConfig::parse(FAKE, "fake", false, &[]).unwrap();
        let summary = run(&config, &Fake, RunOptions { threads: 2, progress: false }).unwrap();
        let a = &summary.arms["a"];
        assert_eq!(a.n_reached, 2);
        assert_eq!(a.metrics["x"].median, 11.5);
        assert_eq!(summary.arms["b"].metrics["x"].min, 110.0);
        assert_eq!(summary.per_seed["a"].iter().map(|s| s.seed).collect::<Vec<_>>(), vec![10, 11, 12, 13]);
        assert_eq!(summary.curves["c"]["a"].median, vec![11.5, 23.0]);
    }

    /// Fails one job: arm 1, seed 12.
    struct Failing;
    impl Study for Failing {
        fn arm_names(&self) -> Vec<String> {
            Fake.arm_names()
        }
        fn run_seed(&self, arm: usize, seed: u64) -> anyhow::Result<SeedResult> {
            anyhow::ensure!((arm, seed) != (1, 12), "this job fails");
            Fake.run_seed(arm, seed)
        }
        fn curves(&self) -> Vec<CurveSpec> {
            Fake.curves()
        }
    }

    #[test]
    fn pooled_batches_give_each_experiment_its_own_results_in_order_and_the_first_error() {
        let config = ExperimentConfig::parse(FAKE, "fake", false, &[]).unwrap();
        let alone = run(&config, &Fake, RunOptions { threads: 1, progress: false }).unwrap();
        let sizes = [3usize, 0, 5, 1];
        let batches: Vec<Batch> = sizes
            .iter()
            .map(|&n| Batch { config: &config, study: &Fake, jobs: jobs(&config, 2).into_iter().take(n).collect() })
            .collect();
        for threads in [1, 2, 5] {
            let mut seen = Vec::new();
            run_batches(&batches, RunOptions { threads, progress: false }, "t", |done| {
                let expected: Vec<u64> = batches[done.index].jobs.iter().map(|j| j.1).collect();
                assert_eq!(done.results.iter().map(|r| r.seed).collect::<Vec<_>>(), expected);
                for (job, r) in batches[done.index].jobs.iter().zip(&done.results) {
                    let same = &alone.per_seed[&alone.arm_order[job.0]][(job.1 - config.seed) as usize];
                    assert_eq!(r.metrics, same.metrics);
                }
                seen.push(done.index);
                Ok(())
            })
            .unwrap();
            seen.sort_unstable();
            assert_eq!(seen, [0, 1, 2, 3], "every batch, the empty one too, once ({threads} threads)");
        }
        // A failing job is the error, whichever batch it is in; so is an error of the callback.
        let failing = [Batch { config: &config, study: &Failing, jobs: jobs(&config, 2) }];
        let err = run_batches(&failing, RunOptions { threads: 2, progress: false }, "t", |_| Ok(())).unwrap_err();
        assert!(format!("{err:#}").contains("this job fails"), "{err:#}");
        let err = run_batches(&batches, RunOptions { threads: 2, progress: false }, "t", |_| anyhow::bail!("no room"))
            .unwrap_err();
        assert!(err.to_string().contains("no room"));
    }
}
