//! The subcommands: each reads its arguments (already parsed by clap), validates everything
//! before writing anything, does its work through the library crates, and prints.
//!
//! `main` maps their errors to exit statuses.

pub mod lfd;
pub mod sessions;

use crate::bad_input::bad_input;
use crate::cli::{ReproduceArgs, RunArgs};
use crate::config::ExperimentConfig;
use crate::files::write_atomic;
use crate::format::number;
use crate::runner::{self, RunOptions, RunSummary, Study};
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
    let mut sections = Vec::new();
    let mut summaries = Vec::new();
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
        let figures = write_run(&summary, study.as_ref(), &args.out, true)?;
        sections.push(report::section(&summary, &figures, &study.findings(&summary)));
        summaries.push(summary);
        // The report is rewritten after every experiment, so an interrupted run keeps what finished.
        let document =
            report::document(&findings::section(&summaries), &sections, args.quick, started.elapsed().as_secs_f64());
        write_atomic(&args.out.join("report.md"), document.as_bytes())?;
    }
    if !args.quiet {
        eprintln!("wrote {}", args.out.join("report.md").display());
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
