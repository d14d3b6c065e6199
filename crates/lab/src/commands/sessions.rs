//! `helplab sessions list|export ID|replay ID|aggregate|rotate-token`: the studio's stored
//! sessions, read from the SQLite store (`rotate-token` replaces the researcher token's hash); `replay` rebuilds a session from its configuration, seed and event log (the
//! same `serve::session::replay` a restarted server uses) and prints its metrics; `aggregate`
//! replays them all and writes performance against interactions by kind, across participants.

use crate::bad_input::bad_input;
use crate::serve::session;
use crate::store::Store;
use serde_json::json;
use std::io::Write as _;
use std::path::Path;

fn open(db: &Path) -> anyhow::Result<Store> {
    if !db.exists() {
        return Err(bad_input(format!("no database at {}: give --db, or run helplab serve first", db.display())));
    }
    Store::open(db)
}

fn row(store: &Store, id: i64) -> anyhow::Result<crate::store::SessionRow> {
    store.session(id)?.ok_or_else(|| bad_input(format!("no session {id}: helplab sessions list shows them")))
}

/// Lists the sessions, one line each (or one JSON document).
pub fn list(db: &Path, as_json: bool) -> anyhow::Result<()> {
    let store = open(db)?;
    let rows = store.sessions()?;
    let mut out = std::io::stdout().lock();
    if as_json {
        writeln!(out, "{}", serde_json::to_string(&json!({"sessions": rows}))?)?;
        return Ok(());
    }
    if rows.is_empty() {
        writeln!(out, "no sessions yet")?;
    }
    for r in rows {
        writeln!(
            out,
            "{:>4}  {:<14} trial {:<3} {:<10} {:<24} {:<15} {:>6} events  {}",
            r.id,
            r.participant,
            r.trial,
            r.study,
            r.condition,
            r.kind,
            r.n_events,
            if r.ended_at_ms.is_some() { "ended" } else { "open" }
        )?;
    }
    Ok(())
}

/// Rebuilds a session from its log.
pub fn rebuild(store: &Store, id: i64) -> anyhow::Result<session::LiveSession> {
    let r = row(store, id)?;
    let events: Vec<String> = store.events(id)?.into_iter().map(|e| e.event).collect();
    session::replay(&r.config, r.seed, &events)
}

/// A session's events as JSON lines (a header line, then one line per event) or CSV, each
/// event marked accepted or refused (found by replaying it).
pub fn render(store: &Store, id: i64, format: &str) -> anyhow::Result<String> {
    let r = row(store, id)?;
    let events = store.events(id)?;
    let config: session::SessionConfig = serde_json::from_str(&r.config)?;
    let mut live = session::LiveSession::build(&config, r.seed)?;
    let mut text = String::new();
    match format {
        "jsonl" => {
            let header = json!({"session": r.id, "participant": r.participant, "trial": r.trial, "study": r.study,
                "condition": r.condition, "kind": r.kind, "seed": r.seed, "config": config, "consent": r.consent,
                "created_at_ms": r.created_at_ms});
            text.push_str(&header.to_string());
            text.push('\n');
        }
        "csv" => text.push_str("session,participant,condition,seq,at_ms,type,practice,accepted,error,event\n"),
        other => return Err(bad_input(format!("unknown format {other:?}: use jsonl or csv"))),
    }
    let quote = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
    for e in &events {
        let wire: session::WireEvent = serde_json::from_str(&e.event)?;
        let practice = live.practicing;
        let result = live.apply(&wire);
        let value: serde_json::Value = serde_json::from_str(&e.event)?;
        if format == "jsonl" {
            let line = json!({"seq": e.seq, "at_ms": e.at_ms, "event": value, "practice": practice, "accepted": result.is_ok(), "error": result.err()});
            text.push_str(&line.to_string());
            text.push('\n');
        } else {
            let kind = value.get("type").and_then(|t| t.as_str()).unwrap_or("");
            text.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{}\n",
                r.id,
                quote(&r.participant),
                quote(&r.condition),
                e.seq,
                e.at_ms,
                kind,
                practice,
                result.is_ok(),
                quote(&result.err().unwrap_or_default()),
                quote(&e.event)
            ));
        }
    }
    Ok(text)
}

/// `sessions export`: with `--out DIR`, writes DIR/session-ID.jsonl and DIR/session-ID.csv;
/// without, prints the `format` (jsonl or csv) on stdout.
pub fn export(db: &Path, id: i64, format: &str, out_dir: Option<&Path>) -> anyhow::Result<()> {
    let store = open(db)?;
    match out_dir {
        Some(dir) => {
            std::fs::create_dir_all(dir).map_err(|e| bad_input(format!("cannot create {}: {e}", dir.display())))?;
            for f in ["jsonl", "csv"] {
                let path = dir.join(format!("session-{id}.{f}"));
                crate::files::write_atomic(&path, render(&store, id, f)?.as_bytes())?;
                println!("wrote {}", path.display());
            }
        }
        None => std::io::stdout().lock().write_all(render(&store, id, format)?.as_bytes())?,
    }
    Ok(())
}

/// Rebuilds a session from its log and prints its metrics as one JSON document.
pub fn replay(db: &Path, id: i64) -> anyhow::Result<()> {
    let store = open(db)?;
    let live = rebuild(&store, id)?;
    let fingerprint = crate::serve::token_hash(&live.fingerprint());
    let doc = json!({"session": id, "metrics": live.metrics(), "curve": live.curve(), "state_sha256": fingerprint});
    writeln!(std::io::stdout().lock(), "{}", serde_json::to_string(&doc)?)?;
    Ok(())
}

/// `sessions rotate-token`: a new researcher token, stored hashed; the old one stops working at
/// once (a running server reads the stored hash on every researcher request).
pub fn rotate_token(db: &Path) -> anyhow::Result<()> {
    let store = open(db)?;
    let token = crate::serve::new_token();
    store.set_setting(crate::serve::RESEARCHER_TOKEN_KEY, &crate::serve::token_hash(&token))?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "researcher token: {token}")?;
    writeln!(out, "(the previous token no longer works; open /researcher#{token})")?;
    Ok(())
}

/// `sessions aggregate`: replays every session and writes performance against interactions by
/// kind and condition (`serve::aggregate`): CSV on stdout, or with `--out DIR` the CSV, the JSON
/// (with the questionnaires' summary), questionnaires.csv and one SVG figure per chart.
pub fn aggregate(db: &Path, out_dir: Option<&Path>) -> anyhow::Result<()> {
    use crate::serve::aggregate;
    let store = open(db)?;
    let mut sessions = Vec::new();
    for r in store.sessions()? {
        let live = rebuild(&store, r.id)?;
        sessions.push(aggregate::SessionProgress::of(&r, &live));
    }
    let charts = aggregate::aggregate(&sessions);
    let answers = crate::serve::questionnaire::summarise(&sessions);
    let Some(dir) = out_dir else {
        std::io::stdout().lock().write_all(aggregate::to_csv(&charts).as_bytes())?;
        return Ok(());
    };
    std::fs::create_dir_all(dir).map_err(|e| bad_input(format!("cannot create {}: {e}", dir.display())))?;
    let mut written = vec![dir.join("aggregate.csv"), dir.join("aggregate.json"), dir.join("questionnaires.csv")];
    crate::files::write_atomic(&written[0], aggregate::to_csv(&charts).as_bytes())?;
    let doc = json!({"charts": charts, "questionnaires": answers});
    crate::files::write_atomic(&written[1], serde_json::to_string_pretty(&doc)?.as_bytes())?;
    crate::files::write_atomic(&written[2], crate::serve::questionnaire::to_csv(&answers).as_bytes())?;
    for c in &charts {
        let path = dir.join(format!("aggregate-{}-{}.svg", c.study, c.kind));
        crate::files::write_atomic(&path, aggregate::to_svg(c)?.as_bytes())?;
        written.push(path);
    }
    for path in written {
        println!("wrote {}", path.display());
    }
    if charts.is_empty() {
        println!("no session has used any interaction yet: the charts are empty");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::serve::session::{parse_message, LiveSession, SessionConfig};

    #[test]
    fn aggregate_writes_the_table_the_json_and_a_figure_per_kind_from_the_logs_alone() {
        let dir = tempfile::tempdir().unwrap();
        let db = dir.path().join("s.db");
        let store = Store::open(&db).unwrap();
        let config: SessionConfig = serde_json::from_str(
            r#"{"study":"instruction","learner":"q-learning","instructor":"directive","max_steps":300}"#,
        )
        .unwrap();
        let study = store.upsert_study("t", "{}").unwrap();
        let condition = store.upsert_condition(study, "directive", &serde_json::to_string(&config).unwrap()).unwrap();
        let participant = store.create_participant(study, "P-1").unwrap();
        let json = serde_json::to_string(&config).unwrap();
        let id = store.create_session(participant, condition, "instruction", &json, 9, "h").unwrap();
        let events =
            [r#"{"type":"advance","steps":10}"#, r#"{"type":"action","action":0}"#, r#"{"type":"advance","steps":5}"#];
        let mut live = LiveSession::build(&config, 9).unwrap();
        for (seq, e) in events.iter().enumerate() {
            store.append_event(id, seq as i64, e).unwrap();
            live.apply(&parse_message(e).unwrap()).unwrap();
        }
        drop(store);
        let out = dir.path().join("out");
        aggregate(&db, Some(&out)).unwrap();
        let csv = std::fs::read_to_string(out.join("aggregate.csv")).unwrap();
        let row = crate::store::Store::open(&db).unwrap().session(id).unwrap().unwrap();
        let expected = crate::serve::aggregate::aggregate(&[crate::serve::aggregate::SessionProgress::of(&row, &live)]);
        assert_eq!(csv, crate::serve::aggregate::to_csv(&expected), "the replayed aggregate is the live one");
        assert!(csv.contains("instruction,actions,\"directive\",1,1,"), "{csv}");
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("aggregate.json")).unwrap()).unwrap();
        assert_eq!(doc["charts"].as_array().unwrap().len(), 2, "all interactions, and actions");
        let svg = std::fs::read_to_string(out.join("aggregate-instruction-actions.svg")).unwrap();
        assert!(svg.contains("directive (n = 1)"));
        assert!(aggregate(&dir.path().join("missing.db"), None).unwrap_err().to_string().contains("no database"));
    }
}
