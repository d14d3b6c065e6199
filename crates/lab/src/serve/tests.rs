//! Tests of the studio server on loopback: messages checked and refused without harm, tokens,
//! commit before apply, replay equal to the live state, resume after the server is dropped
//! mid-session, and a bounded load test (50 concurrent sessions, nothing lost or mixed).

use super::*;
use crate::store::Store;
use std::io::{Read as _, Write as _};
use std::net::TcpStream;
use std::time::Duration;

/// One HTTP/1.1 request with `Connection: close`; returns the status and the body as JSON.
fn http(addr: SocketAddr, method: &str, path: &str, bearer: Option<&str>, body: &str) -> (u16, Value) {
    let mut stream = TcpStream::connect(addr).unwrap();
    stream.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    let auth = bearer.map(|t| format!("Authorization: Bearer {t}\r\n")).unwrap_or_default();
    let request = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nContent-Type: application/json\r\n{auth}Content-Length: {}\r\n\r\n{body}",
        body.len()
    );
    stream.write_all(request.as_bytes()).unwrap();
    let mut response = Vec::new();
    stream.read_to_end(&mut response).unwrap();
    let text = String::from_utf8_lossy(&response).to_string();
    let status: u16 = text.split_whitespace().nth(1).and_then(|s| s.parse().ok()).unwrap_or(0);
    let body = text.split_once("\r\n\r\n").map_or("", |(_, b)| b);
    (status, serde_json::from_str(body).unwrap_or(Value::String(body.to_string())))
}

fn study(text: &str) -> StudyFile {
    StudyFile::parse(text).unwrap()
}

const HIGHWAY: &str = r#"
name = "load"
[[conditions]]
name = "hw"
study = "instruction"
learner = "q-learning"
instructor = "mixed"
max_steps = 400
check_every = 50
"#;

fn options(db: &std::path::Path, study: StudyFile) -> ServeOptions {
    ServeOptions {
        addr: "127.0.0.1:0".parse().unwrap(),
        db: db.to_path_buf(),
        study,
        researcher_token: None,
        token_file: None,
    }
}

fn new_participant(server: &Running, condition: Option<&str>) -> (i64, String) {
    let body = condition.map_or(String::new(), |c| json!({ "condition": c }).to_string());
    let (status, v) = http(server.addr, "POST", "/api/r/participants", Some(&server.researcher_token), &body);
    assert_eq!(status, 200, "{v}");
    (v["session"].as_i64().unwrap(), v["token"].as_str().unwrap().to_string())
}

fn event(server: &Running, token: &str, body: &str) -> (u16, Value) {
    http(server.addr, "POST", &format!("/api/s/{token}/event"), None, body)
}

fn live_fingerprint(server: &Running, id: i64) -> String {
    let live = lock(&server.app.live).get(&id).cloned().unwrap();
    let f = lock(&live).session.fingerprint();
    f
}

#[test]
fn tokens_guard_sessions_and_the_researcher_pages() {
    let dir = tempfile::tempdir().unwrap();
    let server = start(&options(&dir.path().join("s.db"), study(HIGHWAY))).unwrap();
    assert!(server.addr.ip().is_loopback());
    assert_eq!(server.researcher_token.len(), 32);
    let (status, _) = http(server.addr, "GET", "/api/r/sessions", None, "");
    assert_eq!(status, 401);
    let (status, _) = http(server.addr, "GET", "/api/r/sessions", Some("0123456789abcdef0123456789abcdef"), "");
    assert_eq!(status, 401);
    let (_, token) = new_participant(&server, None);
    assert_eq!(token.len(), 32);
    let (status, v) = http(server.addr, "GET", &format!("/api/s/{token}/view"), None, "");
    assert_eq!(status, 200);
    assert_eq!(v["study"], "instruction");
    let wrong = "f".repeat(32);
    assert_eq!(http(server.addr, "GET", &format!("/api/s/{wrong}/view"), None, "").0, 404);
    assert_eq!(http(server.addr, "GET", "/api/s/../view", None, "").0, 404);
    let (status, page) = http(server.addr, "GET", &format!("/s/{token}"), None, "");
    assert_eq!(status, 200);
    assert!(page.as_str().unwrap().contains("instruction.js"));
    let (status, v) = http(server.addr, "GET", "/api/r/sessions", Some(&server.researcher_token), "");
    assert_eq!(status, 200);
    assert_eq!(v["sessions"].as_array().unwrap().len(), 1);
}

#[test]
fn bad_messages_get_an_error_and_the_session_carries_on() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let server = start(&options(&db, study(HIGHWAY))).unwrap();
    let (id, token) = new_participant(&server, None);
    let huge = format!(r#"{{"type":"advance","steps":1,"pad":"{}"}}"#, "x".repeat(5000));
    for bad in ["nonsense", r#"{"type":"fly"}"#, r#"{"type":"advance","steps":"many"}"#, &huge] {
        let (status, v) = event(&server, &token, bad);
        assert!(status == 400 || status == 413, "{bad}: {status} {v}");
    }
    // Well-formed but out of range or out of place: stored, refused, reported.
    let (status, v) = event(&server, &token, r#"{"type":"advance","steps":500}"#);
    assert_eq!(status, 200);
    assert_eq!(v["ok"], false);
    assert!(v["error"].as_str().unwrap().contains("out of range"));
    let (_, v) = event(&server, &token, r#"{"type":"sample","x":1,"y":1}"#);
    assert_eq!(v["ok"], false);
    let (_, v) = event(&server, &token, r#"{"type":"advance","steps":3}"#);
    assert_eq!(v["ok"], true, "{v}");
    assert_eq!(v["metrics"]["steps"], 3);
    let store = Store::open(&db).unwrap();
    assert_eq!(store.events(id).unwrap().len(), 3, "only parsed messages are stored");
}

#[test]
fn every_event_is_committed_before_its_effect_is_seen_and_replays_to_the_live_state() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let server = start(&options(&db, StudyFile::built_in())).unwrap();
    let (id, token) = new_participant(&server, Some("taxi-mbp"));
    let reader = Store::open(&db).unwrap();
    let script = [
        r#"{"type":"start_trace"}"#,
        r#"{"type":"move","action":1}"#,
        r#"{"type":"move","action":3}"#,
        r#"{"type":"finish_trace"}"#,
        r#"{"type":"decline"}"#,
        r#"{"type":"move","action":9}"#,
    ];
    for (seq, text) in script.iter().enumerate() {
        let (status, v) = event(&server, &token, text);
        assert_eq!(status, 200, "{v}");
        assert_eq!(v["seq"], seq);
        // Another connection already sees the event whose effect this answer shows.
        let stored = reader.events(id).unwrap();
        assert_eq!(stored.len(), seq + 1);
        assert_eq!(
            serde_json::from_str::<Value>(&stored[seq].event).unwrap(),
            serde_json::from_str::<Value>(text).unwrap()
        );
    }
    let replayed = crate::commands::sessions::rebuild(&reader, id).unwrap();
    assert_eq!(replayed.fingerprint(), live_fingerprint(&server, id));
    assert_eq!(replayed.metrics()["traces"], 1);
}

#[test]
fn a_session_cut_off_by_a_crash_resumes_from_its_log() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let first = start(&options(&db, study(HIGHWAY))).unwrap();
    let (id, token) = new_participant(&first, None);
    let before = [
        r#"{"type":"advance","steps":10}"#,
        r#"{"type":"action","action":0}"#,
        r#"{"type":"advance","steps":5}"#,
        r#"{"type":"reward","value":-2}"#,
    ];
    for text in before {
        assert_eq!(event(&first, &token, text).0, 200);
    }
    let at_crash = live_fingerprint(&first, id);
    drop(first);
    let second = start(&options(&db, study(HIGHWAY))).unwrap();
    // The view rebuilds the session from the log: the same state as before the crash.
    let (_, v) = http(second.addr, "GET", &format!("/api/s/{token}/view"), None, "");
    assert_eq!(v["metrics"]["steps"], 15);
    assert_eq!(v["seq"], 4);
    assert_eq!(live_fingerprint(&second, id), at_crash);
    let (_, v) = event(&second, &token, r#"{"type":"advance","steps":5}"#);
    assert_eq!((v["ok"].clone(), v["seq"].clone(), v["metrics"]["steps"].clone()), (json!(true), json!(4), json!(20)));
    // Every event, before and after the crash, is in the log, and replaying it gives the live state.
    let store = Store::open(&db).unwrap();
    assert_eq!(store.events(id).unwrap().len(), 5);
    let all: Vec<WireEvent> =
        before.iter().chain([r#"{"type":"advance","steps":5}"#].iter()).map(|t| parse_message(t).unwrap()).collect();
    let row = store.session(id).unwrap().unwrap();
    let mut direct = LiveSession::build(&serde_json::from_str(&row.config).unwrap(), row.seed).unwrap();
    for e in &all {
        let _ = direct.apply(e);
    }
    assert_eq!(direct.fingerprint(), live_fingerprint(&second, id));
    assert_eq!(crate::commands::sessions::rebuild(&store, id).unwrap().fingerprint(), direct.fingerprint());
}

use session::WireEvent;

#[test]
fn fifty_concurrent_sessions_lose_and_mix_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let server = start(&options(&db, study(HIGHWAY))).unwrap();
    let participants: Vec<(i64, String)> = (0..50).map(|_| new_participant(&server, None)).collect();
    const ROUNDS: usize = 8;
    std::thread::scope(|scope| {
        for (i, (_, token)) in participants.iter().enumerate() {
            let server = &server;
            scope.spawn(move || {
                for round in 0..ROUNDS {
                    // Each session gets its own pattern so mixed-up logs would show.
                    let steps = 1 + (i + round) % 5;
                    let (status, v) = event(server, token, &format!(r#"{{"type":"advance","steps":{steps}}}"#));
                    assert_eq!(status, 200, "{v}");
                    let (status, _) = event(server, token, &format!(r#"{{"type":"cluster","cluster":{}}}"#, i % 10));
                    assert_eq!(status, 200);
                }
            });
        }
    });
    let store = Store::open(&db).unwrap();
    for (i, (id, _)) in participants.iter().enumerate() {
        let events = store.events(*id).unwrap();
        assert_eq!(events.len(), 2 * ROUNDS, "session {id}");
        let mut expected_steps = 0;
        for (round, pair) in events.chunks(2).enumerate() {
            let steps = 1 + (i + round) % 5;
            expected_steps += steps;
            assert_eq!(pair[0].event, format!(r#"{{"type":"advance","steps":{steps}}}"#));
            assert_eq!(pair[1].event, format!(r#"{{"type":"cluster","cluster":{}}}"#, i % 10));
        }
        let replayed = crate::commands::sessions::rebuild(&store, *id).unwrap();
        assert_eq!(replayed.metrics()["steps"], expected_steps);
        assert_eq!(replayed.metrics()["clusters"], ROUNDS);
        assert_eq!(replayed.fingerprint(), live_fingerprint(&server, *id));
    }
}

#[test]
fn consent_is_recorded_before_the_session_takes_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let text = "name = \"c\"\nconsent = \"I agree.\"\n[[conditions]]\nname = \"m\"\nstudy = \"demonstration\"\n";
    let server = start(&options(&db, study(text))).unwrap();
    let (id, token) = new_participant(&server, None);
    let (_, v) = http(server.addr, "GET", &format!("/api/s/{token}/view"), None, "");
    assert_eq!(v["consent_required"], true);
    assert_eq!(event(&server, &token, r#"{"type":"end"}"#).0, 403);
    assert_eq!(http(server.addr, "POST", &format!("/api/s/{token}/consent"), None, "").0, 200);
    assert!(Store::open(&db).unwrap().session(id).unwrap().unwrap().consent);
    let (status, v) = event(&server, &token, r#"{"type":"sample","x":10,"y":10}"#);
    assert_eq!((status, v["ok"].clone()), (200, json!(true)));
}

#[test]
fn the_pages_and_assets_are_served() {
    let dir = tempfile::tempdir().unwrap();
    let server = start(&options(&dir.path().join("s.db"), StudyFile::built_in())).unwrap();
    for path in ["/", "/researcher", "/static/common.js", "/static/studio.css"] {
        assert_eq!(http(server.addr, "GET", path, None, "").0, 200, "{path}");
    }
    assert_eq!(http(server.addr, "GET", "/static/secret.txt", None, "").0, 404);
}

#[test]
fn the_researcher_aggregate_puts_each_condition_s_participants_on_one_chart_per_kind() {
    let two = r#"
name = "two"
[[conditions]]
name = "rewards-only"
study = "instruction"
learner = "q-learning"
instructor = "motivational"
max_steps = 400
check_every = 50
[[conditions]]
name = "mixed"
study = "instruction"
learner = "rmax"
instructor = "mixed"
max_steps = 400
check_every = 50
"#;
    let dir = tempfile::tempdir().unwrap();
    let server = start(&options(&dir.path().join("s.db"), study(two))).unwrap();
    for condition in ["rewards-only", "rewards-only", "mixed"] {
        let (_, token) = new_participant(&server, Some(condition));
        for _ in 0..3 {
            assert_eq!(event(&server, &token, r#"{"type":"advance","steps":50}"#).1["ok"], true);
            assert_eq!(event(&server, &token, r#"{"type":"reward","value":-1}"#).1["ok"], true);
        }
        if condition == "mixed" {
            assert_eq!(event(&server, &token, r#"{"type":"action","action":1}"#).1["ok"], true);
        }
        assert_eq!(event(&server, &token, r#"{"type":"advance","steps":50}"#).1["ok"], true);
    }
    assert_eq!(http(server.addr, "GET", "/api/r/aggregate", None, "").0, 401);
    let (status, v) = http(server.addr, "GET", "/api/r/aggregate", Some(&server.researcher_token), "");
    assert_eq!(status, 200, "{v}");
    let charts = v["charts"].as_array().unwrap();
    let kinds: Vec<&str> = charts.iter().map(|c| c["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds, ["interactions", "rewards", "actions"], "no session gave a cluster");
    let rewards = &charts[1];
    let bands = rewards["conditions"].as_array().unwrap();
    assert_eq!(bands.len(), 2);
    assert_eq!((bands[0]["condition"].as_str(), bands[0]["sessions"].as_u64()), (Some("rewards-only"), Some(2)));
    assert_eq!(rewards["grid"], json!([0.0, 1.0, 2.0, 3.0]));
    // The sessions are still running: each counts up to the 3 rewards it gave, no further.
    assert_eq!(bands[0]["n"], json!([2, 2, 2, 2]));
    let actions = &charts[2];
    assert_eq!(actions["conditions"].as_array().unwrap().len(), 1, "only the mixed condition gave actions");
}

#[test]
fn the_aggregate_downloads_as_csv_for_the_researcher_only() {
    let dir = tempfile::tempdir().unwrap();
    let server = start(&options(&dir.path().join("s.db"), study(HIGHWAY))).unwrap();
    let (_, token) = new_participant(&server, None);
    event(&server, &token, r#"{"type":"advance","steps":50}"#);
    event(&server, &token, r#"{"type":"cluster","cluster":1}"#);
    event(&server, &token, r#"{"type":"advance","steps":50}"#);
    assert_eq!(http(server.addr, "GET", "/api/r/aggregate.csv", None, "").0, 401);
    let (status, body) = http(server.addr, "GET", "/api/r/aggregate.csv", Some(&server.researcher_token), "");
    assert_eq!(status, 200);
    let text = body.as_str().unwrap();
    assert!(text.starts_with("study,kind,condition,x,sessions,median,p25,p75\n"), "{text}");
    assert!(text.contains("instruction,clusters,\"hw\",1,1,"), "{text}");
}

#[test]
fn a_returning_participant_gets_their_next_trial_in_the_same_condition() {
    let two = r#"
name = "trials"
[[conditions]]
name = "one"
study = "instruction"
learner = "rmax"
instructor = "directive"
max_steps = 200
[[conditions]]
name = "two"
study = "instruction"
learner = "q-learning"
instructor = "directive"
max_steps = 200
"#;
    let dir = tempfile::tempdir().unwrap();
    let server = start(&options(&dir.path().join("s.db"), study(two))).unwrap();
    let post = |body: Value| {
        http(server.addr, "POST", "/api/r/participants", Some(&server.researcher_token), &body.to_string())
    };
    let (_, first) = post(json!({"condition": "two"}));
    assert_eq!(first["trial"], 1);
    let pseudonym = first["participant"].as_str().unwrap();
    let (status, again) = post(json!({"participant": pseudonym}));
    assert_eq!(status, 200, "{again}");
    assert_eq!((again["trial"].as_u64(), again["condition"].as_str()), (Some(2), Some("two")));
    assert_ne!(again["token"], first["token"], "each trial has its own session and token");
    let (_, moved) = post(json!({"participant": pseudonym, "condition": "one"}));
    assert_eq!((moved["trial"].as_u64(), moved["condition"].as_str()), (Some(3), Some("one")));
    let (status, v) = post(json!({"participant": "P-nobody"}));
    assert_eq!(status, 404, "{v}");
    let (status, _) = post(json!({"participant": 7}));
    assert_eq!(status, 400);
    // Both trials in "two" reach the goal or not; the chart of interactions by trial exists.
    for token in [&first["token"], &again["token"]] {
        let token = token.as_str().unwrap();
        event(&server, token, r#"{"type":"advance","steps":20}"#);
        event(&server, token, r#"{"type":"action","action":1}"#);
        event(&server, token, r#"{"type":"advance","steps":20}"#);
    }
    let (_, v) = http(server.addr, "GET", "/api/r/aggregate", Some(&server.researcher_token), "");
    let trial = v["charts"].as_array().unwrap().iter().find(|c| c["kind"] == "trial").cloned();
    let trial = trial.expect("a participant came back: a chart by trial");
    assert_eq!(trial["grid"], json!([1.0, 2.0, 3.0]));
    let (_, listed) = http(server.addr, "GET", "/api/r/sessions", Some(&server.researcher_token), "");
    let trials: Vec<u64> =
        listed["sessions"].as_array().unwrap().iter().map(|s| s["trial"].as_u64().unwrap()).collect();
    assert_eq!(trials, [1, 2, 3]);
}

#[test]
fn the_researcher_replays_a_session_event_by_event() {
    let dir = tempfile::tempdir().unwrap();
    let server = start(&options(&dir.path().join("s.db"), study(HIGHWAY))).unwrap();
    let (id, token) = new_participant(&server, None);
    let inputs = [
        r#"{"type":"advance","steps":7}"#,
        r#"{"type":"action","action":9}"#,
        r#"{"type":"reward","value":-2}"#,
        r#"{"type":"advance","steps":5}"#,
    ];
    let mut live_metrics = Vec::new();
    for e in inputs {
        live_metrics.push(event(&server, token.as_str(), e).1["metrics"].clone());
    }
    let view = |at: &str| {
        http(server.addr, "GET", &format!("/api/r/sessions/{id}/view{at}"), Some(&server.researcher_token), "")
    };
    let (status, start) = view("?at=0");
    assert_eq!(status, 200, "{start}");
    assert_eq!((start["metrics"]["steps"].as_u64(), start["replay"]["last"].is_null()), (Some(0), true));
    for (k, live) in live_metrics.iter().enumerate() {
        let (_, v) = view(&format!("?at={}", k + 1));
        assert_eq!(&v["metrics"], live, "after event {}: the replay shows what the participant saw", k + 1);
        assert_eq!(v["replay"]["last"]["seq"], k);
    }
    let (_, refused) = view("?at=2");
    assert_eq!(refused["replay"]["last"]["accepted"], false, "action 9 is out of range");
    assert!(refused["replay"]["last"]["error"].as_str().unwrap().contains("out of range"));
    let (_, end) = view("");
    assert_eq!((end["replay"]["at"].as_u64(), end["replay"]["n_events"].as_u64()), (Some(4), Some(4)));
    assert_eq!(view("?at=5").0, 400);
    assert_eq!(view("?at=many").0, 400);
    assert_eq!(http(server.addr, "GET", &format!("/api/r/sessions/{id}/view"), None, "").0, 401);
    let (status, page) =
        http(server.addr, "GET", &format!("/researcher/replay/{id}/{}", end["study"].as_str().unwrap()), None, "");
    assert_eq!(status, 200);
    assert!(page.as_str().unwrap().contains("instruction.js"), "the participant's own page");
    // Replaying stores nothing.
    assert_eq!(Store::open(&dir.path().join("s.db")).unwrap().events(id).unwrap().len(), 4);
}

const MOUSE: &str = "name = \"m\"\n[[conditions]]\nname = \"mouse\"\nstudy = \"demonstration\"\n";

fn samples(server: &Running, token: &str, conn: u64, n: usize, x: f64) {
    for k in 0..n {
        let text = format!(r#"{{"type":"sample","x":{x},"y":{}}}"#, 10 + k);
        let v = server.app.event(token, &text, conn).unwrap();
        assert_eq!(v["ok"], true, "{v}");
    }
}

fn stored_types(db: &std::path::Path, id: i64) -> Vec<String> {
    let events = Store::open(db).unwrap().events(id).unwrap();
    events
        .iter()
        .map(|e| serde_json::from_str::<Value>(&e.event).unwrap()["type"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn a_demonstration_cut_off_by_a_reload_is_thrown_away_with_an_event_saying_so_never_joined() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let server = start(&options(&db, study(MOUSE))).unwrap();
    let (id, token) = new_participant(&server, None);
    // Half a drag from the first page (connection 1), then the page reloads (connection 2).
    samples(&server, &token, 1, 20, 50.0);
    assert_eq!(server.app.connected(&token, 1).unwrap(), None, "the page that began it does not cut it off");
    let notice = server.app.connected(&token, 2).unwrap().expect("the new page is told");
    assert!(notice.contains("20 samples") && notice.contains("thrown away"), "{notice}");
    assert_eq!(server.app.connected(&token, 2).unwrap(), None, "said once");
    // The full drag of the reloaded page is a demonstration of its own samples only.
    samples(&server, &token, 2, 30, 60.0);
    let v = server.app.event(&token, r#"{"type":"end_demo"}"#, 2).unwrap();
    assert_eq!((v["metrics"]["demos"].clone(), v["metrics"]["samples"].clone()), (json!(1), json!(30)));
    assert_eq!(v["metrics"]["interrupted"], 1);
    // A straggling sample of a stale page cuts off the current drag too, rather than joining it.
    samples(&server, &token, 2, 3, 70.0);
    let v = server.app.event(&token, r#"{"type":"sample","x":1,"y":1}"#, 1).unwrap();
    assert_eq!((v["metrics"]["interrupted"].clone(), v["world"]["current_samples"].clone()), (json!(2), json!(1)));
    assert!(v["notice"].as_str().unwrap().contains("3 samples"));
    let types = stored_types(&db, id);
    assert_eq!(types.iter().filter(|t| *t == "interrupted").count(), 2);
    assert_eq!(types[20], "interrupted");
    // Replaying the log gives the live state.
    let replayed = crate::commands::sessions::rebuild(&Store::open(&db).unwrap(), id).unwrap();
    assert_eq!(replayed.fingerprint(), live_fingerprint(&server, id));
}

#[test]
fn a_demonstration_left_in_progress_by_a_crash_is_thrown_away_when_the_page_comes_back() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let first = start(&options(&db, study(MOUSE))).unwrap();
    let (id, token) = new_participant(&first, None);
    samples(&first, &token, 1, 12, 50.0);
    drop(first);
    let second = start(&options(&db, study(MOUSE))).unwrap();
    let notice = second.app.connected(&token, 1).unwrap().expect("after a restart nobody owns the drag");
    assert!(notice.contains("12 samples"), "{notice}");
    assert_eq!(stored_types(&db, id).last().map(String::as_str), Some("interrupted"));
    // A page cannot send it itself.
    let (status, v) = event(&second, &token, r#"{"type":"interrupted"}"#);
    assert_eq!(status, 400, "{v}");
}

#[test]
fn a_second_server_on_the_same_database_refuses_to_start_and_the_first_carries_on() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let first = start(&options(&db, study(HIGHWAY))).unwrap();
    let (_, token) = new_participant(&first, None);
    let refused = start(&options(&db, study(HIGHWAY))).err().expect("the second server refuses");
    let text = refused.to_string();
    assert!(text.contains("in use by another studio server") && text.contains("s.db.lock"), "{text}");
    assert!(text.contains(&format!("process {},", std::process::id())), "the holder is named: {text}");
    // Another path to the same file (a symlink, a path through `..`) is the same database.
    #[cfg(unix)]
    {
        let link = dir.path().join("link.db");
        std::os::unix::fs::symlink(&db, &link).unwrap();
        let refused = start(&options(&link, study(HIGHWAY))).err().expect("a symlink to the database is refused");
        assert!(refused.to_string().contains("in use by another studio server"), "{refused}");
        // A hard link has its own name, so its own lock file: the OS lock on the file refuses it.
        let hard = dir.path().join("hard.db");
        std::fs::hard_link(&db, &hard).unwrap();
        let refused = start(&options(&hard, study(HIGHWAY))).err().expect("a hard link to the database is refused");
        let text = refused.to_string();
        assert!(text.contains("in use by another studio server") && text.contains("hard link"), "{text}");
        #[cfg(target_os = "linux")]
        assert!(text.contains(&format!("process {},", std::process::id())), "the holder is named: {text}");
    }
    let sub = dir.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    let dotted = sub.join("..").join("s.db");
    assert!(start(&options(&dotted, study(HIGHWAY))).is_err(), "a path through .. is refused");
    let (status, v) = event(&first, &token, r#"{"type":"advance","steps":2}"#);
    assert_eq!((status, v["ok"].clone()), (200, json!(true)), "the first one is unharmed: {v}");
    drop(first);
    assert!(start(&options(&db, study(HIGHWAY))).is_ok(), "the lock goes with the server");
}

#[test]
fn the_researcher_token_survives_a_restart_until_rotated() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let first = start(&options(&db, study(HIGHWAY))).unwrap();
    let token = first.researcher_token.clone();
    drop(first);
    let second = start(&options(&db, study(HIGHWAY))).unwrap();
    assert_eq!(second.researcher_token, "", "not printed again");
    assert_eq!(http(second.addr, "GET", "/api/r/sessions", Some(&token), "").0, 200);
    let stored = Store::open(&db).unwrap().setting(RESEARCHER_TOKEN_KEY).unwrap().unwrap();
    assert_eq!(stored, token_hash(&token), "only its SHA-256 is stored");
    crate::commands::sessions::rotate_token(&db).unwrap();
    assert_eq!(http(second.addr, "GET", "/api/r/sessions", Some(&token), "").0, 401, "rotation applies at once");
}

#[test]
fn a_reissued_link_replaces_the_old_one_and_a_mistyped_link_gets_a_page_saying_so() {
    let dir = tempfile::tempdir().unwrap();
    let server = start(&options(&dir.path().join("s.db"), study(HIGHWAY))).unwrap();
    let (id, old) = new_participant(&server, None);
    let path = format!("/api/r/sessions/{id}/link");
    assert_eq!(http(server.addr, "POST", &path, None, "").0, 401);
    let (status, v) = http(server.addr, "POST", &path, Some(&server.researcher_token), "");
    assert_eq!(status, 200, "{v}");
    let new = v["token"].as_str().unwrap();
    assert_eq!(http(server.addr, "GET", &format!("/api/s/{new}/view"), None, "").0, 200);
    assert_eq!(http(server.addr, "GET", &format!("/api/s/{old}/view"), None, "").0, 404, "the old link is revoked");
    let (status, page) = http(server.addr, "GET", &format!("/s/{old}"), None, "");
    assert_eq!(status, 404);
    assert!(page.as_str().unwrap().contains("This link does not lead to a session"), "{page}");
    let (status, page) = http(server.addr, "GET", "/s/not-a-token", None, "");
    assert_eq!(status, 404);
    assert!(page.as_str().unwrap().contains("viewport"), "{page}");
    let (status, v) = http(server.addr, "GET", "/api/nothing", None, "");
    assert_eq!((status, v["ok"].clone()), (404, json!(false)), "the API answers in JSON");
}

#[test]
fn the_replay_page_says_nothing_without_the_token_of_which_sessions_exist() {
    let dir = tempfile::tempdir().unwrap();
    let server = start(&options(&dir.path().join("s.db"), study(HIGHWAY))).unwrap();
    let (id, _) = new_participant(&server, None);
    let existing = http(server.addr, "GET", &format!("/researcher/replay/{id}"), None, "");
    let missing = http(server.addr, "GET", "/researcher/replay/999", None, "");
    assert_eq!(existing, missing);
    assert_eq!(existing.0, 200);
    let (status, page) = http(server.addr, "GET", "/researcher/replay/999/instruction", None, "");
    assert_eq!(status, 200);
    assert!(page.as_str().unwrap().contains("instruction.js"));
    assert_eq!(http(server.addr, "GET", "/researcher/replay/1/secret", None, "").0, 404);
}

#[test]
fn over_long_bodies_get_413_in_json_and_refused_messages_are_limited_per_session() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let server = start(&options(&db, study(HIGHWAY))).unwrap();
    let (id, token) = new_participant(&server, None);
    let (_, other) = new_participant(&server, None);
    let huge = format!(r#"{{"type":"advance","steps":1,"pad":"{}"}}"#, "x".repeat(MAX_MESSAGE_BYTES));
    let (status, v) = event(&server, &token, &huge);
    assert_eq!(status, 413);
    assert!(v["error"].as_str().unwrap().contains("too long"), "{v}");
    let (status, v) = event(&server, &other, &"x".repeat(MAX_FRAME_BYTES + 1));
    assert_eq!((status, v["ok"].clone()), (413, json!(false)), "a body over a frame: 413 in JSON too");
    // 413 counted one; the rest of the limit in refusals of both kinds.
    for k in 1..MAX_REFUSALS {
        let bad = if k % 2 == 0 { r#"{"type":"fly"}"# } else { r#"{"type":"advance","steps":500}"# };
        let (status, _) = event(&server, &token, bad);
        assert!(status == 400 || status == 200, "{status}");
    }
    let (status, v) = event(&server, &token, r#"{"type":"advance","steps":1}"#);
    assert_eq!(status, 429, "{v}");
    assert!(v["error"].as_str().unwrap().contains("refused in the last 60 s"), "{v}");
    let stored = Store::open(&db).unwrap().events(id).unwrap().len();
    assert_eq!(stored, MAX_REFUSALS / 2, "the well-formed refused ones are stored, nothing after the limit");
    let (status, v) = event(&server, &other, r#"{"type":"advance","steps":1}"#);
    assert_eq!((status, v["ok"].clone()), (200, json!(true)), "per session");
}

#[test]
fn questionnaire_answers_come_after_the_end_are_checked_stored_replayed_and_summarised() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let text = format!(
        "{MOUSE}[[questionnaires]]\nname = \"w\"\nnasa_tlx = true\nitems = [{{ id = \"clear\", likert = \"Clear?\", points = 5 }}]\n"
    );
    let server = start(&options(&db, study(&text))).unwrap();
    let (id, token) = new_participant(&server, None);
    let answer =
        |item: &str, value: &str| format!(r#"{{"type":"answer","questionnaire":"w","item":"{item}","value":{value}}}"#);
    let (status, v) = event(&server, &token, &answer("clear", "4"));
    assert_eq!((status, v["ok"].clone()), (200, json!(false)), "not before the end: {v}");
    assert!(v["error"].as_str().unwrap().contains("once the session has ended"));
    assert!(v.get("questionnaires").is_none());
    let (_, v) = event(&server, &token, r#"{"type":"end"}"#);
    assert_eq!(v["questionnaires"][0]["items"].as_array().unwrap().len(), 7, "shown at the end");
    let (status, v) = event(&server, &token, &answer("clear", "9"));
    assert_eq!(status, 400, "{v}");
    assert!(v["error"].as_str().unwrap().contains("1 to 5"), "{v}");
    assert_eq!(event(&server, &token, &answer("nope", "1")).0, 400);
    let (_, v) = event(&server, &token, &answer("clear", "4"));
    assert_eq!((v["ok"].clone(), v["answered"].clone()), (json!(true), json!(["w/clear"])));
    for item in ["mental", "physical", "temporal", "performance", "effort", "frustration"] {
        assert_eq!(event(&server, &token, &answer(item, "40")).1["ok"], true);
    }
    // One answer per item: the same answer sent again is not stored; another value is refused
    // unless it is a revision, which is stored and logged.
    let (_, v) = event(&server, &token, &answer("mental", "40"));
    assert_eq!((v["ok"].clone(), v["unchanged"].clone()), (json!(true), json!(true)), "{v}");
    let (_, v) = event(&server, &token, &answer("mental", "60"));
    assert_eq!(v["ok"], false);
    assert!(
        v["error"].as_str().unwrap().contains("w/mental is already answered (40); a change is sent as a revision"),
        "{v}"
    );
    let revise = r#"{"type":"answer","questionnaire":"w","item":"mental","value":70,"revise":true}"#;
    let (_, v) = event(&server, &token, revise);
    assert_eq!(
        (
            v["ok"].clone(),
            v["stored_answers"]["w/mental"].clone(),
            v["metrics"]["answers"].clone(),
            v["metrics"]["revisions"].clone()
        ),
        (json!(true), json!(70.0), json!(7), json!(1)),
        "{v}"
    );
    assert_eq!(event(&server, &token, r#"{"type":"sample","x":1,"y":1}"#).0, 409, "nothing else after the end");
    let (_, a) = http(server.addr, "GET", "/api/r/aggregate", Some(&server.researcher_token), "");
    let rows = a["questionnaires"].as_array().unwrap();
    let tlx = rows.iter().find(|r| r["item"] == "raw_tlx" && r["session"].is_null()).unwrap();
    assert_eq!(
        (tlx["answers"].clone(), tlx["median"].clone()),
        (json!(1), json!(45.0)),
        "(70 + 5 x 40) / 6, the revision counted"
    );
    let mine = rows.iter().find(|r| r["session"] == json!(id)).unwrap();
    assert_eq!((mine["answers"].clone(), mine["value"].clone()), (json!(6), json!(45.0)), "the session's own raw TLX");
    let store = Store::open(&db).unwrap();
    assert_eq!(
        store.events(id).unwrap().len(),
        11,
        "a refused answer, the end, seven answers, a refused change, a revision"
    );
    let replayed = crate::commands::sessions::rebuild(&store, id).unwrap();
    assert_eq!(replayed.fingerprint(), live_fingerprint(&server, id));
    assert_eq!((replayed.metrics()["answers"].clone(), replayed.metrics()["revisions"].clone()), (json!(7), json!(1)));
    let csv = crate::commands::sessions::render(&store, id, "csv").unwrap();
    assert_eq!(csv.lines().filter(|l| l.contains(",answer,false,true,")).count(), 8, "{csv}");
}

#[test]
fn a_practice_phase_is_logged_but_not_counted() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let text = HIGHWAY.replace("check_every = 50", "check_every = 50\npractice = true");
    let server = start(&options(&db, study(&text))).unwrap();
    let (id, token) = new_participant(&server, None);
    let (_, v) = event(&server, &token, r#"{"type":"advance","steps":4}"#);
    assert_eq!(v["metrics"]["practice"], true);
    let (_, v) = event(&server, &token, r#"{"type":"action","action":0}"#);
    assert_eq!(v["metrics"]["actions"], 1, "the practice has its own counters");
    let (_, v) = event(&server, &token, r#"{"type":"end"}"#);
    assert!(v["error"].as_str().unwrap().contains("practice"), "{v}");
    let (_, v) = event(&server, &token, r#"{"type":"start_study"}"#);
    assert_eq!((v["ok"].clone(), v["metrics"]["practice"].clone()), (json!(true), json!(false)));
    assert_eq!(
        (v["metrics"]["steps"].clone(), v["metrics"]["actions"].clone()),
        (json!(0), json!(0)),
        "counted from zero"
    );
    assert_eq!(v["metrics"]["practice_events"], 4);
    let (_, v) = event(&server, &token, r#"{"type":"start_study"}"#);
    assert_eq!(v["ok"], false, "once");
    let (_, v) = event(&server, &token, r#"{"type":"advance","steps":3}"#);
    assert_eq!(v["metrics"]["steps"], 3);
    // The counted part is the session a condition without practice gives with the same seed.
    let store = Store::open(&db).unwrap();
    let row = store.session(id).unwrap().unwrap();
    let plain: SessionConfig = serde_json::from_str(&row.config.replace(r#","practice":true"#, "")).unwrap();
    assert!(!plain.practice());
    let mut direct = LiveSession::build(&plain, row.seed).unwrap();
    direct.apply(&parse_message(r#"{"type":"advance","steps":3}"#).unwrap()).unwrap();
    assert_eq!(direct.metrics()["fraction_optimal"], v["metrics"]["fraction_optimal"]);
    let export = crate::commands::sessions::render(&store, id, "jsonl").unwrap();
    let practice: Vec<bool> = export
        .lines()
        .skip(1)
        .map(|l| serde_json::from_str::<Value>(l).unwrap()["practice"].as_bool().unwrap())
        .collect();
    assert_eq!(practice, [true, true, true, true, false, false], "each event marked");
    assert_eq!(crate::commands::sessions::rebuild(&store, id).unwrap().fingerprint(), live_fingerprint(&server, id));
}

#[test]
fn a_websocket_opens_only_from_the_studio_s_own_pages_or_an_allowed_origin() {
    use axum::http::{header, HeaderMap, HeaderValue};
    let headers = |origin: Option<&str>| {
        let mut h = HeaderMap::new();
        h.insert(header::HOST, HeaderValue::from_static("127.0.0.1:8080"));
        if let Some(o) = origin {
            h.insert(header::ORIGIN, HeaderValue::from_str(o).unwrap());
        }
        h
    };
    let allowed = vec!["https://studio.example.org".to_string()];
    assert!(super::origin_allowed(&headers(None), &allowed), "not a browser: no origin to check");
    assert!(super::origin_allowed(&headers(Some("http://127.0.0.1:8080")), &allowed), "the studio's own page");
    assert!(super::origin_allowed(&headers(Some("https://studio.example.org")), &allowed), "a configured origin");
    assert!(!super::origin_allowed(&headers(Some("http://127.0.0.1:9090")), &allowed), "another port is another site");
    assert!(!super::origin_allowed(&headers(Some("https://evil.example")), &allowed));
    assert!(!super::origin_allowed(&headers(Some("null")), &allowed), "a sandboxed or file page");
    assert!(StudyFile::parse("name = \"x\"\nallowed_origins = [\"studio.example.org\"]\n[[conditions]]\nname = \"a\"\nstudy = \"demonstration\"\n")
        .unwrap_err()
        .to_string()
        .contains("is not an origin"));
}

/// A 10 MB body is answered with its 413 in JSON, read by a client that is still sending (as a
/// browser or curl would be), not a connection reset before the answer.
#[test]
fn a_ten_megabyte_body_gets_its_413_before_the_connection_closes() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let server = start(&options(&db, study(HIGHWAY))).unwrap();
    let (_, token) = new_participant(&server, None);
    let body_len = 10 * 1024 * 1024;
    let mut stream = TcpStream::connect(server.addr).unwrap();
    stream.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    let head = format!(
        "POST /api/s/{token}/event HTTP/1.1\r\nHost: {}\r\nContent-Type: application/json\r\nContent-Length: {body_len}\r\n\r\n",
        server.addr
    );
    stream.write_all(head.as_bytes()).unwrap();
    let mut writer = stream.try_clone().unwrap();
    let sender = std::thread::spawn(move || {
        let chunk = vec![b'x'; 64 * 1024];
        for _ in 0..body_len / chunk.len() {
            if writer.write_all(&chunk).is_err() {
                break; // the server has answered and closed: the rest is not wanted
            }
        }
    });
    let mut response = Vec::new();
    let mut buf = [0u8; 4096];
    loop {
        match stream.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => {
                response.extend_from_slice(&buf[..n]);
                if String::from_utf8_lossy(&response).contains("too long") {
                    break;
                }
            }
            Err(e) => panic!("the connection failed before the answer ({} bytes read): {e}", response.len()),
        }
    }
    let _ = stream.shutdown(std::net::Shutdown::Both);
    sender.join().unwrap();
    let text = String::from_utf8_lossy(&response);
    assert!(text.starts_with("HTTP/1.1 413"), "{text}");
    assert!(text.contains("too long"), "{text}");
}

/// A request's status, its headers and its body as text.
fn http_text(addr: SocketAddr, method: &str, path: &str) -> (u16, String, String) {
    let mut stream = TcpStream::connect(addr).unwrap();
    stream.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    let request = format!("{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nContent-Length: 0\r\n\r\n");
    stream.write_all(request.as_bytes()).unwrap();
    let mut response = Vec::new();
    stream.read_to_end(&mut response).unwrap();
    let text = String::from_utf8_lossy(&response).to_string();
    let status: u16 = text.split_whitespace().nth(1).and_then(|s| s.parse().ok()).unwrap_or(0);
    let (head, body) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
    (status, head.to_string(), body.to_string())
}

/// The session page an arrival through the study link is sent to (its token).
fn arrive(server: &Running, query: &str) -> String {
    let (status, head, body) = http_text(server.addr, "GET", &format!("/join/{}?{query}", server.join_key));
    assert_eq!(status, 303, "{head}\n{body}");
    let location = head.lines().find_map(|l| l.strip_prefix("location: ").or(l.strip_prefix("Location: "))).unwrap();
    location.strip_prefix("/s/").unwrap().trim().to_string()
}

const ONLINE: &str = r#"
name = "online"
[[conditions]]
name = "a"
study = "demonstration"
[[conditions]]
name = "b"
study = "demonstration"
[[questionnaires]]
name = "workload"
nasa_tlx = true
[[questionnaires]]
name = "check"
items = [
  { id = "attention", likert = "Choose 2 to show you read this.", points = 5, required = 2 },
  { id = "comments", text = "Anything else?" },
]
[completion]
code = "DONE42"
redirect = "https://app.prolific.com/submissions/complete?cc={code}"
withdrawn_code = "LEFT7"
failed_check_code = "FAIL9"
"#;

fn online(extra: &str) -> StudyFile {
    study(&format!("{ONLINE}{extra}"))
}

/// Ends a demonstration session and answers its questionnaires (attention check as given).
fn finish_part(server: &Running, token: &str, attention: u32, comment: &str) -> Value {
    assert_eq!(event(server, token, r#"{"type":"end"}"#).1["ok"], true);
    for item in ["mental", "physical", "temporal", "performance", "effort", "frustration"] {
        let e = json!({"type": "answer", "questionnaire": "workload", "item": item, "value": 50});
        assert_eq!(event(server, token, &e.to_string()).1["ok"], true);
    }
    let e = json!({"type": "answer", "questionnaire": "check", "item": "comments", "value": comment});
    assert_eq!(event(server, token, &e.to_string()).1["ok"], true);
    let e = json!({"type": "answer", "questionnaire": "check", "item": "attention", "value": attention});
    let (status, v) = event(server, token, &e.to_string());
    assert_eq!(status, 200, "{v}");
    v
}

#[test]
fn the_study_link_makes_a_participant_with_the_platform_s_identifiers_once() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let server = start(&options(&db, online(""))).unwrap();
    assert_eq!(server.join_key.len(), 16);
    let token = arrive(&server, "PROLIFIC_PID=pid-aaa&STUDY_ID=st-1&SESSION_ID=se-1");
    let (status, v) = http(server.addr, "GET", &format!("/api/s/{token}/view"), None, "");
    assert_eq!((status, v["condition"].as_str()), (200, Some("a")), "{v}");
    let other = arrive(&server, "workerId=w-1&assignmentId=as-1&hitId=h-1");
    assert_eq!(http(server.addr, "GET", &format!("/api/s/{other}/view"), None, "").1["condition"], "b", "balanced");
    let rows = Store::open(&db).unwrap().sessions().unwrap();
    assert_eq!(rows.len(), 2, "an arrival is a participant and their first session at once");
    assert_eq!(rows[0].identifiers, json!({"PROLIFIC_PID": "pid-aaa", "STUDY_ID": "st-1", "SESSION_ID": "se-1"}));
    assert_eq!(rows[1].identifiers, json!({"workerId": "w-1", "assignmentId": "as-1", "hitId": "h-1"}));
    // The same Prolific participant again: told so, and given their unfinished session back.
    let (status, _, page) = http_text(server.addr, "GET", &format!("/join/{}?PROLIFIC_PID=pid-aaa", server.join_key));
    assert_eq!(status, 200);
    assert!(page.contains("already started"), "{page}");
    let resumed = page.split("href=\"/s/").nth(1).unwrap()[..32].to_string();
    assert_eq!(http(server.addr, "GET", &format!("/api/s/{token}/view"), None, "").0, 404, "the old link is replaced");
    assert_eq!(http(server.addr, "GET", &format!("/api/s/{resumed}/view"), None, "").1["condition"], "a");
    assert_eq!(Store::open(&db).unwrap().sessions().unwrap().len(), 2, "no second participant");
    // Once finished, the same identifier cannot start again.
    finish_part(&server, &resumed, 2, "");
    let (status, _, page) = http_text(server.addr, "GET", &format!("/join/{}?PROLIFIC_PID=pid-aaa", server.join_key));
    assert_eq!(status, 409);
    assert!(page.contains("already taken part"), "{page}");
    assert_eq!(http_text(server.addr, "GET", "/join/0123456789abcdef").0, 404, "a wrong key");
    let (status, ..) = http_text(server.addr, "GET", &format!("/join/{}?PROLIFIC_PID=a%0Ab", server.join_key));
    assert_eq!(status, 400, "an identifier with a control character is refused");
}

#[test]
fn hashed_identifiers_are_stored_as_sha256_only() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let server =
        start(&options(&db, online("[recruitment]\nhash_identifiers = true\nid_parameter = \"pid\"\n"))).unwrap();
    arrive(&server, "pid=plain-id-5150&PROLIFIC_PID=also-secret-6161");
    let rows = Store::open(&db).unwrap().sessions().unwrap();
    assert_eq!(rows[0].identifiers["pid"], json!(token_hash("plain-id-5150")));
    assert_eq!(rows[0].identifiers["PROLIFIC_PID"], json!(token_hash("also-secret-6161")));
    let (status, _, page) = http_text(server.addr, "GET", &format!("/join/{}?pid=plain-id-5150", server.join_key));
    assert_eq!(status, 200, "the configured parameter names the participant: {page}");
    drop(server);
    let bytes = std::fs::read(&db).unwrap();
    let wal = std::fs::read(dir.path().join("s.db-wal")).unwrap_or_default();
    for raw in ["plain-id-5150", "also-secret-6161"] {
        assert!(!contains(&bytes, raw.as_bytes()) && !contains(&wal, raw.as_bytes()), "{raw} is stored as given");
    }
}

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|w| w == needle)
}

#[test]
fn the_study_link_keeps_to_the_cap_and_to_the_study_s_state() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let server = start(&options(&db, online("[recruitment]\ncap_per_condition = 1\n"))).unwrap();
    arrive(&server, "PROLIFIC_PID=p1");
    arrive(&server, "PROLIFIC_PID=p2");
    let (status, _, page) = http_text(server.addr, "GET", &format!("/join/{}?PROLIFIC_PID=p3", server.join_key));
    assert_eq!(status, 410);
    assert!(page.contains("The study is full"), "{page}");
    let researcher = Some(server.researcher_token.as_str());
    assert_eq!(http(server.addr, "POST", "/api/r/study/paused", None, "").0, 401);
    assert_eq!(http(server.addr, "POST", "/api/r/study/paused", researcher, "").0, 200);
    let (status, _, page) = http_text(server.addr, "GET", &format!("/join/{}?PROLIFIC_PID=p4", server.join_key));
    assert_eq!(status, 503);
    assert!(page.contains("paused"), "{page}");
    let (_, v) = http(server.addr, "GET", "/api/r/sessions", researcher, "");
    assert_eq!(v["state"], "paused");
    assert_eq!(v["join_path"], format!("/join/{}", server.join_key));
    // The command line, on the database of the running server.
    let args = crate::cli::StudyStateArgs { db: db.clone(), name: None };
    crate::commands::sessions::set_study_state(&crate::cli::StudyCommand::Close(args)).unwrap();
    let (status, _, page) = http_text(server.addr, "GET", &format!("/join/{}?PROLIFIC_PID=p4", server.join_key));
    assert_eq!(status, 410);
    assert!(page.contains("The study is over"), "{page}");
    assert_eq!(http(server.addr, "POST", "/api/r/study/ajar", researcher, "").0, 400);
    let (status, _, page) = http_text(server.addr, "GET", &format!("/join/{}?PROLIFIC_PID=p1", server.join_key));
    assert_eq!(status, 200, "someone who started may carry on: {page}");
}

#[test]
fn a_within_subject_participant_does_every_condition_in_a_counterbalanced_order_then_gets_the_code() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let server = start(&options(&db, online("[design]\nwithin = true\ncounterbalance = \"permutations\"\n"))).unwrap();
    let first = arrive(&server, "PROLIFIC_PID=w1");
    let second = arrive(&server, "PROLIFIC_PID=w2");
    let view = |t: &str| http(server.addr, "GET", &format!("/api/s/{t}/view"), None, "").1;
    assert_eq!((view(&first)["condition"].clone(), view(&second)["condition"].clone()), (json!("a"), json!("b")));
    assert_eq!(view(&first)["participation"], json!({"position": 1, "of": 2, "next": false, "completion": null}));
    assert_eq!(http(server.addr, "POST", &format!("/api/s/{first}/next"), None, "").0, 409, "not before the end");
    let v = finish_part(&server, &first, 2, "fine");
    assert_eq!(v["participation"]["next"], true, "{v}");
    assert_eq!(v["participation"]["completion"], Value::Null);
    let (status, v) = http(server.addr, "POST", &format!("/api/s/{first}/next"), None, "");
    assert_eq!(status, 200, "{v}");
    let part2 = v["path"].as_str().unwrap().strip_prefix("/s/").unwrap().to_string();
    assert_eq!(view(&part2)["condition"], "b");
    assert_eq!(view(&part2)["participation"]["position"], 2);
    let v = finish_part(&server, &part2, 2, "");
    assert_eq!(
        v["participation"]["completion"],
        json!({"outcome": "completed", "code": "DONE42", "redirect": "https://app.prolific.com/submissions/complete?cc=DONE42"})
    );
    let rows = Store::open(&db).unwrap().sessions().unwrap();
    let of_w1: Vec<_> = rows.iter().filter(|r| r.identifiers["PROLIFIC_PID"] == "w1").collect();
    assert_eq!(
        of_w1.iter().map(|r| (r.condition.as_str(), r.position)).collect::<Vec<_>>(),
        [("a", Some(1)), ("b", Some(2))]
    );
    assert_eq!(of_w1[0].order, ["a", "b"]);
    assert_eq!(of_w1[1].status, "completed");
    assert_eq!(rows.iter().find(|r| r.identifiers["PROLIFIC_PID"] == "w2").unwrap().order, ["b", "a"]);
    let (_, v) = http(server.addr, "GET", "/api/r/sessions", Some(&server.researcher_token), "");
    assert_eq!(v["sessions"][0]["order"], json!(["a", "b"]));
    assert_eq!(v["sessions"][0]["position"], 1);
}

#[test]
fn a_failed_attention_check_is_recorded_and_may_end_the_participation_with_its_own_code() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let extra = "end_on_failed_check = true\n[design]\nwithin = true\n";
    let text = ONLINE.replace("failed_check_code = \"FAIL9\"\n", &format!("failed_check_code = \"FAIL9\"\n{extra}"));
    let server = start(&options(&db, study(&text))).unwrap();
    let token = arrive(&server, "PROLIFIC_PID=careless");
    let v = finish_part(&server, &token, 4, "");
    assert_eq!(v["ok"], true, "a failed check is an answer like any: {v}");
    assert_eq!(v["participation"]["next"], false, "{v}");
    assert_eq!(v["participation"]["completion"]["code"], "FAIL9");
    let row = &Store::open(&db).unwrap().sessions().unwrap()[0];
    assert_eq!(row.status, "failed-check");
    assert_eq!(http(server.addr, "POST", &format!("/api/s/{token}/next"), None, "").0, 409);
    // Items and their required answers never reach the page.
    let (_, view) = http(server.addr, "GET", &format!("/api/s/{token}/view"), None, "");
    assert!(!view["questionnaires"].to_string().contains("required"), "{}", view["questionnaires"]);
}

/// Deletion: a withdrawal from the page or the researcher's deletion removes every row of the
/// participant, and their identifier's bytes are in neither the database file nor its WAL;
/// another participant's data are untouched and a non-personal record is kept.
#[test]
fn withdrawal_and_deletion_remove_a_participant_s_data_from_the_file_and_the_wal() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let server = start(&options(&db, online(""))).unwrap();
    let leaving = arrive(&server, "PROLIFIC_PID=LEAVER-PID-77123&STUDY_ID=st");
    let staying = arrive(&server, "PROLIFIC_PID=STAYER-PID-99&STUDY_ID=st");
    let deleted_later = arrive(&server, "PROLIFIC_PID=DELETED-PID-4242");
    finish_part(&server, &leaving, 2, "LEAVER-ANSWER-3141");
    finish_part(&server, &staying, 2, "STAYER-ANSWER");
    finish_part(&server, &deleted_later, 2, "DELETED-ANSWER-2718");
    let before = Store::open(&db).unwrap().sessions().unwrap();
    let stayer = before.iter().find(|r| r.identifiers["PROLIFIC_PID"] == "STAYER-PID-99").unwrap().clone();
    let stayer_events = Store::open(&db).unwrap().events(stayer.id).unwrap();
    let (status, v) = http(server.addr, "POST", &format!("/api/s/{leaving}/withdraw"), None, "");
    assert_eq!(status, 200, "{v}");
    assert_eq!(v["completion"]["code"], "LEFT7");
    assert_eq!(v["deleted"]["sessions"], 1);
    assert_eq!(http(server.addr, "GET", &format!("/api/s/{leaving}/view"), None, "").0, 404);
    let researcher = Some(server.researcher_token.as_str());
    let target = before.iter().find(|r| r.identifiers["PROLIFIC_PID"] == "DELETED-PID-4242").unwrap().id;
    assert_eq!(http(server.addr, "POST", &format!("/api/r/sessions/{target}/delete"), None, "").0, 401);
    assert_eq!(http(server.addr, "POST", &format!("/api/r/sessions/{target}/delete"), researcher, "").0, 200);
    // With the server still running, as a researcher would look.
    let bytes = std::fs::read(&db).unwrap();
    let wal = std::fs::read(dir.path().join("s.db-wal")).unwrap_or_default();
    for gone in ["LEAVER-PID-77123", "LEAVER-ANSWER-3141", "DELETED-PID-4242", "DELETED-ANSWER-2718"] {
        assert!(!contains(&bytes, gone.as_bytes()), "{gone} is still in the database file");
        assert!(!contains(&wal, gone.as_bytes()), "{gone} is still in the WAL");
    }
    assert!(contains(&bytes, b"STAYER-PID-99") || contains(&wal, b"STAYER-PID-99"));
    let store = Store::open(&db).unwrap();
    let after = store.sessions().unwrap();
    assert_eq!(after.len(), 1);
    assert_eq!(after[0], stayer, "the other participant's session is as it was");
    assert_eq!(store.events(stayer.id).unwrap(), stayer_events);
    let records = store.deletions().unwrap();
    assert_eq!(records.iter().map(|r| r["reason"].as_str().unwrap()).collect::<Vec<_>>(), ["withdrawn", "researcher"]);
    assert_eq!(records[0]["events"], 9, "the end and 8 answers");
    assert!(!records[0].to_string().contains("LEAVER"));
    // A later arrival under a deleted identifier is a new participant.
    arrive(&server, "PROLIFIC_PID=DELETED-PID-4242");
}

#[test]
fn sessions_delete_removes_the_participant_and_vacuums_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let server = start(&options(&db, online(""))).unwrap();
    let token = arrive(&server, "PROLIFIC_PID=CLI-DELETED-5555");
    finish_part(&server, &token, 2, "CLI-ANSWER-6666");
    arrive(&server, "PROLIFIC_PID=kept");
    drop(server);
    let id = Store::open(&db).unwrap().sessions().unwrap()[0].id;
    crate::commands::sessions::delete(&db, id).unwrap();
    let bytes = std::fs::read(&db).unwrap();
    let wal = std::fs::read(dir.path().join("s.db-wal")).unwrap_or_default();
    for gone in ["CLI-DELETED-5555", "CLI-ANSWER-6666"] {
        assert!(!contains(&bytes, gone.as_bytes()) && !contains(&wal, gone.as_bytes()), "{gone} is left");
    }
    let store = Store::open(&db).unwrap();
    assert_eq!(store.sessions().unwrap().len(), 1);
    assert_eq!(store.deletions().unwrap().len(), 1);
    assert!(crate::commands::sessions::delete(&db, id).is_err(), "gone");
}

#[test]
fn an_online_backup_while_the_server_runs_opens_and_replays() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let server = start(&options(&db, study(HIGHWAY))).unwrap();
    let (id, token) = new_participant(&server, None);
    for steps in [5, 7] {
        assert_eq!(event(&server, &token, &json!({"type": "advance", "steps": steps}).to_string()).1["ok"], true);
    }
    let copy = dir.path().join("copy.db");
    crate::commands::sessions::backup(&db, &copy).unwrap();
    // The server carries on while and after the copy is made.
    assert_eq!(event(&server, &token, r#"{"type":"advance","steps":3}"#).1["ok"], true);
    let backup = Store::open(&copy).unwrap();
    assert_eq!(backup.events(id).unwrap().len(), 2, "the copy is the database when it was made");
    let replayed = crate::commands::sessions::rebuild(&backup, id).unwrap();
    let original = Store::open(&db).unwrap();
    let row = original.session(id).unwrap().unwrap();
    let first_two: Vec<String> = original.events(id).unwrap().into_iter().take(2).map(|e| e.event).collect();
    let expected = session::replay(&row.config, row.seed, &first_two).unwrap();
    assert_eq!(replayed.fingerprint(), expected.fingerprint(), "the copy replays to the state it recorded");
    assert_eq!(replayed.metrics()["steps"], 12);
    assert!(
        !dir.path().join("copy.db-wal").exists()
            || std::fs::metadata(dir.path().join("copy.db-wal")).unwrap().len() == 0
    );
}

#[test]
fn the_tidy_export_has_a_row_per_participant_and_condition_and_a_codebook() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let server = start(&options(&db, online("[design]\nwithin = true\n"))).unwrap();
    for pid in ["t1", "t2"] {
        let token = arrive(&server, &format!("PROLIFIC_PID={pid}&STUDY_ID=st"));
        finish_part(&server, &token, 2, "a, \"quoted\"\nanswer");
        let (_, v) = http(server.addr, "POST", &format!("/api/s/{token}/next"), None, "");
        let part2 = v["path"].as_str().unwrap().strip_prefix("/s/").unwrap().to_string();
        finish_part(&server, &part2, 2, "");
    }
    drop(server);
    let out = dir.path().join("export");
    crate::commands::sessions::export_study(&db, &out).unwrap();
    let read = |name: &str| {
        let mut r = csv::Reader::from_path(out.join(name)).unwrap();
        let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
        let rows: Vec<Vec<String>> = r.records().map(|x| x.unwrap().iter().map(String::from).collect()).collect();
        (header, rows)
    };
    let (header, rows) = read("participants.csv");
    assert_eq!(rows.len(), 4, "two participants, two conditions each");
    let col =
        |name: &str| header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}: {header:?}"));
    for row in &rows {
        assert!(row[col("session")].parse::<i64>().is_ok());
        assert!(["1", "2"].contains(&row[col("position")].as_str()));
        assert_eq!(row[col("STUDY_ID")], "st");
        assert_eq!(row[col("ended")], "true");
        assert_eq!(row[col("workload_raw_tlx")].parse::<f64>().unwrap(), 50.0);
        assert_eq!(row[col("check_attention")].parse::<f64>().unwrap(), 2.0);
    }
    let orders: Vec<(&str, &str)> =
        rows.iter().map(|r| (r[col("PROLIFIC_PID")].as_str(), r[col("order")].as_str())).collect();
    assert_eq!(orders, [("t1", "a>b"), ("t1", "a>b"), ("t2", "b>a"), ("t2", "b>a")], "a balanced Latin square of two");
    assert_eq!(rows[0][col("check_comments")], "a, \"quoted\"\nanswer", "text is quoted whole");
    let (answer_header, answers) = read("answers.csv");
    assert_eq!(answers.len(), 4 * 8, "six scales, the comment and the check per session");
    assert!(answers.iter().all(|a| a[answer_header.iter().position(|h| h == "final").unwrap()] == "true"));
    let (_, codebook) = read("codebook.csv");
    for h in &header {
        assert!(codebook.iter().any(|c| c[0] == "participants.csv" && &c[1] == h), "{h} is not in the codebook");
    }
    for h in &answer_header {
        assert!(codebook.iter().any(|c| c[0] == "answers.csv" && &c[1] == h), "{h} is not in the codebook");
    }
}

/// deploy/studio: a multi-stage image whose last stage runs as a non-root user with the database
/// on a volume; a unit on the loopback address; both writing the token to a file, not a log;
/// proxies that forward the websocket's upgrade.
#[test]
fn the_deployment_files_run_the_studio_unprivileged_behind_a_proxy() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../deploy/studio");
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let docker = read("Dockerfile");
    let stages: Vec<&str> = docker.split("\nFROM ").collect();
    assert!(stages.len() >= 3, "a build stage and a run stage");
    let last = stages.last().unwrap();
    assert!(last.contains("COPY --from=build") && last.contains("USER helplab") && last.contains("VOLUME [\"/data\"]"));
    assert!(!last.contains("cargo"), "the run stage holds the binary only");
    let unit = read("helplab-studio.service");
    assert!(unit.contains("User=helplab") && unit.contains("--addr 127.0.0.1:"), "{unit}");
    // Neither prints the researcher token into a log.
    assert!(unit.contains("--token-file /var/lib/helplab/") && last.contains("\"--token-file\", \"/data/"), "{unit}");
    assert!(read("nginx.conf").contains("proxy_set_header Upgrade $http_upgrade"));
    assert!(read("Caddyfile").contains("reverse_proxy 127.0.0.1:7878"));
    let text = read("README.md");
    for part in ["Dockerfile", "helplab-studio.service", "Caddyfile", "nginx.conf"] {
        assert!(text.contains(part), "the README says what {part} is");
    }
}

/// Every answer carries the security headers: a CSP allowing only the studio's own scripts, no
/// referrer, no MIME sniffing (pages, scripts, the API, an error, the study link's redirect).
#[test]
fn every_answer_carries_the_security_headers() {
    let dir = tempfile::tempdir().unwrap();
    let server = start(&options(&dir.path().join("s.db"), online(""))).unwrap();
    let (_, token) = new_participant(&server, None);
    let join = format!("/join/{}?PROLIFIC_PID=h", server.join_key);
    for path in ["/", "/researcher", "/static/common.js", "/api/r/sessions", "/nowhere", &format!("/s/{token}"), &join]
    {
        let (_, head, _) = http_text(server.addr, "GET", path);
        let head = head.to_ascii_lowercase();
        assert!(head.contains("content-security-policy: default-src 'self'; script-src 'self';"), "{path}: {head}");
        assert!(head.contains("referrer-policy: no-referrer"), "{path}");
        assert!(head.contains("x-content-type-options: nosniff"), "{path}");
    }
}

/// Behind a proxy, the pages come from the public address whatever Host the proxy sends: a
/// websocket from there is let in, one from another site is not; the researcher API names it.
#[test]
fn the_public_address_s_pages_may_open_websockets_and_the_researcher_page_is_told_it() {
    let dir = tempfile::tempdir().unwrap();
    let server =
        start(&options(&dir.path().join("s.db"), online("[server]\npublic_url = \"https://studio.example.org\"\n")))
            .unwrap();
    let headers = |origin: &str| {
        let mut h = HeaderMap::new();
        h.insert(header::ORIGIN, origin.parse().unwrap());
        h.insert(header::HOST, "127.0.0.1:7878".parse().unwrap());
        h
    };
    assert!(origin_allowed(&headers("https://studio.example.org"), &server.app.allowed_origins));
    assert!(!origin_allowed(&headers("https://evil.example.org"), &server.app.allowed_origins));
    let (_, v) = http(server.addr, "GET", "/api/r/sessions", Some(&server.researcher_token), "");
    assert_eq!(v["public_url"], "https://studio.example.org");
}

/// A study without completion codes or parts (a lab study) shows no completion at the end.
#[test]
fn a_lab_study_s_end_shows_no_completion() {
    let dir = tempfile::tempdir().unwrap();
    let text = "name = \"lab\"\n[[conditions]]\nname = \"a\"\nstudy = \"demonstration\"\n";
    let server = start(&options(&dir.path().join("s.db"), study(text))).unwrap();
    let (_, token) = new_participant(&server, None);
    let (_, v) = event(&server, &token, r#"{"type":"end"}"#);
    assert_eq!(v["participation"], json!({"position": null, "of": 0, "next": false, "completion": null}), "{v}");
}

#[test]
fn under_a_base_path_every_page_api_and_link_carries_the_prefix_and_nothing_is_served_outside_it() {
    let dir = tempfile::tempdir().unwrap();
    let server = start(&options(&dir.path().join("s.db"), online("[server]\nbase_path = \"/lab/help\"\n"))).unwrap();
    let (status, v) = http(server.addr, "POST", "/lab/help/api/r/participants", Some(&server.researcher_token), "");
    assert_eq!(status, 200, "{v}");
    let token = v["token"].as_str().unwrap().to_string();
    assert_eq!(v["path"], format!("/lab/help/s/{token}"));
    // The page is there, told its base address, so its relative assets, API calls and websocket
    // resolve under the prefix; the root serves nothing of the studio.
    let (status, _, page) = http_text(server.addr, "GET", &format!("/lab/help/s/{token}"));
    assert_eq!(status, 200);
    assert!(page.contains("<head><base href=\"/lab/help/\">"), "{page}");
    assert!(page.contains("src=\"static/common.js\"") && !page.contains("src=\"/static/"), "{page}");
    for path in ["/lab/help/static/common.js", "/lab/help/researcher", "/lab/help/"] {
        assert_eq!(http(server.addr, "GET", path, None, "").0, 200, "{path}");
    }
    assert_eq!(http(server.addr, "GET", &format!("/lab/help/api/s/{token}/view"), None, "").0, 200);
    for path in
        [format!("/s/{token}"), "/static/common.js".into(), format!("/api/s/{token}/view"), "/researcher".into()]
    {
        assert_eq!(http(server.addr, "GET", &path, None, "").0, 404, "{path}");
    }
    // The study link redirects within the prefix, and the researcher's listing names it.
    let (status, head, _) =
        http_text(server.addr, "GET", &format!("/lab/help/join/{}?PROLIFIC_PID=p1", server.join_key));
    assert_eq!(status, 303);
    assert!(head.to_lowercase().contains("location: /lab/help/s/"), "{head}");
    let (_, listed) = http(server.addr, "GET", "/lab/help/api/r/sessions", Some(&server.researcher_token), "");
    assert_eq!(listed["join_path"], format!("/lab/help/join/{}", server.join_key));
    // A missing page under the prefix is the studio's own message page, with its base too.
    let (status, _, missing) = http_text(server.addr, "GET", "/lab/help/nothing-here");
    assert_eq!(status, 404);
    assert!(missing.contains("<base href=\"/lab/help/\">") && missing.contains("static/studio.css"), "{missing}");
}

#[test]
fn a_base_path_must_be_a_clean_absolute_path() {
    for good in ["", "/help", "/lab/study-1", "/a_b.c"] {
        assert_eq!(study::check_base_path(good).unwrap(), good);
    }
    for bad in ["help", "/help/", "/", "//help", "/../x", "/a/./b", "/a b", "/a?b", "/a\"b"] {
        let err = study::check_base_path(bad).unwrap_err().to_string();
        assert!(err.contains("base path"), "{bad}: {err}");
    }
    let err = StudyFile::parse(&format!("{ONLINE}[server]\nbase_path = \"help/\"\n")).unwrap_err().to_string();
    assert!(err.contains("server: base path \"help/\""), "{err}");
}
