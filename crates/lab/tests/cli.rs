//! The command-line contract of DESIGN section 6, tested by running the real binary in a
//! temporary folder (one integration test target, ripgrep's way).

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

/// Runs helplab with `args` in `dir`.
fn helplab(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_helplab")).args(args).current_dir(dir).output().expect("helplab runs")
}

fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Asserts a bad-input failure: status 2, one line on stderr, nothing written in `dir`.
fn assert_bad_input(dir: &Path, args: &[&str], expected: &str) {
    let output = helplab(dir, args);
    assert_eq!(output.status.code(), Some(2), "{args:?}: {}", stderr(&output));
    let err = stderr(&output);
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: not one line: {err}");
    assert!(err.contains(expected), "{args:?}: {err:?} does not mention {expected:?}");
    assert!(stdout(&output).is_empty());
    let leftovers: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    let leftovers: Vec<_> = leftovers.into_iter().filter(|n| n != "bad.toml").collect();
    assert!(leftovers.is_empty(), "{args:?} wrote {leftovers:?}");
}

#[test]
fn bad_input_exits_2_with_one_line_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert_bad_input(d, &["run", "no-such-experiment"], "helplab list");
    assert_bad_input(d, &["run", "taxi-autonomous", "--set", "domain.gamma=1.5"], "domain.gamma = 1.5");
    assert_bad_input(d, &["run", "taxi-autonomous", "--seeds", "0"], "a positive number of seeds, or `auto`");
    assert_bad_input(d, &["run", "taxi-autonomous", "--set", "seeds=0"], "seeds = 0");
    assert_bad_input(d, &["run", "taxi-autonomous", "--set", "max_seeds=3"], "max_seeds = 3 is below seeds = 20");
    assert_bad_input(d, &["run", "taxi-autonomous", "--set", "arms.Q-learning.agent.epsilon=-0.5"], "epsilon = -0.5");
    std::fs::write(d.join("bad.toml"), "name = \"x\"\nseeds = [").unwrap();
    assert_bad_input(d, &["run", "bad.toml"], "not valid TOML");
    assert_bad_input(d, &["solve", "chess"], "unknown domain");
    assert_bad_input(d, &["solve", "taxi", "--gamma", "2"], "gamma = 2");
}

#[test]
fn run_says_what_it_wrote_and_warns_before_replacing_another_configuration() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let run = |seeds: &str| {
        let output = helplab(d, &["run", "highway-motivational", "--quick", "--seeds", seeds, "--out", "out"]);
        assert!(output.status.success(), "{}", stderr(&output));
        stderr(&output)
    };
    let first = run("1");
    assert!(first.contains("wrote out/results/highway-motivational.json"), "{first}");
    assert!(!first.contains("warning"), "nothing to replace: {first}");
    let other = run("2");
    assert!(other.contains("warning: replacing out/results/highway-motivational.json"), "{other}");
    assert!(other.contains("wrote out/results/highway-motivational.json"), "{other}");
    let same = run("2");
    assert!(!same.contains("warning"), "the same configuration again is no surprise: {same}");
    // Without a terminal (as here) the run ends with no bar left behind, only plain lines.
    assert!(!same.contains('\r'), "{same:?}");
}

#[test]
fn solve_and_export_mdp_help_list_the_domains() {
    let dir = tempfile::tempdir().unwrap();
    for command in ["export-mdp", "solve"] {
        let help = stdout(&helplab(dir.path(), &[command, "--help"]));
        for domain in ["taxi ", "taxi10", "lock", "highway", "robot-taxi"] {
            assert!(help.contains(&format!("  {domain}")), "{command} --help does not list {domain}: {help}");
        }
    }
}

#[test]
fn three_shards_merged_equal_one_run_apart_from_timings() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ok = |args: &[&str]| {
        let output = helplab(d, args);
        assert!(output.status.success(), "{args:?}: {}", stderr(&output));
    };
    let experiment = ["taxi-apprenticeship", "--quick", "--seeds", "4"];
    ok(&[&["run"], &experiment[..], &["--out", "whole", "--quiet"]].concat());
    for i in 1..=3 {
        let shard = format!("{i}/3");
        let out = format!("part{i}");
        ok(&[&["run"], &experiment[..], &["--shard", &shard, "--out", &out, "--quiet"]].concat());
    }
    // Not every shard: refused, naming the missing one.
    let partial = helplab(d, &["merge", "part1", "part3", "--out", "bad"]);
    assert_eq!(partial.status.code(), Some(2));
    assert!(stderr(&partial).contains("missing 2/3"), "{}", stderr(&partial));
    ok(&["merge", "part1", "part2", "part3", "--out", "merged", "--quiet"]);
    let results = |root: &str| {
        let text = std::fs::read_to_string(d.join(root).join("results/taxi-apprenticeship.json")).unwrap();
        let mut json: Value = serde_json::from_str(&text).unwrap();
        json.as_object_mut().unwrap().remove("elapsed_seconds");
        json
    };
    assert_eq!(results("whole"), results("merged"), "the merged summary is the one run's");
    let figures = |root: &str| {
        let mut names: Vec<_> =
            std::fs::read_dir(d.join(root).join("figures")).unwrap().map(|e| e.unwrap().path()).collect();
        names.sort();
        names.iter().map(|p| (p.file_name().unwrap().to_owned(), std::fs::read(p).unwrap())).collect::<Vec<_>>()
    };
    let (whole, merged) = (figures("whole"), figures("merged"));
    assert!(!whole.is_empty());
    assert!(whole == merged, "figures differ between the run and the merged shards");
    assert!(std::fs::read_to_string(d.join("merged/report.md")).unwrap().contains("## taxi-apprenticeship"));
}

#[test]
fn seeds_auto_adds_new_seeds_to_undecided_claims_the_same_way_on_one_machine_or_three() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ok = |args: &[&str]| {
        let output = helplab(d, args);
        assert!(output.status.success(), "{args:?}: {}", stderr(&output));
        output
    };
    let experiment = ["taxi-apprenticeship", "--quick", "--seeds", "auto", "--set", "seeds=3", "--set", "max_seeds=12"];
    ok(&[&["run"], &experiment[..], &["--out", "whole", "--quiet"]].concat());
    ok(&[&["run"], &experiment[..], &["--out", "again", "--quiet"]].concat());
    let results = |root: &str| {
        let text = std::fs::read_to_string(d.join(root).join("results/taxi-apprenticeship.json")).unwrap();
        let mut json: Value = serde_json::from_str(&text).unwrap();
        json.as_object_mut().unwrap().remove("elapsed_seconds");
        json
    };
    let whole = results("whole");
    assert_eq!(whole, results("again"), "the same command gives the same seeds and results");
    // Some claim was undecided at 3 seeds, so its arms grew, with new seeds 3, 4, ... (never reruns).
    let arm_seeds = whole["arm_seeds"].as_object().unwrap();
    assert!(arm_seeds.values().any(|n| n.as_u64().unwrap() > 3), "{arm_seeds:?}");
    for (arm, n) in arm_seeds {
        let seeds: Vec<u64> =
            whole["per_seed"][arm].as_array().unwrap().iter().map(|s| s["seed"].as_u64().unwrap()).collect();
        assert_eq!(seeds, (0..n.as_u64().unwrap()).collect::<Vec<_>>(), "{arm}");
        assert!([3, 6, 12].contains(&seeds.len()), "{arm}: doubling to the cap: {}", seeds.len());
    }
    // Three shards: merge replays the rule, asks for each look, and ends equal to the one run.
    let shard_run = |i: usize, continue_from: Option<&str>| {
        let (shard, out) = (format!("{i}/3"), format!("part{i}"));
        let mut args: Vec<&str> = vec!["run"];
        args.extend(experiment);
        args.extend(["--shard", &shard, "--out", &out, "--quiet"]);
        if let Some(c) = continue_from {
            args.extend(["--continue", c]);
        }
        ok(&args);
    };
    for i in 1..=3 {
        shard_run(i, None);
    }
    let mut asked = 0;
    loop {
        let merged = ok(&["merge", "part1", "part2", "part3", "--out", "merged"]);
        if !d.join("merged/next-look.json").exists() {
            break;
        }
        assert!(stderr(&merged).contains("--continue"), "{}", stderr(&merged));
        asked += 1;
        assert!(asked <= 3, "more looks than the rule plans");
        for i in 1..=3 {
            shard_run(i, Some("merged"));
        }
    }
    assert!(asked >= 1, "the sharded run needed a look as the single one did");
    assert_eq!(results("merged"), whole, "a merged run equals one run");
    let claims: Value = serde_json::from_str(&std::fs::read_to_string(d.join("merged/claims.json")).unwrap()).unwrap();
    let row = claims["claims"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["statement"].as_str().unwrap().starts_with("DOORmax needs at most 529 steps"))
        .unwrap();
    for key in [
        "id",
        "chapter",
        "source",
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
        assert!(row.get(key).is_some(), "{key} missing: {row}");
    }
    assert!(["holds", "does-not-hold", "undecided"].contains(&row["verdict"].as_str().unwrap()), "{row}");
}

#[test]
fn solve_taxi_json_is_one_document_with_optimal_values() {
    let dir = tempfile::tempdir().unwrap();
    let output = helplab(dir.path(), &["solve", "taxi", "--json"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let doc: Value = serde_json::from_str(&stdout(&output)).expect("exactly one JSON document");
    assert_eq!(doc["domain"], "taxi");
    assert_eq!(doc["n_states"], 500);
    assert_eq!(doc["n_actions"], 6);
    assert_eq!(doc["start_states"].as_array().unwrap().len(), 300);
    let values = doc["values"].as_array().unwrap();
    let policy = doc["policy"].as_array().unwrap();
    assert_eq!((values.len(), policy.len()), (500, 500));
    // Taxi at R(0,0) with the passenger in the taxi and destination R: drop off now, +20.
    // ((row * 5 + col) * 5 + passenger) * 4 + destination with row = col = 0, passenger 4, destination 0.
    let state = 4 * 4;
    assert!((values[state].as_f64().unwrap() - 20.0).abs() < 1e-9);
    assert_eq!(policy[state], 5);
    assert!(stderr(&output).is_empty());
}

#[test]
fn export_mdp_follows_the_schema() {
    let dir = tempfile::tempdir().unwrap();
    let output = helplab(dir.path(), &["export-mdp", "taxi", "--out", "taxi.json"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("taxi.json")).unwrap()).unwrap();
    let keys: Vec<&str> = doc.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    let mut expected =
        vec!["domain", "n_states", "n_actions", "actions", "gamma", "start_states", "transitions", "states"];
    expected.sort_unstable();
    let mut keys_sorted = keys.clone();
    keys_sorted.sort_unstable();
    assert_eq!(keys_sorted, expected);
    assert_eq!(doc["actions"][5], "dropoff");
    let transitions = doc["transitions"].as_array().unwrap();
    assert_eq!(transitions.len(), 500 * 6);
    for t in transitions {
        let outcomes = t[2].as_array().unwrap();
        let total: f64 = outcomes.iter().map(|o| o[0].as_f64().unwrap()).sum();
        assert!((total - 1.0).abs() < 1e-12);
        assert!(outcomes.iter().all(|o| o[3].is_boolean() && o[1].as_u64().unwrap() < 500));
    }
    assert_eq!(doc["states"][499]["index"], 499);
    assert!(doc["states"][0]["label"].as_str().unwrap().contains("taxi"));
}

#[test]
fn run_json_summary_follows_the_contract_and_rmax_learns_taxi() {
    let dir = tempfile::tempdir().unwrap();
    let output = helplab(
        dir.path(),
        &[
            "run",
            "taxi-autonomous",
            "--json",
            "--seeds",
            "2",
            "--set",
            "protocol.max_agent_steps=20000",
            "--set",
            "arms=[{name = \"R-Max\", agent = {type = \"rmax\", m = 1, rmax = 20.0}}]",
        ],
    );
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(stderr(&output).is_empty(), "--json must not print progress: {}", stderr(&output));
    let doc: Value = serde_json::from_str(&stdout(&output)).expect("one JSON document");
    assert_eq!(doc["experiment"], "taxi-autonomous");
    assert_eq!(doc["seeds"], 2);
    let rmax = &doc["arms"]["R-Max"];
    for key in ["median", "p25", "p75", "mean", "min", "max", "n"] {
        assert!(rmax["steps_to_optimal"][key].is_number(), "missing {key}");
    }
    assert_eq!(rmax["n_reached"], 2, "R-Max should learn 5x5 Taxi within 20,000 steps");
    assert!(rmax["steps_to_optimal"]["max"].as_f64().unwrap() < 20000.0);
    assert!(dir.path().join("out/results/taxi-autonomous.json").is_file());
    assert!(dir.path().join("out/figures/taxi-autonomous-fraction_optimal.svg").is_file());
}

#[test]
fn list_and_show_cover_the_built_in_experiments() {
    let dir = tempfile::tempdir().unwrap();
    let output = helplab(dir.path(), &["list"]);
    assert!(output.status.success());
    assert!(stdout(&output).lines().any(|l| l.starts_with("taxi-autonomous")));
    let shown = helplab(dir.path(), &["show", "taxi-autonomous"]);
    std::fs::write(dir.path().join("copy.toml"), shown.stdout).unwrap();
    let output = helplab(
        dir.path(),
        &["run", "copy.toml", "--quiet", "--seeds", "1", "--set", "protocol.max_agent_steps=300", "--out", "o"],
    );
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(stdout(&output).is_empty(), "--quiet prints nothing");
    assert!(dir.path().join("o/results/taxi-autonomous.json").is_file());
}

/// Two well-separated 2D clusters, deterministic.
fn two_clusters_csv() -> String {
    let mut csv = String::from("a,b\n");
    for i in 0..200 {
        let jitter = ((i * 37) % 17) as f64 / 17.0 - 0.5;
        let jitter2 = ((i * 53) % 13) as f64 / 13.0 - 0.5;
        let (cx, cy) = if i % 2 == 0 { (0.0, 0.0) } else { (10.0, 10.0) };
        csv.push_str(&format!("{},{}\n", cx + jitter, cy + jitter2));
    }
    csv
}

#[test]
fn gmm_fit_writes_the_model_json_and_auto_picks_two_clusters() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("data.csv"), two_clusters_csv()).unwrap();
    let output = helplab(dir.path(), &["gmm", "fit", "data.csv", "--k", "2", "--json", "--out", "m.json"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let doc: Value = serde_json::from_str(&stdout(&output)).unwrap();
    for key in ["weights", "means", "covariances", "log_likelihood", "bic", "n_iter", "converged"] {
        assert!(doc.get(key).is_some(), "model JSON lacks {key}");
    }
    let mut means: Vec<f64> = doc["means"].as_array().unwrap().iter().map(|m| m[0].as_f64().unwrap()).collect();
    means.sort_by(f64::total_cmp);
    assert!((means[0] - 0.0).abs() < 0.2 && (means[1] - 10.0).abs() < 0.2, "{means:?}");
    assert!(dir.path().join("m.json").is_file());
    let auto = helplab(dir.path(), &["gmm", "fit", "data.csv", "--k", "auto", "--json"]);
    assert!(auto.status.success(), "{}", stderr(&auto));
    let doc: Value = serde_json::from_str(&stdout(&auto)).unwrap();
    assert_eq!(doc["weights"].as_array().unwrap().len(), 2, "BIC should pick 2 components for 2 clusters");
    // Four 2D points carry 8 numbers: K = 2 has 11 parameters, so auto stays at K = 1.
    std::fs::write(dir.path().join("four.csv"), "a,b\n0,0\n0.1,0.2\n10,10\n10.2,9.9\n").unwrap();
    let four = helplab(dir.path(), &["gmm", "fit", "four.csv", "--k", "auto", "--json"]);
    assert!(four.status.success(), "{}", stderr(&four));
    let doc: Value = serde_json::from_str(&stdout(&four)).unwrap();
    assert_eq!(doc["weights"].as_array().unwrap().len(), 1, "auto on 4 points: {doc}");
}

#[test]
fn gmm_fit_takes_a_covariance_type_records_it_and_refuses_an_unknown_one() {
    // --covariance-type diag: diagonal covariances (written as full matrices with zeros off the
    // diagonal), "covariance_type": "diag" in the JSON, BIC with diag's parameter count; the
    // default is full, and gmr answers a diag model.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("data.csv"), two_clusters_csv()).unwrap();
    let full = helplab(dir.path(), &["gmm", "fit", "data.csv", "--k", "2", "--json"]);
    assert!(full.status.success(), "{}", stderr(&full));
    let full: Value = serde_json::from_str(&stdout(&full)).unwrap();
    assert_eq!(full["covariance_type"], "full");
    for (kind, parameters) in [("tied", 1 + 4 + 3), ("diag", 1 + 4 + 4), ("spherical", 1 + 4 + 2)] {
        let args = ["gmm", "fit", "data.csv", "--k", "2", "--covariance-type", kind, "--json", "--out", "m.json"];
        let output = helplab(dir.path(), &args);
        assert!(output.status.success(), "{kind}: {}", stderr(&output));
        let doc: Value = serde_json::from_str(&stdout(&output)).unwrap();
        assert_eq!(doc["covariance_type"], kind);
        let covariances = doc["covariances"].as_array().unwrap();
        assert_eq!(covariances.len(), 2);
        if kind != "tied" {
            assert_eq!(covariances[0][0][1].as_f64(), Some(0.0), "{kind}: {doc}");
        } else {
            assert_eq!(covariances[0], covariances[1]);
        }
        let ll = doc["log_likelihood"].as_f64().unwrap();
        let bic = -2.0 * ll * 200.0 + parameters as f64 * 200f64.ln();
        assert!((doc["bic"].as_f64().unwrap() - bic).abs() < 1e-9 * bic.abs(), "{kind}: {doc}");
        let gmr = helplab(dir.path(), &["gmr", "m.json", "--in", "0", "--at", "0;10", "--json"]);
        assert!(gmr.status.success(), "{kind}: {}", stderr(&gmr));
        let text = helplab(dir.path(), &["gmm", "fit", "data.csv", "--k", "2", "--covariance-type", kind]);
        assert!(stdout(&text).contains(&format!("({kind} covariances)")), "{}", stdout(&text));
    }
    let bad = helplab(dir.path(), &["gmm", "fit", "data.csv", "--k", "2", "--covariance-type", "diagonal"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("use full, tied, diag or spherical"), "{}", stderr(&bad));
}

#[test]
fn gmm_fit_refuses_bad_data_with_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.toml"), "a,b\n1,2\n3,NaN\n").unwrap();
    assert_bad_input(dir.path(), &["gmm", "fit", "bad.toml", "--k", "1"], "bad.toml:3:2");
    assert_bad_input(dir.path(), &["gmm", "fit", "bad.toml", "--k", "0"], "K = 0");
}

/// Four demonstrations of start -> file -> bin as straight strokes, in the CSV format of help-lfd.
fn demonstrations_csv() -> String {
    let mut csv = String::from("demo,t,x,y,file_x,file_y,bin_x,bin_y\n");
    let configs = [
        ([10.0, 10.0], [40.0, 60.0], [80.0, 20.0]),
        ([20.0, 80.0], [50.0, 30.0], [85.0, 70.0]),
        ([80.0, 80.0], [30.0, 40.0], [15.0, 85.0]),
        ([60.0, 10.0], [70.0, 70.0], [20.0, 30.0]),
    ];
    for (d, (start, file, bin)) in configs.iter().enumerate() {
        for i in 0..=100 {
            let s = i as f64 / 100.0;
            let (from, to, u) = if s < 0.5 { (start, file, s / 0.5) } else { (file, bin, (s - 0.5) / 0.5) };
            let smooth = u * u * (3.0 - 2.0 * u);
            let x = from[0] + (to[0] - from[0]) * smooth;
            let y = from[1] + (to[1] - from[1]) * smooth;
            csv.push_str(&format!("{d},{s},{x},{y},{},{},{},{}\n", file[0], file[1], bin[0], bin[1]));
        }
    }
    csv
}

/// The final distance to the Bin at (70, 30) of `lfd reproduce`'s CSV.
fn final_bin_distance(csv: &str) -> f64 {
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let (xi, yi) = (header.iter().position(|h| *h == "x").unwrap(), header.iter().position(|h| *h == "y").unwrap());
    let last: Vec<f64> = csv.lines().last().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    ((last[xi] - 70.0).powi(2) + (last[yi] - 30.0).powi(2)).sqrt()
}

#[test]
fn lfd_learn_then_reproduce_ends_at_the_new_bin() {
    // The straight, dwell-free strokes of `demonstrations_csv`: the thesis's model (the
    // default) ends within 10 units of the Bin (its linear-in-time components miss the
    // endpoint), with `--key-points` within 2, and with `--isotropic-prior` too (which writes
    // itself into the model).
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("demos.csv"), demonstrations_csv()).unwrap();
    let reproduce_args =
        ["lfd", "reproduce", "model.json", "--object", "file=30,70", "--object", "bin=70,30", "--start", "20,20"];
    for (extra, within) in [(None, 10.0), (Some("--key-points"), 2.0), (Some("--isotropic-prior"), 10.0)] {
        let mut args = vec!["lfd", "learn", "demos.csv", "--out", "model.json"];
        args.extend(extra);
        let learn = helplab(dir.path(), &args);
        assert!(learn.status.success(), "{}", stderr(&learn));
        assert!(stderr(&learn).contains("numbers stored"), "{}", stderr(&learn));
        let reproduce = helplab(dir.path(), &reproduce_args);
        assert!(reproduce.status.success(), "{}", stderr(&reproduce));
        let distance = final_bin_distance(&stdout(&reproduce));
        assert!(distance < within, "{extra:?}: the reproduction ends {distance} from the bin");
        let model = std::fs::read_to_string(dir.path().join("model.json")).unwrap();
        assert_eq!(model.contains("\"isotropic_prior\": true"), extra == Some("--isotropic-prior"));
    }
    let unknown =
        helplab(dir.path(), &["lfd", "reproduce", "model.json", "--object", "cup=1,2", "--object", "bin=1,1"]);
    assert_eq!(unknown.status.code(), Some(2), "an object the model never saw is bad input");
}

#[test]
fn gmr_answers_a_gmm_fit_model_and_each_frame_of_a_task_model() {
    // A K = 1 fit of (x, y) on a line y = 2x: GMR of y given x = -1 and 3 is near -2 and 6,
    // with both covariances (for K = 1 they are the same number). A task model's every
    // frame answers; --at takes negative values as typed; a row of the wrong length is bad input.
    let dir = tempfile::tempdir().unwrap();
    let mut csv = String::from("x,y\n");
    for i in 0..50 {
        let x = i as f64 / 10.0 - 1.0;
        csv.push_str(&format!("{x},{}\n", 2.0 * x + 0.01 * ((i * 7 % 5) as f64 - 2.0)));
    }
    std::fs::write(dir.path().join("line.csv"), csv).unwrap();
    let fit = helplab(dir.path(), &["gmm", "fit", "line.csv", "--k", "1", "--out", "line.json"]);
    assert!(fit.status.success(), "{}", stderr(&fit));
    let out = helplab(dir.path(), &["gmr", "line.json", "--in", "0", "--at", "-1;3", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let doc: Value = serde_json::from_str(&stdout(&out)).unwrap();
    let queries = doc["models"][0]["queries"].as_array().unwrap();
    assert_eq!(queries.len(), 2);
    for (q, expected) in queries.iter().zip([-2.0, 6.0]) {
        let mean = q["mean"][0].as_f64().unwrap();
        assert!((mean - expected).abs() < 0.05, "{q}");
        let (mm, h2) =
            (q["covariance_moment_matched"][0].as_f64().unwrap(), q["covariance_sum_h2"][0].as_f64().unwrap());
        assert!(mm > 0.0 && (mm - h2).abs() <= 1e-12 * mm.max(1e-300), "{q}");
    }
    let text = helplab(dir.path(), &["gmr", "line.json", "--in", "0", "--at", "0.5"]);
    assert!(stdout(&text).contains("sum h^2 S"), "{}", stdout(&text));
    std::fs::write(dir.path().join("demos.csv"), demonstrations_csv()).unwrap();
    let learn = helplab(dir.path(), &["lfd", "learn", "demos.csv", "--out", "model.json"]);
    assert!(learn.status.success(), "{}", stderr(&learn));
    let out = helplab(dir.path(), &["gmr", "model.json", "--in", "0", "--at", "0;0.5;1", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let doc: Value = serde_json::from_str(&stdout(&out)).unwrap();
    let models = doc["models"].as_array().unwrap();
    let frames: Vec<&str> = models.iter().map(|m| m["frame"].as_str().unwrap()).collect();
    assert_eq!(frames, ["file", "bin"]);
    // Every demonstration ends on the Bin: the Bin frame's constraint at s = 1 is near 0.
    let end = &models[1]["queries"][2]["mean"];
    assert!(end[0].as_f64().unwrap().hypot(end[1].as_f64().unwrap()) < 10.0, "{end}");
    assert_eq!(models[0]["queries"][1]["covariance_sum_h2"].as_array().unwrap().len(), 4);
    std::fs::remove_file(dir.path().join("line.csv")).unwrap();
    let bad = helplab(dir.path(), &["gmr", "line.json", "--in", "0", "--at", "1,2"]);
    assert_eq!(bad.status.code(), Some(2), "{}", stderr(&bad));
}

#[test]
fn lfd_reproduce_takes_a_negative_start_and_writes_phase_and_target_covariance() {
    // `--start -150,-150` works as typed; every step has its phase in [0, 1] (never
    // decreasing, ending at 1) and a fused target covariance with a positive diagonal.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("demos.csv"), demonstrations_csv()).unwrap();
    assert!(helplab(dir.path(), &["lfd", "learn", "demos.csv", "--out", "model.json"]).status.success());
    let out = helplab(
        dir.path(),
        &[
            "lfd",
            "reproduce",
            "model.json",
            "--object",
            "file=-30,70",
            "--object",
            "bin=70,-30",
            "--start",
            "-150,-150",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = stdout(&out);
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no {name} in {header:?}"));
    let (phase, xx, yy, x) = (col("phase"), col("target_cov_xx"), col("target_cov_yy"), col("x"));
    col("target_cov_xy");
    let rows: Vec<Vec<f64>> = csv.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!((rows[0][x], rows[0][x + 1]), (-150.0, -150.0));
    assert!(rows.windows(2).all(|w| w[1][phase] >= w[0][phase]));
    assert!(rows.iter().all(|r| (0.0..=1.0).contains(&r[phase]) && r[xx] > 0.0 && r[yy] > 0.0));
    assert_eq!(rows.last().unwrap()[phase], 1.0);
}

#[test]
fn lfd_learn_refuses_a_bad_file_with_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let mut csv = demonstrations_csv();
    csv = csv.replacen("0,0.01,", "0,0.01,NaN_", 1);
    std::fs::write(dir.path().join("bad.toml"), csv).unwrap();
    let output = helplab(dir.path(), &["lfd", "learn", "bad.toml", "--out", "model.json"]);
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(stderr(&output).contains("line 3"), "{}", stderr(&output));
    assert!(!dir.path().join("model.json").exists());
}

/// One HTTP/1.1 request to the studio on loopback; returns the status and the JSON body.
fn studio_http(addr: &str, method: &str, path: &str, bearer: Option<&str>, body: &str) -> (u16, Value) {
    use std::io::{Read as _, Write as _};
    let mut stream = std::net::TcpStream::connect(addr).expect("the studio listens");
    stream.set_read_timeout(Some(std::time::Duration::from_secs(30))).unwrap();
    let auth = bearer.map(|t| format!("Authorization: Bearer {t}\r\n")).unwrap_or_default();
    let request = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n{auth}Content-Length: {}\r\n\r\n{body}",
        body.len()
    );
    stream.write_all(request.as_bytes()).unwrap();
    let mut response = String::new();
    stream.read_to_string(&mut response).unwrap();
    let status = response.split_whitespace().nth(1).and_then(|s| s.parse().ok()).unwrap_or(0);
    let body = response.split_once("\r\n\r\n").map_or("", |(_, b)| b);
    (status, serde_json::from_str(body).unwrap_or(Value::Null))
}

/// Starts `helplab serve` on a free loopback port; returns the child, its address and the
/// researcher token it printed (the first start prints it; later ones say it is unchanged).
fn start_studio(dir: &Path) -> (std::process::Child, String, String) {
    use std::io::BufRead as _;
    let mut child = Command::new(env!("CARGO_BIN_EXE_helplab"))
        .args(["serve", "--addr", "127.0.0.1:0", "--db", "studio.db"])
        .current_dir(dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("helplab serve starts");
    let mut lines = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
    let (mut addr, mut token) = (String::new(), String::new());
    for line in lines.by_ref().take(5) {
        let line = line.unwrap();
        if let Some(rest) = line.strip_prefix("helplab studio listening on http://") {
            addr = rest.split('/').next().unwrap().to_string();
        }
        if let Some(t) = line.strip_prefix("researcher token: ") {
            token = t.trim().to_string();
            break;
        }
    }
    assert!(
        !addr.is_empty() && (token.len() == 32 || token.starts_with("unchanged")),
        "serve printed {addr:?} {token:?}"
    );
    (child, addr, token)
}

#[test]
fn a_killed_studio_resumes_every_session_from_its_log_and_sessions_replays_it() {
    let dir = tempfile::tempdir().unwrap();
    let (mut child, addr, researcher) = start_studio(dir.path());
    let (status, created) =
        studio_http(&addr, "POST", "/api/r/participants", Some(&researcher), r#"{"condition":"highway-directive"}"#);
    assert_eq!(status, 200, "{created}");
    let token = created["token"].as_str().unwrap().to_string();
    let id = created["session"].as_i64().unwrap();
    let event = |addr: &str, body: &str| studio_http(addr, "POST", &format!("/api/s/{token}/event"), None, body);
    for body in
        [r#"{"type":"advance","steps":7}"#, r#"{"type":"action","action":2}"#, r#"{"type":"advance","steps":3}"#]
    {
        assert_eq!(event(&addr, body).1["ok"], true);
    }
    let (_, refused) = event(&addr, r#"{"type":"reward","value":1}"#);
    assert_eq!(refused["ok"], false, "a directive session takes no reward");
    let before = studio_http(&addr, "GET", &format!("/api/s/{token}/view"), None, "").1;
    // A crash: SIGKILL, no shutdown.
    child.kill().unwrap();
    child.wait().unwrap();
    // The lock went with the killed server; the researcher token is the one of the first start.
    let (mut child, addr, again) = start_studio(dir.path());
    assert!(again.starts_with("unchanged"), "{again}");
    let after = studio_http(&addr, "GET", &format!("/api/s/{token}/view"), None, "").1;
    assert_eq!(after["metrics"], before["metrics"]);
    assert_eq!(after["world"], before["world"]);
    assert_eq!(after["seq"], 4);
    let (_, more) = event(&addr, r#"{"type":"advance","steps":5}"#);
    assert_eq!((more["seq"].clone(), more["metrics"]["steps"].clone()), (serde_json::json!(4), serde_json::json!(15)));
    let (status, list) = studio_http(&addr, "GET", "/api/r/sessions", Some(&researcher), "");
    assert_eq!(status, 200);
    let live_metrics = list["sessions"][0]["metrics"].clone();
    child.kill().unwrap();
    child.wait().unwrap();

    let replay = helplab(dir.path(), &["sessions", "replay", &id.to_string(), "--db", "studio.db"]);
    assert!(replay.status.success(), "{}", stderr(&replay));
    let replayed: Value = serde_json::from_str(&stdout(&replay)).unwrap();
    assert_eq!(replayed["metrics"], live_metrics);
    assert_eq!(replayed["metrics"]["events"], 5);
    assert_eq!(replayed["metrics"]["refused"], 1);
    let list = helplab(dir.path(), &["sessions", "list", "--db", "studio.db"]);
    assert!(stdout(&list).contains("highway-directive"), "{}", stdout(&list));
    let export =
        helplab(dir.path(), &["sessions", "export", &id.to_string(), "--db", "studio.db", "--out", "exported"]);
    assert!(export.status.success(), "{}", stderr(&export));
    let jsonl = std::fs::read_to_string(dir.path().join(format!("exported/session-{id}.jsonl"))).unwrap();
    assert_eq!(jsonl.lines().count(), 1 + 5);
    assert!(jsonl.lines().nth(4).unwrap().contains("\"accepted\":false"));
    let csv = std::fs::read_to_string(dir.path().join(format!("exported/session-{id}.csv"))).unwrap();
    assert_eq!(csv.lines().count(), 1 + 5);
    assert!(csv.lines().nth(2).unwrap().contains(",action,false,true,"), "{csv}");
}

/// The study link is printed beside the researcher page; an arrival through it is listed with
/// its platform identifier; the database is backed up while the server runs; `study close` and
/// `sessions delete` work on the command line.
/// Starts `helplab serve` on a free loopback port with `studio.db` in `dir` (and `extra`
/// arguments) and reads what it prints up to the researcher token's line, which comes last.
fn start_serve(dir: &Path, extra: &[&str]) -> (std::process::Child, Vec<String>) {
    use std::io::BufRead as _;
    let mut child = Command::new(env!("CARGO_BIN_EXE_helplab"))
        .args(["serve", "--addr", "127.0.0.1:0", "--db", "studio.db"])
        .args(extra)
        .current_dir(dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("helplab serve starts");
    let mut printed = Vec::new();
    for line in std::io::BufReader::new(child.stdout.take().unwrap()).lines().take(8) {
        let line = line.unwrap();
        let last = line.starts_with("researcher token: ");
        printed.push(line);
        if last {
            break;
        }
    }
    (child, printed)
}

#[test]
fn serve_prints_the_study_link_and_the_sessions_commands_manage_an_online_study() {
    let dir = tempfile::tempdir().unwrap();
    let (mut child, printed) = start_serve(dir.path(), &[]);
    let addr = printed[0].strip_prefix("helplab studio listening on http://").unwrap().split('/').next().unwrap();
    let link = printed.iter().find_map(|l| l.strip_prefix("study link: ")).expect("the study link is printed");
    let path = link.split_whitespace().next().unwrap().strip_prefix(&format!("http://{addr}")).unwrap().to_string();
    assert!(path.starts_with("/join/") && path.len() == "/join/".len() + 16, "{link}");
    assert!(printed.last().unwrap().starts_with("researcher token: "), "the token's line comes last: {printed:?}");
    let (status, _) = studio_http(addr, "GET", &format!("{path}?workerId=W-77&assignmentId=A-1&hitId=H-1"), None, "");
    assert_eq!(status, 303);
    let backup = helplab(dir.path(), &["sessions", "backup", "--db", "studio.db", "--out", "copy.db"]);
    assert!(backup.status.success(), "{}", stderr(&backup));
    let close = helplab(dir.path(), &["study", "close", "--db", "studio.db"]);
    assert!(close.status.success(), "{}", stderr(&close));
    assert_eq!(studio_http(addr, "GET", &format!("{path}?workerId=W-78"), None, "").0, 410, "closed, at once");
    child.kill().unwrap();
    child.wait().unwrap();
    for db in ["studio.db", "copy.db"] {
        let list = helplab(dir.path(), &["sessions", "list", "--db", db]);
        assert!(stdout(&list).contains("workerId=W-77"), "{db}: {}", stdout(&list));
    }
    let delete = helplab(dir.path(), &["sessions", "delete", "1", "--db", "studio.db"]);
    assert!(delete.status.success(), "{}", stderr(&delete));
    let list = helplab(dir.path(), &["sessions", "list", "--db", "studio.db", "--json"]);
    let doc: Value = serde_json::from_str(&stdout(&list)).unwrap();
    assert_eq!(doc["sessions"].as_array().unwrap().len(), 0);
    assert_eq!(doc["deletions"][0]["reason"], "researcher");
    let again = helplab(dir.path(), &["sessions", "delete", "1", "--db", "studio.db"]);
    assert_eq!(again.status.code(), Some(2), "bad input: {}", stderr(&again));
    assert!(stderr(&again).contains("no session 1"), "{}", stderr(&again));
}

#[test]
fn sessions_commands_refuse_bad_input_with_status_2() {
    let dir = tempfile::tempdir().unwrap();
    assert_bad_input(dir.path(), &["sessions", "list", "--db", "missing.db"], "no database");
    assert_bad_input(dir.path(), &["sessions", "replay", "3", "--db", "missing.db"], "no database");
    assert_bad_input(dir.path(), &["serve", "--addr", "nowhere"], "invalid");
}

// ---- Chapter 2 (learning by demonstration), issue 22: what `lfd learn --components auto` chose,
// ---- and no silent wrong results from `lfd reproduce`, `lfd learn` and `gmr`.

/// `n` demonstrations of the mouse task as CSV (seeded as the `mouse-task` experiment seeds
/// them), and a new layout drawn after them.
fn mouse_demonstrations(n: usize, seed: u64) -> (String, help_lfd::tasks::mouse::Config) {
    use rand::SeedableRng as _;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed + n as u64 * 1000);
    let (demos, _) = help_lfd::tasks::mouse::demonstrations(n, &help_lfd::tasks::HumanMotion::default(), &mut rng);
    (demos.to_csv_string(), help_lfd::tasks::mouse::random_config(&mut rng))
}

/// A column of `lfd reproduce`'s CSV, by name.
fn csv_column(csv: &str, name: &str) -> Vec<f64> {
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let i = header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no {name} in {header:?}"));
    csv.lines().skip(1).map(|l| l.split(',').nth(i).unwrap().parse().unwrap()).collect()
}

/// Asserts a refusal as bad input: status 2 and `expected` on stderr.
fn assert_refused(output: &Output, expected: &str) {
    assert_eq!(output.status.code(), Some(2), "{}", stderr(output));
    assert!(stderr(output).contains(expected), "{:?} does not mention {expected:?}", stderr(output));
}

#[test]
fn lfd_learn_auto_chooses_k_by_bic_under_its_cap_says_so_and_reproduces_the_mouse_task() {
    // Four mouse-task demonstrations: `--components auto` prints, per frame, the K chosen, the
    // aligned samples BIC counted, N_eff and the cap; BIC on the 400 correlated samples wants
    // more components than N_eff allows, so the cap decided, and a warning says so. The model
    // stores the K printed and reproduces a new layout: within 2 units of the File, then of
    // the Bin. (Leave-one-demonstration-out, `auto` before, chose K = 1 and missed both.)
    let dir = tempfile::tempdir().unwrap();
    let (csv, c) = mouse_demonstrations(4, 0);
    std::fs::write(dir.path().join("demos.csv"), csv).unwrap();
    let learn = helplab(dir.path(), &["lfd", "learn", "demos.csv", "--components", "auto", "--out", "model.json"]);
    assert!(learn.status.success(), "{}", stderr(&learn));
    let err = stderr(&learn);
    let model: Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("model.json")).unwrap()).unwrap();
    for (frame, mixture) in ["file", "bin"].iter().zip(model["frames"].as_array().unwrap()) {
        let k = mixture["weights"].as_array().unwrap().len();
        let line =
            err.lines().find(|l| l.starts_with(&format!("frame {frame}: K = "))).unwrap_or_else(|| panic!("{err}"));
        assert!(
            line.starts_with(&format!("frame {frame}: K = {k} by BIC over K = 1..10 on 400 aligned samples")),
            "{line}"
        );
        assert!(line.contains("N_eff = ") && line.contains(&format!("cap K at {k}")), "{line}");
        assert!(err.contains(&format!("warning: frame {frame}: the cap, not the data, decided K = {k}")), "{err}");
    }
    let at = |name: &str, p: [f64; 2]| format!("{name}={},{}", p[0], p[1]);
    let (file, bin, start) = (at("file", c.file), at("bin", c.bin), format!("{},{}", c.start[0], c.start[1]));
    let out = helplab(
        dir.path(),
        &["lfd", "reproduce", "model.json", "--object", &file, "--object", &bin, "--start", &start],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = stdout(&out);
    let (x, y) = (csv_column(&csv, "x"), csv_column(&csv, "y"));
    let to = |p: [f64; 2], i: usize| (x[i] - p[0]).hypot(y[i] - p[1]);
    let file_distance = (0..x.len()).map(|i| to(c.file, i)).fold(f64::INFINITY, f64::min);
    let bin_distance = to(c.bin, x.len() - 1);
    assert!(file_distance < 2.0 && bin_distance < 2.0, "File missed by {file_distance}, Bin by {bin_distance}");
}

#[test]
fn lfd_learn_model_tp_gmm_states_its_type_and_reproduces_the_mouse_task() {
    // `--model tp-gmm --components 4` writes a model whose JSON says "model": "tp-gmm", with the
    // same weights in both frames (one joint mixture); `lfd reproduce` runs it through the same
    // reproduction: within 2 units of the File, then of the Bin. The default stays the thesis's
    // model ("per-frame"); a bad model name or key points with the TP-GMM are refused as bad
    // input.
    let dir = tempfile::tempdir().unwrap();
    let (csv, c) = mouse_demonstrations(4, 0);
    std::fs::write(dir.path().join("demos.csv"), csv).unwrap();
    let args = ["lfd", "learn", "demos.csv", "--model", "tp-gmm", "--components", "4", "--out", "tp.json"];
    let learn = helplab(dir.path(), &args);
    assert!(learn.status.success(), "{}", stderr(&learn));
    assert!(stderr(&learn).contains("joint TP-GMM of K = 4") && stderr(&learn).contains("75 free parameters"));
    let model: Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("tp.json")).unwrap()).unwrap();
    assert_eq!(model["model"], "tp-gmm");
    let frames = model["frames"].as_array().unwrap();
    assert_eq!(frames[0]["weights"], frames[1]["weights"]);
    let at = |name: &str, p: [f64; 2]| format!("{name}={},{}", p[0], p[1]);
    let (file, bin, start) = (at("file", c.file), at("bin", c.bin), format!("{},{}", c.start[0], c.start[1]));
    let out =
        helplab(dir.path(), &["lfd", "reproduce", "tp.json", "--object", &file, "--object", &bin, "--start", &start]);
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = stdout(&out);
    let (x, y) = (csv_column(&csv, "x"), csv_column(&csv, "y"));
    let to = |p: [f64; 2], i: usize| (x[i] - p[0]).hypot(y[i] - p[1]);
    let file_distance = (0..x.len()).map(|i| to(c.file, i)).fold(f64::INFINITY, f64::min);
    let bin_distance = to(c.bin, x.len() - 1);
    assert!(file_distance < 2.0 && bin_distance < 2.0, "File missed by {file_distance}, Bin by {bin_distance}");
    assert!(helplab(dir.path(), &["lfd", "learn", "demos.csv", "--out", "plain.json"]).status.success());
    let plain: Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("plain.json")).unwrap()).unwrap();
    assert_eq!(plain["model"], "per-frame");
    let refused = helplab(dir.path(), &["lfd", "learn", "demos.csv", "--model", "pbd", "--out", "x.json"]);
    assert_refused(&refused, "is not a task model");
    // `--components auto`: BIC on the joint likelihood, said once for the joint mixture, and the
    // model is the fixed-K model of the K it chose.
    let auto = helplab(
        dir.path(),
        &["lfd", "learn", "demos.csv", "--model", "tp-gmm", "--components", "auto", "--out", "auto.json"],
    );
    assert!(auto.status.success(), "{}", stderr(&auto));
    let err = stderr(&auto);
    let said: Vec<_> = err.lines().filter(|l| l.contains("by BIC over K = 1..10")).collect();
    assert_eq!(said.len(), 1, "{err}");
    assert!(said[0].starts_with("the joint TP-GMM: K = ") && said[0].contains("on 400 aligned samples"), "{err}");
    let chosen: Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("auto.json")).unwrap()).unwrap();
    let k = chosen["frames"][0]["weights"].as_array().unwrap().len();
    assert!(said[0].starts_with(&format!("the joint TP-GMM: K = {k} by BIC")), "{err}");
    let k_text = k.to_string();
    let args = ["lfd", "learn", "demos.csv", "--model", "tp-gmm", "--components", &k_text, "--out", "fixed.json"];
    assert!(helplab(dir.path(), &args).status.success());
    let fixed: Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("fixed.json")).unwrap()).unwrap();
    assert_eq!(chosen, fixed, "K by BIC is the fixed-K model of the K chosen");
    let refused =
        helplab(dir.path(), &["lfd", "learn", "demos.csv", "--model", "tp-gmm", "--key-points", "--out", "x.json"]);
    assert_refused(&refused, "key points");
}

#[test]
fn lfd_learn_refuses_more_components_than_the_unpadded_samples_carry_and_values_out_of_range() {
    // One demonstration aligned to 100 points (120 with the rest padding): 120 components are
    // refused, by the aligned samples' count. A value of 1e200 is refused as out of range, at
    // its line and column, not with advice about reg_covar.
    let dir = tempfile::tempdir().unwrap();
    let (csv, _) = mouse_demonstrations(1, 0);
    std::fs::write(dir.path().join("one.csv"), &csv).unwrap();
    let out = helplab(dir.path(), &["lfd", "learn", "one.csv", "--components", "120", "--out", "model.json"]);
    assert_refused(&out, "300 numbers of the 100 aligned samples");
    assert!(!dir.path().join("model.json").exists());
    let mut lines: Vec<String> = csv.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[5].split(',').map(String::from).collect();
    cells[2] = "1e200".into();
    lines[5] = cells.join(",");
    std::fs::write(dir.path().join("huge.csv"), lines.join("\n")).unwrap();
    let out = helplab(dir.path(), &["lfd", "learn", "huge.csv", "--out", "model.json"]);
    assert_refused(&out, "line 6, column 3: 1e200 is out of range");
    assert!(!stderr(&out).contains("reg_covar"), "{}", stderr(&out));
}

#[test]
fn lfd_reproduce_refuses_far_coordinates_repeated_objects_and_ignored_angles_and_says_if_it_settled() {
    // Objects or a start beyond ±1e9 are refused (at 1e160 the old norm overflowed and the path
    // never moved, exit 0). An object given twice, and an angle for a translation-only model,
    // are refused rather than silently dropped. A reproduction far from the demonstrations'
    // workspace (objects 1e6 away, within range) cannot get there: settled is 0 and stderr
    // warns; an ordinary one settles (settled 1 in every row) without a warning.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("demos.csv"), demonstrations_csv()).unwrap();
    assert!(helplab(dir.path(), &["lfd", "learn", "demos.csv", "--out", "model.json"]).status.success());
    let reproduce = |args: &[&str]| {
        let mut all = vec!["lfd", "reproduce", "model.json"];
        all.extend(args);
        helplab(dir.path(), &all)
    };
    assert_refused(&reproduce(&["--object", "file=1e160,1e160", "--object", "bin=70,30"]), "out of range");
    assert_refused(
        &reproduce(&["--object", "file=30,70", "--object", "bin=70,30", "--start", "2e9,0"]),
        "out of range",
    );
    assert_refused(
        &reproduce(&["--object", "file=30,70", "--object", "bin=70,30", "--object", "file=40,40"]),
        "given twice",
    );
    assert_refused(&reproduce(&["--object", "file=30,70@1.2", "--object", "bin=70,30"]), "translation-only");
    let far = reproduce(&["--object", "file=1e6,1e6", "--object", "bin=1e6,-1e6", "--start", "0,0"]);
    assert!(far.status.success(), "{}", stderr(&far));
    assert!(stderr(&far).contains("warning: the reproduction did not settle"), "{}", stderr(&far));
    assert!(csv_column(&stdout(&far), "settled").iter().all(|&s| s == 0.0));
    let near = reproduce(&["--object", "file=30,70", "--object", "bin=70,30", "--start", "20,20"]);
    assert!(near.status.success() && !stderr(&near).contains("warning"), "{}", stderr(&near));
    assert!(csv_column(&stdout(&near), "settled").iter().all(|&s| s == 1.0));
}

#[test]
fn gmr_says_which_coordinates_each_frame_answers_in() {
    // A translation-only frame answers in x - o (the offset along the world axes), an oriented
    // frame in R^T (x - o) (the object's turned axes), a `gmm fit` model in its data's columns;
    // the JSON says which for each, the text output and `--help` too.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("demos.csv"), demonstrations_csv()).unwrap();
    assert!(helplab(dir.path(), &["lfd", "learn", "demos.csv", "--out", "plain.json"]).status.success());
    let oriented = demonstrations_csv()
        .lines()
        .enumerate()
        .map(|(i, l)| if i == 0 { format!("{l},bin_angle") } else { format!("{l},0.3") })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(dir.path().join("oriented.csv"), oriented).unwrap();
    let learn = helplab(dir.path(), &["lfd", "learn", "oriented.csv", "--out", "oriented.json"]);
    assert!(learn.status.success(), "{}", stderr(&learn));
    std::fs::write(dir.path().join("points.csv"), two_clusters_csv()).unwrap();
    assert!(helplab(dir.path(), &["gmm", "fit", "points.csv", "--k", "2", "--out", "gmm.json"]).status.success());
    for (model, expected) in [("plain.json", "object offset"), ("oriented.json", "object turned"), ("gmm.json", "data")]
    {
        let out = helplab(dir.path(), &["gmr", model, "--in", "0", "--at", "0.5", "--json"]);
        assert!(out.status.success(), "{}", stderr(&out));
        let doc: Value = serde_json::from_str(&stdout(&out)).unwrap();
        for m in doc["models"].as_array().unwrap() {
            assert_eq!(m["coordinates"], expected, "{model}: {m}");
        }
    }
    let text = helplab(dir.path(), &["gmr", "oriented.json", "--in", "0", "--at", "0.5"]);
    assert!(stdout(&text).contains("the object's turned axes"), "{}", stdout(&text));
    let help = helplab(dir.path(), &["gmr", "--help"]);
    assert!(stdout(&help).contains("R^T (x - o)") && stdout(&help).contains("turned axes"), "{}", stdout(&help));
}

#[test]
fn serve_with_a_token_file_writes_the_token_there_owner_only_and_never_prints_it() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("token"), "old, world-readable\n").unwrap();
    let (mut child, printed) = start_serve(dir.path(), &["--token-file", "token", "--base-path", "/help"]);
    child.kill().unwrap();
    child.wait().unwrap();
    let token = std::fs::read_to_string(dir.path().join("token")).unwrap().trim().to_string();
    assert_eq!(token.len(), 32, "{token}");
    let all = printed.join("\n");
    assert!(!all.contains(&token), "the token is not printed: {all}");
    assert!(printed.last().unwrap().contains("written to token"), "{all}");
    assert!(all.contains("/help/join/") && all.contains("/help/researcher#TOKEN"), "links carry the prefix: {all}");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        let mode = std::fs::metadata(dir.path().join("token")).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o600, "{mode:o}");
    }
    let bad = helplab(dir.path(), &["serve", "--db", "other.db", "--base-path", "help/"]);
    assert_eq!(bad.status.code(), Some(2), "{}", stderr(&bad));
    assert!(stderr(&bad).contains("base path \"help/\""), "{}", stderr(&bad));
}
