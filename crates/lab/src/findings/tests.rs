//! The findings' tests: every claim is a row, capped values are lower bounds, every verdict
//! agrees with its interval, and the chapters' rules judge what they say.

use super::testing::{arm, run, FakeArm};
use super::*;
use crate::config::ExperimentConfig;

/// The row whose statement starts with `start`.
fn row<'a>(rows: &'a [Row], start: &str) -> &'a Row {
    rows.iter().find(|r| r.statement.starts_with(start)).unwrap_or_else(|| panic!("no row starting {start:?}"))
}

fn verdict<'a>(rows: &'a [Row], start: &str) -> &'a Judged {
    row(rows, start).outcome.as_ref().unwrap_or_else(|e| panic!("{start:?} not measured: {e}"))
}

/// The level of a run with fixed seeds.
const FIXED: Level = Level { alpha: ALPHA, looks: 1 };

fn judge_fixed(summaries: &[RunSummary]) -> Vec<Row> {
    judge_all(summaries, FIXED)
}

/// Every measure a test names directly (rules are opaque).
fn measures(test: &Test, out: &mut Vec<Measure>) {
    match test {
        Test::Median { of, .. } => out.push(of.clone()),
        Test::Between { left, right, .. } => out.extend([left.clone(), right.clone()]),
        Test::Ratio { of, to, .. } => out.extend([of.clone(), to.clone()]),
        Test::Ascending(ms) => out.extend(ms.iter().cloned()),
        Test::Reached { experiment, arm, .. } => out.push(at(experiment, arm.clone(), "")),
        Test::Fraction { experiment, arms: Arms::Named(names), .. } => {
            out.extend(names.iter().map(|n| at(experiment, n.clone(), "")))
        }
        Test::WiderGap { wide, narrow } => out.extend(wide.iter().chain(narrow).cloned()),
        Test::All(tests) => tests.iter().for_each(|t| measures(t, out)),
        Test::Fraction { .. } | Test::Growth { .. } => {}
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
    let all = judge_fixed(&[]);
    assert_eq!(all.len(), claims().len(), "no claim vanishes");
    let r = row(&all, "DOORmax needs at most 529 steps");
    assert_eq!(r.outcome, Err("taxi-apprenticeship did not run".to_string()));
    let no_arm = judge_fixed(&[run("taxi-apprenticeship", vec![])]);
    assert_eq!(
        row(&no_arm, "DOORmax needs at most 529").outcome,
        Err("taxi-apprenticeship has no arm \"DOORmax\"".into())
    );
    let no_metric = judge_fixed(&[run("taxi-apprenticeship", vec![arm("DOORmax", 10, &[("traces", 1.0)])])]);
    assert_eq!(
        row(&no_metric, "DOORmax needs at most 529").outcome,
        Err("taxi-apprenticeship / DOORmax has no metric steps_to_optimal".into())
    );
    let nan = judge_fixed(&[run("taxi-apprenticeship", vec![arm("DOORmax", 10, &[("steps_to_optimal", f64::NAN)])])]);
    assert!(row(&nan, "DOORmax needs at most 529").outcome.as_ref().unwrap_err().contains("finite"));
    let text = section(&judge_fixed(&[]), FIXED, "");
    assert!(text.contains("| DOORmax needs at most 529 steps in 5x5 Taxi (Diuk 2008) | Diuk 2008 | not measured: taxi-apprenticeship did not run | not measured |"), "{text}");
    assert!(
        text.contains(&format!(
            "**{} claims: 0 hold, 0 do not hold, 0 undecided, {} not measured.**",
            claims().len(),
            claims().len()
        )),
        "{text}"
    );
    assert!(
        text.contains("### Chapter 2: learning by demonstration")
            && text.contains("### Chapter 4: modes of human instruction")
    );
}

#[test]
fn a_capped_median_is_a_lower_bound_that_cannot_show_a_value_is_small() {
    let doormax = |values: Vec<f64>, capped: usize| {
        let n = values.len();
        let a = FakeArm {
            name: "DOORmax".into(),
            n_reached: n - capped,
            metrics: vec![("steps_to_optimal", values, capped)],
        };
        judge_fixed(&[run("taxi-apprenticeship", vec![a])])
    };
    // Ten seeds, all at the budget of 500: the median is at least 500, which may or may not be
    // at most 529: undecided, never holding.
    let capped = doormax(vec![500.0; 10], 10);
    let v = verdict(&capped, "DOORmax needs at most 529");
    assert_eq!(v.verdict, Outcome::Undecided, "{}", v.text);
    assert!(v.text.contains("median steps_to_optimal = >= 500 [500, >= 500]"), "{}", v.text);
    // ... and all at 600: wholly above 529, so it does not hold.
    let v = doormax(vec![600.0; 10], 10);
    assert_eq!(verdict(&v, "DOORmax needs at most 529").verdict, Outcome::DoesNotHold);
    // 4 of 20 capped at 600, 16 at 400: a resample's median is capped only when half of its draws
    // are (p = 0.003), so the interval is [400, 400] and the claim holds.
    let mut values = vec![400.0; 16];
    values.extend([600.0; 4]);
    let rows = doormax(values.clone(), 4);
    let v = verdict(&rows, "DOORmax needs at most 529");
    assert_eq!(v.verdict, Outcome::Holds, "{}", v.text);
    assert!(v.text.contains("= 400 [400, 400] over 20 seeds (4 capped at the budget)"), "{}", v.text);
    // With 4 of 10 capped, 4 in 10 resamples have a capped median: the top is open, undecided.
    let rows = doormax(values[6..].to_vec(), 4);
    assert_eq!(verdict(&rows, "DOORmax needs at most 529").verdict, Outcome::Undecided);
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
        let rows = judge_fixed(&[doormax.clone(), table(factored)]);
        row(&rows, "In 5x5 Taxi the learners keep").outcome.clone()
    };
    let v = order(1273.0).unwrap();
    assert_eq!(v.verdict, Outcome::Holds);
    assert!(v.text.starts_with("medians: DOORmax 486 < Factored R-Max 1,273 < R-Max 3,170"), "{}", v.text);
    assert_eq!(
        order(4000.0).unwrap().verdict,
        Outcome::DoesNotHold,
        "Factored R-Max slower than R-Max breaks the order"
    );
    let rows = judge_fixed(&[table(1273.0)]);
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
    let rows = judge_fixed(&[negative]);
    let helps = |learner: &str| {
        verdict(&rows, &format!("Purposefully showing a negative reward helps: {learner} needs fewer steps")).clone()
    };
    let q = helps("Q-learning");
    assert_eq!(q.verdict, Outcome::Holds, "every K > 0 below K = 0");
    assert!(
        q.text.starts_with("median steps_to_optimal: Q-learning, K = 5 6,500 < Q-learning, K = 0 7,000; difference -500 [-500, -500] over 10 seeds, paired, P(left < right) 1.00"),
        "{}",
        q.text
    );
    assert_eq!(helps("R-Max").verdict, Outcome::DoesNotHold, "K = 20 is slower");
    assert_eq!(
        verdict(&rows, "Purposefully shown negatives cost no extra interactions (Q-learning").verdict,
        Outcome::DoesNotHold
    );
    assert_eq!(
        verdict(&rows, "Purposefully shown negatives cost no extra interactions (R-Max").verdict,
        Outcome::Holds,
        "455 and 460 against 460"
    );
}

#[test]
fn a_universal_claim_is_a_rate_judged_on_its_exact_interval() {
    // 30 seeds each: "never" holds at 0/30 (at most 11.6%), "every" at 30/30 (at least 88.4%).
    let rows_for = |without: usize, seeds: usize| {
        let negative = run(
            "highway-negative",
            vec![
                FakeArm {
                    name: "Q-learning, K = 0".into(),
                    n_reached: seeds,
                    metrics: vec![("steps", vec![1.0; seeds], 0)],
                },
                FakeArm {
                    name: "Q-learning, no veto, K = 0".into(),
                    n_reached: without,
                    metrics: vec![("steps", vec![1.0; seeds], 0)],
                },
            ],
        );
        judge_fixed(&[negative])
    };
    let start = "A learner only ever steered to good actions never learns what is bad (Q-learning";
    let rows = rows_for(0, 30);
    let v = verdict(&rows, start);
    assert_eq!(v.verdict, Outcome::Holds, "{}", v.text);
    assert!(
        v.text.contains("seeds that reached optimal policy: 0/30 = 0.00 [0.00, 0.12] (claim: rate <= 0.2"),
        "{}",
        v.text
    );
    // Half the seeds optimal without the veto: wholly above 0.2, so it does not hold.
    assert_eq!(verdict(&rows_for(15, 30), start).verdict, Outcome::DoesNotHold);
    // At 10 seeds 0/10 and 10/10 cannot exclude a 20% failure rate: undecided at 10 seeds.
    let rows = rows_for(0, 10);
    assert_eq!(verdict(&rows, start).verdict, Outcome::Undecided);
    assert!(section(&rows, FIXED, "").contains("undecided at 10 seeds"));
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
        judge_fixed(&[run("gmm-components", arms)])
    };
    let rows = components([0.9, 4.0, 0.0], [0.6, 2.5, 1.0], Some([0.7, 3.0, 0.5]));
    let coverage = verdict(&rows, "With K = 2 the regressed band accounts");
    assert_eq!(coverage.verdict, Outcome::Holds);
    assert!(
        coverage.text.starts_with("median band_coverage: K=2 0.900 > K=3 0.600; difference 0.300 [0.300, 0.300]"),
        "{}",
        coverage.text
    );
    assert!(
        coverage.text.ends_with("beside: BIC 0.700, CV not measured (gmm-components has no arm \"CV\")"),
        "{}",
        coverage.text
    );
    assert_eq!(verdict(&rows, "With K = 3 the band is narrower").verdict, Outcome::Holds);
    assert_eq!(
        verdict(&rows, "Reproductions for new object positions").verdict,
        Outcome::DoesNotHold,
        "K = 2 fails where K = 3 succeeds"
    );
    let equal = components([0.8, 3.0, 1.0], [0.8, 3.0, 1.0], None);
    assert_eq!(
        verdict(&equal, "With K = 2 the regressed band accounts").verdict,
        Outcome::DoesNotHold,
        "ties do not hold: the claim is strict"
    );
    assert!(verdict(&equal, "With K = 2 the regressed band accounts")
        .text
        .contains("beside: BIC not measured (gmm-components has no arm \"BIC\")"));
    assert_eq!(
        verdict(&equal, "Reproductions for new object positions").verdict,
        Outcome::Holds,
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
    let rows = judge_fixed(&[
        quick("gmm-components"),
        quick("demo-outlier"),
        quick("obstacle-avoidance"),
        quick("nao-obstacle"),
    ]);
    for start in [
        "The obstacle paths clear every untrained height between",
        "The obstacle paths clear every untrained height below or above",
        "The Nao's forearm and hand pass the obstacle without touching it (box 100 mm",
        "With K = 2 the regressed band accounts",
        "With K = 3 the band is narrower",
        "Reproductions for new object positions",
        "A demonstration far from the others spoils",
        "More demonstrations near the gap restore it",
    ] {
        let v = verdict(&rows, start);
        assert!(!v.text.contains("not measured"), "{start}: {}", v.text);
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
        judge(&test, &Runs(&runs_owned), FIXED, "ratio")
    };
    let v = ratio((6.0, 0), (10.0, 0)).unwrap();
    assert_eq!(v.verdict, Outcome::Holds);
    assert!(v.text.contains("ratio 0.60 [0.600, 0.600] over 10 seeds, paired (claim: <= 0.7)"), "{}", v.text);
    let v = ratio((8.0, 0), (10.0, 0)).unwrap();
    assert!(v.verdict == Outcome::DoesNotHold && v.text.contains("ratio 0.80"), "{}", v.text);
    // A capped numerator is a lower bound: the true ratio may be larger, and its top is open.
    let v = ratio((6.0, 10), (10.0, 0)).unwrap();
    assert!(v.verdict == Outcome::Undecided && v.text.contains("ratio >= 0.60 [0.600, >= 0.600]"), "{}", v.text);
    // A capped denominator only makes the true ratio smaller.
    let v = ratio((6.0, 0), (10.0, 10)).unwrap();
    assert!(v.verdict == Outcome::Holds && v.text.contains("ratio <= 0.60"), "{}", v.text);
    assert!(ratio((6.0, 0), (0.0, 0)).unwrap_err().contains("no ratio"));
}

#[test]
fn every_verdict_agrees_with_its_interval() {
    // Every (interval, comparison, reference) of a grid: holds only with the whole interval on
    // the claimed side, does not hold only with it wholly on the other, undecided otherwise.
    let points = [f64::NEG_INFINITY, -2.0, -1.0, 0.0, 1.0, 2.0, f64::INFINITY];
    for (i, &lo) in points.iter().enumerate() {
        for &hi in &points[i..] {
            let ci = Interval::new(lo, hi);
            for cmp in [Cmp::Less, Cmp::AtMost, Cmp::Greater, Cmp::AtLeast] {
                for r in [-1.0, 0.0, 1.0] {
                    let v = cmp.verdict(ci, r);
                    let side = |x: f64| match cmp {
                        Cmp::Less => x < r,
                        Cmp::AtMost => x <= r,
                        Cmp::Greater => x > r,
                        Cmp::AtLeast => x >= r,
                    };
                    let (all_in, all_out) = (side(lo) && side(hi), !side(lo) && !side(hi));
                    assert_eq!(v == Outcome::Holds, all_in, "{ci:?} {cmp:?} {r}");
                    assert_eq!(v == Outcome::DoesNotHold, all_out, "{ci:?} {cmp:?} {r}");
                }
            }
        }
    }
}

#[test]
fn the_rows_of_a_run_agree_with_their_intervals_and_undecided_rows_never_count_as_holding() {
    // Spread-out seeds (so intervals are wide), some claims near their reference.
    let spread = |centre: f64| -> Vec<f64> { (0..10).map(|i| centre * (0.6 + 0.09 * i as f64)).collect() };
    let apprenticeship = run(
        "taxi-apprenticeship",
        vec![
            FakeArm { name: "DOORmax".into(), n_reached: 10, metrics: vec![("steps_to_optimal", spread(520.0), 0)] },
            FakeArm {
                name: "MBP-Agent, DOORmax hypotheses (thesis)".into(),
                n_reached: 10,
                metrics: vec![("steps_to_optimal", spread(500.0), 0), ("traces_to_optimal", spread(4.0), 0)],
            },
            FakeArm {
                name: "MBP-Agent, most-general conditions (extension)".into(),
                n_reached: 10,
                metrics: vec![("steps_to_optimal", spread(230.0), 0), ("traces_to_optimal", spread(9.0), 0)],
            },
        ],
    );
    let rows = judge_fixed(&[apprenticeship]);
    let mut seen = [0; 4];
    for r in &rows {
        let Ok(j) = &r.outcome else { continue };
        for p in &j.parts {
            assert_eq!(p.verdict, p.cmp.verdict(p.ci, p.threshold), "{}: {}", r.statement, p.text);
        }
        assert_eq!(j.verdict, Outcome::all(j.parts.iter().map(|p| p.verdict)), "{}", r.statement);
        seen[match j.verdict {
            Outcome::Holds => 0,
            Outcome::DoesNotHold => 1,
            Outcome::Undecided => 2,
            Outcome::NotMeasured => 3,
        }] += 1;
    }
    assert!(seen[0] > 0 && seen[1] > 0 && seen[2] > 0, "the fixture decides some rows each way: {seen:?}");
    let [h, d, u, m] = counts(&rows);
    assert_eq!((h, d, u), (seen[0], seen[1], seen[2]));
    assert_eq!(h + d + u + m, rows.len());
    let json = claims_json(&rows, FIXED);
    assert_eq!(json["counts"]["holds"], h);
    assert_eq!(json["counts"]["undecided"], u);
    let objects = json["claims"].as_array().unwrap();
    assert_eq!(objects.len(), rows.len());
    for (o, r) in objects.iter().zip(&rows) {
        for key in [
            "id",
            "chapter",
            "source",
            "statement",
            "measures",
            "statistic",
            "reference",
            "cmp",
            "estimate",
            "ci95",
            "n_seeds",
            "verdict",
            "reason",
        ] {
            assert!(o.get(key).is_some(), "{key} missing in {o}");
        }
        assert_eq!(o["verdict"], serde_json::to_value(r.verdict()).unwrap());
        if o["verdict"] == "holds" && o.get("parts").is_none() {
            // A single comparison that holds has its interval on the claimed side.
            let ci = &o["ci95"];
            assert!(ci.is_array(), "{o}");
        }
    }
    let ids: std::collections::BTreeSet<&str> = objects.iter().map(|o| o["id"].as_str().unwrap()).collect();
    assert_eq!(ids.len(), rows.len(), "ids are unique");
}

#[test]
fn claim_ids_are_unique_and_stable() {
    let ids: Vec<String> = claims().iter().map(|c| claim_id(c.chapter, &c.statement)).collect();
    let unique: std::collections::BTreeSet<&String> = ids.iter().collect();
    assert_eq!(unique.len(), ids.len(), "two claims share an id");
    assert_eq!(
        claim_id(Chapter::Apprenticeship, "The MBP-Agent is optimal"),
        format!("ch3-the-mbp-agent-is-optimal-{:06x}", confidence::seed_of("The MBP-Agent is optimal") & 0xff_ffff)
    );
}

#[test]
fn growth_claims_are_fitted_slopes_and_pooled_fractions_count_every_seed() {
    let lock = |factor: f64, traces_over: usize| {
        let source = crate::registry::find("lock-scaling").unwrap().source;
        let config = ExperimentConfig::parse(source, "lock-scaling", false, &[]).unwrap();
        let mut arms = Vec::new();
        for a in &config.arms {
            let group = a.group.clone().unwrap_or_default();
            let x = a.x.unwrap_or(0.0);
            if group.starts_with("KWIK conjunctions") {
                arms.push(FakeArm {
                    name: a.name.clone(),
                    n_reached: 10,
                    metrics: vec![(
                        "dont_knows",
                        (0..10).map(|i| 3.0 * factor.powf(x) * (1.0 + 0.01 * i as f64)).collect(),
                        0,
                    )],
                });
            } else if group.starts_with("MBP-Agent") {
                let n = a.domain.as_ref().and_then(|d| d.params.get("n")).and_then(|v| v.as_integer()).unwrap() as f64;
                let mut traces = vec![1.0; 10];
                for t in traces.iter_mut().take(traces_over) {
                    *t = n + 1.0;
                }
                arms.push(FakeArm {
                    name: a.name.clone(),
                    n_reached: 10,
                    metrics: vec![("traces_to_optimal", traces, 0)],
                });
            }
        }
        judge_fixed(&[run("lock-scaling", arms)])
    };
    let kwik = "The KWIK conjunction learner alone says";
    let rows = lock(1.5, 0);
    let v = verdict(&rows, kwik);
    assert_eq!(v.verdict, Outcome::Holds, "1.5 per tumbler > 2^(1/4): {}", v.text);
    assert!(v.text.contains("fitted growth factor per extra tumbler 1.50"), "{}", v.text);
    assert_eq!(verdict(&lock(1.05, 0), kwik).verdict, Outcome::DoesNotHold);
    let within_n = "The MBP-Agent is optimal in a lock after at most n traces";
    let all = verdict(&rows, within_n);
    assert_eq!(all.verdict, Outcome::Holds, "{}", all.text);
    // Half the seeds of every size over the bound: the exact interval of the pooled rate is
    // wholly below 80%.
    let half = lock(1.5, 5);
    let some = verdict(&half, within_n);
    assert_eq!(some.verdict, Outcome::DoesNotHold, "half the seeds over the bound: {}", some.text);
}

#[test]
fn cached_rows_equal_fresh_ones_and_change_when_their_experiment_grows() {
    let with = |n: usize| {
        let values: Vec<f64> = (0..n).map(|i| 400.0 + 13.0 * i as f64).collect();
        run(
            "taxi-apprenticeship",
            vec![FakeArm { name: "DOORmax".into(), n_reached: n, metrics: vec![("steps_to_optimal", values, 0)] }],
        )
    };
    let mut cache = Cache::default();
    let first = judge_all_cached(&[with(10)], FIXED, &mut cache);
    assert_eq!(first, judge_fixed(&[with(10)]));
    assert_eq!(judge_all_cached(&[with(10)], FIXED, &mut cache), first, "a cached row is the fresh row");
    let grown = judge_all_cached(&[with(30)], FIXED, &mut cache);
    assert_eq!(grown, judge_fixed(&[with(30)]), "more seeds: judged again");
    assert_ne!(grown, first);
}
