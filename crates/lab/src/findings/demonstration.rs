//! Chapter 2's claims: reproduction of the mouse task, perturbations, obstacles, the choice of
//! components and of demonstrations; and our comparison of pbdlib's joint TP-GMM with the
//! thesis's per-frame model on new object poses.

use super::{at, Arms, Chapter, Claim, Cmp, Test, UNIVERSAL_RATE};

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
        clearance(true),
    ));
    claims.push(Claim::new(
        Chapter::Demonstration,
        "thesis 2.1.4, experiment 3",
        "The obstacle paths clear every untrained height below or above the training heights (extrapolation)",
        clearance(false),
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
                Test::Fraction {
                    experiment: "nao-obstacle",
                    arms: Arms::Named(vec![arm.to_string()]),
                    passing: "no touch of the box by the forearm or hand (arm_collision_rate 0)",
                    test: Box::new(|_, seed| seed.metrics.get("arm_collision_rate").map(|v| *v == 0.0)),
                    cmp: Cmp::AtLeast,
                    reference: UNIVERSAL_RATE,
                },
            )
            .with_beside(vec![
                at("nao-obstacle", arm, "success_rate"),
                at("nao-obstacle", arm, "arm_clearance_min_mm"),
                at("nao-obstacle", arm, "demonstrations_refused"),
            ]),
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
    const ORIENTED: &str = "oriented frames, per-frame GMMs (extension)";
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
    // Our comparison (issue 22), not a thesis claim: pbdlib's joint TP-GMM against the thesis's
    // per-frame mixtures on new object poses, with about the same number of free parameters
    // (`model_parameters` shown beside), on the same demonstrations and test placements.
    const JOINT: &str = "joint TP-GMM, oriented frames (ours)";
    claims.push(
        Claim::new(
            Chapter::Demonstration,
            "our comparison (issue 22): pbdlib's TP-GMM, Calinon 2016",
            "With about the same number of parameters (K = 3: 56 against 58), the joint TP-GMM succeeds on more new mouse-task configurations than the thesis's per-frame model (3 demonstrations)",
            Test::Between {
                left: at("mouse-task", "3 demonstrations, TP-GMM K=3", "success_rate"),
                cmp: Cmp::Greater,
                right: at("mouse-task", "3 demonstrations", "success_rate"),
            },
        )
        .with_beside(vec![
            at("mouse-task", "3 demonstrations, TP-GMM K=3", "model_parameters"),
            at("mouse-task", "3 demonstrations", "model_parameters"),
            at("mouse-task", "3 demonstrations, TP-GMM K=4", "success_rate"),
            at("mouse-task", "3 demonstrations, TP-GMM K=4", "model_parameters"),
        ]),
    );
    // Both oriented arms succeed on (nearly) every placement at every angle, so a row on the
    // success rate could not hold whatever the models did (the notes say so, and it is shown
    // beside); the gate error is not at a ceiling and can go either way.
    claims.push(
        Claim::new(
            Chapter::Demonstration,
            "our comparison (issue 22): pbdlib's TP-GMM, Calinon 2016",
            "With about the same number of parameters (K = 5: 94 against 98), the joint TP-GMM on oriented frames passes closer to the gate than the per-frame oriented model at every rotation of the dock tried, 0 to 180 degrees",
            Test::All(
                [
                    "gate_distance_mean_at_000deg",
                    "gate_distance_mean_at_030deg",
                    "gate_distance_mean_at_060deg",
                    "gate_distance_mean_at_090deg",
                    "gate_distance_mean_at_135deg",
                    "gate_distance_mean_at_180deg",
                ]
                .into_iter()
                .map(|m| Test::Between { left: rotated(JOINT, m), cmp: Cmp::Less, right: rotated(ORIENTED, m) })
                .collect(),
            ),
        )
        .with_beside(vec![
            rotated(JOINT, "model_parameters"),
            rotated(ORIENTED, "model_parameters"),
            rotated(JOINT, "success_rate_worst_angle"),
            rotated(ORIENTED, "success_rate_worst_angle"),
        ]),
    );
    claims
}

/// The fraction of obstacle-avoidance's seeds, over the heights inside the training range
/// (`inside`) or outside it, whose every reproduction clears the obstacle (`clearance_min > 0`),
/// read as a universal claim.
fn clearance(inside: bool) -> Test {
    Test::Fraction {
        experiment: "obstacle-avoidance",
        arms: Arms::All,
        passing: if inside {
            "every run clearing the obstacle, heights inside the training range"
        } else {
            "every run clearing the obstacle, heights outside the training range"
        },
        test: Box::new(move |_, seed| {
            let within = *seed.metrics.get("within_training_range")? > 0.5;
            if within != inside {
                return None;
            }
            seed.metrics.get("clearance_min").filter(|c| c.is_finite()).map(|c| *c > 0.0)
        }),
        cmp: Cmp::AtLeast,
        reference: UNIVERSAL_RATE,
    }
}
