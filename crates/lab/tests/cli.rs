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
    assert_bad_input(d, &["run", "taxi-autonomous", "--seeds", "0"], "seeds = 0");
    assert_bad_input(d, &["run", "taxi-autonomous", "--set", "arms.Q-learning.agent.epsilon=-0.5"], "epsilon = -0.5");
    std::fs::write(d.join("bad.toml"), "name = \"x\"\nseeds = [").unwrap();
    assert_bad_input(d, &["run", "bad.toml"], "not valid TOML");
    assert_bad_input(d, &["solve", "chess"], "unknown domain");
    assert_bad_input(d, &["solve", "taxi", "--gamma", "2"], "gamma = 2");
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
