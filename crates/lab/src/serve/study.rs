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
        for origin in &raw.allowed_origins {
            let ok = origin.split_once("://").is_some_and(|(scheme, host)| {
                matches!(scheme, "http" | "https") && !host.is_empty() && !host.contains('/')
            });
            if !ok {
                return Err(bad_input(format!(
                    "study file: allowed_origins: {origin:?} is not an origin: give scheme://host[:port], e.g. \"https://studio.example.org\""
                )));
            }
        }
        Ok(Self {
            name: raw.name,
            consent: raw.consent.filter(|c| !c.trim().is_empty()),
            allowed_origins: raw.allowed_origins,
            conditions,
            questionnaires,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
            SessionConfig::Demonstration { min_demos: 2, max_demos: 4, practice: false }
        );
    }
}
