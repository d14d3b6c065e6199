//! The studio's SQLite store: studies and their conditions, pseudonymous participants, consent,
//! sessions (configuration JSON, seed, the hash of the participant's token) and every event.
//!
//! **Invariant:** an event is committed (its own transaction, WAL journal) before the session
//! applies it, so after a crash the log holds every input whose effect anyone saw; a session is
//! its configuration, its seed and this log, and `serve::session::replay` rebuilds it. The web
//! layer (`serve`) and `helplab sessions` are the only users. Tokens are never stored, only
//! their SHA-256.

use anyhow::Context as _;
use rusqlite::{params, Connection, OptionalExtension};
use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

/// Milliseconds since the Unix epoch.
pub fn now_ms() -> i64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_millis() as i64)
}

/// A session as stored, with its participant, condition and study.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SessionRow {
    /// The session's id.
    pub id: i64,
    /// The participant's pseudonym.
    pub participant: String,
    /// The participant's row id.
    pub participant_id: i64,
    /// The study's name.
    pub study: String,
    /// The condition's name.
    pub condition: String,
    /// The case study: apprenticeship, instruction or demonstration.
    pub kind: String,
    /// The session's configuration (JSON).
    pub config: String,
    /// The session's seed.
    pub seed: u64,
    /// When it was created (ms since the epoch).
    pub created_at_ms: i64,
    /// When it ended, if it did.
    pub ended_at_ms: Option<i64>,
    /// Events stored.
    pub n_events: i64,
    /// Whether the participant accepted the consent form.
    pub consent: bool,
    /// Which of the participant's sessions this is, from 1 (repeated trials).
    pub trial: usize,
    /// The recruitment platform's identifiers of the participant, as stored (given or hashed;
    /// a JSON object, null when they came without any).
    pub identifiers: serde_json::Value,
    /// Where the participant is: active, completed, withdrawn or failed-check.
    pub status: String,
    /// A within-subject participant's conditions in their order (empty between subjects).
    pub order: Vec<String>,
    /// Where this session's condition is in `order`, from 1 (none between subjects).
    pub position: Option<usize>,
}

/// One stored event.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EventRow {
    /// Its session.
    pub session_id: i64,
    /// Its sequence number in the session, from 0.
    pub seq: i64,
    /// The event (JSON, as the studio normalised it).
    pub event: String,
    /// When it was committed (ms since the epoch).
    pub at_ms: i64,
}

/// The store (module doc).
pub struct Store {
    conn: Connection,
}

impl std::fmt::Debug for Store {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Store")
    }
}

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS studies (
    id INTEGER PRIMARY KEY,
    name TEXT NOT NULL UNIQUE,
    definition TEXT NOT NULL,
    created_at_ms INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS conditions (
    id INTEGER PRIMARY KEY,
    study_id INTEGER NOT NULL REFERENCES studies(id),
    name TEXT NOT NULL,
    config TEXT NOT NULL,
    UNIQUE (study_id, name)
);
CREATE TABLE IF NOT EXISTS participants (
    id INTEGER PRIMARY KEY,
    pseudonym TEXT NOT NULL UNIQUE,
    study_id INTEGER NOT NULL REFERENCES studies(id),
    created_at_ms INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS consents (
    id INTEGER PRIMARY KEY,
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    form_sha256 TEXT NOT NULL,
    accepted_at_ms INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS sessions (
    id INTEGER PRIMARY KEY,
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    condition_id INTEGER NOT NULL REFERENCES conditions(id),
    kind TEXT NOT NULL,
    config TEXT NOT NULL,
    seed INTEGER NOT NULL,
    token_sha256 TEXT NOT NULL UNIQUE,
    created_at_ms INTEGER NOT NULL,
    ended_at_ms INTEGER
);
CREATE TABLE IF NOT EXISTS settings (
    key TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS deletions (
    id INTEGER PRIMARY KEY,
    study_id INTEGER NOT NULL REFERENCES studies(id),
    reason TEXT NOT NULL,
    sessions INTEGER NOT NULL,
    events INTEGER NOT NULL,
    deleted_at_ms INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS events (
    session_id INTEGER NOT NULL REFERENCES sessions(id),
    seq INTEGER NOT NULL,
    event TEXT NOT NULL,
    at_ms INTEGER NOT NULL,
    PRIMARY KEY (session_id, seq)
);
";

const SESSION_SELECT: &str = "
SELECT s.id, p.pseudonym, p.id, st.name, c.name, s.kind, s.config, s.seed, s.created_at_ms, s.ended_at_ms,
       (SELECT COUNT(*) FROM events e WHERE e.session_id = s.id),
       EXISTS (SELECT 1 FROM consents k WHERE k.participant_id = p.id),
       (SELECT COUNT(*) FROM sessions t WHERE t.participant_id = s.participant_id AND t.id <= s.id),
       p.identifiers, p.status, p.condition_order
FROM sessions s
JOIN participants p ON p.id = s.participant_id
JOIN conditions c ON c.id = s.condition_id
JOIN studies st ON st.id = c.study_id
";

fn session_row(row: &rusqlite::Row<'_>) -> rusqlite::Result<SessionRow> {
    Ok(SessionRow {
        id: row.get(0)?,
        participant: row.get(1)?,
        participant_id: row.get(2)?,
        study: row.get(3)?,
        condition: row.get(4)?,
        kind: row.get(5)?,
        config: row.get(6)?,
        seed: row.get::<_, i64>(7)? as u64,
        created_at_ms: row.get(8)?,
        ended_at_ms: row.get(9)?,
        n_events: row.get(10)?,
        consent: row.get(11)?,
        trial: row.get::<_, i64>(12)? as usize,
        identifiers: json_column(row.get::<_, Option<String>>(13)?)?,
        status: row.get(14)?,
        order: match json_column(row.get::<_, Option<String>>(15)?)? {
            serde_json::Value::Null => Vec::new(),
            v => serde_json::from_value(v)
                .map_err(|e| rusqlite::Error::FromSqlConversionFailure(15, rusqlite::types::Type::Text, Box::new(e)))?,
        },
        position: None,
    })
    .map(|mut r: SessionRow| {
        r.position = r.order.iter().position(|c| *c == r.condition).map(|i| i + 1);
        r
    })
}

fn json_column(text: Option<String>) -> rusqlite::Result<serde_json::Value> {
    match text {
        None => Ok(serde_json::Value::Null),
        Some(t) => serde_json::from_str(&t)
            .map_err(|e| rusqlite::Error::FromSqlConversionFailure(0, rusqlite::types::Type::Text, Box::new(e))),
    }
}

/// Columns added to `participants` after its first version, added to an older database on open.
const PARTICIPANT_COLUMNS: &[(&str, &str)] = &[
    ("platform_id", "TEXT"),
    ("identifiers", "TEXT"),
    ("status", "TEXT NOT NULL DEFAULT 'active'"),
    ("condition_order", "TEXT"),
];

/// A new participant as the store takes it.
#[derive(Debug, Clone, Default)]
pub struct NewParticipant<'a> {
    /// The pseudonym.
    pub pseudonym: &'a str,
    /// The identifier that makes a platform's participant unique in the study, as stored.
    pub platform_id: Option<&'a str>,
    /// Every identifier the platform gave, as stored (a JSON object).
    pub identifiers: Option<&'a serde_json::Value>,
    /// A within-subject participant's conditions in order.
    pub order: &'a [String],
}

/// What a deletion removed (and what its record keeps: counts, never who).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Deleted {
    /// Sessions removed.
    pub sessions: i64,
    /// Events (inputs and answers) removed.
    pub events: i64,
}

impl Store {
    /// Opens (or creates) the database at `path`, in WAL mode, with the schema in place.
    pub fn open(path: &Path) -> anyhow::Result<Self> {
        let conn = Connection::open(path).with_context(|| format!("cannot open the database {}", path.display()))?;
        Self::setup(conn).with_context(|| format!("cannot set up the database {}", path.display()))
    }

    fn setup(conn: Connection) -> anyhow::Result<Self> {
        conn.busy_timeout(std::time::Duration::from_secs(5))?;
        let mode: String = conn.query_row("PRAGMA journal_mode = WAL", [], |r| r.get(0))?;
        if !mode.eq_ignore_ascii_case("wal") && !mode.eq_ignore_ascii_case("memory") {
            anyhow::bail!("the database would not switch to WAL mode (it is in {mode} mode)");
        }
        // FULL: each commit is synced to disk before it returns, so a committed event survives a
        // power cut, not only a crash of the server (NORMAL in WAL mode would lose the last
        // commits on power loss). Human inputs come a few a second; the sync costs nothing there.
        conn.execute_batch("PRAGMA synchronous = FULL; PRAGMA foreign_keys = ON;")?;
        conn.execute_batch(SCHEMA)?;
        for (column, kind) in PARTICIPANT_COLUMNS {
            let present: bool = conn.query_row(
                "SELECT EXISTS (SELECT 1 FROM pragma_table_info('participants') WHERE name = ?1)",
                [column],
                |r| r.get(0),
            )?;
            if !present {
                conn.execute_batch(&format!("ALTER TABLE participants ADD COLUMN {column} {kind}"))?;
            }
        }
        conn.execute_batch(
            "CREATE UNIQUE INDEX IF NOT EXISTS participants_platform ON participants (study_id, platform_id)
             WHERE platform_id IS NOT NULL",
        )?;
        Ok(Self { conn })
    }

    /// The journal mode (for tests: "wal").
    #[cfg(test)]
    pub fn journal_mode(&self) -> anyhow::Result<String> {
        Ok(self.conn.query_row("PRAGMA journal_mode", [], |r| r.get(0))?)
    }

    /// The synchronous setting (for tests: 2, FULL).
    #[cfg(test)]
    pub fn synchronous(&self) -> anyhow::Result<i64> {
        Ok(self.conn.query_row("PRAGMA synchronous", [], |r| r.get(0))?)
    }

    /// Creates the study `name`, or updates its definition; returns its id.
    pub fn upsert_study(&self, name: &str, definition: &str) -> anyhow::Result<i64> {
        self.conn.execute(
            "INSERT INTO studies (name, definition, created_at_ms) VALUES (?1, ?2, ?3)
             ON CONFLICT(name) DO UPDATE SET definition = excluded.definition",
            params![name, definition, now_ms()],
        )?;
        Ok(self.conn.query_row("SELECT id FROM studies WHERE name = ?1", [name], |r| r.get(0))?)
    }

    /// The names of the studies stored, oldest first.
    pub fn study_names(&self) -> anyhow::Result<Vec<String>> {
        let mut stmt = self.conn.prepare("SELECT name FROM studies ORDER BY id")?;
        let names = stmt.query_map([], |r| r.get(0))?.collect::<Result<Vec<String>, _>>()?;
        Ok(names)
    }

    /// Creates a condition of a study, or updates its configuration; returns its id.
    pub fn upsert_condition(&self, study_id: i64, name: &str, config: &str) -> anyhow::Result<i64> {
        self.conn.execute(
            "INSERT INTO conditions (study_id, name, config) VALUES (?1, ?2, ?3)
             ON CONFLICT(study_id, name) DO UPDATE SET config = excluded.config",
            params![study_id, name, config],
        )?;
        Ok(self.conn.query_row(
            "SELECT id FROM conditions WHERE study_id = ?1 AND name = ?2",
            params![study_id, name],
            |r| r.get(0),
        )?)
    }

    /// Sessions started so far in each of the given conditions.
    pub fn sessions_per_condition(&self, condition_ids: &[i64]) -> anyhow::Result<Vec<i64>> {
        let mut stmt = self.conn.prepare_cached("SELECT COUNT(*) FROM sessions WHERE condition_id = ?1")?;
        condition_ids.iter().map(|id| Ok(stmt.query_row([id], |r| r.get(0))?)).collect()
    }

    /// A new participant of a study with the given pseudonym; returns its id.
    pub fn create_participant(&self, study_id: i64, pseudonym: &str) -> anyhow::Result<i64> {
        self.add_participant(study_id, &NewParticipant { pseudonym, ..NewParticipant::default() })
    }

    /// A new participant with a platform's identifiers and a within-subject order; returns its id.
    pub fn add_participant(&self, study_id: i64, p: &NewParticipant<'_>) -> anyhow::Result<i64> {
        let order = if p.order.is_empty() { None } else { Some(serde_json::to_string(p.order)?) };
        self.conn.execute(
            "INSERT INTO participants (pseudonym, study_id, created_at_ms, platform_id, identifiers, condition_order)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
            params![p.pseudonym, study_id, now_ms(), p.platform_id, p.identifiers.map(|v| v.to_string()), order],
        )?;
        Ok(self.conn.last_insert_rowid())
    }

    /// The participant of a study whose platform identifier (as stored) is `platform_id`.
    pub fn participant_by_platform_id(&self, study_id: i64, platform_id: &str) -> anyhow::Result<Option<i64>> {
        Ok(self
            .conn
            .query_row(
                "SELECT id FROM participants WHERE study_id = ?1 AND platform_id = ?2",
                params![study_id, platform_id],
                |r| r.get(0),
            )
            .optional()?)
    }

    /// A participant's sessions, oldest first.
    pub fn sessions_of(&self, participant_id: i64) -> anyhow::Result<Vec<SessionRow>> {
        let sql = format!("{SESSION_SELECT} WHERE s.participant_id = ?1 ORDER BY s.id");
        let mut stmt = self.conn.prepare(&sql)?;
        let rows = stmt.query_map([participant_id], session_row)?.collect::<Result<Vec<_>, _>>()?;
        Ok(rows)
    }

    /// Sets where a participant is (active, completed, withdrawn, failed-check).
    pub fn set_status(&self, participant_id: i64, status: &str) -> anyhow::Result<()> {
        self.conn.execute("UPDATE participants SET status = ?2 WHERE id = ?1", params![participant_id, status])?;
        Ok(())
    }

    /// Participants of a study so far, and of them those with a session in each given condition.
    pub fn participants_per_condition(&self, study_id: i64, condition_ids: &[i64]) -> anyhow::Result<(i64, Vec<i64>)> {
        let all =
            self.conn.query_row("SELECT COUNT(*) FROM participants WHERE study_id = ?1", [study_id], |r| r.get(0))?;
        let mut stmt =
            self.conn.prepare_cached("SELECT COUNT(DISTINCT participant_id) FROM sessions WHERE condition_id = ?1")?;
        let per =
            condition_ids.iter().map(|id| Ok(stmt.query_row([id], |r| r.get(0))?)).collect::<anyhow::Result<_>>()?;
        Ok((all, per))
    }

    /// Participants of a study given a within-subject order so far.
    pub fn ordered_participants(&self, study_id: i64) -> anyhow::Result<i64> {
        Ok(self.conn.query_row(
            "SELECT COUNT(*) FROM participants WHERE study_id = ?1 AND condition_order IS NOT NULL",
            [study_id],
            |r| r.get(0),
        )?)
    }

    /// Removes a participant and everything of theirs (consent, sessions, every event and answer)
    /// and records that a deletion happened (the study, the reason, the counts: nothing of who).
    /// Then the WAL is checkpointed and truncated and the file vacuumed, so the removed rows are
    /// left neither in the database file's free pages nor in the -wal file (`secure_delete`
    /// also overwrites them as they are freed). Nobody else's rows are touched.
    pub fn delete_participant(&mut self, participant_id: i64, reason: &str) -> anyhow::Result<Deleted> {
        self.conn.execute_batch("PRAGMA secure_delete = ON")?;
        let tx = self.conn.transaction()?;
        let study_id: i64 = tx
            .query_row("SELECT study_id FROM participants WHERE id = ?1", [participant_id], |r| r.get(0))
            .optional()?
            .ok_or_else(|| anyhow::anyhow!("no participant {participant_id}"))?;
        let sessions = "SELECT id FROM sessions WHERE participant_id = ?1";
        let events = tx.execute(&format!("DELETE FROM events WHERE session_id IN ({sessions})"), [participant_id])?;
        let n_sessions = tx.execute("DELETE FROM sessions WHERE participant_id = ?1", [participant_id])?;
        tx.execute("DELETE FROM consents WHERE participant_id = ?1", [participant_id])?;
        tx.execute("DELETE FROM participants WHERE id = ?1", [participant_id])?;
        let deleted = Deleted { sessions: n_sessions as i64, events: events as i64 };
        tx.execute(
            "INSERT INTO deletions (study_id, reason, sessions, events, deleted_at_ms) VALUES (?1, ?2, ?3, ?4, ?5)",
            params![study_id, reason, deleted.sessions, deleted.events, now_ms()],
        )?;
        tx.commit()?;
        self.compact()?;
        Ok(deleted)
    }

    /// Copies every WAL frame into the database file and truncates the WAL, rebuilds the file
    /// without free pages (VACUUM), and truncates the WAL VACUUM wrote again. Fails if a reader
    /// kept a frame from being checkpointed.
    fn compact(&self) -> anyhow::Result<()> {
        let checkpoint = || -> anyhow::Result<()> {
            let busy: i64 = self.conn.query_row("PRAGMA wal_checkpoint(TRUNCATE)", [], |r| r.get(0))?;
            if busy != 0 {
                anyhow::bail!("the WAL could not be checkpointed (another connection is reading): try again");
            }
            Ok(())
        };
        checkpoint()?;
        self.conn.execute_batch("VACUUM")?;
        checkpoint()
    }

    /// The deletions recorded: (study, reason, sessions, events, when), oldest first.
    pub fn deletions(&self) -> anyhow::Result<Vec<serde_json::Value>> {
        let mut stmt = self.conn.prepare(
            "SELECT st.name, d.reason, d.sessions, d.events, d.deleted_at_ms FROM deletions d
             JOIN studies st ON st.id = d.study_id ORDER BY d.id",
        )?;
        let rows = stmt
            .query_map([], |r| {
                Ok(serde_json::json!({"study": r.get::<_, String>(0)?, "reason": r.get::<_, String>(1)?,
                    "sessions": r.get::<_, i64>(2)?, "events": r.get::<_, i64>(3)?, "deleted_at_ms": r.get::<_, i64>(4)?}))
            })?
            .collect::<Result<Vec<_>, _>>()?;
        Ok(rows)
    }

    /// Copies the database to `out` with SQLite's online backup (a consistent copy while a
    /// server writes to it), through a temporary file renamed into place.
    pub fn backup(&self, out: &Path) -> anyhow::Result<()> {
        let dir = out.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let name = out.file_name().ok_or_else(|| anyhow::anyhow!("{} names no file", out.display()))?;
        let tmp = dir.join(format!(".{}.{}.tmp", name.to_string_lossy(), std::process::id()));
        let _ = std::fs::remove_file(&tmp);
        let copied = (|| -> anyhow::Result<()> {
            let mut dst = Connection::open(&tmp)?;
            {
                let backup = rusqlite::backup::Backup::new(&self.conn, &mut dst)?;
                backup.run_to_completion(256, std::time::Duration::from_millis(5), None)?;
            }
            // One file, no journal beside it: the copy is whole when renamed.
            dst.query_row("PRAGMA journal_mode = DELETE", [], |_| Ok(()))?;
            drop(dst);
            std::fs::File::open(&tmp)?.sync_all()?;
            std::fs::rename(&tmp, out)?;
            Ok(())
        })();
        if copied.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        copied.with_context(|| format!("cannot back up the database to {}", out.display()))
    }

    /// The participant of a study with this pseudonym, and the condition of their latest session.
    pub fn participant(&self, study_id: i64, pseudonym: &str) -> anyhow::Result<Option<(i64, Option<i64>)>> {
        let found: Option<i64> = self
            .conn
            .query_row(
                "SELECT id FROM participants WHERE study_id = ?1 AND pseudonym = ?2",
                params![study_id, pseudonym],
                |r| r.get(0),
            )
            .optional()?;
        let Some(id) = found else { return Ok(None) };
        let condition: Option<i64> = self
            .conn
            .query_row(
                "SELECT condition_id FROM sessions WHERE participant_id = ?1 ORDER BY id DESC LIMIT 1",
                [id],
                |r| r.get(0),
            )
            .optional()?;
        Ok(Some((id, condition)))
    }

    /// Records that a participant accepted the consent form with this SHA-256.
    pub fn record_consent(&self, participant_id: i64, form_sha256: &str) -> anyhow::Result<()> {
        self.conn.execute(
            "INSERT INTO consents (participant_id, form_sha256, accepted_at_ms) VALUES (?1, ?2, ?3)",
            params![participant_id, form_sha256, now_ms()],
        )?;
        Ok(())
    }

    /// A new session; returns its id.
    pub fn create_session(
        &self,
        participant_id: i64,
        condition_id: i64,
        kind: &str,
        config: &str,
        seed: u64,
        token_sha256: &str,
    ) -> anyhow::Result<i64> {
        self.conn.execute(
            "INSERT INTO sessions (participant_id, condition_id, kind, config, seed, token_sha256, created_at_ms)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
            params![participant_id, condition_id, kind, config, seed as i64, token_sha256, now_ms()],
        )?;
        Ok(self.conn.last_insert_rowid())
    }

    /// The session whose token has this SHA-256.
    pub fn session_by_token(&self, token_sha256: &str) -> anyhow::Result<Option<SessionRow>> {
        let sql = format!("{SESSION_SELECT} WHERE s.token_sha256 = ?1");
        Ok(self.conn.query_row(&sql, [token_sha256], session_row).optional()?)
    }

    /// The session with this id.
    pub fn session(&self, id: i64) -> anyhow::Result<Option<SessionRow>> {
        let sql = format!("{SESSION_SELECT} WHERE s.id = ?1");
        Ok(self.conn.query_row(&sql, [id], session_row).optional()?)
    }

    /// Every session, oldest first.
    pub fn sessions(&self) -> anyhow::Result<Vec<SessionRow>> {
        let sql = format!("{SESSION_SELECT} ORDER BY s.id");
        let mut stmt = self.conn.prepare(&sql)?;
        let rows = stmt.query_map([], session_row)?.collect::<Result<Vec<_>, _>>()?;
        Ok(rows)
    }

    /// Commits one event of a session. Its `seq` must be the next one: a gap or a repeat is an
    /// error (the primary key refuses a repeat), so two writers cannot interleave a log.
    pub fn append_event(&self, session_id: i64, seq: i64, event: &str) -> anyhow::Result<()> {
        let next: i64 = self.conn.query_row(
            "SELECT COALESCE(MAX(seq) + 1, 0) FROM events WHERE session_id = ?1",
            [session_id],
            |r| r.get(0),
        )?;
        if next != seq {
            anyhow::bail!("event {seq} of session {session_id} is out of order: the log expects {next}");
        }
        self.conn.execute(
            "INSERT INTO events (session_id, seq, event, at_ms) VALUES (?1, ?2, ?3, ?4)",
            params![session_id, seq, event, now_ms()],
        )?;
        Ok(())
    }

    /// A session's events, in order.
    pub fn events(&self, session_id: i64) -> anyhow::Result<Vec<EventRow>> {
        let mut stmt = self
            .conn
            .prepare_cached("SELECT session_id, seq, event, at_ms FROM events WHERE session_id = ?1 ORDER BY seq")?;
        let rows = stmt
            .query_map([session_id], |r| {
                Ok(EventRow { session_id: r.get(0)?, seq: r.get(1)?, event: r.get(2)?, at_ms: r.get(3)? })
            })?
            .collect::<Result<Vec<_>, _>>()?;
        Ok(rows)
    }

    /// A stored setting (e.g. the SHA-256 of the researcher token).
    pub fn setting(&self, key: &str) -> anyhow::Result<Option<String>> {
        Ok(self.conn.query_row("SELECT value FROM settings WHERE key = ?1", [key], |r| r.get(0)).optional()?)
    }

    /// Stores a setting, replacing any previous value.
    pub fn set_setting(&self, key: &str, value: &str) -> anyhow::Result<()> {
        self.conn.execute(
            "INSERT INTO settings (key, value) VALUES (?1, ?2) ON CONFLICT(key) DO UPDATE SET value = excluded.value",
            params![key, value],
        )?;
        Ok(())
    }

    /// Gives a session a new participant token (its SHA-256): the old one stops working.
    pub fn replace_session_token(&self, session_id: i64, token_sha256: &str) -> anyhow::Result<bool> {
        let n = self
            .conn
            .execute("UPDATE sessions SET token_sha256 = ?2 WHERE id = ?1", params![session_id, token_sha256])?;
        Ok(n == 1)
    }

    /// Marks a session as ended (the first time only).
    pub fn mark_ended(&self, session_id: i64) -> anyhow::Result<()> {
        self.conn.execute(
            "UPDATE sessions SET ended_at_ms = ?2 WHERE id = ?1 AND ended_at_ms IS NULL",
            params![session_id, now_ms()],
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn store() -> (tempfile::TempDir, Store) {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("t.db")).unwrap();
        (dir, store)
    }

    #[test]
    fn the_database_is_in_wal_mode_and_keeps_sessions_and_events() {
        let (_dir, s) = store();
        assert_eq!(s.journal_mode().unwrap(), "wal");
        assert_eq!(s.synchronous().unwrap(), 2, "FULL: a commit is on disk when it returns");
        let study = s.upsert_study("pilot", "{}").unwrap();
        assert_eq!(s.upsert_study("pilot", "{\"v\":2}").unwrap(), study);
        let condition = s.upsert_condition(study, "a", "{}").unwrap();
        let p = s.create_participant(study, "P-1").unwrap();
        let id = s.create_session(p, condition, "instruction", "{}", 7, "abc").unwrap();
        s.append_event(id, 0, "{\"type\":\"end\"}").unwrap();
        assert!(s.append_event(id, 0, "{}").is_err(), "a repeated seq is refused");
        assert!(s.append_event(id, 2, "{}").is_err(), "a gap is refused");
        let row = s.session_by_token("abc").unwrap().unwrap();
        assert_eq!((row.id, row.seed, row.n_events, row.consent), (id, 7, 1, false));
        s.record_consent(p, "f").unwrap();
        assert!(s.session(id).unwrap().unwrap().consent);
        assert_eq!(s.sessions_per_condition(&[condition]).unwrap(), vec![1]);
        assert!(s.session_by_token("nope").unwrap().is_none());
        s.mark_ended(id).unwrap();
        assert!(s.session(id).unwrap().unwrap().ended_at_ms.is_some());
        assert!(s.replace_session_token(id, "def").unwrap());
        assert!(s.session_by_token("abc").unwrap().is_none(), "the old token is revoked");
        assert_eq!(s.session_by_token("def").unwrap().unwrap().id, id);
        assert!(!s.replace_session_token(id + 1, "x").unwrap());
        assert_eq!(s.setting("k").unwrap(), None);
        s.set_setting("k", "1").unwrap();
        s.set_setting("k", "2").unwrap();
        assert_eq!(s.setting("k").unwrap().as_deref(), Some("2"));
    }

    #[test]
    fn a_participant_s_sessions_are_numbered_as_trials() {
        let (_dir, s) = store();
        let study = s.upsert_study("pilot", "{}").unwrap();
        let (a, b) = (s.upsert_condition(study, "a", "{}").unwrap(), s.upsert_condition(study, "b", "{}").unwrap());
        let p = s.create_participant(study, "P-1").unwrap();
        let q = s.create_participant(study, "P-2").unwrap();
        assert_eq!(s.participant(study, "P-1").unwrap(), Some((p, None)), "no session yet");
        let first = s.create_session(p, a, "instruction", "{}", 1, "t1").unwrap();
        let other = s.create_session(q, a, "instruction", "{}", 2, "t2").unwrap();
        let second = s.create_session(p, b, "instruction", "{}", 3, "t3").unwrap();
        let trial = |id| s.session(id).unwrap().unwrap().trial;
        assert_eq!((trial(first), trial(other), trial(second)), (1, 1, 2));
        assert_eq!(s.participant(study, "P-1").unwrap(), Some((p, Some(b))), "the latest session's condition");
        assert_eq!(s.participant(study, "P-9").unwrap(), None);
        let other_study = s.upsert_study("other", "{}").unwrap();
        assert_eq!(s.participant(other_study, "P-1").unwrap(), None, "pseudonyms belong to their study");
    }
}
