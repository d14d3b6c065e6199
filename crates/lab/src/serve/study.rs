//! A study file: the study's name, an optional consent form, and its conditions (which learner,
//! which instructor, what budget), from which `helplab serve` assigns each new participant a
//! condition: the one with the fewest sessions so far, the first listed on a tie.
//!
//! ```toml
//! name = "pilot"
//! consent = "I agree that my key presses are recorded under a pseudonym."
//! allowed_origins = ["https://studio.example.org"]   # besides the server's own (e.g. a proxy's)
//! [[conditions]]
//! name = "taxi-mbp"
//! study = "apprenticeship"
//! learner = "mbp-doormax"            # a learner with default parameters, or:
//! trace_budget = 10
//! [[conditions]]
//! name = "highway-q-directive"
//! study = "instruction"
//! instructor = "directive"
//! agent = { type = "q-learning", alpha = 0.5, epsilon = 0.05 }   # as in experiment files
//! gamma = 0.95
//! interaction_budget = 300
//! ```
//!
//! An online study adds (every table optional):
//!
//! ```toml
//! [recruitment]                      # the study link /join/KEY that a platform posts
//! id_parameter = "pid"               # the URL parameter naming a participant (default PROLIFIC_PID, then workerId)
//! hash_identifiers = true            # store the platform's identifiers as SHA-256, not as given
//! cap_per_condition = 20             # participants per condition; then the link says the study is full
//! [completion]
//! code = "C1234ABC"                  # shown when the participant has finished
//! redirect = "https://app.prolific.com/submissions/complete?cc={code}"   # a link there instead, {code} filled in
//! withdrawn_code = "CWITHDRAWN"      # for a withdrawal (none if not given)
//! failed_check_code = "CFAILED"      # for a failed attention check (none if not given)
//! end_on_failed_check = true         # a failed attention check ends the participation
//! [server]
//! public_url = "https://studio.example.org"   # where people reach it: printed links, websocket origin
//! behind_tls_proxy = true            # listening beyond loopback is then expected (no warning)
//! base_path = "/help"                # served under this path prefix (default: the root)
//! [design]
//! within = true                      # each participant does every condition, in an order from:
//! counterbalance = "latin-square"    # a balanced Latin square, or "permutations" (all orders)
//! ```
//!
//! Every key of a condition is a field of [`SessionConfig`]; unknown keys are refused.
//! `[[questionnaires]]` (module `questionnaire`) are shown when a session ends.

use super::session::SessionConfig;
use crate::bad_input::bad_input;
use serde::Deserialize;

/// One condition: a name and a session configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    /// The condition's name, unique in its study.
    pub name: String,
    /// What its sessions are.
    pub config: SessionConfig,
}

/// A study (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct StudyFile {
    /// The study's name.
    pub name: String,
    /// The consent form participants accept before they start, if any.
    pub consent: Option<String>,
    /// Origins (`scheme://host:port`) besides the server's own whose pages may open a session's
    /// websocket (e.g. the address a reverse proxy serves the studio at).
    pub allowed_origins: Vec<String>,
    /// The conditions, at least one.
    pub conditions: Vec<Condition>,
    /// The questionnaires shown when a session ends (none if not declared).
    pub questionnaires: Vec<super::questionnaire::Questionnaire>,
    /// How the study link takes arrivals.
    pub recruitment: Recruitment,
    /// What a participant is given at the end.
    pub completion: Completion,
    /// A within-subject design's orders of conditions (empty: between subjects).
    pub orders: Vec<Vec<usize>>,
    /// Where the studio is reached.
    pub server: Server,
}

/// `[server]` (module doc).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Server {
    /// The origin people reach the studio at (`https://host[:port]`), behind a proxy.
    #[serde(default)]
    pub public_url: Option<String>,
    /// Whether a TLS proxy is in front (no warning for a non-loopback address).
    #[serde(default)]
    pub behind_tls_proxy: bool,
    /// The path prefix every page, API and websocket address is served under, e.g. `/help`
    /// (default none: the root); `serve --base-path` sets it too. Checked by [`check_base_path`].
    #[serde(default)]
    pub base_path: String,
}

/// Checks a path prefix: empty (the root), or `/` followed by segments of letters, digits, `-`,
/// `_` and `.` separated by single slashes, with no trailing slash and no `.` or `..` segment.
/// Returns it unchanged.
pub fn check_base_path(path: &str) -> anyhow::Result<String> {
    let segments_ok = path.strip_prefix('/').is_some_and(|rest| {
        rest.split('/').all(|segment| {
            !segment.is_empty()
                && segment != "."
                && segment != ".."
                && segment.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        })
    });
    if path.is_empty() || segments_ok {
        Ok(path.to_string())
    } else {
        Err(bad_input(format!(
            "base path {path:?}: give \"/\" and a path without a trailing slash, e.g. \"/help\" or \"/lab/study-1\" \
             (letters, digits, '-', '_' and '.')"
        )))
    }
}

/// Whether `text` is an origin: `http(s)://host[:port]`, no path.
fn is_origin(text: &str) -> bool {
    text.split_once("://")
        .is_some_and(|(scheme, host)| matches!(scheme, "http" | "https") && !host.is_empty() && !host.contains('/'))
}

/// `[recruitment]` (module doc).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Recruitment {
    /// The URL parameter naming a participant besides Prolific's and MTurk's.
    #[serde(default)]
    pub id_parameter: Option<String>,
    /// Whether identifiers are stored as SHA-256.
    #[serde(default)]
    pub hash_identifiers: bool,
    /// Participants per condition at most.
    #[serde(default)]
    pub cap_per_condition: Option<u32>,
}

/// `[completion]` (module doc).
#[derive(Debug, Clone, PartialEq, Default, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Completion {
    /// The code of a participant who finished.
    #[serde(default)]
    pub code: Option<String>,
    /// The platform's completion address, `{code}` replaced by the code.
    #[serde(default)]
    pub redirect: Option<String>,
    /// The code of a participant who withdrew.
    #[serde(default)]
    pub withdrawn_code: Option<String>,
    /// The code of a participant who failed an attention check.
    #[serde(default)]
    pub failed_check_code: Option<String>,
    /// Whether a failed attention check ends the participation.
    #[serde(default)]
    pub end_on_failed_check: bool,
}

impl Completion {
    /// What the page shows for an outcome (`completed`, `withdrawn`, `failed-check`): the code,
    /// and the redirect address with it, if the study names them.
    pub fn for_outcome(&self, outcome: &str) -> serde_json::Value {
        let code = match outcome {
            "completed" => self.code.as_ref(),
            "withdrawn" => self.withdrawn_code.as_ref(),
            _ => self.failed_check_code.as_ref(),
        };
        let redirect = match (code, &self.redirect) {
            (Some(code), Some(url)) => Some(url.replace("{code}", code)),
            _ => None,
        };
        serde_json::json!({"outcome": outcome, "code": code, "redirect": redirect})
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDesign {
    #[serde(default)]
    within: bool,
    #[serde(default)]
    counterbalance: Option<String>,
}

/// Every order of `n` conditions, in lexicographic order.
pub fn permutations(n: usize) -> Vec<Vec<usize>> {
    if n == 0 {
        return vec![Vec::new()];
    }
    let mut out = Vec::new();
    for first in 0..n {
        for rest in permutations(n - 1) {
            let mut order = vec![first];
            order.extend(rest.into_iter().map(|c| if c >= first { c + 1 } else { c }));
            out.push(order);
        }
    }
    out
}

/// A balanced Latin square of `n` conditions (Williams 1949): every condition once at each
/// position and, across the rows, every condition immediately followed by every other equally
/// often. Its rows are 0, 1, n-1, 2, n-2, ... shifted by the row; for an odd `n` they are
/// followed by their reverses (2n rows), which balances the carry-over.
pub fn balanced_latin_square(n: usize) -> Vec<Vec<usize>> {
    let first: Vec<usize> = (0..n).map(|j| if j % 2 == 1 { j.div_ceil(2) } else { (n - j / 2) % n }).collect();
    let mut rows: Vec<Vec<usize>> = (0..n).map(|r| first.iter().map(|c| (c + r) % n).collect()).collect();
    if n % 2 == 1 {
        let reversed: Vec<Vec<usize>> = rows.iter().map(|r| r.iter().rev().copied().collect()).collect();
        rows.extend(reversed);
    }
    rows
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStudy {
    name: String,
    #[serde(default)]
    consent: Option<String>,
    #[serde(default)]
    allowed_origins: Vec<String>,
    conditions: Vec<toml::Table>,
    #[serde(default)]
    questionnaires: Vec<super::questionnaire::RawQuestionnaire>,
    #[serde(default)]
    recruitment: Recruitment,
    #[serde(default)]
    completion: Completion,
    #[serde(default)]
    design: Option<RawDesign>,
    #[serde(default)]
    server: Server,
}

impl StudyFile {
    /// The study served when no file is given: one condition per case study and instructor type.
    pub fn built_in() -> Self {
        Self::parse(
            r#"
name = "studio"
[[conditions]]
name = "taxi-mbp"
study = "apprenticeship"
learner = "mbp-doormax"
[[conditions]]
name = "highway-motivational"
study = "instruction"
learner = "q-learning"
instructor = "motivational"
[[conditions]]
name = "highway-directive"
study = "instruction"
learner = "rmax"
instructor = "directive"
[[conditions]]
name = "highway-associative"
study = "instruction"
learner = "q-learning"
instructor = "associative"
[[conditions]]
name = "mouse-task"
study = "demonstration"
"#,
        )
        .expect("the built-in study parses")
    }

    /// Parses and checks a study file's text.
    pub fn parse(text: &str) -> anyhow::Result<Self> {
        let raw: RawStudy = toml::from_str(text).map_err(|e| bad_input(format!("study file: {e}")))?;
        if raw.name.trim().is_empty() {
            return Err(bad_input("study file: name must not be empty"));
        }
        if raw.conditions.is_empty() {
            return Err(bad_input("study file: give at least one [[conditions]]"));
        }
        let mut conditions: Vec<Condition> = Vec::new();
        for (i, mut table) in raw.conditions.into_iter().enumerate() {
            let name = match table.remove("name") {
                Some(toml::Value::String(n)) if !n.trim().is_empty() => n,
                _ => return Err(bad_input(format!("study file: condition {} needs a name = \"...\"", i + 1))),
            };
            if conditions.iter().any(|c| c.name == name) {
                return Err(bad_input(format!("study file: condition {name:?} is listed twice")));
            }
            let config = SessionConfig::deserialize(toml::Value::Table(table))
                .map_err(|e| bad_input(format!("study file: condition {name:?}: {e}")))?;
            // Build it once now, so a bad budget is reported before anyone joins.
            super::session::LiveSession::build(&config, 0)
                .map_err(|e| bad_input(format!("study file: condition {name:?}: {e:#}")))?;
            conditions.push(Condition { name, config });
        }
        let mut questionnaires: Vec<super::questionnaire::Questionnaire> = Vec::new();
        for q in raw.questionnaires {
            let q = q.check()?;
            if questionnaires.iter().any(|other| other.name == q.name) {
                return Err(bad_input(format!("study file: questionnaire {:?} is listed twice", q.name)));
            }
            questionnaires.push(q);
        }
        check_base_path(&raw.server.base_path).map_err(|e| bad_input(format!("study file: server: {e}")))?;
        if let Some(url) = raw.server.public_url.as_ref().filter(|u| !is_origin(u)) {
            return Err(bad_input(format!(
                "study file: server: public_url = {url:?}: give scheme://host[:port] without a path, e.g. \"https://studio.example.org\""
            )));
        }
        for origin in &raw.allowed_origins {
            if !is_origin(origin) {
                return Err(bad_input(format!(
                    "study file: allowed_origins: {origin:?} is not an origin: give scheme://host[:port], e.g. \"https://studio.example.org\""
                )));
            }
        }
        let orders = match raw.design {
            Some(RawDesign { within: true, counterbalance }) => match counterbalance.as_deref() {
                Some("latin-square") | None => balanced_latin_square(conditions.len()),
                Some("permutations") if conditions.len() <= 6 => permutations(conditions.len()),
                Some("permutations") => {
                    return Err(bad_input(
                        "study file: design: all permutations of more than 6 conditions are too many: use counterbalance = \"latin-square\"",
                    ))
                }
                Some(other) => {
                    return Err(bad_input(format!(
                        "study file: design: counterbalance = {other:?}: give \"latin-square\" or \"permutations\""
                    )))
                }
            },
            Some(RawDesign { within: false, counterbalance: Some(_) }) => {
                return Err(bad_input("study file: design: counterbalance needs within = true"))
            }
            _ => Vec::new(),
        };
        if raw.recruitment.cap_per_condition == Some(0) {
            return Err(bad_input("study file: recruitment: cap_per_condition = 0 admits nobody: give 1 or more"));
        }
        if raw.recruitment.id_parameter.as_ref().is_some_and(|p| p.trim().is_empty()) {
            return Err(bad_input("study file: recruitment: id_parameter must name a URL parameter"));
        }
        if raw.completion.redirect.as_ref().is_some_and(|r| !r.starts_with("https://") && !r.starts_with("http://")) {
            return Err(bad_input("study file: completion: redirect must be an http(s) address"));
        }
        Ok(Self {
            name: raw.name,
            consent: raw.consent.filter(|c| !c.trim().is_empty()),
            allowed_origins: raw.allowed_origins,
            conditions,
            questionnaires,
            recruitment: raw.recruitment,
            completion: raw.completion,
            orders,
            server: raw.server,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each condition once per position, and every ordered pair of neighbours equally often.
    #[test]
    fn the_latin_square_is_balanced_and_permutations_are_every_order() {
        for n in 2..=5 {
            let rows = balanced_latin_square(n);
            assert_eq!(rows.len(), if n % 2 == 0 { n } else { 2 * n });
            for pos in 0..n {
                let mut seen: Vec<usize> = rows.iter().map(|r| r[pos]).collect();
                seen.sort_unstable();
                seen.dedup();
                assert_eq!(seen.len(), n, "n = {n}: every condition at position {pos}");
            }
            let mut pairs = std::collections::HashMap::new();
            for r in &rows {
                for w in r.windows(2) {
                    *pairs.entry((w[0], w[1])).or_insert(0) += 1;
                }
            }
            assert_eq!(pairs.len(), n * (n - 1), "n = {n}: every ordered pair follows once or twice");
            assert!(pairs.values().all(|&k| k == pairs[&(0, 1)]), "n = {n}: {pairs:?}");
        }
        assert_eq!(permutations(3), [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]]);
    }

    #[test]
    fn online_study_keys_are_read_and_checked() {
        let base = "name = \"x\"\n[[conditions]]\nname = \"a\"\nstudy = \"demonstration\"\n[[conditions]]\nname = \"b\"\nstudy = \"demonstration\"\n";
        let s = StudyFile::parse(&format!(
            "{base}[recruitment]\nhash_identifiers = true\ncap_per_condition = 2\n[completion]\ncode = \"C1\"\nredirect = \"https://p.example/done?cc={{code}}\"\n[design]\nwithin = true\ncounterbalance = \"permutations\"\n"
        ))
        .unwrap();
        assert!(s.recruitment.hash_identifiers);
        assert_eq!(s.orders, [[0, 1], [1, 0]]);
        assert_eq!(s.completion.for_outcome("completed")["redirect"], "https://p.example/done?cc=C1");
        assert_eq!(s.completion.for_outcome("withdrawn")["code"], serde_json::Value::Null);
        assert!(StudyFile::parse(base).unwrap().orders.is_empty(), "between subjects by default");
        let proxied = StudyFile::parse(&format!(
            "{base}[server]\npublic_url = \"https://s.example.org\"\nbehind_tls_proxy = true\n"
        ))
        .unwrap();
        assert_eq!(
            proxied.server,
            Server {
                public_url: Some("https://s.example.org".into()),
                behind_tls_proxy: true,
                base_path: String::new()
            }
        );
        for bad in [
            "[design]\ncounterbalance = \"latin-square\"\n",
            "[design]\nwithin = true\ncounterbalance = \"magic\"\n",
            "[recruitment]\ncap_per_condition = 0\n",
            "[completion]\nredirect = \"ftp://x\"\n",
            "[recruitment]\nidparam = \"x\"\n",
            "[server]\npublic_url = \"https://studio.example.org/help\"\n",
        ] {
            assert!(StudyFile::parse(&format!("{base}{bad}")).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_built_in_study_has_a_condition_per_study() {
        let s = StudyFile::built_in();
        assert_eq!(s.conditions.len(), 5);
        assert!(s.consent.is_none());
    }

    #[test]
    fn the_readme_s_study_file_is_a_valid_study() {
        let readme = include_str!("../../../../README.md");
        let section = &readme[readme.find("## The teaching studio").expect("the README has a studio section")..];
        let start = section.find("```toml\n").expect("with a study file") + "```toml\n".len();
        let text = &section[start..start + section[start..].find("```").unwrap()];
        let study = StudyFile::parse(text).unwrap();
        assert_eq!(study.conditions.len(), 3);
        assert!(study.consent.is_some());
        let names: Vec<&str> = study.questionnaires.iter().map(|q| q.name.as_str()).collect();
        assert_eq!(names, ["workload", "experience"], "the README declares NASA-TLX and its own items");
        assert_eq!(study.questionnaires[0].items.len(), 6);
    }

    #[test]
    fn the_readme_s_online_study_file_is_a_valid_study() {
        let readme = include_str!("../../../../README.md");
        let section = &readme[readme.find("## Running an online study").expect("the README has the section")..];
        let start = section.find("```toml\n").expect("with a study file") + "```toml\n".len();
        let study = StudyFile::parse(&section[start..start + section[start..].find("```").unwrap()]).unwrap();
        assert_eq!(study.orders, balanced_latin_square(2));
        assert!(study.recruitment.hash_identifiers && study.completion.end_on_failed_check);
        assert!(study.server.behind_tls_proxy);
        assert_eq!(
            study.questionnaires[1].items[0].required,
            Some(super::super::questionnaire::AnswerValue::Number(2.0))
        );
    }

    #[test]
    fn bad_study_files_are_refused_with_the_reason() {
        let no_name = "name = \"x\"\n[[conditions]]\nstudy = \"demonstration\"\n";
        assert!(StudyFile::parse(no_name).unwrap_err().to_string().contains("needs a name"));
        let bad_learner =
            "name = \"x\"\n[[conditions]]\nname = \"a\"\nstudy = \"apprenticeship\"\nlearner = \"magic\"\n";
        assert!(StudyFile::parse(bad_learner).unwrap_err().to_string().contains("magic"));
        let zero = "name = \"x\"\n[[conditions]]\nname = \"a\"\nstudy = \"instruction\"\nlearner = \"rmax\"\ninstructor = \"directive\"\nmax_steps = 0\n";
        assert!(StudyFile::parse(zero).is_err());
        let table = "name = \"x\"\n[[conditions]]\nname = \"a\"\nstudy = \"instruction\"\ninstructor = \"directive\"\nagent = { type = \"rmax\", m = 2, rmax = 1.0 }\ngamma = 0.9\n";
        let s = StudyFile::parse(table).unwrap();
        match &s.conditions[0].config {
            SessionConfig::Instruction { agent, gamma, learner, .. } => {
                assert_eq!(agent, &Some(crate::config::AgentConfig::Rmax { m: 2, rmax: 1.0 }));
                assert_eq!((*gamma, *learner), (0.9, None));
            }
            other => panic!("{other:?}"),
        }
        let typo = "name = \"x\"\n[[conditions]]\nname = \"a\"\nstudy = \"instruction\"\ninstructor = \"directive\"\nlearner = \"rmax\"\ngama = 0.9\n";
        assert!(StudyFile::parse(typo).unwrap_err().to_string().contains("gama"));
        let ok =
            "name = \"x\"\nconsent = \"ok?\"\n[[conditions]]\nname = \"a\"\nstudy = \"demonstration\"\nmax_demos = 4\n";
        let s = StudyFile::parse(ok).unwrap();
        assert_eq!(s.consent.as_deref(), Some("ok?"));
        assert_eq!(
            s.conditions[0].config,
            SessionConfig::Demonstration { min_demos: 2, max_demos: 4, practice: false, model: None }
        );
    }
}
