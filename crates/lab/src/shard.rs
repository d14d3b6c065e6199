//! Sharded runs: `--shard I/N` runs a deterministic share of the (experiment, arm, seed) jobs,
//! and `helplab merge` combines the shares into the results, figures and report of one run.
//!
//! Job k of the run's job list (experiments in order, then arms, then seeds) belongs to shard
//! `k mod N + 1`, so every shard gets a similar mix of cheap and costly jobs. A shard writes one
//! file, `shards/NAME-I-of-N.json`, holding each experiment's configuration and its jobs' raw
//! results; numbers are written so they read back bit for bit (non-finite values as strings),
//! so a merged summary is byte-identical to one run's apart from timings.

use crate::config::ExperimentConfig;
use crate::runner::{Job, SeedResult};
use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Which share of the jobs to run: shard `index` (1-based) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1..=count.
    pub index: usize,
    /// How many shards the jobs are split into.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard {s:?}: expected I/N with 1 <= I <= N, e.g. 2/8");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) =
            (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if count == 0 || index == 0 || index > count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

impl Shard {
    /// Whether job number `k` of the run's job list is this shard's.
    pub fn takes(&self, k: usize) -> bool {
        k % self.count == self.index - 1
    }

    /// The shard file's name for look `look` (0-based) of a run called `name`.
    pub fn file_name(&self, name: &str, look: usize) -> String {
        if look == 0 {
            format!("{name}-{}-of-{}.json", self.index, self.count)
        } else {
            format!("{name}-{}-of-{}-look-{}.json", self.index, self.count, look + 1)
        }
    }
}

/// A number that reads back exactly: finite values as JSON numbers, others as strings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
enum Exact {
    Finite(f64),
    Other(String),
}

impl From<f64> for Exact {
    fn from(v: f64) -> Self {
        if v.is_finite() {
            Exact::Finite(v)
        } else {
            Exact::Other(v.to_string())
        }
    }
}

impl Exact {
    fn value(&self) -> anyhow::Result<f64> {
        match self {
            Exact::Finite(v) => Ok(*v),
            Exact::Other(s) => match s.as_str() {
                "NaN" => Ok(f64::NAN),
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                other => anyhow::bail!("{other:?} is not a number"),
            },
        }
    }
}

/// One job's result as a shard file holds it.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct JobRecord {
    arm: usize,
    seed: u64,
    reached: bool,
    metrics: BTreeMap<String, Exact>,
    curves: BTreeMap<String, Vec<Exact>>,
    capped: BTreeSet<String>,
}

impl JobRecord {
    fn of((arm, seed): Job, r: &SeedResult) -> Self {
        Self {
            arm,
            seed,
            reached: r.reached,
            metrics: r.metrics.iter().map(|(k, v)| (k.clone(), Exact::from(*v))).collect(),
            curves: r.curves.iter().map(|(k, v)| (k.clone(), v.iter().map(|x| Exact::from(*x)).collect())).collect(),
            capped: r.capped.clone(),
        }
    }

    fn result(&self) -> anyhow::Result<(Job, SeedResult)> {
        let mut metrics = BTreeMap::new();
        for (k, v) in &self.metrics {
            metrics.insert(k.clone(), v.value()?);
        }
        let mut curves = BTreeMap::new();
        for (k, v) in &self.curves {
            curves.insert(k.clone(), v.iter().map(Exact::value).collect::<anyhow::Result<Vec<f64>>>()?);
        }
        let result =
            SeedResult { seed: self.seed, metrics, reached: self.reached, curves, capped: self.capped.clone() };
        Ok(((self.arm, self.seed), result))
    }
}

/// One experiment's part of a shard.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ExperimentPart {
    /// The configuration that ran (after overrides); every shard of an experiment must agree.
    pub config: ExperimentConfig,
    /// Seconds this shard spent on the experiment.
    pub seconds: f64,
    jobs: Vec<JobRecord>,
}

impl ExperimentPart {
    /// A part holding `results` of `config`'s jobs.
    pub fn new(config: &ExperimentConfig, results: &[(Job, SeedResult)], seconds: f64) -> Self {
        Self { config: config.clone(), seconds, jobs: results.iter().map(|(job, r)| JobRecord::of(*job, r)).collect() }
    }

    /// The jobs' results, read back.
    pub fn results(&self) -> anyhow::Result<Vec<(Job, SeedResult)>> {
        self.jobs.iter().map(JobRecord::result).collect()
    }
}

/// What one shard wrote.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ShardFile {
    /// This shard's index, 1-based.
    pub index: usize,
    /// The number of shards.
    pub count: usize,
    /// Whether the run used the experiments' `[quick]` settings.
    pub quick: bool,
    /// Whether the run chose its seeds by the sequential rule (`--seeds auto`).
    #[serde(default)]
    pub auto: bool,
    /// Which look of the rule these jobs belong to (0: the configured seeds).
    #[serde(default)]
    pub look: usize,
    /// Its experiments, in the run's order.
    pub experiments: Vec<ExperimentPart>,
}

/// Checks that `files` are one split: every look's shards 1..=N each once, all with the same N,
/// `--quick` and `--seeds` mode, and the looks 0, 1, ... without a gap.
pub fn check_split(files: &[ShardFile]) -> anyhow::Result<()> {
    let first = &files[0];
    let count = first.count;
    if files.iter().any(|f| f.count != count || f.quick != first.quick || f.auto != first.auto) {
        return Err(crate::bad_input::bad_input(
            "the shard files are not one split: they differ in N, --quick or --seeds auto; every shard I/N of one \
             run is needed",
        ));
    }
    let looks = files.iter().map(|f| f.look).max().unwrap_or(0);
    for look in 0..=looks {
        let mut indices: Vec<usize> = files.iter().filter(|f| f.look == look).map(|f| f.index).collect();
        indices.sort_unstable();
        let expected: Vec<usize> = (1..=count).collect();
        if indices != expected {
            let missing: Vec<String> =
                expected.iter().filter(|i| !indices.contains(i)).map(|i| format!("{i}/{count}")).collect();
            return Err(crate::bad_input::bad_input(format!(
                "the shard files are not one split: found shards {indices:?} of {count} for look {}{}; every shard \
                 I/N of one run, each once, with the same --quick, is needed",
                look + 1,
                if missing.is_empty() { String::new() } else { format!(" (missing {})", missing.join(", ")) }
            )));
        }
    }
    Ok(())
}

/// The file `merge` writes when the sequential rule asks for seeds no shard has run.
pub const PLAN_FILE: &str = "next-look.json";

/// A look of the sequential rule for sharded runs: per experiment, the seeds each arm has and the
/// seeds it must have.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The look (0-based; 1 is the first that adds seeds).
    pub look: usize,
    /// Per experiment that grows: its name, and per arm (in order) the seeds it has and wants.
    pub experiments: Vec<PlanExperiment>,
}

/// One experiment's part of a [`Plan`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanExperiment {
    /// The experiment.
    pub name: String,
    /// Seeds each arm has.
    pub from: Vec<usize>,
    /// Seeds each arm must have after this look.
    pub to: Vec<usize>,
}

impl Plan {
    /// The plan that takes `summaries` to `counts` at `look`.
    pub fn new(look: usize, summaries: &[crate::runner::RunSummary], counts: &[Vec<usize>]) -> Self {
        let experiments = summaries
            .iter()
            .zip(counts)
            .filter_map(|(s, to)| {
                let from = crate::runner::seed_counts(s);
                (&from != to).then(|| PlanExperiment { name: s.experiment.clone(), from, to: to.clone() })
            })
            .collect();
        Self { look, experiments }
    }

    /// The new jobs of `config` (none when it does not grow), arm by arm, seeds in order.
    pub fn jobs_of(&self, config: &ExperimentConfig) -> anyhow::Result<Vec<Job>> {
        let Some(e) = self.experiments.iter().find(|e| e.name == config.name) else { return Ok(Vec::new()) };
        anyhow::ensure!(e.from.len() == e.to.len(), "the plan of {} is damaged", e.name);
        Ok(e.from
            .iter()
            .zip(&e.to)
            .enumerate()
            .flat_map(|(arm, (&from, &to))| (from as u64..to as u64).map(move |i| (arm, config.seed + i)))
            .collect())
    }

    /// How many jobs the look runs.
    pub fn n_jobs(&self) -> usize {
        self.experiments.iter().map(|e| e.from.iter().zip(&e.to).map(|(f, t)| t - f).sum::<usize>()).sum()
    }

    /// Checks that `gathered` (a look's shard results) holds exactly this plan's jobs.
    pub fn check(&self, gathered: &[Gathered]) -> anyhow::Result<()> {
        for (config, results, _) in gathered {
            let mut got: Vec<Job> = results.iter().map(|(job, _)| *job).collect();
            got.sort_unstable();
            let mut want = self.jobs_of(config)?;
            want.sort_unstable();
            anyhow::ensure!(
                got == want,
                "the shards of look {} ran other seeds of {} than the sequential rule asks for ({} jobs given, {} \
                 asked): were they run with --continue on this merge's plan?",
                self.look + 1,
                config.name,
                got.len(),
                want.len()
            );
        }
        let named: BTreeSet<&str> = gathered.iter().map(|(c, _, _)| c.name.as_str()).collect();
        for e in &self.experiments {
            anyhow::ensure!(
                named.contains(e.name.as_str()),
                "no shard of look {} ran {}: run every shard with --continue on this merge's plan",
                self.look + 1,
                e.name
            );
        }
        Ok(())
    }
}

/// Writes `plan` into `out` and returns its path.
pub fn write_plan(out: &Path, plan: &Plan) -> anyhow::Result<PathBuf> {
    let path = out.join(PLAN_FILE);
    crate::files::write_atomic(&path, &serde_json::to_vec_pretty(plan)?)?;
    Ok(path)
}

/// Reads the plan `merge` wrote into `dir`.
pub fn read_plan(dir: &Path) -> anyhow::Result<Plan> {
    let path = if dir.is_file() { dir.to_path_buf() } else { dir.join(PLAN_FILE) };
    let bytes = std::fs::read(&path).map_err(|e| {
        crate::bad_input::bad_input(format!(
            "cannot read {}: {e}; --continue takes the --out folder of a `helplab merge` that asked for another look",
            path.display()
        ))
    })?;
    serde_json::from_slice(&bytes).with_context(|| format!("{} is not a helplab plan", path.display()))
}

/// Every shard file under `dirs` (each a folder holding `shards/`, a `shards/` folder itself, or
/// a shard file), sorted by path.
pub fn find_files(dirs: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for dir in dirs {
        if dir.is_file() {
            files.push(dir.clone());
            continue;
        }
        let folder = if dir.join("shards").is_dir() { dir.join("shards") } else { dir.clone() };
        let entries = std::fs::read_dir(&folder).with_context(|| format!("cannot read {}", folder.display()))?;
        for entry in entries {
            let path = entry?.path();
            if path.extension().is_some_and(|e| e == "json") {
                files.push(path);
            }
        }
    }
    files.sort();
    files.dedup();
    Ok(files)
}

/// Reads a shard file.
pub fn read(path: &Path) -> anyhow::Result<ShardFile> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_slice(&bytes).with_context(|| format!("{} is not a helplab shard file", path.display()))
}

/// One experiment gathered from its shards: its configuration, every job's result, and the
/// seconds the shards spent on it.
pub type Gathered = (ExperimentConfig, Vec<(Job, SeedResult)>, f64);

/// The shards' parts gathered per experiment (in the order first seen), each experiment's
/// configurations checked equal across shards, with the shards' seconds summed.
pub fn gather<'a>(files: impl IntoIterator<Item = &'a ShardFile>) -> anyhow::Result<Vec<Gathered>> {
    let mut out: Vec<Gathered> = Vec::new();
    for file in files {
        for part in &file.experiments {
            let results = part.results()?;
            match out.iter_mut().find(|(c, _, _)| c.name == part.config.name) {
                Some((config, all, seconds)) => {
                    let same = serde_json::to_value(&*config)? == serde_json::to_value(&part.config)?;
                    anyhow::ensure!(
                        same,
                        "shards disagree on the configuration of {}: were they run with the same files, --quick and \
                         --set options?",
                        config.name
                    );
                    all.extend(results);
                    *seconds += part.seconds;
                }
                None => out.push((part.config.clone(), results, part.seconds)),
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_split_the_jobs_into_disjoint_covering_shares() {
        let shards: Vec<Shard> = (1..=3).map(|i| format!("{i}/3").parse().unwrap()).collect();
        for k in 0..20 {
            assert_eq!(shards.iter().filter(|s| s.takes(k)).count(), 1, "job {k} in exactly one shard");
        }
        assert!(shards[0].takes(0) && shards[1].takes(1) && shards[2].takes(2) && shards[0].takes(3));
        for bad in ["0/3", "4/3", "1/0", "3", "a/b", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad:?} accepted");
        }
        assert_eq!("2/8".parse::<Shard>().unwrap().file_name("reproduce", 0), "reproduce-2-of-8.json");
        assert_eq!("2/8".parse::<Shard>().unwrap().file_name("reproduce", 1), "reproduce-2-of-8-look-2.json");
    }

    #[test]
    fn a_job_record_reads_back_bit_for_bit_with_non_finite_values() {
        let mut r = SeedResult { seed: 7, reached: true, ..Default::default() };
        r.metrics.insert("a".into(), 0.1 + 0.2);
        r.metrics.insert("nan".into(), f64::NAN);
        r.metrics.insert("inf".into(), f64::NEG_INFINITY);
        r.curves.insert("c".into(), vec![1.0 / 3.0, f64::INFINITY, 1e-310]);
        r.capped.insert("a".into());
        let json = serde_json::to_string(&JobRecord::of((2, 7), &r)).unwrap();
        let back: JobRecord = serde_json::from_str(&json).unwrap();
        let ((arm, seed), b) = back.result().unwrap();
        assert_eq!((arm, seed, b.seed, b.reached), (2, 7, 7, true));
        assert_eq!(b.metrics["a"].to_bits(), (0.1f64 + 0.2).to_bits());
        assert!(b.metrics["nan"].is_nan() && b.metrics["inf"] == f64::NEG_INFINITY);
        let bits: Vec<u64> = b.curves["c"].iter().map(|v| v.to_bits()).collect();
        assert_eq!(bits, r.curves["c"].iter().map(|v| v.to_bits()).collect::<Vec<_>>());
        assert_eq!(b.capped, r.capped);
    }
}
