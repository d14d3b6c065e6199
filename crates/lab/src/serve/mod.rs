//! `helplab serve`: the teaching studio's web server (axum on tokio), between the browser and
//! the pure sessions of `help_teach::session`.
//!
//! It listens on 127.0.0.1 by default and serves the pages of `web/` (embedded with
//! `include_str!`). A participant reaches only their own session, through an unguessable token
//! (128 random bits, hex; only its SHA-256 is stored); the researcher's pages and API need the
//! researcher token printed at start-up. Every browser message (websocket or POST) is checked for
//! size, shape and type (`session::parse_message`), committed to the store, then applied; a
//! refused one gets an error message and the session carries on. Live sessions are kept in
//! memory and rebuilt from the log on first use after a restart, so a session cut off by a crash
//! resumes where it stopped. Neighbours: `session` (configuration -> state machine, wire format,
//! views), `study` (study files and condition assignment), `web` (the embedded pages), `crate::store`.

pub mod aggregate;
pub mod questionnaire;
pub mod session;
pub mod study;
#[cfg(test)]
mod tests;
mod web;

use crate::bad_input::bad_input;
use crate::store::Store;
use axum::extract::rejection::StringRejection;
use axum::extract::ws::{close_code, CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::{DefaultBodyLimit, Path as UrlPath, Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use rand::RngCore as _;
use serde_json::{json, Value};
use session::{parse_message, LiveSession, SessionConfig, WireEvent, MAX_MESSAGE_BYTES};
use sha2::{Digest as _, Sha256};
use std::collections::{HashMap, VecDeque};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use study::StudyFile;

/// The setting under which the SHA-256 of the researcher token is stored.
pub const RESEARCHER_TOKEN_KEY: &str = "researcher_token_sha256";

/// The setting (then the study's name) holding the key of a study's link `/join/KEY`: not a
/// secret (a platform posts it), so it is kept as it is and printed at every start.
pub const JOIN_KEY_PREFIX: &str = "join_key:";
/// The setting (then the study's name) holding whether the study link takes arrivals: open,
/// paused or closed (open when never set).
pub const STUDY_STATE_PREFIX: &str = "study_state:";
/// What a study can be.
pub const STUDY_STATES: [&str; 3] = ["open", "paused", "closed"];

/// The recruitment platforms' URL parameters stored with a participant (Prolific's, then
/// MTurk's); the first of `PROLIFIC_PID` and `workerId` given names the participant.
pub const PLATFORM_PARAMETERS: [&str; 6] =
    ["PROLIFIC_PID", "STUDY_ID", "SESSION_ID", "workerId", "assignmentId", "hitId"];

/// Whether a study link takes arrivals now (`open`, `paused`, `closed`).
pub fn study_state(store: &Store, study: &str) -> anyhow::Result<String> {
    Ok(store.setting(&format!("{STUDY_STATE_PREFIX}{study}"))?.unwrap_or_else(|| "open".into()))
}

/// Refused messages (bad JSON, unknown type, out of range, out of place) a session may send in
/// [`REFUSAL_WINDOW`] before the server refuses everything it sends, unstored, until the window
/// has passed: a page stuck in a loop cannot fill the log.
pub const MAX_REFUSALS: usize = 30;
/// The window of [`MAX_REFUSALS`].
pub const REFUSAL_WINDOW: Duration = Duration::from_secs(60);

/// The largest request body read; a body over [`MAX_MESSAGE_BYTES`] gets a JSON error (413), as
/// one over this does.
const MAX_FRAME_BYTES: usize = 64 * 1024;
/// The largest websocket message read whole: one up to this size (over [`MAX_MESSAGE_BYTES`])
/// is read to its end, so the error and the close with code 1009 reach the page before the
/// socket closes (a message cut off unread would reset the connection, code 1006).
const MAX_WS_READ_BYTES: usize = 1024 * 1024;

/// What `helplab serve` was asked for.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// Where to listen.
    pub addr: SocketAddr,
    /// The SQLite database.
    pub db: PathBuf,
    /// The study (conditions, consent).
    pub study: StudyFile,
    /// The researcher token (random when `None`).
    pub researcher_token: Option<String>,
    /// Where to write a new researcher token (readable by its owner only) instead of printing
    /// it, so that it never reaches a service's log (`serve --token-file`).
    pub token_file: Option<PathBuf>,
}

/// Writes `token` to `path` (replacing it), readable and writable by its owner only.
pub fn write_token_file(path: &Path, token: &str) -> anyhow::Result<()> {
    use std::io::Write as _;
    let cannot = |e: std::io::Error| bad_input(format!("cannot write the token file {}: {e}", path.display()));
    let mut options = std::fs::OpenOptions::new();
    options.write(true).create(true).truncate(true);
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::mode(&mut options, 0o600);
    let mut file = options.open(path).map_err(cannot)?;
    // A file that was there keeps its mode through `open`: set it.
    #[cfg(unix)]
    file.set_permissions(std::os::unix::fs::PermissionsExt::from_mode(0o600)).map_err(cannot)?;
    file.write_all(format!("{token}\n").as_bytes()).map_err(cannot)?;
    Ok(())
}

/// 128 random bits from the operating system, as 32 hex digits.
pub fn new_token() -> String {
    let mut bytes = [0u8; 16];
    rand::rngs::OsRng.fill_bytes(&mut bytes);
    hex(&bytes)
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The SHA-256 of a token, as stored.
pub fn token_hash(token: &str) -> String {
    hex(&Sha256::digest(token.as_bytes()))
}

struct ConditionEntry {
    id: i64,
    name: String,
    config: SessionConfig,
}

/// The server's shared state.
struct App {
    store: Mutex<Store>,
    live: Mutex<HashMap<i64, Arc<Mutex<Live>>>>,
    refusals: Mutex<HashMap<i64, VecDeque<Instant>>>,
    study_id: i64,
    study_name: String,
    consent: Option<String>,
    conditions: Vec<ConditionEntry>,
    questionnaires: Vec<questionnaire::Questionnaire>,
    /// Origins besides the server's own whose pages may open a websocket.
    allowed_origins: Vec<String>,
    recruitment: study::Recruitment,
    completion: study::Completion,
    /// A within-subject design's orders (indices into `conditions`); empty between subjects.
    orders: Vec<Vec<usize>>,
    /// The key of the study link `/join/KEY`.
    join_key: String,
    /// The address people reach the studio at, if the study file gives one.
    public_url: Option<String>,
    /// The path prefix everything is served under (empty: the root).
    base: String,
    /// Held while the server runs: a second server on the same database refuses to start.
    _lock: Mutex<DatabaseLock>,
}

/// What a running server holds on its database: the lock file beside it (which names the
/// holder for every path that resolves to the same name) and an OS lock on the database file
/// itself (which catches every other path to the same file, a hard link included).
#[derive(Debug)]
struct DatabaseLock {
    _beside: rusqlite::Connection,
    _file: std::fs::File,
}

/// A live session and the connection that began its demonstration in progress, if any (kept in
/// memory only: after a restart nobody owns it, and the first page to connect interrupts it).
struct Live {
    session: LiveSession,
    owner: Option<u64>,
}

type Shared = Arc<App>;

/// Websocket connections, numbered from 1 (0 is no connection: an HTTP request).
static CONNECTIONS: AtomicU64 = AtomicU64::new(1);

/// A refused request: its status and what was wrong, in the same words over HTTP (a JSON body)
/// and over the websocket (a JSON message).
#[derive(Debug)]
pub struct ApiError {
    status: StatusCode,
    message: String,
}

impl ApiError {
    fn json(&self) -> Value {
        json!({"ok": false, "error": self.message, "status": self.status.as_u16()})
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (self.status, Json(self.json())).into_response()
    }
}

/// A JSON error answer.
fn error(status: StatusCode, message: impl Into<String>) -> ApiError {
    ApiError { status, message: message.into() }
}

fn internal(e: impl std::fmt::Display) -> ApiError {
    error(StatusCode::INTERNAL_SERVER_ERROR, format!("server error: {e}"))
}

/// The lock file beside a database: beside the database's own file, whatever path names it (a
/// symlink, a relative path, `..`), so that every path to one database names one lock.
pub fn lock_path(db: &Path) -> PathBuf {
    let real = std::fs::canonicalize(db).unwrap_or_else(|_| {
        // Not created yet: its directory resolved, its name as given.
        let dir = db.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        match (std::fs::canonicalize(dir), db.file_name()) {
            (Ok(dir), Some(name)) => dir.join(name),
            _ => db.to_path_buf(),
        }
    });
    let mut name = real.into_os_string();
    name.push(".lock");
    PathBuf::from(name)
}

/// Takes the database's lock file, or says that another server holds it. The lock is a small
/// SQLite file kept exclusively locked (`locking_mode = EXCLUSIVE`, after one write) by an open
/// connection for as long as the server runs; it goes with the process, even on kill -9.
/// The holder writes its process id beside the lock (`DB.lock.pid`), so that a refused second
/// server can name it (the locked file itself cannot be read).
fn take_lock(db: &Path) -> anyhow::Result<DatabaseLock> {
    let path = lock_path(db);
    let mut pid_name = path.clone().into_os_string();
    pid_name.push(".pid");
    let pid_path = PathBuf::from(pid_name);
    let held = || {
        let holder = std::fs::read_to_string(&pid_path)
            .ok()
            .and_then(|t| t.trim().parse::<u32>().ok())
            .map_or_else(|| "helplab serve".to_string(), |pid| format!("helplab serve, process {pid},"));
        bad_input(format!(
            "the database {} is in use by another studio server ({holder} holds the lock {}): stop it first, or give another --db",
            db.display(),
            path.display()
        ))
    };
    let conn = rusqlite::Connection::open(&path)
        .map_err(|e| bad_input(format!("cannot open the lock file {}: {e}", path.display())))?;
    conn.busy_timeout(Duration::ZERO)?;
    let taken = conn.execute_batch(&format!(
        "PRAGMA locking_mode = EXCLUSIVE; BEGIN EXCLUSIVE;
         CREATE TABLE IF NOT EXISTS holder (process INTEGER NOT NULL); DELETE FROM holder;
         INSERT INTO holder VALUES ({}); COMMIT;",
        std::process::id()
    ));
    match taken {
        Ok(()) => {
            let file = lock_database_file(db)?;
            crate::files::write_atomic(&pid_path, format!("{}\n", std::process::id()).as_bytes())?;
            Ok(DatabaseLock { _beside: conn, _file: file })
        }
        Err(rusqlite::Error::SqliteFailure(e, _))
            if matches!(e.code, rusqlite::ErrorCode::DatabaseBusy | rusqlite::ErrorCode::DatabaseLocked) =>
        {
            Err(held())
        }
        Err(e) => Err(bad_input(format!("cannot lock {}: {e}", path.display()))),
    }
}

/// Takes an exclusive OS lock (`flock`) on the database file itself, creating it if it is not
/// there (an empty file is an empty SQLite database). It is advisory and separate from SQLite's
/// own byte-range locks, so the store works as before; it goes with the process, even on kill -9.
fn lock_database_file(db: &Path) -> anyhow::Result<std::fs::File> {
    let file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(db)
        .map_err(|e| bad_input(format!("cannot open the database {}: {e}", db.display())))?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => {
            let holder = lock_holder(&file)
                .map_or_else(|| "helplab serve".to_string(), |pid| format!("helplab serve, process {pid},"));
            Err(bad_input(format!(
                "the database {} is in use by another studio server ({holder} holds an OS lock on the same file under \
                 another name, e.g. a hard link): stop it first, or give another --db",
                db.display()
            )))
        }
        Err(std::fs::TryLockError::Error(e)) => Err(bad_input(format!("cannot lock {}: {e}", db.display()))),
    }
}

/// The process holding a `flock` on `file`, read from Linux's /proc/locks (`None` elsewhere, or
/// if the holder is not listed).
fn lock_holder(file: &std::fs::File) -> Option<u32> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let inode = file.metadata().ok()?.ino();
        let locks = std::fs::read_to_string("/proc/locks").ok()?;
        // "1: FLOCK  ADVISORY  WRITE 4242 fd:01:123456 0 EOF": the holder, then major:minor:inode.
        locks.lines().find_map(|line| {
            let fields: Vec<&str> = line.split_whitespace().collect();
            let (kind, pid, id) = (fields.get(1)?, fields.get(4)?, fields.get(5)?);
            (*kind == "FLOCK" && id.rsplit(':').next()?.parse::<u64>().ok()? == inode).then(|| pid.parse().ok())?
        })
    }
    #[cfg(not(unix))]
    {
        let _ = file;
        None
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A poisoned lock only means another request panicked; the data is still consistent
    // because every write to the store is one statement.
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl App {
    /// Opens the database (taking its lock) and the study. The researcher token is returned when
    /// it is new (first start, or given): afterwards only its SHA-256 is kept, in the database,
    /// so the same token works after a restart until `helplab sessions rotate-token`.
    fn open(options: &ServeOptions) -> anyhow::Result<(Self, Option<String>)> {
        let lock = take_lock(&options.db)?;
        let store = Store::open(&options.db)?;
        let definition = serde_json::to_string(
            &options.study.conditions.iter().map(|c| json!({"name": c.name, "config": c.config})).collect::<Vec<_>>(),
        )?;
        let study_id = store.upsert_study(&options.study.name, &definition)?;
        let mut conditions = Vec::new();
        for c in &options.study.conditions {
            // Each session is stored with every choice written out, so it replays as it ran.
            let config = c.config.clone().pinned();
            let id = store.upsert_condition(study_id, &c.name, &serde_json::to_string(&config)?)?;
            conditions.push(ConditionEntry { id, name: c.name.clone(), config });
        }
        let token = match (&options.researcher_token, store.setting(RESEARCHER_TOKEN_KEY)?) {
            (Some(given), _) => Some(given.clone()),
            (None, Some(_)) => None,
            (None, None) => Some(new_token()),
        };
        if let Some(token) = &token {
            store.set_setting(RESEARCHER_TOKEN_KEY, &token_hash(token))?;
        }
        let key_setting = format!("{JOIN_KEY_PREFIX}{}", options.study.name);
        let join_key = match store.setting(&key_setting)? {
            Some(key) => key,
            None => {
                let key = new_token()[..16].to_string();
                store.set_setting(&key_setting, &key)?;
                key
            }
        };
        Ok((
            Self {
                store: Mutex::new(store),
                live: Mutex::new(HashMap::new()),
                refusals: Mutex::new(HashMap::new()),
                study_id,
                study_name: options.study.name.clone(),
                consent: options.study.consent.clone(),
                conditions,
                questionnaires: options.study.questionnaires.clone(),
                // The public address's pages open websockets too (behind a proxy the Host header
                // may be the proxy's own).
                allowed_origins: options
                    .study
                    .allowed_origins
                    .iter()
                    .chain(&options.study.server.public_url)
                    .cloned()
                    .collect(),
                recruitment: options.study.recruitment.clone(),
                completion: options.study.completion.clone(),
                orders: options.study.orders.clone(),
                join_key,
                public_url: options.study.server.public_url.clone(),
                base: options.study.server.base_path.clone(),
                _lock: Mutex::new(lock),
            },
            token,
        ))
    }

    /// A new session in `condition` (or, by default, the least used one): for a new participant,
    /// or, given a pseudonym, the participant's next trial (by default in the condition of their
    /// latest session).
    fn new_session(&self, condition: Option<&str>, participant: Option<&str>) -> Result<Value, ApiError> {
        let store = lock(&self.store);
        let returning = match participant {
            Some(pseudonym) => Some(
                store
                    .participant(self.study_id, pseudonym)
                    .map_err(internal)?
                    .map(|(id, last)| (pseudonym.to_string(), id, last))
                    .ok_or_else(|| {
                        error(StatusCode::NOT_FOUND, format!("no participant {pseudonym:?} in this study"))
                    })?,
            ),
            None => None,
        };
        let previous = returning.as_ref().and_then(|(_, _, last)| *last);
        let index = match (condition, previous) {
            (Some(name), _) => self
                .conditions
                .iter()
                .position(|c| c.name == name)
                .ok_or_else(|| error(StatusCode::BAD_REQUEST, format!("no condition {name:?} in this study")))?,
            (None, Some(last)) => self.conditions.iter().position(|c| c.id == last).ok_or_else(|| {
                error(StatusCode::BAD_REQUEST, "the participant's last condition is not in this study file: name one")
            })?,
            (None, None) => {
                let ids: Vec<i64> = self.conditions.iter().map(|c| c.id).collect();
                let counts = store.sessions_per_condition(&ids).map_err(internal)?;
                (0..counts.len()).min_by_key(|&i| (counts[i], i)).unwrap_or(0)
            }
        };
        let (pseudonym, participant) = match returning {
            Some((pseudonym, id, _)) => (pseudonym, id),
            None => {
                let pseudonym = new_pseudonym();
                let id = store.create_participant(self.study_id, &pseudonym).map_err(internal)?;
                (pseudonym, id)
            }
        };
        self.open_session(&store, index, participant, &pseudonym)
    }

    /// A new session of a participant in condition `index`, with a new link.
    fn open_session(&self, store: &Store, index: usize, participant: i64, pseudonym: &str) -> Result<Value, ApiError> {
        let condition = &self.conditions[index];
        let token = new_token();
        let seed = rand::rngs::OsRng.next_u64() >> 1;
        let config = serde_json::to_string(&condition.config).map_err(internal)?;
        let id = store
            .create_session(participant, condition.id, condition.config.kind(), &config, seed, &token_hash(&token))
            .map_err(internal)?;
        let trial = store.session(id).map_err(internal)?.map_or(1, |r| r.trial);
        Ok(json!({
            "ok": true, "session": id, "participant": pseudonym, "condition": condition.name, "trial": trial,
            "study": condition.config.kind(), "token": token, "path": format!("{}/s/{token}", self.base),
        }))
    }

    /// The live session of a stored session, rebuilt from its log if need be.
    fn live(&self, row: &crate::store::SessionRow) -> Result<Arc<Mutex<Live>>, ApiError> {
        if let Some(live) = lock(&self.live).get(&row.id) {
            return Ok(live.clone());
        }
        let events = lock(&self.store).events(row.id).map_err(internal)?;
        let texts: Vec<String> = events.into_iter().map(|e| e.event).collect();
        let session = session::replay(&row.config, row.seed, &texts).map_err(internal)?;
        Ok(lock(&self.live)
            .entry(row.id)
            .or_insert_with(|| Arc::new(Mutex::new(Live { session, owner: None })))
            .clone())
    }

    fn session_row(&self, token: &str) -> Result<crate::store::SessionRow, ApiError> {
        let missing = || {
            error(
                StatusCode::NOT_FOUND,
                "no session has this link: check that it was copied whole, or ask the researcher for a new one",
            )
        };
        if token.len() != 32 || !token.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(missing());
        }
        lock(&self.store).session_by_token(&token_hash(token)).map_err(internal)?.ok_or_else(missing)
    }

    fn view(&self, token: &str) -> Result<Value, ApiError> {
        let row = self.session_row(token)?;
        let live = self.live(&row)?;
        let live = lock(&live);
        let mut view = live.session.view();
        view["participant"] = json!(row.participant);
        view["condition"] = json!(row.condition);
        view["consent_required"] = json!(self.consent.is_some() && !row.consent);
        view["consent_text"] = json!(self.consent);
        view["seq"] = json!(live.session.n_events);
        self.add_questionnaires(&mut view, &live.session);
        self.add_participation(&mut view, row.id, live.session.ended());
        Ok(view)
    }

    /// Once a session has ended: the study's questionnaires, which items it has answered, and
    /// the answer stored for each (what a reloaded form shows, and what the page confirms).
    fn add_questionnaires(&self, view: &mut Value, live: &LiveSession) {
        if live.ended() && !self.questionnaires.is_empty() {
            let stored = live.stored_answers();
            view["questionnaires"] = json!(self.questionnaires);
            view["answered"] = json!(stored.keys().collect::<Vec<_>>());
            view["stored_answers"] = Value::Object(stored);
        }
    }

    /// A page connected (connection `conn`): a demonstration another connection began, or one
    /// left in progress by a restart, is cut off; it is thrown away by an `interrupted` event in
    /// the log, and the returned notice tells the person.
    fn connected(&self, token: &str, conn: u64) -> Result<Option<String>, ApiError> {
        let row = self.session_row(token)?;
        if self.consent.is_some() && !row.consent {
            return Ok(None);
        }
        let live = self.live(&row)?;
        let mut live = lock(&live);
        self.interrupt(&row, &mut live, conn)
    }

    /// Records and applies `interrupted` if a demonstration is in progress that `conn` did not
    /// begin; returns the notice for the person.
    fn interrupt(
        &self,
        row: &crate::store::SessionRow,
        live: &mut Live,
        conn: u64,
    ) -> Result<Option<String>, ApiError> {
        let samples = live.session.in_progress();
        if samples == 0 || live.session.ended() || live.owner == Some(conn) {
            return Ok(None);
        }
        let stored = serde_json::to_string(&WireEvent::Interrupted).map_err(internal)?;
        lock(&self.store).append_event(row.id, live.session.n_events as i64, &stored).map_err(internal)?;
        live.session.apply(&WireEvent::Interrupted).map_err(internal)?;
        live.owner = None;
        Ok(Some(format!(
            "Your last demonstration was cut off (the page was reloaded, or the connection or the server was lost) \
             and was thrown away ({samples} samples): drag the grey dot again from the start."
        )))
    }

    /// Counts a refused message of session `id`; an error once it has sent too many lately.
    fn refused(&self, id: i64, count: bool) -> Result<(), ApiError> {
        let mut all = lock(&self.refusals);
        let times = all.entry(id).or_default();
        let now = Instant::now();
        while times.front().is_some_and(|t| now.duration_since(*t) > REFUSAL_WINDOW) {
            times.pop_front();
        }
        if times.len() >= MAX_REFUSALS {
            return Err(error(
                StatusCode::TOO_MANY_REQUESTS,
                format!(
                    "{MAX_REFUSALS} messages of this session were refused in the last {} s: nothing more is taken until a minute has passed",
                    REFUSAL_WINDOW.as_secs()
                ),
            ));
        }
        if count {
            times.push_back(now);
        }
        Ok(())
    }

    fn consent(&self, token: &str) -> Result<Value, ApiError> {
        let row = self.session_row(token)?;
        let Some(form) = &self.consent else {
            return Err(error(StatusCode::BAD_REQUEST, "this study has no consent form"));
        };
        if !row.consent {
            lock(&self.store).record_consent(row.participant_id, &token_hash(form)).map_err(internal)?;
        }
        Ok(json!({"ok": true}))
    }

    /// One browser message from connection `conn` (0: an HTTP request): check, commit, apply,
    /// answer. Refused messages count towards the session's limit ([`MAX_REFUSALS`]).
    fn event(&self, token: &str, text: &str, conn: u64) -> Result<Value, ApiError> {
        let row = self.session_row(token)?;
        self.refused(row.id, false)?;
        let result = self.event_of(&row, text, conn);
        let refused = match &result {
            Ok(view) => view["ok"] == json!(false),
            Err(e) => e.status.is_client_error(),
        };
        if refused {
            self.refused(row.id, true)?;
        }
        result
    }

    fn event_of(&self, row: &crate::store::SessionRow, text: &str, conn: u64) -> Result<Value, ApiError> {
        if text.len() > MAX_MESSAGE_BYTES {
            return Err(error(
                StatusCode::PAYLOAD_TOO_LARGE,
                format!("message of {} bytes is too long: at most {MAX_MESSAGE_BYTES}", text.len()),
            ));
        }
        let wire = parse_message(text).map_err(|e| error(StatusCode::BAD_REQUEST, e))?;
        if self.consent.is_some() && !row.consent {
            return Err(error(StatusCode::FORBIDDEN, "accept the consent form first"));
        }
        if let WireEvent::Answer { questionnaire, item, value, .. } = &wire {
            questionnaire::check_answer(&self.questionnaires, questionnaire, item, value)
                .map_err(|e| error(StatusCode::BAD_REQUEST, e))?;
        }
        let live = self.live(row)?;
        let mut live = lock(&live);
        if live.session.ended() && !matches!(wire, WireEvent::Answer { .. }) {
            return Err(error(StatusCode::CONFLICT, "the session has ended: nothing more is taken"));
        }
        // An answer already stored, sent again (a double click, a resend after a lost reply):
        // nothing changes and nothing is stored, so an item has one answer however often it is
        // sent; the reply says so.
        if let WireEvent::Answer { questionnaire, item, value, .. } = &wire {
            if live.session.ended() && live.session.stored_answer(questionnaire, item) == Some(value) {
                let mut view = live.session.view();
                self.add_questionnaires(&mut view, &live.session);
                view["ok"] = json!(true);
                view["unchanged"] = json!(true);
                view["seq"] = json!(live.session.n_events);
                return Ok(view);
            }
        }
        // A demonstration belongs to the page that began it: input of another page (a reload,
        // a second tab) cuts it off first, so two drags are never joined.
        let demo_input = matches!(wire, WireEvent::Sample { .. } | WireEvent::EndDemo | WireEvent::DiscardDemo { .. });
        let notice = if conn != 0 && demo_input { self.interrupt(row, &mut live, conn)? } else { None };
        let stored = serde_json::to_string(&wire).map_err(internal)?;
        let seq = live.session.n_events;
        let before = live.session.in_progress();
        // Commit before apply: the event is in the database before anything sees its effect.
        lock(&self.store).append_event(row.id, seq as i64, &stored).map_err(internal)?;
        let result = live.session.apply(&wire);
        if let (Ok(()), WireEvent::Answer { questionnaire, item, value, .. }) = (&result, &wire) {
            if questionnaire::fails_check(&self.questionnaires, questionnaire, item, value) && row.status == "active" {
                lock(&self.store).set_status(row.participant_id, "failed-check").map_err(internal)?;
            }
        }
        if before == 0 && live.session.in_progress() > 0 {
            live.owner = Some(conn);
        }
        if live.session.ended() {
            lock(&self.store).mark_ended(row.id).map_err(internal)?;
        }
        let mut view = live.session.view();
        self.add_questionnaires(&mut view, &live.session);
        self.add_participation(&mut view, row.id, live.session.ended());
        view["ok"] = json!(result.is_ok());
        view["seq"] = json!(seq);
        if let Err(e) = result {
            view["error"] = json!(e);
        }
        if let Some(notice) = notice {
            view["notice"] = json!(notice);
        }
        Ok(view)
    }

    /// Checks the researcher token against the stored SHA-256 (read each time, so a rotated
    /// token takes effect at once).
    fn check_researcher(&self, headers: &HeaderMap) -> Result<(), ApiError> {
        let given = headers
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "))
            .unwrap_or("");
        let stored = lock(&self.store).setting(RESEARCHER_TOKEN_KEY).map_err(internal)?;
        if stored.is_some_and(|hash| hash == token_hash(given)) {
            Ok(())
        } else {
            Err(error(
                StatusCode::UNAUTHORIZED,
                "the researcher token is needed (printed at the first start, or by helplab sessions rotate-token)",
            ))
        }
    }

    /// A new participant link for session `id`; the old link stops working.
    fn reissue(&self, id: i64) -> Result<Value, ApiError> {
        let token = new_token();
        let store = lock(&self.store);
        let row =
            store.session(id).map_err(internal)?.ok_or_else(|| error(StatusCode::NOT_FOUND, "no such session"))?;
        store.replace_session_token(id, &token_hash(&token)).map_err(internal)?;
        Ok(json!({
            "ok": true, "session": id, "participant": row.participant, "condition": row.condition, "trial": row.trial,
            "study": row.kind, "token": token, "path": format!("{}/s/{token}", self.base), "reissued": true,
        }))
    }

    fn sessions(&self) -> Result<Value, ApiError> {
        let rows = lock(&self.store).sessions().map_err(internal)?;
        let mut list = Vec::new();
        for row in rows {
            let live = self.live(&row)?;
            let live = &lock(&live).session;
            list.push(json!({
                "id": row.id, "participant": row.participant, "study_name": row.study, "condition": row.condition,
                "study": row.kind, "created_at_ms": row.created_at_ms, "ended_at_ms": row.ended_at_ms,
                "events": row.n_events, "consent": row.consent, "trial": row.trial,
                "identifiers": row.identifiers, "status": row.status, "order": row.order, "position": row.position,
                "metrics": live.metrics(), "curve": live.curve(),
            }));
        }
        let conditions: Vec<&str> = self.conditions.iter().map(|c| c.name.as_str()).collect();
        let state = study_state(&lock(&self.store), &self.study_name).map_err(internal)?;
        Ok(json!({"ok": true, "study": self.study_name, "sessions": list, "conditions": conditions,
                  "state": state, "join_path": format!("{}/join/{}", self.base, self.join_key), "public_url": self.public_url}))
    }

    /// Performance against interactions by kind, across the participants of each condition,
    /// and the questionnaires' answers summarised per condition.
    fn aggregate(&self) -> Result<Value, ApiError> {
        let sessions = self.progress()?;
        Ok(
            json!({"ok": true, "charts": aggregate::aggregate(&sessions), "questionnaires": questionnaire::summarise(&sessions)}),
        )
    }

    fn progress(&self) -> Result<Vec<aggregate::SessionProgress>, ApiError> {
        let rows = lock(&self.store).sessions().map_err(internal)?;
        let mut sessions = Vec::with_capacity(rows.len());
        for row in rows {
            let live = self.live(&row)?;
            sessions.push(aggregate::SessionProgress::of(&row, &lock(&live).session));
        }
        Ok(sessions)
    }

    fn charts(&self) -> Result<Vec<aggregate::KindChart>, ApiError> {
        Ok(aggregate::aggregate(&self.progress()?))
    }

    /// The view of session `id` after its first `at` stored events (replayed from the log), for
    /// the researcher's replay page: what the participant saw then, with the event that led
    /// there and whether the session took it.
    fn replay_view(&self, id: i64, at: Option<usize>) -> Result<Value, ApiError> {
        let (row, events) = {
            let store = lock(&self.store);
            let row =
                store.session(id).map_err(internal)?.ok_or_else(|| error(StatusCode::NOT_FOUND, "no such session"))?;
            (row, store.events(id).map_err(internal)?)
        };
        let n = events.len();
        let at = at.unwrap_or(n);
        if at > n {
            return Err(error(StatusCode::BAD_REQUEST, format!("at = {at}: the session has {n} events (0 to {n})")));
        }
        let texts: Vec<String> = events.iter().take(at.saturating_sub(1)).map(|e| e.event.clone()).collect();
        let mut live = session::replay(&row.config, row.seed, &texts).map_err(internal)?;
        let last = match events.get(at.wrapping_sub(1)).filter(|_| at > 0) {
            Some(e) => {
                let wire: session::WireEvent = serde_json::from_str(&e.event).map_err(internal)?;
                let result = live.apply(&wire);
                json!({"seq": e.seq, "at_ms": e.at_ms, "event": serde_json::from_str::<Value>(&e.event).map_err(internal)?,
                       "accepted": result.is_ok(), "error": result.err()})
            }
            None => Value::Null,
        };
        let mut view = live.view();
        view["ok"] = json!(true);
        view["participant"] = json!(row.participant);
        view["condition"] = json!(row.condition);
        view["replay"] = json!({"session": id, "at": at, "n_events": n, "last": last, "trial": row.trial});
        Ok(view)
    }

    fn events_of(&self, id: i64) -> Result<Value, ApiError> {
        let store = lock(&self.store);
        if store.session(id).map_err(internal)?.is_none() {
            return Err(error(StatusCode::NOT_FOUND, "no such session"));
        }
        let events = store.events(id).map_err(internal)?;
        Ok(json!({"ok": true, "events": events}))
    }
}

/// What an arrival through the study link gets.
#[derive(Debug)]
enum Joined {
    /// A new participant and session: go to its page.
    Start(String),
    /// The participant had begun: a page saying so, with a new link to their unfinished session.
    Resume(String),
    /// A page saying why not (the study is paused, closed or full; the participant took part).
    Refused(StatusCode, &'static str, String),
}

fn new_pseudonym() -> String {
    format!("P-{}", &new_token()[..10])
}

impl App {
    /// The platform's identifiers in a study link's parameters, as stored (given, or SHA-256
    /// when the study says so), and the one naming the participant (`PARAM:value`).
    fn identifiers(&self, query: &HashMap<String, String>) -> Result<(Option<String>, Value), ApiError> {
        let custom = self.recruitment.id_parameter.as_deref();
        let mut stored = serde_json::Map::new();
        for name in PLATFORM_PARAMETERS.iter().copied().chain(custom) {
            let Some(value) = query.get(name).map(|v| v.trim()).filter(|v| !v.is_empty()) else { continue };
            if value.len() > 128 || value.chars().any(char::is_control) {
                return Err(error(StatusCode::BAD_REQUEST, format!("the link's {name} is not an identifier")));
            }
            let value = if self.recruitment.hash_identifiers { token_hash(value) } else { value.to_string() };
            stored.insert(name.to_string(), json!(value));
        }
        let id = custom
            .into_iter()
            .chain(["PROLIFIC_PID", "workerId"])
            .find_map(|name| stored.get(name).and_then(Value::as_str).map(|v| format!("{name}:{v}")));
        Ok((id, if stored.is_empty() { Value::Null } else { Value::Object(stored) }))
    }

    /// An arrival through the study link `/join/KEY` with the platform's parameters.
    fn join(&self, key: &str, query: &HashMap<String, String>) -> Result<Joined, ApiError> {
        if key != self.join_key {
            return Err(error(StatusCode::NOT_FOUND, "no study has this link"));
        }
        let (platform_id, identifiers) = self.identifiers(query)?;
        let store = lock(&self.store);
        if let Some(id) = &platform_id {
            if let Some(participant) = store.participant_by_platform_id(self.study_id, id).map_err(internal)? {
                return self.rejoin(&store, participant);
            }
        }
        match study_state(&store, &self.study_name).map_err(internal)?.as_str() {
            "paused" => {
                return Ok(Joined::Refused(
                    StatusCode::SERVICE_UNAVAILABLE,
                    "The study is paused",
                    "The study takes no new participants at the moment. Please try again later.".into(),
                ))
            }
            "closed" => {
                return Ok(Joined::Refused(
                    StatusCode::GONE,
                    "The study is over",
                    "The study is closed: it takes no more participants. Thank you for your interest.".into(),
                ))
            }
            _ => {}
        }
        let full = || {
            Joined::Refused(
                StatusCode::GONE,
                "The study is full",
                "The study has all the participants it needs. Thank you for your interest.".into(),
            )
        };
        let cap = self.recruitment.cap_per_condition.map(i64::from);
        let ids: Vec<i64> = self.conditions.iter().map(|c| c.id).collect();
        let (everyone, per_condition) = store.participants_per_condition(self.study_id, &ids).map_err(internal)?;
        let (index, order) = if self.orders.is_empty() {
            let counts = store.sessions_per_condition(&ids).map_err(internal)?;
            let room = (0..counts.len()).filter(|&i| cap.is_none_or(|cap| per_condition[i] < cap));
            match room.min_by_key(|&i| (counts[i], i)) {
                Some(i) => (i, Vec::new()),
                None => return Ok(full()),
            }
        } else {
            // Every participant does every condition: the cap is on participants.
            if cap.is_some_and(|cap| everyone >= cap) {
                return Ok(full());
            }
            let k = store.ordered_participants(self.study_id).map_err(internal)? as usize;
            let order = &self.orders[k % self.orders.len()];
            (order[0], order.iter().map(|&i| self.conditions[i].name.clone()).collect::<Vec<_>>())
        };
        let pseudonym = new_pseudonym();
        let participant = store
            .add_participant(
                self.study_id,
                &crate::store::NewParticipant {
                    pseudonym: &pseudonym,
                    platform_id: platform_id.as_deref(),
                    identifiers: Some(&identifiers).filter(|v| !v.is_null()),
                    order: &order,
                },
            )
            .map_err(internal)?;
        let started = self.open_session(&store, index, participant, &pseudonym)?;
        Ok(Joined::Start(started["path"].as_str().unwrap_or_default().to_string()))
    }

    /// A participant arriving again: their unfinished session (with a new link: the old one
    /// stops working), their next condition, or a page saying they have taken part.
    fn rejoin(&self, store: &Store, participant: i64) -> Result<Joined, ApiError> {
        let sessions = store.sessions_of(participant).map_err(internal)?;
        let Some(last) = sessions.last() else {
            return Err(error(StatusCode::CONFLICT, "this participant has no session: ask the researcher"));
        };
        let path = if let Some(unfinished) = sessions.iter().find(|r| r.ended_at_ms.is_none()) {
            let token = new_token();
            store.replace_session_token(unfinished.id, &token_hash(&token)).map_err(internal)?;
            format!("{}/s/{token}", self.base)
        } else if self.next_condition(last).is_some() {
            self.next_session(store, last)?
        } else {
            return Ok(Joined::Refused(
                StatusCode::CONFLICT,
                "You have already taken part",
                "This study has already been done under your identifier, and each person takes part once. Thank you!"
                    .into(),
            ));
        };
        Ok(Joined::Resume(path))
    }

    /// The condition a within-subject participant does after `row`'s (its index), if any: none
    /// between subjects, at the end of the order, or after a failed check that ends the study.
    fn next_condition(&self, row: &crate::store::SessionRow) -> Option<anyhow::Result<usize>> {
        let failed = row.status == "failed-check" && self.completion.end_on_failed_check;
        let next = row.order.get(row.position?).filter(|_| !failed)?;
        Some(
            self.conditions
                .iter()
                .position(|c| &c.name == next)
                .ok_or_else(|| anyhow::anyhow!("the condition {next:?} of this participant is not in the study file")),
        )
    }

    /// The page of the participant's session in the condition after `row`'s: made now, or, if
    /// it was made already, given a new link.
    fn next_session(&self, store: &Store, row: &crate::store::SessionRow) -> Result<String, ApiError> {
        let index = match self.next_condition(row) {
            Some(index) => index.map_err(internal)?,
            None => return Err(error(StatusCode::CONFLICT, "this participant has no condition after this one")),
        };
        let existing = store.sessions_of(row.participant_id).map_err(internal)?;
        let name = &self.conditions[index].name;
        if let Some(made) = existing.iter().find(|r| &r.condition == name) {
            let token = new_token();
            store.replace_session_token(made.id, &token_hash(&token)).map_err(internal)?;
            return Ok(format!("{}/s/{token}", self.base));
        }
        let started = self.open_session(store, index, row.participant_id, &row.participant)?;
        Ok(started["path"].as_str().unwrap_or_default().to_string())
    }

    /// `POST /api/s/TOKEN/next`: once a session has ended, the page of the next condition.
    fn next(&self, token: &str) -> Result<Value, ApiError> {
        let row = self.session_row(token)?;
        if row.ended_at_ms.is_none() {
            return Err(error(StatusCode::CONFLICT, "this part of the study has not ended yet"));
        }
        let path = self.next_session(&lock(&self.store), &row)?;
        Ok(json!({"ok": true, "path": path}))
    }

    /// Where the participant is in the study, for the page: the part (`position` of `of`),
    /// whether a next part follows, and, once they are done, the completion code and address.
    fn add_participation(&self, view: &mut Value, row_id: i64, ended: bool) {
        let Ok(Some(row)) = lock(&self.store).session(row_id) else { return };
        let failed_end = row.status == "failed-check" && self.completion.end_on_failed_check;
        let next = self.next_condition(&row).is_some();
        let done = (ended && !next) || failed_end;
        if done && row.status == "active" {
            let _ = lock(&self.store).set_status(row.participant_id, "completed");
        }
        let outcome = if row.status == "failed-check" { "failed-check" } else { "completed" };
        // A study with nothing to hand out and no parts says nothing more than its end.
        let shown = done && (self.completion != study::Completion::default() || !row.order.is_empty());
        view["participation"] = json!({
            "position": row.position, "of": row.order.len(), "next": ended && next,
            "completion": if shown { self.completion.for_outcome(outcome) } else { Value::Null },
        });
    }

    /// Deletes a participant and all of their data; their live sessions are dropped.
    fn delete_participant(&self, participant: i64, reason: &str) -> Result<crate::store::Deleted, ApiError> {
        let mut store = lock(&self.store);
        let ids: Vec<i64> = store.sessions_of(participant).map_err(internal)?.iter().map(|r| r.id).collect();
        let deleted = store.delete_participant(participant, reason).map_err(internal)?;
        let mut live = lock(&self.live);
        for id in ids {
            live.remove(&id);
            lock(&self.refusals).remove(&id);
        }
        Ok(deleted)
    }

    /// `POST /api/s/TOKEN/withdraw`: the participant leaves; everything of theirs is deleted.
    fn withdraw(&self, token: &str) -> Result<Value, ApiError> {
        let row = self.session_row(token)?;
        let deleted = self.delete_participant(row.participant_id, "withdrawn")?;
        Ok(
            json!({"ok": true, "withdrawn": true, "deleted": deleted, "completion": self.completion.for_outcome("withdrawn")}),
        )
    }

    /// The researcher deletes the participant of session `id`.
    fn delete_of_session(&self, id: i64) -> Result<Value, ApiError> {
        let row = lock(&self.store)
            .session(id)
            .map_err(internal)?
            .ok_or_else(|| error(StatusCode::NOT_FOUND, "no such session"))?;
        let deleted = self.delete_participant(row.participant_id, "researcher")?;
        Ok(json!({"ok": true, "deleted": deleted}))
    }

    /// Opens, pauses or closes the study link.
    fn set_study_state(&self, state: &str) -> Result<Value, ApiError> {
        if !STUDY_STATES.contains(&state) {
            return Err(error(StatusCode::BAD_REQUEST, format!("state = {state:?}: give open, paused or closed")));
        }
        lock(&self.store).set_setting(&format!("{STUDY_STATE_PREFIX}{}", self.study_name), state).map_err(internal)?;
        Ok(json!({"ok": true, "state": state}))
    }
}

async fn blocking<F>(f: F) -> Response
where
    F: FnOnce() -> Result<Value, ApiError> + Send + 'static,
{
    match tokio::task::spawn_blocking(f).await {
        Ok(Ok(v)) => Json(v).into_response(),
        Ok(Err(e)) => e.into_response(),
        Err(e) => internal(e).into_response(),
    }
}

/// [`blocking`], for the researcher's API: refused without the researcher token.
async fn as_researcher<F>(app: Shared, headers: HeaderMap, f: F) -> Response
where
    F: FnOnce(&App) -> Result<Value, ApiError> + Send + 'static,
{
    blocking(move || {
        app.check_researcher(&headers)?;
        f(&app)
    })
    .await
}

/// A request body, or a JSON error saying why it was not read (413 when it is too long).
fn body_text(body: Result<String, StringRejection>) -> Result<String, ApiError> {
    body.map_err(|e| match e.status() {
        StatusCode::PAYLOAD_TOO_LARGE => {
            error(StatusCode::PAYLOAD_TOO_LARGE, format!("the message is too long: at most {MAX_MESSAGE_BYTES} bytes"))
        }
        status => error(status, format!("bad request: {}", e.body_text())),
    })
}

fn page(html: &'static str) -> Response {
    ([(header::CACHE_CONTROL, "no-store"), (header::X_FRAME_OPTIONS, "DENY")], Html(html)).into_response()
}

/// A page for a person that says what went wrong (a mistyped link, a missing page).
fn message_page(status: StatusCode, title: &str, text: &str) -> Response {
    (status, [(header::CACHE_CONTROL, "no-store")], Html(web::message_page(title, text))).into_response()
}

/// The study link: a new participant and their first session (a redirect to its page), their
/// unfinished session again, or a page saying why not.
async fn join_page(
    State(app): State<Shared>,
    UrlPath(key): UrlPath<String>,
    Query(query): Query<HashMap<String, String>>,
) -> Response {
    match tokio::task::spawn_blocking(move || app.join(&key, &query)).await {
        Ok(Ok(Joined::Start(path))) => {
            (StatusCode::SEE_OTHER, [(header::LOCATION, path), (header::CACHE_CONTROL, "no-store".into())])
                .into_response()
        }
        Ok(Ok(Joined::Resume(path))) => (
            StatusCode::OK,
            [(header::CACHE_CONTROL, "no-store")],
            Html(web::message_page_with_link(
                "You have already started this study",
                "You began this study before, and each person takes part once. You can carry on where you left off.",
                Some((&path, "Continue where I left off")),
            )),
        )
            .into_response(),
        Ok(Ok(Joined::Refused(status, title, text))) => message_page(status, title, &text),
        Ok(Err(e)) if e.status == StatusCode::NOT_FOUND => message_page(
            StatusCode::NOT_FOUND,
            "This link does not lead to a study",
            "No study has this link. Check that the whole link was copied.",
        ),
        Ok(Err(e)) => message_page(e.status, "This link cannot be used", &e.message),
        Err(e) => internal(e).into_response(),
    }
}

async fn participant_page(State(app): State<Shared>, UrlPath(token): UrlPath<String>) -> Response {
    let found = tokio::task::spawn_blocking(move || app.session_row(&token).map(|r| r.kind)).await;
    match found {
        Ok(Ok(kind)) => page(web::page_for(&kind)),
        Ok(Err(e)) if e.status == StatusCode::NOT_FOUND => message_page(
            StatusCode::NOT_FOUND,
            "This link does not lead to a session",
            "No session has this link. Check that the whole link was copied (it ends in 32 letters and digits), \
             or ask the researcher for a new one: a link they have reissued no longer works.",
        ),
        Ok(Err(e)) => e.into_response(),
        Err(e) => internal(e).into_response(),
    }
}

/// Whether a websocket request comes from a page the studio serves: no `Origin` (not a
/// browser), or one whose host is the request's own `Host`, or one of the study's
/// `allowed_origins`. A page of another site cannot open a session's socket.
fn origin_allowed(headers: &HeaderMap, allowed: &[String]) -> bool {
    let Some(origin) = headers.get(header::ORIGIN) else { return true };
    let Ok(origin) = origin.to_str() else { return false };
    let host = headers.get(header::HOST).and_then(|h| h.to_str().ok());
    let own = origin.split_once("://").is_some_and(|(scheme, rest)| {
        matches!(scheme, "http" | "https") && host.is_some_and(|h| h.eq_ignore_ascii_case(rest))
    });
    own || allowed.iter().any(|a| a.eq_ignore_ascii_case(origin))
}

async fn ws_handler(
    State(app): State<Shared>,
    UrlPath(token): UrlPath<String>,
    headers: HeaderMap,
    ws: WebSocketUpgrade,
) -> Response {
    if !origin_allowed(&headers, &app.allowed_origins) {
        return error(
            StatusCode::FORBIDDEN,
            "this page's origin may not open a studio session: open the participant's link itself (or add the origin to allowed_origins in the study file)",
        )
        .into_response();
    }
    let check = {
        let app = app.clone();
        let token = token.clone();
        tokio::task::spawn_blocking(move || app.session_row(&token).map(|_| ())).await
    };
    match check {
        Ok(Ok(())) => ws
            .max_message_size(MAX_WS_READ_BYTES)
            .max_frame_size(MAX_WS_READ_BYTES)
            .on_upgrade(move |socket| ws_loop(app, token, socket)),
        Ok(Err(e)) => e.into_response(),
        Err(e) => internal(e).into_response(),
    }
}

/// One page's websocket: each message answered with the view, or with the error the HTTP API
/// gives for it (the same words); a message over [`MAX_MESSAGE_BYTES`] gets its error, then a
/// close with code 1009.
async fn ws_loop(app: Shared, token: String, mut socket: WebSocket) {
    let conn = CONNECTIONS.fetch_add(1, Ordering::Relaxed);
    let mut notice = {
        let (app, token) = (app.clone(), token.clone());
        tokio::task::spawn_blocking(move || app.connected(&token, conn)).await.ok().and_then(Result::ok).flatten()
    };
    while let Some(received) = socket.recv().await {
        let message = match received {
            Ok(message) => message,
            // Over [`MAX_WS_READ_BYTES`]: the websocket layer stops reading it; the page still gets
            // the error and the close with code 1009 that a message over the 4 KB limit gets.
            Err(e) if is_too_long(&e) => {
                let too_long =
                    format!("message of more than {MAX_WS_READ_BYTES} bytes is too long: at most {MAX_MESSAGE_BYTES}");
                refuse_too_long(&mut socket, too_long).await;
                break;
            }
            Err(_) => break,
        };
        let text = match message {
            Message::Text(t) => t,
            Message::Close(_) => break,
            Message::Binary(_) => {
                let reply = error(StatusCode::BAD_REQUEST, "send text (JSON) messages").json();
                if socket.send(Message::Text(reply.to_string())).await.is_err() {
                    break;
                }
                continue;
            }
            _ => continue,
        };
        if text.len() > MAX_MESSAGE_BYTES {
            let too_long = format!("message of {} bytes is too long: at most {MAX_MESSAGE_BYTES}", text.len());
            refuse_too_long(&mut socket, too_long).await;
            break;
        }
        let (app, token) = (app.clone(), token.clone());
        let reply = tokio::task::spawn_blocking(move || {
            // `{"type":"view"}` asks for the view (in any JSON spelling: spaces are no error).
            if text.len() < 64 && serde_json::from_str::<Value>(&text).is_ok_and(|v| v == json!({"type": "view"})) {
                app.view(&token)
            } else {
                app.event(&token, &text, conn)
            }
        })
        .await;
        let mut reply = match reply {
            Ok(Ok(v)) => v,
            Ok(Err(e)) => e.json(),
            Err(e) => internal(e).json(),
        };
        if let Some(text) = notice.take() {
            reply["notice"] = json!(text);
        }
        if socket.send(Message::Text(reply.to_string())).await.is_err() {
            break;
        }
    }
}

/// Answers an over-long websocket message with its JSON error (413) and closes with 1009.
async fn refuse_too_long(socket: &mut WebSocket, message: String) {
    let reply = error(StatusCode::PAYLOAD_TOO_LARGE, message).json();
    let _ = socket.send(Message::Text(reply.to_string())).await;
    let close = CloseFrame {
        code: close_code::SIZE,
        reason: format!("message too long: at most {MAX_MESSAGE_BYTES} bytes").into(),
    };
    let _ = socket.send(Message::Close(Some(close))).await;
}

/// Whether a websocket error is a message or frame over the size limit.
fn is_too_long(e: &axum::Error) -> bool {
    let mut source: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(err) = source {
        let text = err.to_string();
        if text.contains("Space limit exceeded") || text.contains("too long") || text.contains("too big") {
            return true;
        }
        source = err.source();
    }
    false
}

/// A participant's POST without a body, answered by `f` with the session's token.
fn participant_action(f: fn(&App, &str) -> Result<Value, ApiError>) -> axum::routing::MethodRouter<Shared> {
    post(move |State(app): State<Shared>, UrlPath(token): UrlPath<String>| async move {
        blocking(move || f(&app, &token)).await
    })
}

/// A researcher's POST without a body about session `id`, answered by `f`.
fn researcher_action(f: fn(&App, i64) -> Result<Value, ApiError>) -> axum::routing::MethodRouter<Shared> {
    post(move |State(app): State<Shared>, headers: HeaderMap, UrlPath(id): UrlPath<i64>| async move {
        as_researcher(app, headers, move |app| f(app, id)).await
    })
}

/// The Content-Security-Policy of every answer: scripts, styles, connections (the websocket)
/// only from the studio's own address; inline `style` attributes allowed (the pages set a few),
/// inline scripts not; no framing, no `<base>`, forms only to the studio.
pub const CONTENT_SECURITY_POLICY: &str = "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; \
     img-src 'self' data: blob:; connect-src 'self'; frame-ancestors 'none'; base-uri 'self'; form-action 'self'";

/// The security headers every answer carries (pages, scripts, the API, errors).
async fn security_headers(mut response: Response) -> Response {
    let headers = response.headers_mut();
    headers.insert(header::CONTENT_SECURITY_POLICY, header::HeaderValue::from_static(CONTENT_SECURITY_POLICY));
    headers.insert(header::REFERRER_POLICY, header::HeaderValue::from_static("no-referrer"));
    headers.insert(header::X_CONTENT_TYPE_OPTIONS, header::HeaderValue::from_static("nosniff"));
    response
}

/// The routes, under the study's path prefix when it has one (outside it, nothing is served),
/// every HTML page told its base address.
fn router(app: Shared) -> Router {
    let base = app.base.clone();
    let routes = routes(app);
    // Nested, `PREFIX` is the landing page; `PREFIX/` is too, as people type it.
    let routes = if base.is_empty() {
        routes
    } else {
        Router::new().route(&format!("{base}/"), get(|| async { page(web::INDEX) })).nest(&base, routes)
    };
    routes.layer(axum::middleware::map_response_with_state(Arc::<str>::from(format!("{base}/")), add_base))
}

/// Adds `<base href="PREFIX/">` to an HTML page, so the pages' relative addresses (assets, API,
/// websocket) resolve under the path prefix from every page's depth.
async fn add_base(State(href): State<Arc<str>>, response: Response) -> Response {
    let html = response
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|t| t.starts_with("text/html"));
    if !html {
        return response;
    }
    let (mut parts, body) = response.into_parts();
    let Ok(bytes) = axum::body::to_bytes(body, 1 << 20).await else {
        return StatusCode::INTERNAL_SERVER_ERROR.into_response();
    };
    let page = String::from_utf8_lossy(&bytes).replacen("<head>", &format!("<head><base href=\"{href}\">"), 1);
    parts.headers.remove(header::CONTENT_LENGTH);
    Response::from_parts(parts, axum::body::Body::from(page))
}

/// The routes at the root.
fn routes(app: Shared) -> Router {
    Router::new()
        .route("/", get(|| async { page(web::INDEX) }))
        .route("/static/:file", get(|UrlPath(file): UrlPath<String>| async move { web::asset(&file) }))
        .route("/s/:token", get(participant_page))
        .route("/ws/:token", get(ws_handler))
        .route(
            "/api/s/:token/view",
            get(|State(app): State<Shared>, UrlPath(token): UrlPath<String>| async move {
                blocking(move || app.view(&token)).await
            }),
        )
        .route("/api/s/:token/consent", participant_action(App::consent))
        .route(
            "/api/s/:token/event",
            post(
                |State(app): State<Shared>,
                 UrlPath(token): UrlPath<String>,
                 body: Result<String, StringRejection>| async move {
                    blocking(move || app.event(&token, &body_text(body)?, 0)).await
                },
            ),
        )
        .route("/join/:key", get(join_page))
        .route("/api/s/:token/next", participant_action(App::next))
        .route("/api/s/:token/withdraw", participant_action(App::withdraw))
        .route("/researcher", get(|| async { page(web::RESEARCHER) }))
        .route("/api/r/sessions/:id/delete", researcher_action(App::delete_of_session))
        .route(
            "/api/r/study/:state",
            post(|State(app): State<Shared>, headers: HeaderMap, UrlPath(state): UrlPath<String>| async move {
                as_researcher(app, headers, move |app| app.set_study_state(&state)).await
            }),
        )
        .route(
            "/api/r/sessions",
            get(|State(app): State<Shared>, headers: HeaderMap| async move {
                as_researcher(app, headers, move |app| app.sessions()).await
            }),
        )
        .route(
            "/api/r/aggregate",
            get(|State(app): State<Shared>, headers: HeaderMap| async move {
                as_researcher(app, headers, move |app| app.aggregate()).await
            }),
        )
        .route(
            "/api/r/aggregate.csv",
            get(|State(app): State<Shared>, headers: HeaderMap| async move {
                let csv = tokio::task::spawn_blocking(move || {
                    app.check_researcher(&headers)?;
                    app.charts().map(|c| aggregate::to_csv(&c))
                })
                .await;
                match csv {
                    Ok(Ok(text)) => ([(header::CONTENT_TYPE, "text/csv; charset=utf-8")], text).into_response(),
                    Ok(Err(e)) => e.into_response(),
                    Err(e) => internal(e).into_response(),
                }
            }),
        )
        // The same loader page for every id: without the token it says nothing of which
        // sessions exist. With it, the loader asks the API for the session's study and opens
        // the participant page of that study in replay mode.
        .route("/researcher/replay/:id", get(|| async { page(web::REPLAY) }))
        .route(
            "/researcher/replay/:id/:kind",
            get(|UrlPath((_, kind)): UrlPath<(String, String)>| async move {
                match web::study_page(&kind) {
                    Some(html) => page(html),
                    None => message_page(StatusCode::NOT_FOUND, "No such page", "This replay link is not whole."),
                }
            }),
        )
        .route(
            "/api/r/sessions/:id/view",
            get(
                |State(app): State<Shared>,
                 headers: HeaderMap,
                 UrlPath(id): UrlPath<i64>,
                 Query(query): Query<HashMap<String, String>>| async move {
                    as_researcher(app, headers, move |app| {
                        let at = match query.get("at") {
                            None => None,
                            Some(text) => Some(text.parse::<usize>().map_err(|_| {
                                error(
                                    StatusCode::BAD_REQUEST,
                                    format!("at = {text:?}: give the number of events, 0 or more"),
                                )
                            })?),
                        };
                        app.replay_view(id, at)
                    })
                    .await
                },
            ),
        )
        .route(
            "/api/r/sessions/:id/events",
            get(|State(app): State<Shared>, headers: HeaderMap, UrlPath(id): UrlPath<i64>| async move {
                as_researcher(app, headers, move |app| app.events_of(id)).await
            }),
        )
        .route("/api/r/sessions/:id/link", researcher_action(App::reissue))
        .route(
            "/api/r/participants",
            post(|State(app): State<Shared>, headers: HeaderMap, body: Result<String, StringRejection>| async move {
                as_researcher(app, headers, move |app| {
                    let body = body_text(body)?;
                    let v: Value = if body.trim().is_empty() {
                        Value::Null
                    } else {
                        serde_json::from_str(&body)
                            .map_err(|e| error(StatusCode::BAD_REQUEST, format!("bad request: {e}")))?
                    };
                    let name = |key: &str| match v.get(key) {
                        None | Some(Value::Null) => Ok(None),
                        Some(Value::String(s)) => Ok(Some(s.clone())),
                        Some(_) => Err(error(StatusCode::BAD_REQUEST, format!("{key} must be a name"))),
                    };
                    let (condition, participant) = (name("condition")?, name("participant")?);
                    app.new_session(condition.as_deref(), participant.as_deref())
                })
                .await
            }),
        )
        .fallback(|uri: axum::http::Uri| async move {
            let path = uri.path();
            if path.starts_with("/api/") || path.starts_with("/ws/") || path.starts_with("/static/") {
                error(StatusCode::NOT_FOUND, "not found").into_response()
            } else {
                message_page(
                    StatusCode::NOT_FOUND,
                    "No such page",
                    "Nothing is at this address. If you were given a link, check that it was copied whole.",
                )
            }
        })
        // Bodies up to a frame are read, so that an over-long message is refused (413, in JSON)
        // by the same check as over the websocket and counts towards its session's refusals.
        .layer(DefaultBodyLimit::max(MAX_FRAME_BYTES))
        .layer(axum::middleware::map_response(security_headers))
        .with_state(app)
}

/// A server running in the background (for tests), stopped when dropped.
#[cfg(test)]
pub struct Running {
    /// Where it listens.
    pub addr: SocketAddr,
    /// The researcher token (empty when the database already had one).
    pub researcher_token: String,
    /// The key of the study link `/join/KEY`.
    pub join_key: String,
    app: Shared,
    shutdown: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

#[cfg(test)]
impl Drop for Running {
    fn drop(&mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    Ok(tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build()?)
}

/// Starts a server on its own thread and returns once it listens.
#[cfg(test)]
pub fn start(options: &ServeOptions) -> anyhow::Result<Running> {
    let (app, token) = App::open(options)?;
    let rt = runtime()?;
    let listener = rt
        .block_on(tokio::net::TcpListener::bind(options.addr))
        .map_err(|e| bad_input(format!("cannot listen on {}: {e}", options.addr)))?;
    let addr = listener.local_addr()?;
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    let app = Arc::new(app);
    let served = app.clone();
    let thread = std::thread::spawn(move || {
        rt.block_on(async move {
            let _ = axum::serve(listener, router(served))
                .with_graceful_shutdown(async move {
                    let _ = rx.await;
                })
                .await;
        });
    });
    let join_key = app.join_key.clone();
    Ok(Running {
        addr,
        researcher_token: token.unwrap_or_default(),
        join_key,
        app,
        shutdown: Some(tx),
        thread: Some(thread),
    })
}

/// `helplab serve`: runs until Ctrl-C.
pub fn serve(options: &ServeOptions) -> anyhow::Result<()> {
    if !options.addr.ip().is_loopback() && !options.study.server.behind_tls_proxy {
        eprintln!(
            "warning: listening on {}, reachable from other machines without TLS (put a TLS proxy in front, see \
             deploy/studio, and say so in the study file: [server] behind_tls_proxy = true)",
            options.addr.ip()
        );
    }
    let (app, token) = App::open(options)?;
    let rt = runtime()?;
    let listener = rt
        .block_on(tokio::net::TcpListener::bind(options.addr))
        .map_err(|e| bad_input(format!("cannot listen on {}: {e}", options.addr)))?;
    let addr = listener.local_addr()?;
    println!(
        "helplab studio listening on http://{addr}{}/ (study {:?}, database {})",
        options.study.server.base_path,
        options.study.name,
        options.db.display()
    );
    // The links people use: at the public address when the study file gives one (behind a
    // proxy), never built from a request's Host header.
    let base = format!(
        "{}{}",
        options.study.server.public_url.clone().unwrap_or_else(|| format!("http://{addr}")),
        options.study.server.base_path
    );
    println!(
        "study link: {base}/join/{} (for a platform, e.g. ?PROLIFIC_PID={{{{%PROLIFIC_PID%}}}}&STUDY_ID={{{{%STUDY_ID%}}}}&SESSION_ID={{{{%SESSION_ID%}}}})",
        app.join_key
    );
    match &token {
        Some(token) if options.token_file.is_some() => {
            let path = options.token_file.as_deref().expect("given");
            write_token_file(path, token)?;
            println!("researcher page: {base}/researcher#TOKEN, with the token written to {}", path.display());
            println!("(the token is kept hashed in the database: the same one works after a restart; keep it)");
            println!("researcher token: written to {} (owner-only), not printed", path.display());
        }
        Some(token) => {
            // The token's line comes last: scripts may stop reading there.
            println!("researcher page: {base}/researcher#{token}");
            println!("(the token is kept hashed in the database: the same one works after a restart; keep it)");
            println!("researcher token: {token}");
        }
        None => {
            println!("researcher page: {base}/researcher#TOKEN, with the token printed at the first start");
            println!(
                "researcher token: unchanged (lost it? helplab sessions rotate-token --db {} prints a new one)",
                options.db.display()
            );
        }
    }
    use std::io::Write as _;
    let _ = std::io::stdout().flush();
    let app = Arc::new(app);
    rt.block_on(async move {
        axum::serve(listener, router(app))
            .with_graceful_shutdown(async {
                let _ = tokio::signal::ctrl_c().await;
            })
            .await
    })?;
    Ok(())
}
