//! The report: `report.md` with one section per experiment (tables and linked SVG figures), and
//! the figures themselves.
//!
//! Everything is derived from [`RunSummary`]s; the published anchors come from the experiment
//! files, so the report sets our numbers beside the literature's without hard-coding either.

use crate::files::write_atomic;
use crate::findings::{median_is_lower_bound, show_median};
use crate::format::number;
use crate::plot;
use crate::runner::{ArmSummary, RunSummary};
use crate::stats::Summary;
use std::fmt::Write as _;
use std::path::Path;

/// The metrics drawn against an arm's x in scaling experiments, when present.
const SCALING_METRICS: &[&str] = &["steps_to_optimal", "traces", "valid_traces", "interactions"];

/// Draws every figure of one run into `out/figures/` and returns `(caption, relative path)` pairs.
pub fn write_figures(summary: &RunSummary, out: &Path) -> anyhow::Result<Vec<(String, String)>> {
    let mut figures = Vec::new();
    for spec in &summary.curve_specs {
        let Some(per_arm) = summary.curves.get(&spec.name) else { continue };
        let arms: Vec<(String, &crate::runner::CurveBand)> =
            summary.arm_order.iter().filter_map(|a| per_arm.get(a).map(|b| (a.clone(), b))).collect();
        let svg = plot::learning_curves(spec, &arms)?;
        let relative = format!("figures/{}-{}.svg", summary.experiment, spec.name);
        write_atomic(&out.join(&relative), svg.as_bytes())?;
        let band = if arms.iter().all(|(_, b)| b.median_lo.len() == b.median.len()) {
            "band: the median's 95% interval"
        } else {
            "band p25-p75"
        };
        figures.push((format!("{} (median over seeds, {band})", spec.title), relative));
    }
    let scaled: Vec<&crate::config::ArmConfig> = summary.config.arms.iter().filter(|a| a.group.is_some()).collect();
    if !scaled.is_empty() {
        let mut metric_names: Vec<&String> = summary.arms.values().flat_map(|a| a.metrics.keys()).collect();
        metric_names.sort();
        metric_names.dedup();
        for metric in SCALING_METRICS.iter().filter(|m| metric_names.iter().any(|n| n == *m)) {
            let mut any_capped = false;
            let mut groups: Vec<(String, Vec<plot::ScalingPoint>)> = Vec::new();
            for arm in &scaled {
                let (Some(group), Some(x)) = (&arm.group, arm.x) else { continue };
                let Some(a) = summary.arms.get(&arm.name) else { continue };
                let Some(s) = a.metrics.get(*metric) else { continue };
                let lower_bound = lower_bound(a, metric, s);
                any_capped |= lower_bound;
                let (lo, hi) = median_whisker(a, metric, s);
                let point = plot::ScalingPoint { x, median: s.median, p25: lo, p75: hi, lower_bound };
                match groups.iter_mut().find(|(g, _)| g == group) {
                    Some((_, points)) => points.push(point),
                    None => groups.push((group.clone(), vec![point])),
                }
            }
            for (_, points) in &mut groups {
                points.sort_by(|a, b| a.x.total_cmp(&b.x));
            }
            let x_label = summary.config.scaling_x_label.as_deref().unwrap_or("x");
            let title = format!("{}: {metric} (median, its 95% interval)", summary.experiment);
            let svg = plot::scaling_lines(&title, x_label, &format!("{metric} (log scale)"), &groups)?;
            let relative = format!("figures/{}-scaling-{metric}.svg", summary.experiment);
            write_atomic(&out.join(&relative), svg.as_bytes())?;
            figures.push((format!("{metric} against {x_label}{}", capped_caption(any_capped)), relative));
        }
    }
    let bars: Vec<plot::Bar> = summary
        .arm_order
        .iter()
        .filter_map(|name| {
            let arm = summary.arms.get(name)?;
            let s = arm.metrics.get("steps_to_optimal")?;
            let anchor =
                summary.config.arms.iter().find(|a| &a.name == name).and_then(|a| a.published_steps_to_optimal);
            let (lo, hi) = median_whisker(arm, "steps_to_optimal", s);
            Some(plot::Bar {
                name: name.clone(),
                median: s.median,
                p25: lo,
                p75: hi,
                anchor,
                lower_bound: lower_bound(arm, "steps_to_optimal", s),
            })
        })
        .collect();
    if !bars.is_empty() {
        let title = format!("{}: steps to an optimal policy (triangle: published)", summary.experiment);
        let svg = plot::bars_with_anchors(&title, "agent steps (log scale)", &bars)?;
        let relative = format!("figures/{}-steps_to_optimal.svg", summary.experiment);
        write_atomic(&out.join(&relative), svg.as_bytes())?;
        figures.push((
            format!(
                "Steps to an optimal policy: median bar, whisker the median's 95% interval (to the largest seed where \
                 its top is open), published value as a triangle{}",
                capped_caption(bars.iter().any(|b| b.lower_bound))
            ),
            relative,
        ));
    }
    Ok(figures)
}

/// The whisker of a median: its 95% interval, an open end drawn to the extreme seed.
fn median_whisker(arm: &ArmSummary, metric: &str, s: &Summary) -> (f64, f64) {
    match arm.median_ci95.get(metric) {
        Some([lo, hi]) => (lo.unwrap_or(s.min), hi.unwrap_or(s.max)),
        None => (s.p25, s.p75),
    }
}

/// Whether `arm`'s median of `metric` is only a lower bound (it falls among budget-capped seeds).
fn lower_bound(arm: &ArmSummary, metric: &str, s: &Summary) -> bool {
    median_is_lower_bound(s.n, arm.capped.get(metric).copied().unwrap_or(0))
}

/// The caption's note on capped values, when a figure has any.
fn capped_caption(any: bool) -> &'static str {
    if any {
        "; hollow markers with an arrow up are lower bounds: at least half the seeds ran out of budget, so the \
         median is the budget"
    } else {
        ""
    }
}

/// A median as the tables print it: `>= x` when it is a lower bound.
fn shown_median(arm: &ArmSummary, metric: &str, s: &Summary) -> String {
    show_median(s.median, lower_bound(arm, metric, s))
}

/// The markdown section of one experiment.
pub fn section(summary: &RunSummary, figures: &[(String, String)], findings: &str) -> String {
    let mut md = String::new();
    let c = &summary.config;
    let _ = writeln!(md, "## {}: {}\n", summary.experiment, c.title);
    let _ = writeln!(md, "{}\n", c.description);
    let grown: Vec<String> = summary
        .arm_order
        .iter()
        .filter_map(|a| summary.arm_seeds.get(a).filter(|&&n| n > summary.seeds).map(|n| format!("{a} {n}")))
        .collect();
    let _ = writeln!(
        md,
        "{} seeds per arm (first seed {}){}, {:.1} s wall clock (in `reproduce`, experiments run back to back on one pool of workers and share the cores where they meet). Command: `helplab run {}`.\n",
        summary.seeds,
        c.seed,
        if grown.is_empty() {
            String::new()
        } else {
            format!("; more for undecided claims (`--seeds auto`, at most {}): {}", c.max_seeds(), grown.join(", "))
        },
        summary.elapsed_seconds,
        summary.experiment
    );
    let has_steps = summary.arms.values().any(|a| a.metrics.contains_key("steps_to_optimal"));
    if has_steps {
        let budget = c.protocol.as_ref().map_or(0, |p| p.max_agent_steps);
        // With probe states (protocol.probe_states), also the count on those alone: the
        // published Taxi numbers used that weaker criterion.
        let probes = c.protocol.as_ref().map_or(0, |p| p.probe_states);
        let probe_header =
            if probes > 0 { format!(" on {probes} probe states | probes / published |") } else { String::new() };
        let _ = writeln!(
            md,
            "| arm | steps to optimal: median [p25, p75] | reached / seeds | published | ours / published |{probe_header}"
        );
        let _ = writeln!(md, "| --- | --- | --- | --- | --- |{}", if probes > 0 { " --- | --- |" } else { "" });
        for name in &summary.arm_order {
            let Some(arm) = summary.arms.get(name) else { continue };
            let Some(s) = arm.metrics.get("steps_to_optimal") else { continue };
            let config_arm = c.arms.iter().find(|a| &a.name == name);
            let published = config_arm.and_then(|a| a.published_steps_to_optimal);
            let ratio = |v: f64| published.map_or("".into(), |p| format!("{:.2}", v / p));
            let probe_cells = match arm.metrics.get("steps_to_optimal_probes") {
                Some(p) if probes > 0 => {
                    format!(" {} [{}, {}] | {} |", number(p.median), number(p.p25), number(p.p75), ratio(p.median))
                }
                _ if probes > 0 => " | |".to_string(),
                _ => String::new(),
            };
            let _ = writeln!(
                md,
                "| {name} | {} [{}, {}] | {} / {} | {} | {} |{probe_cells}",
                shown_median(arm, "steps_to_optimal", s),
                number(s.p25),
                number(s.p75),
                arm.n_reached,
                s.n,
                published.map_or("".into(), number),
                if lower_bound(arm, "steps_to_optimal", s) { String::new() } else { ratio(s.median) },
            );
        }
        let own: Vec<String> = c
            .arms
            .iter()
            .filter_map(|a| a.max_agent_steps.map(|b| format!("{} {}", a.name, number(b as f64))))
            .collect();
        let budgets = if own.is_empty() {
            format!("the budget of {} agent steps", number(budget as f64))
        } else {
            format!("its arm's budget of agent steps ({}; otherwise {})", own.join(", "), number(budget as f64))
        };
        let _ = writeln!(
            md,
            "\nA seed that did not reach an optimal policy within {budgets} is capped: its value is the budget, a \
             lower bound. A median written `>= x` falls among capped seeds.\n"
        );
    }
    let mut keys: Vec<&String> = summary.arms.values().flat_map(|a| a.metrics.keys()).collect();
    keys.sort();
    keys.dedup();
    let _ = writeln!(
        md,
        "All metrics (median over seeds; `>= x` is a lower bound, `(k capped)` counts seeds that ran out of \
         budget, `(k/n finite)` seeds that gave a number):\n"
    );
    let _ = writeln!(
        md,
        "| arm | reached / seeds (criterion) | {} |",
        keys.iter().map(|k| k.as_str()).collect::<Vec<_>>().join(" | ")
    );
    let _ = writeln!(md, "| --- | --- |{}", " --- |".repeat(keys.len()));
    for name in &summary.arm_order {
        let Some(arm) = summary.arms.get(name) else { continue };
        let cells: Vec<String> = keys
            .iter()
            .map(|k| {
                let Some(s) = arm.metrics.get(*k) else { return String::new() };
                let mut cell = shown_median(arm, k, s);
                if let Some(c) = arm.capped.get(*k) {
                    let _ = write!(cell, " ({c} capped)");
                }
                if !s.all_finite() {
                    let _ = write!(cell, " ({}/{} finite)", s.n_finite, s.n);
                }
                cell
            })
            .collect();
        let _ = writeln!(
            md,
            "| {name} | {} / {} ({}) | {} |",
            arm.n_reached,
            summary.arm_seeds.get(name).copied().unwrap_or(summary.seeds),
            arm.reached_criterion,
            cells.join(" | ")
        );
    }
    let _ = writeln!(md);
    for (caption, path) in figures {
        let _ = writeln!(md, "![{caption}]({path})\n\n*{caption}*\n");
    }
    if !findings.trim().is_empty() {
        let _ = writeln!(md, "{}\n", findings.trim());
    }
    if !c.notes.trim().is_empty() {
        let _ = writeln!(md, "{}\n", c.notes.trim());
    }
    let _ = writeln!(md, "Raw numbers: [results/{0}.json](results/{0}.json).\n", summary.experiment);
    md
}

/// The whole report.
pub fn document(findings: &str, sections: &[String], quick: bool, total_seconds: f64) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# HELP: reproduced experiments\n");
    let _ = writeln!(
        md,
        "Written by `helplab reproduce{}` in {:.0} s. Every number below was measured in that run; \
         published figures are quoted from the papers named beside them.\n",
        if quick { " --quick" } else { "" },
        total_seconds
    );
    if quick {
        let _ = writeln!(
            md,
            "> **Quick mode**: fewer seeds and smaller budgets than the full experiments, so arms that need \
             many steps may not reach their goal here. Run `helplab reproduce` for the full numbers.\n"
        );
    }
    md.push_str(findings);
    for s in sections {
        md.push_str(s);
    }
    md
}
