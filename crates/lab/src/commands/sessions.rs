//! `helplab sessions list|export ID|replay ID|aggregate|export-study|delete ID|backup|rotate-token`
//! and `helplab study open|pause|close`: the studio's stored sessions, read from the SQLite store
//! (`rotate-token` replaces the researcher token's hash); `replay` rebuilds a session from its
//! configuration, seed and event log (the same `serve::session::replay` a restarted server uses)
//! and prints its metrics; `aggregate` replays them all and writes performance against
//! interactions by kind, across participants; `export-study` writes the same replayed sessions
//! as tidy tables with a codebook; `delete` removes a participant's data; `backup` copies the
//! database while a server runs.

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
        writeln!(out, "{}", serde_json::to_string(&json!({"sessions": rows, "deletions": store.deletions()?}))?)?;
        return Ok(());
    }
    if rows.is_empty() {
        writeln!(out, "no sessions yet")?;
    }
    let deletions = store.deletions()?.len();
    if deletions > 0 {
        writeln!(out, "({deletions} participants' data deleted: withdrawn or by the researcher)")?;
    }
    for r in rows {
        writeln!(
            out,
            "{:>4}  {:<14} trial {:<3} {:<10} {:<24} {:<15} {:>6} events  {}{}{}",
            r.id,
            r.participant,
            r.trial,
            r.study,
            r.condition,
            r.kind,
            r.n_events,
            if r.ended_at_ms.is_some() { "ended" } else { "open" },
            match r.position {
                Some(p) => format!("  part {p} of {} ({})", r.order.len(), r.order.join(" > ")),
                None => String::new(),
            },
            identifiers_shown(&r.identifiers),
        )?;
    }
    Ok(())
}

/// A participant's platform identifiers as `  NAME=value ...` (nothing when there are none).
fn identifiers_shown(identifiers: &serde_json::Value) -> String {
    let Some(map) = identifiers.as_object() else { return String::new() };
    map.iter().map(|(k, v)| format!("  {k}={}", v.as_str().unwrap_or_default())).collect()
}

/// `sessions delete ID`: removes the participant of session ID and all of their data.
pub fn delete(db: &Path, id: i64) -> anyhow::Result<()> {
    let mut store = open(db)?;
    let r = row(&store, id)?;
    let deleted = store.delete_participant(r.participant_id, "researcher")?;
    println!(
        "deleted participant {} of session {id}: {} sessions, {} events and answers (the database is vacuumed; a record of the deletion is kept)",
        r.participant, deleted.sessions, deleted.events
    );
    Ok(())
}

/// `sessions backup --out FILE`: SQLite's online backup of the database.
pub fn backup(db: &Path, out: &Path) -> anyhow::Result<()> {
    let store = open(db)?;
    store.backup(out)?;
    println!("wrote {}", out.display());
    Ok(())
}

/// `study open|pause|close`: whether the study link takes new participants (a running server
/// reads it at every arrival).
pub fn set_study_state(command: &crate::cli::StudyCommand) -> anyhow::Result<()> {
    use crate::cli::StudyCommand;
    let (args, state) = match command {
        StudyCommand::Open(a) => (a, "open"),
        StudyCommand::Pause(a) => (a, "paused"),
        StudyCommand::Close(a) => (a, "closed"),
    };
    let store = open(&args.db)?;
    let names = store.study_names()?;
    let name = match (&args.name, names.as_slice()) {
        (Some(n), _) if names.contains(n) => n.clone(),
        (Some(n), _) => return Err(bad_input(format!("no study {n:?} in {}: it has {names:?}", args.db.display()))),
        (None, [one]) => one.clone(),
        (None, []) => return Err(bad_input("the database has no study yet: run helplab serve --study FILE first")),
        (None, _) => return Err(bad_input(format!("the database has several studies ({names:?}): give --name"))),
    };
    store.set_setting(&format!("{}{name}", crate::serve::STUDY_STATE_PREFIX), state)?;
    println!("study {name:?} is {state}");
    Ok(())
}

/// A stored session, as the aggregate sees it, and its metrics.
type Replayed = (crate::store::SessionRow, crate::serve::aggregate::SessionProgress, serde_json::Value);

/// Every stored session replayed.
fn progress(store: &Store) -> anyhow::Result<Vec<Replayed>> {
    let mut sessions = Vec::new();
    for r in store.sessions()? {
        let live = rebuild(store, r.id)?;
        let p = crate::serve::aggregate::SessionProgress::of(&r, &live);
        sessions.push((r, p, live.metrics()));
    }
    Ok(sessions)
}

/// The fixed columns of participants.csv in order, as the codebook describes them: (column,
/// meaning, unit, range); the identifiers come after the first two, the interaction counts
/// before the last two, the questionnaires' columns after them.
const PARTICIPANT_COLUMNS: &[(&str, &str, &str, &str)] = &[
    ("session", "the session's id (one row per participant and condition)", "id", "1 or more"),
    ("participant", "the participant's pseudonym", "text", "P- and 10 hex digits"),
    ("status", "where the participant is", "category", "active, completed, failed-check"),
    ("condition", "the condition of this session", "category", "the study file's condition names"),
    ("study", "the case study", "category", "apprenticeship, instruction, demonstration"),
    ("order", "a within-subject participant's conditions in order, joined by >", "text", "empty between subjects"),
    ("position", "where this condition is in the order", "count", "1 to the number of conditions; empty between subjects"),
    ("trial", "which of the participant's sessions this is", "count", "1 or more"),
    ("ended", "whether the session has ended", "boolean", "true, false"),
    ("events", "inputs stored in the session's log (practice and answers included)", "count", "0 or more"),
    ("refused", "inputs the session refused", "count", "0 or more"),
    ("practice", "whether the session is still in its practice phase", "boolean", "true, false"),
    ("performance", "the final performance: the fraction of start states where the greedy policy is optimal (demonstrations: 1 if the reproduction reached the File then the Bin)", "fraction", "0 to 1; empty before any measure"),
    ("interactions_to_goal", "interactions used when the performance first reached its goal", "count", "empty if never"),
];

/// The columns of answers.csv, as the codebook describes them.
const ANSWER_COLUMNS: &[(&str, &str, &str, &str)] = &[
    ("session", "the session's id", "id", "1 or more"),
    ("participant", "the participant's pseudonym", "text", "P- and 10 hex digits"),
    ("condition", "the session's condition", "category", "the study file's condition names"),
    ("position", "where the condition is in the participant's order", "count", "empty between subjects"),
    ("questionnaire", "the questionnaire", "category", "the study file's questionnaire names"),
    ("item", "the item", "category", "the questionnaire's item ids"),
    ("value", "the answer", "as the item (Likert point, scale value, text)", "as the item declares"),
    ("revision", "0 for the first answer to the item, then 1, 2, ... for each revision", "count", "0 or more"),
    ("final", "whether this is the item's stored answer (its last revision)", "boolean", "true, false"),
];

/// The tidy tables of `sessions export-study`: (file name, CSV text), codebook last.
pub fn study_tables(store: &Store) -> anyhow::Result<Vec<(&'static str, String)>> {
    use crate::serve::questionnaire::AnswerValue;
    use std::collections::BTreeMap;
    let sessions = progress(store)?;
    let progress: Vec<_> = sessions.iter().map(|(_, p, _)| p.clone()).collect();
    // The columns found in the data: identifiers (the platforms' first), kinds, answered items.
    let mut ids: Vec<String> = crate::serve::PLATFORM_PARAMETERS.iter().map(|s| s.to_string()).collect();
    let mut kinds: Vec<&'static str> = Vec::new();
    let mut items: Vec<(String, String)> = Vec::new();
    for (r, p, _) in &sessions {
        for key in r.identifiers.as_object().into_iter().flat_map(|m| m.keys()) {
            if !ids.contains(key) {
                ids.push(key.clone());
            }
        }
        for (kind, _) in p.points.iter().flat_map(|pt| &pt.counts) {
            if !kinds.contains(kind) {
                kinds.push(kind);
            }
        }
        for (q, item, _) in &p.answers {
            if !items.iter().any(|(a, b)| a == q && b == item) {
                items.push((q.clone(), item.clone()));
            }
        }
    }
    // Raw TLX per session and questionnaire, as `questionnaires.csv` computes it.
    let mut tlx: BTreeMap<(i64, String), Option<f64>> = BTreeMap::new();
    let mut tlx_questionnaires: Vec<String> = Vec::new();
    for r in crate::serve::questionnaire::summarise(&progress) {
        if let (Some(session), Some(q)) = (r["session"].as_i64(), r["questionnaire"].as_str()) {
            tlx.insert((session, q.to_string()), r["value"].as_f64());
            if !tlx_questionnaires.iter().any(|t| t == q) {
                tlx_questionnaires.push(q.to_string());
            }
        }
    }
    let shown = |v: &AnswerValue| match v {
        AnswerValue::Number(x) => x.to_string(),
        AnswerValue::Text(t) => t.clone(),
    };
    let mut table = csv::Writer::from_writer(Vec::new());
    let fixed: Vec<String> = PARTICIPANT_COLUMNS.iter().map(|c| c.0.to_string()).collect();
    let mut header: Vec<String> = fixed[..2].to_vec();
    header.extend(ids.iter().cloned());
    header.extend(fixed[2..fixed.len() - 2].iter().cloned());
    header.extend(kinds.iter().map(|k| format!("n_{k}")));
    header.extend(fixed[fixed.len() - 2..].iter().cloned());
    header.extend(items.iter().map(|(q, i)| format!("{q}_{i}")));
    header.extend(tlx_questionnaires.iter().map(|q| format!("{q}_raw_tlx")));
    table.write_record(&header)?;
    let mut answers = csv::Writer::from_writer(Vec::new());
    answers.write_record(ANSWER_COLUMNS.iter().map(|c| c.0))?;

    for (r, p, metrics) in &sessions {
        let last = p.points.last();
        let mut line = vec![r.id.to_string(), r.participant.clone()];
        line.extend(ids.iter().map(|k| r.identifiers.get(k).and_then(|v| v.as_str()).unwrap_or("").to_string()));
        let opt = |v: Option<usize>| v.map_or(String::new(), |v| v.to_string());
        line.extend([
            r.status.clone(),
            r.condition.clone(),
            r.kind.clone(),
            r.order.join(">"),
            opt(r.position),
            r.trial.to_string(),
            p.ended.to_string(),
            metrics["events"].to_string(),
            metrics["refused"].to_string(),
            metrics["practice"].to_string(),
        ]);
        line.extend(kinds.iter().map(|k| {
            last.and_then(|pt| pt.counts.iter().find(|(kind, _)| kind == k))
                .map_or(String::new(), |(_, n)| n.to_string())
        }));
        line.push(last.map_or(String::new(), |pt| pt.performance.to_string()));
        line.push(opt(p.to_goal));
        let mut final_answer: BTreeMap<(&str, &str), &AnswerValue> = BTreeMap::new();
        let mut revision: BTreeMap<(&str, &str), usize> = BTreeMap::new();
        for (q, item, v) in &p.answers {
            final_answer.insert((q, item), v);
        }
        for (q, item, v) in &p.answers {
            let n = revision.entry((q, item)).or_insert(0);
            let is_final = *n + 1 == p.answers.iter().filter(|(a, b, _)| a == q && b == item).count();
            answers.write_record([
                r.id.to_string(),
                r.participant.clone(),
                r.condition.clone(),
                opt(r.position),
                q.clone(),
                item.clone(),
                shown(v),
                n.to_string(),
                is_final.to_string(),
            ])?;
            *n += 1;
        }
        line.extend(
            items.iter().map(|(q, i)| final_answer.get(&(q.as_str(), i.as_str())).map_or(String::new(), |v| shown(v))),
        );
        line.extend(
            tlx_questionnaires
                .iter()
                .map(|q| tlx.get(&(r.id, q.clone())).copied().flatten().map_or(String::new(), |v| v.to_string())),
        );
        table.write_record(&line)?;
    }
    let mut codebook = csv::Writer::from_writer(Vec::new());
    codebook.write_record(["file", "column", "meaning", "unit", "range"])?;
    let mut entry = |file: &str, column: &str, meaning: &str, unit: &str, range: &str| {
        codebook.write_record([file, column, meaning, unit, range])
    };
    let f = "participants.csv";
    let (head, tail) = PARTICIPANT_COLUMNS.split_at(2);
    for (column, meaning, unit, range) in head {
        entry(f, column, meaning, unit, range)?;
    }
    let platform = "the recruitment platform's identifier, as given or as its SHA-256 (hex), as the study file said";
    for k in &ids {
        entry(f, k, platform, "text", "empty when not given")?;
    }
    let (middle, last) = tail.split_at(tail.len() - 2);
    for (column, meaning, unit, range) in middle {
        entry(f, column, meaning, unit, range)?;
    }
    for k in &kinds {
        let meaning = format!("{k} given when the session was last measured (practice not counted)");
        entry(f, &format!("n_{k}"), &meaning, "count", "0 or more; empty if the case study has no such kind")?;
    }
    for (column, meaning, unit, range) in last {
        entry(f, column, meaning, unit, range)?;
    }
    for (q, i) in &items {
        let meaning = format!("the answer to item {i} of questionnaire {q} (its last revision)");
        entry(
            f,
            &format!("{q}_{i}"),
            &meaning,
            "as the item (Likert point, scale value, text)",
            "empty when unanswered",
        )?;
    }
    for q in &tlx_questionnaires {
        let meaning = format!("raw NASA-TLX of questionnaire {q}: the mean of its six scales");
        entry(f, &format!("{q}_raw_tlx"), &meaning, "points", "0 to 100; empty if a scale is unanswered")?;
    }
    for (column, meaning, unit, range) in ANSWER_COLUMNS {
        entry("answers.csv", column, meaning, unit, range)?;
    }
    let text = |w: csv::Writer<Vec<u8>>| -> anyhow::Result<String> { Ok(String::from_utf8(w.into_inner()?)?) };
    Ok(vec![("participants.csv", text(table)?), ("answers.csv", text(answers)?), ("codebook.csv", text(codebook)?)])
}

/// `sessions export-study --out DIR`: the tidy tables and their codebook.
pub fn export_study(db: &Path, dir: &Path) -> anyhow::Result<()> {
    let store = open(db)?;
    std::fs::create_dir_all(dir).map_err(|e| bad_input(format!("cannot create {}: {e}", dir.display())))?;
    for (name, text) in study_tables(&store)? {
        let path = dir.join(name);
        crate::files::write_atomic(&path, text.as_bytes())?;
        println!("wrote {}", path.display());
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
/// (with the questionnaires' summary), questionnaires.csv, by_position.csv (within subjects: each
/// condition's final performance by where it came in the order) and one SVG figure per chart.
pub fn aggregate(db: &Path, out_dir: Option<&Path>) -> anyhow::Result<()> {
    use crate::serve::aggregate;
    let store = open(db)?;
    let sessions: Vec<_> = progress(&store)?.into_iter().map(|(_, p, _)| p).collect();
    let charts = aggregate::aggregate(&sessions);
    let answers = crate::serve::questionnaire::summarise(&sessions);
    let Some(dir) = out_dir else {
        std::io::stdout().lock().write_all(aggregate::to_csv(&charts).as_bytes())?;
        return Ok(());
    };
    std::fs::create_dir_all(dir).map_err(|e| bad_input(format!("cannot create {}: {e}", dir.display())))?;
    let mut written = vec![
        dir.join("aggregate.csv"),
        dir.join("aggregate.json"),
        dir.join("questionnaires.csv"),
        dir.join("by_position.csv"),
    ];
    crate::files::write_atomic(&written[0], aggregate::to_csv(&charts).as_bytes())?;
    let orders: Vec<_> = sessions
        .iter()
        .filter(|s| s.position.is_some())
        .map(|s| json!({"session": s.session, "condition": s.condition, "order": s.order, "position": s.position}))
        .collect();
    let by_position = aggregate::by_position(&sessions);
    let doc = json!({"charts": charts, "questionnaires": answers, "by_position": by_position, "orders": orders});
    crate::files::write_atomic(&written[1], serde_json::to_string_pretty(&doc)?.as_bytes())?;
    crate::files::write_atomic(&written[2], crate::serve::questionnaire::to_csv(&answers).as_bytes())?;
    crate::files::write_atomic(&written[3], aggregate::by_position_csv(&by_position)?.as_bytes())?;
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
        let by_position = std::fs::read_to_string(out.join("by_position.csv")).unwrap();
        assert_eq!(by_position, "condition,position,sessions,median,p25,p75\n", "between subjects: no positions");
        assert!(aggregate(&dir.path().join("missing.db"), None).unwrap_err().to_string().contains("no database"));
    }
}
