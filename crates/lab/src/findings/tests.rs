//! The findings' tests: every claim is a row, capped values are lower bounds, and the chapters'
//! rules judge what they say.

use super::testing::{arm, run, FakeArm};
use super::*;
use crate::config::ExperimentConfig;

/// The row whose statement starts with `start`.
fn row<'a>(rows: &'a [Row], start: &str) -> &'a Row {
    rows.iter().find(|r| r.statement.starts_with(start)).unwrap_or_else(|| panic!("no row starting {start:?}"))
}

fn verdict<'a>(rows: &'a [Row], start: &str) -> &'a Verdict {
    row(rows, start).outcome.as_ref().unwrap_or_else(|e| panic!("{start:?} not measured: {e}"))
}

/// Every measure a test names directly (rules are opaque).
fn measures(test: &Test, out: &mut Vec<Measure>) {
    match test {
        Test::Median { of, .. } => out.push(of.clone()),
        Test::Between { left, right, .. } => out.extend([left.clone(), right.clone()]),
        Test::Ratio { of, to, .. } => out.extend([of.clone(), to.clone()]),
        Test::Ascending(ms) => out.extend(ms.iter().cloned()),
        Test::Reached { experiment, arm, .. } => out.push(at(experiment, arm.clone(), "")),
        Test::All(tests) => tests.iter().for_each(|t| measures(t, out)),
        Test::Rule(_) => {}
    }
}

#[test]
fn every_claim_names_a_built_in_experiment_and_one_of_its_arms() {
    // A renamed arm or experiment would otherwise turn its rows into "not measured" silently.
    for claim in claims() {
        let mut ms = Vec::new();
        measures(&claim.test, &mut ms);
        ms.extend(claim.beside.iter().cloned());
        for m in ms {
            let found = crate::registry::find(m.experiment)
                .unwrap_or_else(|| panic!("{:?}: no built-in experiment {}", claim.statement, m.experiment));
            let config = ExperimentConfig::parse(found.source, m.experiment, false, &[]).unwrap();
            let names = crate::studies::build(&config).unwrap().arm_names();
            assert!(
                names.contains(&m.arm),
                "{:?}: {} has no arm {:?} (arms: {names:?})",
                claim.statement,
                m.experiment,
                m.arm
            );
        }
    }
}

#[test]
fn a_claim_whose_run_arm_or_metric_is_missing_is_a_not_measured_row() {
    let all = judge_all(&[]);
    assert_eq!(all.len(), claims().len(), "no claim vanishes");
    let r = row(&all, "DOORmax needs at most 529 steps");
    assert_eq!(r.outcome, Err("taxi-apprenticeship did not run".to_string()));
    let no_arm = judge_all(&[run("taxi-apprenticeship", vec![])]);
    assert_eq!(
        row(&no_arm, "DOORmax needs at most 529").outcome,
        Err("taxi-apprenticeship has no arm \"DOORmax\"".into())
    );
    let no_metric = judge_all(&[run("taxi-apprenticeship", vec![arm("DOORmax", 10, &[("traces", 1.0)])])]);
    assert_eq!(
        row(&no_metric, "DOORmax needs at most 529").outcome,
        Err("taxi-apprenticeship / DOORmax has no metric steps_to_optimal".into())
    );
    let nan = judge_all(&[run("taxi-apprenticeship", vec![arm("DOORmax", 10, &[("steps_to_optimal", f64::NAN)])])]);
    assert!(row(&nan, "DOORmax needs at most 529").outcome.as_ref().unwrap_err().contains("finite"));
    let text = section(&[]);
    assert!(text.contains("| DOORmax needs at most 529 steps in 5x5 Taxi (Diuk 2008) | Diuk 2008 | not measured: taxi-apprenticeship did not run | not measured |"), "{text}");
    assert!(
        text.contains("### Chapter 2: learning by demonstration")
            && text.contains("### Chapter 4: modes of human instruction")
    );
    assert!(text.contains(&format!("0 of 0 measured claims hold; {} not measured", claims().len())));
}

#[test]
fn a_capped_median_is_a_lower_bound_that_cannot_show_a_value_is_small() {
    let doormax = |values: Vec<f64>, capped: usize| {
        let a = FakeArm {
            name: "DOORmax".into(),
            n_reached: 10 - capped,
            metrics: vec![("steps_to_optimal", values, capped)],
        };
        judge_all(&[run("taxi-apprenticeship", vec![a])])
    };
    // Ten seeds, all at the budget of 500: the median 500 is <= 529 only as a lower bound.
    let capped = doormax(vec![500.0; 10], 10);
    let v = verdict(&capped, "DOORmax needs at most 529");
    assert!(!v.holds, "a lower bound does not show the value is at most 529");
    assert!(v.measured.contains(">= 500 (10/10 seeds capped at the budget)"), "{}", v.measured);
    // Four of ten capped at 600: the median (the 5th and 6th values, measured) is exact.
    let mut values = vec![400.0; 6];
    values.extend([600.0; 4]);
    let rows = doormax(values, 4);
    let v = verdict(&rows, "DOORmax needs at most 529");
    assert!(v.holds, "{}", v.measured);
    assert!(v.measured.contains("= 400 (4/10 seeds capped at the budget)"), "{}", v.measured);
    // A lower bound does decide a claim that the value is large.
    let l = Value { median: 10.0, n: 2, n_finite: 2, capped: 2, lower_bound: true };
    assert!(Cmp::Greater.decides(&l, 5.0, false));
    assert!(!Cmp::Less.decides(&l, 50.0, false));
    assert!(!Cmp::Greater.decides(&Value { lower_bound: false, ..l }, 5.0, true), "the right side may be larger still");
    assert!(median_is_lower_bound(10, 5) && !median_is_lower_bound(10, 4) && !median_is_lower_bound(3, 0));
}

#[test]
fn the_autonomous_order_holds_only_when_every_learner_beats_the_next() {
    let table = |factored: f64| {
        run(
            "taxi-autonomous",
            vec![
                arm("Factored R-Max", 10, &[("steps_to_optimal", factored)]),
                arm("R-Max", 10, &[("steps_to_optimal", 3170.0)]),
                arm("Q-learning, optimistic", 10, &[("steps_to_optimal", 51819.0)]),
                arm("Q-learning", 10, &[("steps_to_optimal", 131339.0)]),
            ],
        )
    };
    let doormax = run("taxi-apprenticeship", vec![arm("DOORmax", 10, &[("steps_to_optimal", 486.0)])]);
    let order = |factored: f64| {
        let rows = judge_all(&[doormax.clone(), table(factored)]);
        row(&rows, "In 5x5 Taxi the learners keep").outcome.clone()
    };
    let v = order(1273.0).unwrap();
    assert!(v.holds);
    assert!(v.measured.starts_with("medians: DOORmax 486 < Factored R-Max 1,273 < R-Max 3,170"), "{}", v.measured);
    assert!(!order(4000.0).unwrap().holds, "Factored R-Max slower than R-Max breaks the order");
    let rows = judge_all(&[table(1273.0)]);
    assert_eq!(row(&rows, "In 5x5 Taxi the learners keep").outcome, Err("taxi-apprenticeship did not run".into()));
}

#[test]
fn the_negative_reward_claims_compare_every_k_with_none() {
    let a = |learner: &str, k: usize, steps: f64, interactions: f64| {
        arm(
            &format!("{learner}, K = {k}"),
            10,
            &[("steps_to_optimal", steps), ("interactions_to_optimal", interactions)],
        )
    };
    let negative = run(
        "highway-negative",
        vec![
            a("Q-learning", 0, 7000.0, 460.0),
            a("Q-learning", 5, 6500.0, 466.0),
            a("Q-learning", 20, 6800.0, 481.0),
            a("R-Max", 0, 3400.0, 460.0),
            a("R-Max", 5, 3000.0, 455.0),
            a("R-Max", 20, 3700.0, 460.0),
        ],
    );
    let rows = judge_all(&[negative]);
    let helps = |learner: &str| {
        verdict(&rows, &format!("Purposefully showing a negative reward helps: {learner} needs fewer steps")).clone()
    };
    let q = helps("Q-learning");
    assert!(q.holds, "every K > 0 below K = 0");
    assert_eq!(
        q.measured,
        "median steps_to_optimal: Q-learning, K = 5 6,500 < Q-learning, K = 0 7,000; \
         median steps_to_optimal: Q-learning, K = 20 6,800 < Q-learning, K = 0 7,000"
    );
    assert!(!helps("R-Max").holds, "K = 20 is slower");
    assert!(!verdict(&rows, "Purposefully shown negatives cost no extra interactions (Q-learning").holds);
    assert!(
        verdict(&rows, "Purposefully shown negatives cost no extra interactions (R-Max").holds,
        "455 and 460 against 460"
    );
}

#[test]
fn the_steered_only_claim_needs_no_seed_optimal_without_the_veto_and_all_with_it() {
    let rows_for = |without: usize| {
        let negative = run(
            "highway-negative",
            vec![arm("Q-learning, K = 0", 10, &[]), arm("Q-learning, no veto, K = 0", without, &[])],
        );
        judge_all(&[negative])
    };
    let rows = rows_for(0);
    let v = verdict(&rows, "A learner only ever steered to good actions never learns what is bad (Q-learning");
    assert!(v.holds);
    assert_eq!(
        v.measured,
        "highway-negative / Q-learning, no veto, K = 0: 0/10 seeds reached optimal policy; \
         highway-negative / Q-learning, K = 0: 10/10 seeds reached optimal policy"
    );
    assert!(
        !verdict(&rows_for(3), "A learner only ever steered to good actions never learns what is bad (Q-learning")
            .holds
    );
    let r = row(&rows, "A learner only ever steered to good actions never learns what is bad (R-Max");
    assert!(r.outcome.as_ref().unwrap_err().contains("no arm"), "no R-Max arms: not measured, not dropped");
}

#[test]
fn the_component_rows_measure_the_band_with_bic_beside() {
    let components = |k2: [f64; 3], k3: [f64; 3], bic: Option<[f64; 3]>| {
        let a = |name: &str, v: [f64; 3]| {
            arm(name, 10, &[("band_coverage", v[0]), ("band_width", v[1]), ("success_rate", v[2])])
        };
        let mut arms = vec![a("K=2", k2), a("K=3", k3)];
        arms.extend(bic.map(|b| a("BIC", b)));
        judge_all(&[run("gmm-components", arms)])
    };
    let rows = components([0.9, 4.0, 0.0], [0.6, 2.5, 1.0], Some([0.7, 3.0, 0.5]));
    let coverage = verdict(&rows, "With K = 2 the regressed band accounts");
    assert!(coverage.holds);
    assert_eq!(
        coverage.measured,
        "median band_coverage: K=2 0.900 > K=3 0.600; beside: BIC 0.700, CV not measured (gmm-components has no arm \"CV\")"
    );
    assert!(verdict(&rows, "With K = 3 the band is narrower").holds);
    assert!(!verdict(&rows, "Reproductions for new object positions").holds, "K = 2 fails where K = 3 succeeds");
    let equal = components([0.8, 3.0, 1.0], [0.8, 3.0, 1.0], None);
    assert!(!verdict(&equal, "With K = 2 the regressed band accounts").holds, "ties do not hold: the claim is strict");
    assert!(verdict(&equal, "With K = 2 the regressed band accounts")
        .measured
        .contains("beside: BIC not measured (gmm-components has no arm \"BIC\")"));
    assert!(
        verdict(&equal, "Reproductions for new object positions").holds,
        "equal success counts as at least as often"
    );
}

#[test]
fn the_demonstration_rows_come_from_real_quick_runs() {
    // The studies' metric names are the ones the rows read.
    let quick = |name: &str| {
        let source = crate::registry::find(name).unwrap().source;
        let config = ExperimentConfig::parse(source, name, true, &[]).unwrap();
        let study = crate::studies::build(&config).unwrap();
        crate::runner::run(&config, study.as_ref(), crate::runner::RunOptions { threads: 1, progress: false }).unwrap()
    };
    let rows = judge_all(&[quick("gmm-components"), quick("demo-outlier")]);
    for start in [
        "With K = 2 the regressed band accounts",
        "With K = 3 the band is narrower",
        "Reproductions for new object positions",
        "A demonstration far from the others spoils",
        "More demonstrations near the gap restore it",
    ] {
        let v = verdict(&rows, start);
        assert!(!v.measured.contains("not measured"), "{start}: {}", v.measured);
    }
}

#[test]
fn a_ratio_holds_only_when_its_numerator_is_measured_and_small_enough() {
    let ratio = |asking: (f64, usize), thesis: (f64, usize)| {
        let fake = |name: &str, (value, capped): (f64, usize)| FakeArm {
            name: name.into(),
            n_reached: 10 - capped,
            metrics: vec![("human_effort", vec![value; 10], capped)],
        };
        let runs_owned = [run(
            "taxi-apprenticeship",
            vec![fake("DOORmax", asking), fake("MBP-Agent, DOORmax hypotheses (thesis)", thesis)],
        )];
        let test = Test::Ratio {
            of: at("taxi-apprenticeship", "DOORmax", "human_effort"),
            to: at("taxi-apprenticeship", "MBP-Agent, DOORmax hypotheses (thesis)", "human_effort"),
            at_most: 0.7,
        };
        judge(&test, &Runs(&runs_owned))
    };
    let v = ratio((6.0, 0), (10.0, 0)).unwrap();
    assert!(v.holds && v.measured.contains("ratio 0.60 (claim: <= 0.7)"), "{}", v.measured);
    let v = ratio((8.0, 0), (10.0, 0)).unwrap();
    assert!(!v.holds && v.measured.contains("ratio 0.80"), "{}", v.measured);
    // A capped numerator is a lower bound: the true ratio may be larger.
    let v = ratio((6.0, 10), (10.0, 0)).unwrap();
    assert!(!v.holds && v.measured.contains("ratio >= 0.60"), "{}", v.measured);
    // A capped denominator only makes the true ratio smaller.
    let v = ratio((6.0, 0), (10.0, 10)).unwrap();
    assert!(v.holds && v.measured.contains("ratio <= 0.60"), "{}", v.measured);
    assert!(ratio((6.0, 0), (0.0, 0)).unwrap_err().contains("no ratio"));
}
