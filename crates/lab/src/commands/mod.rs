//! The subcommands: each reads its arguments (already parsed by clap), validates everything
//! before writing anything, does its work through the library crates, and prints.
//!
//! `main` maps their errors to exit statuses.

pub mod lfd;
pub mod sessions;

use crate::bad_input::bad_input;
use crate::cli::{MergeArgs, ReproduceArgs, RunArgs};
use crate::config::ExperimentConfig;
use crate::files::write_atomic;
use crate::findings::Level;
use crate::format::number;
use crate::runner::{self, RunOptions, RunSummary, Study};
use crate::sequential::{self, Seeds};
use crate::shard::{self, ExperimentPart, Shard, ShardFile};
use crate::{domains, findings, registry, report, studies};
use help_mdp::{greedy_policy, value_iteration, Discount, ValueIterationConfig};
use serde_json::json;
use std::path::Path;
use std::time::Instant;

/// `helplab list`.
pub fn list() -> anyhow::Result<()> {
    for built_in in registry::BUILT_IN {
        let config = ExperimentConfig::parse(built_in.source, built_in.name, false, &[])?;
        println!("{:<24} {}", config.name, config.description);
    }
    Ok(())
}

/// `helplab show NAME`.
pub fn show(name: &str) -> anyhow::Result<()> {
    let built_in = find_built_in(name)?;
    print!("{}", built_in.source);
    Ok(())
}

fn find_built_in(name: &str) -> anyhow::Result<&'static registry::BuiltIn> {
    registry::find(name).ok_or_else(|| {
        bad_input(format!(
            "unknown experiment {name:?}: `helplab list` shows the built-in ones, or give a path to a .toml file"
        ))
    })
}

/// Reads an experiment given by name or path, with the command line's overrides.
fn load(experiment: &str, quick: bool, sets: &[String]) -> anyhow::Result<ExperimentConfig> {
    let path = Path::new(experiment);
    if experiment.ends_with(".toml") || path.is_file() {
        let source = std::fs::read_to_string(path)
            .map_err(|e| bad_input(format!("cannot read {experiment}: {e}; check the path")))?;
        return ExperimentConfig::parse(&source, experiment, quick, sets);
    }
    let built_in = find_built_in(experiment)?;
    ExperimentConfig::parse(built_in.source, built_in.name, quick, sets)
}

/// Writes a run's results file and figures into `out`; returns the figures' captions and paths.
/// Says on stderr (unless `quiet`) what it wrote, and warns first when it replaces the results of
/// a different configuration under the same name.
fn write_run(
    summary: &RunSummary,
    study: &dyn Study,
    out: &Path,
    quiet: bool,
) -> anyhow::Result<Vec<(String, String)>> {
    let path = out.join(format!("results/{}.json", summary.experiment));
    if !quiet {
        if let Some(warning) = overwrite_warning(&path, summary) {
            eprintln!("{warning}");
        }
    }
    let json = serde_json::to_vec_pretty(summary)?;
    write_atomic(&path, &json)?;
    if !quiet {
        eprintln!("wrote {}", path.display());
    }
    let mut figures = report::write_figures(summary, out)?;
    figures.extend(study.extra_figures(summary, out)?);
    Ok(figures)
}

/// A warning when `path` holds the results of another configuration than `summary`'s (another
/// experiment file with the same name, or other overrides); `None` when it holds none or the same.
fn overwrite_warning(path: &Path, summary: &RunSummary) -> Option<String> {
    let old: serde_json::Value = serde_json::from_slice(&std::fs::read(path).ok()?).ok()?;
    let new = serde_json::to_value(&summary.config).ok()?;
    let previous = old.get("config")?;
    (previous != &new).then(|| {
        format!(
            "warning: replacing {}, which holds results of a different configuration of {:?} (another experiment \
             file or other overrides); use --out to keep both",
            path.display(),
            summary.experiment
        )
    })
}

/// The `--set` overrides that `--seeds` stands for: a fixed count is also the cap, so the rule
/// never adds seeds to it.
fn seed_sets(seeds: Option<Seeds>) -> Vec<String> {
    match seeds {
        Some(Seeds::Fixed(n)) => vec![format!("seeds={n}"), format!("max_seeds={n}")],
        Some(Seeds::Auto) | None => Vec::new(),
    }
}

/// `helplab run`.
pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    let mut sets = args.sets.clone();
    sets.extend(seed_sets(args.seeds));
    if let Some(seed) = args.seed {
        sets.push(format!("seed={seed}"));
    }
    let config = load(&args.experiment, args.quick, &sets)?;
    let study = studies::build(&config)?;
    let options = RunOptions { threads: args.threads, progress: !(args.quiet || args.json) };
    let auto = args.seeds == Some(Seeds::Auto);
    let prepared = vec![(config, study)];
    if let Some(shard) = args.sharding.shard {
        let name = prepared[0].0.name.clone();
        let target =
            ShardTarget { quick: args.quick, out: &args.out, continue_from: args.sharding.continue_from.as_deref() };
        return run_shard(&name, &prepared, shard, target, options, auto);
    }
    let (config, study) = &prepared[0];
    let mut summaries = vec![runner::run(config, study.as_ref(), options)?];
    let level = sequential::level([config], auto);
    if auto {
        run_looks(&prepared, &mut summaries, level, options, |_, _| Ok(()))?;
    }
    let summary = summaries.pop().expect("one summary");
    write_run(&summary, study.as_ref(), &args.out, args.quiet || args.json)?;
    if args.json {
        println!("{}", serde_json::to_string(&summary)?);
    } else if !args.quiet {
        print_table(&summary);
    }
    Ok(())
}

/// Looks 1, 2, ... of the sequential rule on `summaries` (one per prepared experiment, in
/// order): while a claim is undecided and its arms below their caps, their extra seeds run, and
/// `changed` hears of every summary that grew. Returns the looks run (1 when none was needed).
fn run_looks(
    prepared: &[(ExperimentConfig, Box<dyn Study>)],
    summaries: &mut [RunSummary],
    level: Level,
    options: RunOptions,
    mut changed: impl FnMut(usize, &RunSummary) -> anyhow::Result<()>,
) -> anyhow::Result<usize> {
    let mut looks_run = 1;
    for look in 1..level.looks {
        let rows = findings::judge_all(summaries, level);
        let Some(counts) = sequential::next_counts(summaries, &rows, look) else { break };
        looks_run += 1;
        // Every experiment's extra seeds of this look on one pool of workers.
        let mut batches = Vec::new();
        let mut growing = Vec::new();
        for (i, ((config, study), want)) in prepared.iter().zip(&counts).enumerate() {
            let extra = runner::extra_jobs(&summaries[i], config, want);
            if extra.is_empty() {
                continue;
            }
            if options.progress {
                let most = want.iter().max().copied().unwrap_or(0);
                eprintln!("look {}: {} gets more seeds for undecided claims (up to {most})", look + 1, config.name);
            }
            batches.push(runner::Batch { config, study: study.as_ref(), jobs: extra });
            growing.push(i);
        }
        runner::run_batches(&batches, options, &format!("look {}", look + 1), |done| {
            let i = growing[done.index];
            let (config, study) = &prepared[i];
            let batch = &batches[done.index];
            summaries[i] =
                runner::grow(&summaries[i], config, study.as_ref(), &batch.jobs, done.results, done.seconds)?;
            changed(i, &summaries[i])
        })?;
    }
    Ok(looks_run)
}

fn print_table(summary: &RunSummary) {
    println!("{} ({} seeds, {:.1} s)", summary.experiment, summary.seeds, summary.elapsed_seconds);
    for name in &summary.arm_order {
        let arm = &summary.arms[name];
        let cells: Vec<String> = arm
            .metrics
            .iter()
            .map(|(k, s)| format!("{k}={} [{}, {}]", number(s.median), number(s.p25), number(s.p75)))
            .collect();
        println!(
            "  {name}: reached {}/{} ({}); {}",
            arm.n_reached,
            summary.arm_seeds.get(name).copied().unwrap_or(summary.seeds),
            arm.reached_criterion,
            cells.join("; ")
        );
    }
}

/// Every built-in experiment, checked before any runs, with the command line's overrides.
fn prepare_built_in(quick: bool, sets: &[String]) -> anyhow::Result<Vec<(ExperimentConfig, Box<dyn Study>)>> {
    let mut prepared = Vec::new();
    for built_in in registry::BUILT_IN {
        let config = ExperimentConfig::parse(built_in.source, built_in.name, quick, sets)?;
        let study = studies::build(&config)?;
        prepared.push((config, study));
    }
    Ok(prepared)
}

/// `helplab reproduce`.
pub fn reproduce(args: &ReproduceArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    // Check every experiment before running any, so a bad file costs nothing.
    let prepared = prepare_built_in(args.quick, &seed_sets(Some(args.seeds)))?;
    let options = RunOptions { threads: args.threads, progress: !args.quiet };
    // The quick smoke run never adds seeds: its budgets are too small for verdicts to mean much.
    let auto = args.seeds == Seeds::Auto && !args.quick;
    if let Some(shard) = args.sharding.shard {
        let target =
            ShardTarget { quick: args.quick, out: &args.out, continue_from: args.sharding.continue_from.as_deref() };
        return run_shard("reproduce", &prepared, shard, target, options, auto);
    }
    let level = sequential::level(prepared.iter().map(|(c, _)| c), auto);
    let mut report = Report::new(&args.out, args.quick, started, level, auto);
    // Every experiment's jobs on one pool of workers, in order; each experiment's results, and
    // the report so far, are written as soon as it and every experiment before it have finished.
    let batches: Vec<runner::Batch> = prepared
        .iter()
        .map(|(config, study)| runner::Batch {
            config,
            study: study.as_ref(),
            jobs: runner::jobs(config, study.arm_names().len()),
        })
        .collect();
    if !args.quiet {
        let runs: usize = batches.iter().map(|b| b.jobs.len()).sum();
        eprintln!("running {} experiments ({runs} runs)", batches.len());
    }
    let mut finished: Vec<Option<RunSummary>> = prepared.iter().map(|_| None).collect();
    let mut written = 0;
    runner::run_batches(&batches, options, "reproduce", |done| {
        let (config, study) = &prepared[done.index];
        let jobs = batches[done.index].jobs.iter().copied();
        let summary = runner::assemble(config, study.as_ref(), jobs.zip(done.results).collect(), done.seconds)?;
        if !args.quiet {
            eprintln!(
                "finished {}: {} seeds x {} arms in {:.1} s",
                config.name,
                config.seeds,
                summary.arm_order.len(),
                summary.elapsed_seconds
            );
        }
        finished[done.index] = Some(summary);
        while let Some(summary) = finished.get_mut(written).and_then(Option::take) {
            report.add(summary, prepared[written].1.as_ref())?;
            written += 1;
        }
        Ok(())
    })?;
    if auto {
        let mut summaries = std::mem::take(&mut report.summaries);
        let looks = run_looks(&prepared, &mut summaries, level, options, |_, _| Ok(()))?;
        report.replace_all(summaries, &prepared, looks)?;
    }
    if !args.quiet {
        eprintln!("wrote {}", args.out.join("report.md").display());
    }
    Ok(())
}

/// The report of a reproduction (or of merged shards), rewritten after every experiment so an
/// interrupted run keeps what finished.
struct Report<'a> {
    out: &'a Path,
    quick: bool,
    started: Instant,
    level: Level,
    auto: bool,
    looks_run: usize,
    sections: Vec<String>,
    summaries: Vec<RunSummary>,
    judged: findings::Cache,
}

impl<'a> Report<'a> {
    fn new(out: &'a Path, quick: bool, started: Instant, level: Level, auto: bool) -> Self {
        Self {
            out,
            quick,
            started,
            level,
            auto,
            looks_run: 1,
            sections: Vec::new(),
            summaries: Vec::new(),
            judged: findings::Cache::default(),
        }
    }

    /// Writes one experiment's results and figures, and the report so far.
    fn add(&mut self, summary: RunSummary, study: &dyn Study) -> anyhow::Result<()> {
        let figures = write_run(&summary, study, self.out, true)?;
        self.sections.push(report::section(&summary, &figures, &study.findings(&summary)));
        self.summaries.push(summary);
        self.write()
    }

    /// Every experiment's results, figures and section again (after the sequential rule's looks).
    fn replace_all(
        &mut self,
        summaries: Vec<RunSummary>,
        prepared: &[(ExperimentConfig, Box<dyn Study>)],
        looks_run: usize,
    ) -> anyhow::Result<()> {
        self.looks_run = looks_run;
        self.sections.clear();
        for (summary, (_, study)) in summaries.iter().zip(prepared) {
            let figures = write_run(summary, study.as_ref(), self.out, true)?;
            self.sections.push(report::section(summary, &figures, &study.findings(summary)));
        }
        self.summaries = summaries;
        self.write()
    }

    /// report.md and claims.json from what has run so far.
    fn write(&mut self) -> anyhow::Result<()> {
        let rows = findings::judge_all_cached(&self.summaries, self.level, &mut self.judged);
        let note = sequential::note(&rows, &self.summaries, self.auto, self.looks_run);
        let document = report::document(
            &findings::section(&rows, self.level, &note),
            &self.sections,
            self.quick,
            self.started.elapsed().as_secs_f64(),
        );
        write_atomic(
            &self.out.join("claims.json"),
            &serde_json::to_vec_pretty(&findings::claims_json(&rows, self.level))?,
        )?;
        write_atomic(&self.out.join("report.md"), document.as_bytes())
    }
}

/// Where a shard run writes, and what it continues.
struct ShardTarget<'a> {
    quick: bool,
    out: &'a Path,
    continue_from: Option<&'a Path>,
}

/// Runs this shard's share of the prepared experiments' jobs and writes its shard file: the
/// configured seeds (look 1), or with `--continue DIR` the extra seeds of the look that
/// `DIR/next-look.json` (written by `merge`) asks for.
fn run_shard(
    name: &str,
    prepared: &[(ExperimentConfig, Box<dyn Study>)],
    shard: Shard,
    args: ShardTarget,
    options: RunOptions,
    auto: bool,
) -> anyhow::Result<()> {
    let plan = match args.continue_from {
        Some(dir) => Some(shard::read_plan(dir)?),
        None => None,
    };
    let look = plan.as_ref().map_or(0, |p| p.look);
    let (mut k, mut taken) = (0, 0);
    let mut experiments = Vec::new();
    for (config, study) in prepared {
        let all = match &plan {
            None => runner::jobs(config, study.arm_names().len()),
            Some(p) => p.jobs_of(config)?,
        };
        let mut mine: Vec<runner::Job> = Vec::new();
        for job in all {
            if shard.takes(k) {
                mine.push(job);
            }
            k += 1;
        }
        taken += mine.len();
        let started = Instant::now();
        let results = runner::run_jobs(config, study.as_ref(), options, &mine)?;
        let results: Vec<_> = mine.into_iter().zip(results).collect();
        experiments.push(ExperimentPart::new(config, &results, started.elapsed().as_secs_f64()));
    }
    let file = ShardFile { index: shard.index, count: shard.count, quick: args.quick, auto, look, experiments };
    let path = args.out.join("shards").join(shard.file_name(name, look));
    write_atomic(&path, &serde_json::to_vec(&file)?)?;
    if options.progress {
        eprintln!("wrote {} ({taken} of the {k} jobs of look {})", path.display(), look + 1);
    }
    Ok(())
}

/// `helplab merge`: the shards' results, figures and report, as one run would have written them.
/// Under `--seeds auto` it replays the sequential rule on the gathered results; when the rule
/// asks for seeds no shard has run yet, it writes the report so far and `next-look.json`, and
/// says how to run that look.
pub fn merge(args: &MergeArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    let paths = shard::find_files(&args.dirs)?;
    if paths.is_empty() {
        return Err(bad_input("no shard files found: give the --out folders of the `--shard I/N` runs"));
    }
    let files: Vec<ShardFile> = paths.iter().map(|p| shard::read(p)).collect::<anyhow::Result<_>>()?;
    shard::check_split(&files)?;
    let (quick, auto) = (files[0].quick, files[0].auto);
    let looks_given = files.iter().map(|f| f.look).max().unwrap_or(0) + 1;
    // Look 1: the configured seeds of every experiment.
    let gathered = shard::gather(files.iter().filter(|f| f.look == 0))?;
    let mut prepared = Vec::new();
    let mut summaries = Vec::new();
    for (config, results, seconds) in gathered {
        let study = studies::build(&config)?;
        summaries.push(runner::assemble(&config, study.as_ref(), results, seconds)?);
        prepared.push((config, study));
    }
    let level = sequential::level(prepared.iter().map(|(c, _)| c), auto);
    let mut looks_run = 1;
    let mut pending = None;
    if auto {
        for look in 1..level.looks {
            let rows = findings::judge_all(&summaries, level);
            let Some(counts) = sequential::next_counts(&summaries, &rows, look) else { break };
            let plan = shard::Plan::new(look, &summaries, &counts);
            if look >= looks_given {
                pending = Some(plan);
                break;
            }
            let extra = shard::gather(files.iter().filter(|f| f.look == look))?;
            plan.check(&extra)?;
            for (config, results, seconds) in extra {
                let i = prepared.iter().position(|(c, _)| c.name == config.name).expect("checked by the plan");
                let mut all = runner::jobs_of(&summaries[i]);
                all.extend(results);
                let elapsed = summaries[i].elapsed_seconds + seconds;
                summaries[i] = runner::assemble(&prepared[i].0, prepared[i].1.as_ref(), all, elapsed)?;
            }
            looks_run += 1;
        }
        if pending.is_none() && looks_given > looks_run {
            return Err(bad_input(format!(
                "the shard files hold look {looks_given} but the sequential rule stopped after look {looks_run}: were \
                 they made by another run?"
            )));
        }
    }
    let mut report = Report::new(&args.out, quick, started, level, auto);
    report.looks_run = looks_run;
    for (summary, (_, study)) in summaries.into_iter().zip(&prepared) {
        report.add(summary, study.as_ref())?;
    }
    match pending {
        Some(plan) => {
            let path = shard::write_plan(&args.out, &plan)?;
            eprintln!(
                "merged {} shards; wrote {} as of look {looks_run}. The sequential rule (--seeds auto) asks for {} more \
                 jobs at look {}: run each shard again with `--continue {}` (same --shard I/N, its own --out), then \
                 merge all the shard folders again. The plan is {}.",
                files.len(),
                args.out.join("report.md").display(),
                plan.n_jobs(),
                plan.look + 1,
                args.out.display(),
                path.display()
            );
        }
        None => {
            let _ = std::fs::remove_file(args.out.join(shard::PLAN_FILE));
            if !args.quiet {
                eprintln!("merged {} shards; wrote {}", files.len(), args.out.join("report.md").display());
            }
        }
    }
    Ok(())
}

/// `helplab solve`.
pub fn solve(domain_name: &str, gamma: Option<f64>, as_json: bool) -> anyhow::Result<()> {
    let domain = domains::build(domain_name, &toml::Table::new())?;
    let gamma = gamma.unwrap_or(domain.default_gamma);
    let discount = Discount::new(gamma).map_err(|e| bad_input(e.to_string()))?;
    let solution = value_iteration(&domain.mdp, &ValueIterationConfig::new(discount))?;
    let policy = greedy_policy(&domain.mdp, &solution.values, discount)?;
    let starts = domain.mdp.start_states();
    let mean_start = starts.iter().map(|&s| solution.values[s]).sum::<f64>() / starts.len() as f64;
    if as_json {
        let document = json!({
            "domain": domain.name,
            "gamma": gamma,
            "n_states": domain.mdp.n_states(),
            "n_actions": domain.mdp.n_actions(),
            "actions": domain.action_names,
            "sweeps": solution.sweeps,
            "residual": solution.residual,
            "start_states": starts,
            "mean_start_value": mean_start,
            "values": solution.values,
            "policy": policy.actions(),
        });
        println!("{document}");
        return Ok(());
    }
    println!("{}: {} states, {} actions, gamma = {gamma}", domain.name, domain.mdp.n_states(), domain.mdp.n_actions());
    println!("value iteration: {} sweeps, last change {:.2e}", solution.sweeps, solution.residual);
    println!("{} start states, mean V* over them {mean_start:.4}", starts.len());
    let best = starts.iter().copied().max_by(|&a, &b| solution.values[a].total_cmp(&solution.values[b]));
    let worst = starts.iter().copied().min_by(|&a, &b| solution.values[a].total_cmp(&solution.values[b]));
    for (what, state) in [("best", best), ("worst", worst)] {
        if let Some(s) = state {
            println!(
                "{what} start: {} V* = {:.4}, first action {}",
                domain.state_labels[s],
                solution.values[s],
                domain.action_names[policy.action(s)]
            );
        }
    }
    Ok(())
}

/// `helplab export-mdp`.
pub fn export_mdp(domain_name: &str, out: Option<&Path>) -> anyhow::Result<()> {
    let domain = domains::build(domain_name, &toml::Table::new())?;
    let mdp = &domain.mdp;
    let mut transitions = Vec::with_capacity(mdp.n_states() * mdp.n_actions());
    for s in 0..mdp.n_states() {
        for a in 0..mdp.n_actions() {
            let outcomes: Vec<_> =
                mdp.outcomes(s, a).iter().map(|o| json!([o.probability, o.next_state, o.reward, o.terminal])).collect();
            transitions.push(json!([s, a, outcomes]));
        }
    }
    let states: Vec<_> =
        domain.state_labels.iter().enumerate().map(|(i, label)| json!({"index": i, "label": label})).collect();
    let document = json!({
        "domain": domain.name,
        "n_states": mdp.n_states(),
        "n_actions": mdp.n_actions(),
        "actions": domain.action_names,
        "gamma": domain.default_gamma,
        "start_states": mdp.start_states(),
        "transitions": transitions,
        "states": states,
    });
    let text = serde_json::to_string(&document)?;
    match out {
        Some(path) => write_atomic(path, text.as_bytes()),
        None => {
            println!("{text}");
            Ok(())
        }
    }
}
