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
use crate::format::number;
use crate::runner::{self, RunOptions, RunSummary, Study};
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

/// `helplab run`.
pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    let mut sets = args.sets.clone();
    if let Some(seeds) = args.seeds {
        sets.push(format!("seeds={seeds}"));
    }
    if let Some(seed) = args.seed {
        sets.push(format!("seed={seed}"));
    }
    let config = load(&args.experiment, args.quick, &sets)?;
    let study = studies::build(&config)?;
    let options = RunOptions { threads: args.threads, progress: !(args.quiet || args.json) };
    if let Some(shard) = args.shard {
        let name = config.name.clone();
        return run_shard(&name, &[(config, study)], shard, args.quick, options, &args.out);
    }
    let summary = runner::run(&config, study.as_ref(), options)?;
    write_run(&summary, study.as_ref(), &args.out, args.quiet || args.json)?;
    if args.json {
        println!("{}", serde_json::to_string(&summary)?);
    } else if !args.quiet {
        print_table(&summary);
    }
    Ok(())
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
            summary.seeds,
            arm.reached_criterion,
            cells.join("; ")
        );
    }
}

/// `helplab reproduce`.
pub fn reproduce(args: &ReproduceArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    let sets: Vec<String> = args.seeds.map(|s| format!("seeds={s}")).into_iter().collect();
    // Check every experiment before running any, so a bad file costs nothing.
    let mut prepared = Vec::new();
    for built_in in registry::BUILT_IN {
        let config = ExperimentConfig::parse(built_in.source, built_in.name, args.quick, &sets)?;
        let study = studies::build(&config)?;
        prepared.push((config, study));
    }
    let options = RunOptions { threads: args.threads, progress: !args.quiet };
    if let Some(shard) = args.shard {
        return run_shard("reproduce", &prepared, shard, args.quick, options, &args.out);
    }
    let mut report = Report::new(&args.out, args.quick, started);
    for (config, study) in &prepared {
        if !args.quiet {
            eprintln!("running {} ({} seeds)", config.name, config.seeds);
        }
        let summary = runner::run(config, study.as_ref(), options)?;
        if !args.quiet {
            eprintln!(
                "finished {}: {} seeds x {} arms in {:.1} s",
                config.name,
                config.seeds,
                summary.arm_order.len(),
                summary.elapsed_seconds
            );
        }
        report.add(summary, study.as_ref())?;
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
    sections: Vec<String>,
    summaries: Vec<RunSummary>,
}

impl<'a> Report<'a> {
    fn new(out: &'a Path, quick: bool, started: Instant) -> Self {
        Self { out, quick, started, sections: Vec::new(), summaries: Vec::new() }
    }

    /// Writes one experiment's results and figures, and the report so far.
    fn add(&mut self, summary: RunSummary, study: &dyn Study) -> anyhow::Result<()> {
        let figures = write_run(&summary, study, self.out, true)?;
        self.sections.push(report::section(&summary, &figures, &study.findings(&summary)));
        self.summaries.push(summary);
        let document = report::document(
            &findings::section(&self.summaries),
            &self.sections,
            self.quick,
            self.started.elapsed().as_secs_f64(),
        );
        write_atomic(&self.out.join("report.md"), document.as_bytes())
    }
}

/// Runs this shard's share of the prepared experiments' jobs and writes its shard file.
fn run_shard(
    name: &str,
    prepared: &[(ExperimentConfig, Box<dyn Study>)],
    shard: Shard,
    quick: bool,
    options: RunOptions,
    out: &Path,
) -> anyhow::Result<()> {
    let (mut k, mut taken) = (0, 0);
    let mut experiments = Vec::new();
    for (config, study) in prepared {
        let mut mine: Vec<runner::Job> = Vec::new();
        for job in runner::jobs(config, study.arm_names().len()) {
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
    let file = ShardFile { index: shard.index, count: shard.count, quick, experiments };
    let path = out.join("shards").join(shard.file_name(name));
    write_atomic(&path, &serde_json::to_vec(&file)?)?;
    if options.progress {
        eprintln!("wrote {} ({taken} of the {k} jobs)", path.display());
    }
    Ok(())
}

/// `helplab merge`: the shards' results, figures and report, as one run would have written them.
pub fn merge(args: &MergeArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    let paths = shard::find_files(&args.dirs)?;
    if paths.is_empty() {
        return Err(bad_input("no shard files found: give the --out folders of the `--shard I/N` runs"));
    }
    let files: Vec<ShardFile> = paths.iter().map(|p| shard::read(p)).collect::<anyhow::Result<_>>()?;
    let count = files[0].count;
    let mut indices: Vec<usize> = files.iter().map(|f| f.index).collect();
    indices.sort_unstable();
    let expected: Vec<usize> = (1..=count).collect();
    if files.iter().any(|f| f.count != count || f.quick != files[0].quick) || indices != expected {
        let missing: Vec<String> =
            expected.iter().filter(|i| !indices.contains(i)).map(|i| format!("{i}/{count}")).collect();
        return Err(bad_input(format!(
            "the shard files are not one split: found shards {indices:?} of {count}{}; every shard I/N of one run, \
             each once, with the same --quick, is needed",
            if missing.is_empty() { String::new() } else { format!(" (missing {})", missing.join(", ")) }
        )));
    }
    let mut report = Report::new(&args.out, files[0].quick, started);
    for (config, results, seconds) in shard::gather(&files)? {
        let study = studies::build(&config)?;
        let summary = runner::assemble(&config, study.as_ref(), results, seconds)?;
        report.add(summary, study.as_ref())?;
    }
    if !args.quiet {
        eprintln!("merged {} shards; wrote {}", files.len(), args.out.join("report.md").display());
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
