//! Chapter 2's claims: reproduction of the mouse task, perturbations, obstacles, the choice of
//! components and of demonstrations.

use super::{at, Chapter, Claim, Cmp, Runs, Test, Verdict};
use crate::format::number;

/// The chapter's claims.
pub fn claims() -> Vec<Claim> {
    let mut claims = Vec::new();
    for demos in ["3 demonstrations", "4 demonstrations"] {
        claims.push(
            Claim::new(
                Chapter::Demonstration,
                "thesis 2.1.4, figures 2.10-2.11",
                format!(
                    "With {demos} the thesis's model succeeds on at least 95% of new configurations of the mouse task"
                ),
                Test::Median { of: at("mouse-task", demos, "success_rate"), cmp: Cmp::AtLeast, reference: 0.95 },
            )
            .with_beside(vec![at("mouse-task", format!("{demos} + key points"), "success_rate")]),
        );
    }
    for (scenario, source) in [
        ("file-moved-midway", "thesis 2.1.4, figure 2.12"),
        (
            "bin-moved-at-the-last-step",
            "thesis 2.1.4, figure 2.13 (the Bin moves at the last step of a fixed-length run)",
        ),
        (
            "bin-moved-at-phase-1",
            "extension of figure 2.13: the Bin moves when the phase reaches 1, with up to 100 settling steps after",
        ),
        ("bin-moved-after-file", "thesis 2.1.4, figure 2.13"),
    ] {
        claims.push(
            Claim::new(
                Chapter::Demonstration,
                source,
                format!("The perturbed runs still succeed with 3 demonstrations ({scenario})"),
                Test::Median {
                    of: at("mouse-perturbation", format!("3 demos: {scenario}"), "success_rate"),
                    cmp: Cmp::AtLeast,
                    reference: 0.95,
                },
            )
            .with_beside(vec![at("mouse-perturbation", format!("4 demos: {scenario}"), "success_rate")]),
        );
    }
    // Heights between the training walls (interpolation) and outside them (extrapolation),
    // each judged on its own smallest clearance.
    claims.push(Claim::new(
        Chapter::Demonstration,
        "thesis 2.1.4, experiment 3",
        "The obstacle paths clear every untrained height between the training heights (interpolation)",
        Test::Rule(Box::new(|runs| clearance(runs, true))),
    ));
    claims.push(Claim::new(
        Chapter::Demonstration,
        "thesis 2.1.4, experiment 3",
        "The obstacle paths clear every untrained height below or above the training heights (extrapolation)",
        Test::Rule(Box::new(|runs| clearance(runs, false))),
    ));
    // Thesis 2.1.5, "Choice of Gaussian Components" (figures 2.19 and 2.20): with K = 3 the
    // regressed model is "too narrow and constricted", while K = 2 "accounts for all the training
    // demonstrations": a claim about the GMR band against the demonstrations it was fitted to
    // (`band_coverage`, the fraction of training samples inside the 95% band; `band_width`, mean
    // sqrt(trace) of the GMR covariance); reproduction success is a separate row.
    let k = |k: &str, metric: &'static str| at("gmm-components", k, metric);
    let bic = |metric: &'static str| vec![k("BIC", metric), k("CV", metric)];
    claims.push(
        Claim::new(
            Chapter::Demonstration,
            "thesis 2.1.5, figures 2.19-2.20",
            "With K = 2 the regressed band accounts for the training demonstrations better than with K = 3",
            Test::Between { left: k("K=2", "band_coverage"), cmp: Cmp::Greater, right: k("K=3", "band_coverage") },
        )
        .with_beside(bic("band_coverage")),
    );
    claims.push(
        Claim::new(
            Chapter::Demonstration,
            "thesis 2.1.5",
            "With K = 3 the band is narrower than with K = 2 (\"too narrow and constricted\")",
            Test::Between { left: k("K=3", "band_width"), cmp: Cmp::Less, right: k("K=2", "band_width") },
        )
        .with_beside(bic("band_width")),
    );
    claims.push(
        Claim::new(
            Chapter::Demonstration,
            "thesis 2.1.5 (our reading)",
            "Reproductions for new object positions succeed at least as often with K = 2 as with K = 3 (our reading \
             of \"may not lead to accurate results in all positions\"; not the band claim)",
            Test::Between { left: k("K=2", "success_rate"), cmp: Cmp::AtLeast, right: k("K=3", "success_rate") },
        )
        .with_beside(bic("success_rate")),
    );
    // The rules that choose K: the thesis's BIC, and our leave-one-demonstration-out
    // cross-validation, each against the best fixed K on reproduction.
    for (arm, source, label) in
        [("BIC", "thesis 2.1.3.2", "BIC, the thesis's rule,"), ("CV", "extension", "Cross-validation (ours)")]
    {
        claims.push(
            Claim::new(
                Chapter::Demonstration,
                source,
                format!("{label} picks a K that reproduces the task as often as K = 3"),
                Test::Between { left: k(arm, "success_rate"), cmp: Cmp::AtLeast, right: k("K=3", "success_rate") },
            )
            .with_beside(vec![k("K=2", "success_rate")]),
        );
    }
    claims.push(Claim::new(
        Chapter::Demonstration,
        "thesis 2.1.4, experiment 4, figures 2.16-2.17",
        "The Nao reaches the object from new positions (20 demonstrations)",
        Test::Median { of: at("nao-reach", "20 demonstrations", "success_rate"), cmp: Cmp::AtLeast, reference: 0.95 },
    ));
    for arm in ["box 100 mm", "box 135 mm"] {
        claims.push(
            Claim::new(
                Chapter::Demonstration,
                "thesis 2.1.4, experiment 5, figure 2.18",
                format!("The Nao's forearm and hand pass the obstacle without touching it ({arm}, on every seed)"),
                Test::Rule(Box::new(move |runs| worst_seed_collisions(runs, arm))),
            )
            .with_beside(vec![at("nao-obstacle", arm, "success_rate"), at("nao-obstacle", arm, "clearance_min_mm")]),
        );
    }
    // Thesis 2.1.5, "Choice of Demonstrations" (figure 2.21), measured by `demo-outlier`: band
    // coverage of the arm's own training samples, and `gap_rate`, how often a reproduction runs
    // farther than `gap_distance` from every demonstrated route. Rules fixed before the numbers
    // were seen: spoils = the outlier arm covers less and runs through a gap more often than the
    // similar arm (both strict); restores = the gap arm covers more and runs through a gap less
    // often than the outlier arm (both strict).
    let d = |arm: &str, metric: &'static str| at("demo-outlier", arm, metric);
    let [similar, outlying, gap, control] =
        ["3 similar", "3 with an outlier", "outlier + 3 in the gap", "outlier + 3 similar"];
    claims.push(
        Claim::new(
            Chapter::Demonstration,
            "thesis 2.1.5, figure 2.21",
            "A demonstration far from the others spoils generalisation: the band covers fewer of the training \
             samples and reproductions run where no demonstration went",
            Test::All(vec![
                Test::Between {
                    left: d(outlying, "band_coverage"),
                    cmp: Cmp::Less,
                    right: d(similar, "band_coverage"),
                },
                Test::Between { left: d(outlying, "gap_rate"), cmp: Cmp::Greater, right: d(similar, "gap_rate") },
            ]),
        )
        .with_beside(vec![d(similar, "success_rate"), d(outlying, "success_rate")]),
    );
    claims.push(
        Claim::new(
            Chapter::Demonstration,
            "thesis 2.1.5",
            "More demonstrations near the gap restore it (\"more demonstrations should be performed focusing on \
             those areas\")",
            Test::All(vec![
                Test::Between { left: d(gap, "band_coverage"), cmp: Cmp::Greater, right: d(outlying, "band_coverage") },
                Test::Between { left: d(gap, "gap_rate"), cmp: Cmp::Less, right: d(outlying, "gap_rate") },
            ]),
        )
        .with_beside(vec![d(gap, "success_rate"), d(control, "band_coverage"), d(control, "gap_rate")]),
    );
    // Turned objects (thesis 2.1.6, limitation 2): the thesis's frames are translations; the
    // oriented frames are ours, judged beside them.
    let rotated = |arm: &str, metric: &'static str| at("rotated-objects", arm, metric);
    const TRANSLATION: &str = "translation-only frames (thesis)";
    const ORIENTED: &str = "oriented frames (TP-GMM, extension)";
    claims.push(Claim::new(
        Chapter::Demonstration,
        "thesis 2.1.7 item 2",
        "The thesis's model, with translation-only frames, succeeds on at least 95% of placements whose object is turned 90 degrees from the demonstrations",
        Test::Median { of: rotated(TRANSLATION, "success_rate_at_090deg"), cmp: Cmp::AtLeast, reference: 0.95 },
    ).with_beside(vec![rotated(TRANSLATION, "success_rate_at_000deg"), rotated(ORIENTED, "success_rate_at_090deg")]));
    claims.push(
        Claim::new(
            Chapter::Demonstration,
            "thesis 2.1.6 limitation 2 (extension)",
            "Oriented frames succeed on at least 95% of placements at every rotation tried, 0 to 180 degrees",
            Test::All(
                [
                    "success_rate_at_000deg",
                    "success_rate_at_030deg",
                    "success_rate_at_060deg",
                    "success_rate_at_090deg",
                    "success_rate_at_135deg",
                    "success_rate_at_180deg",
                ]
                .into_iter()
                .map(|m| Test::Median { of: rotated(ORIENTED, m), cmp: Cmp::AtLeast, reference: 0.95 })
                .collect(),
            ),
        )
        // Both arms fit 5 components per frame, so their sizes are equal by construction: shown, not
        // claimed.
        .with_beside(vec![rotated(ORIENTED, "model_numbers"), rotated(TRANSLATION, "model_numbers")]),
    );
    claims
}

/// The smallest clearance over every arm and seed of obstacle-avoidance, above zero.
/// The smallest clearance over every seed and run of the heights inside the training range
/// (`inside`) or outside it, by each arm's `within_training_range`.
fn clearance(runs: &Runs, inside: bool) -> Result<Verdict, String> {
    let run = runs.run("obstacle-avoidance")?;
    let mut lowest: Option<(String, f64)> = None;
    for name in &run.arm_order {
        let arm = runs.arm("obstacle-avoidance", name)?;
        let within = arm
            .metrics
            .get("within_training_range")
            .ok_or_else(|| format!("obstacle-avoidance / {name} has no within_training_range"))?;
        if (within.median > 0.5) != inside {
            continue;
        }
        let c = arm
            .metrics
            .get("clearance_min")
            .ok_or_else(|| format!("obstacle-avoidance / {name} has no clearance_min"))?;
        if !c.all_finite() {
            return Err(format!("obstacle-avoidance / {name}: clearance_min finite in {}/{} seeds", c.n_finite, c.n));
        }
        if lowest.as_ref().is_none_or(|(_, v)| c.min < *v) {
            lowest = Some((name.clone(), c.min));
        }
    }
    let (arm, v) = lowest.ok_or(if inside {
        "obstacle-avoidance has no height inside the training range"
    } else {
        "obstacle-avoidance has no height outside the training range"
    })?;
    Ok(Verdict {
        measured: format!("smallest clearance over all seeds and runs: {} ({arm})", number(v)),
        holds: v > 0.0,
    })
}

/// "Without touching" on the worst seed: the largest `arm_collision_rate` over the seeds of
/// nao-obstacle's `arm` must be 0 (a median would let 2 of 5 seeds collide on every run).
fn worst_seed_collisions(runs: &Runs, arm: &str) -> Result<Verdict, String> {
    let c = runs
        .arm("nao-obstacle", arm)?
        .metrics
        .get("arm_collision_rate")
        .ok_or_else(|| format!("nao-obstacle / {arm} has no arm_collision_rate"))?;
    if !c.all_finite() {
        return Err(format!("nao-obstacle / {arm}: arm_collision_rate finite in {}/{} seeds", c.n_finite, c.n));
    }
    Ok(Verdict {
        measured: format!(
            "nao-obstacle / {arm}: worst seed's arm_collision_rate = {} (median {}, {} seeds; claim: <= 0)",
            number(c.max),
            number(c.median),
            c.n
        ),
        holds: c.max <= 0.0,
    })
}
