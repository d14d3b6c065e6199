//! Questionnaires a study file declares (Likert items, free text, and NASA-TLX built in), shown
//! to a participant when a session ends; each answer is an `answer` event in the session's own log
//! (checked here against the study file before it is stored, so a stored answer is always one the
//! session takes), exported with the session and summarised per condition for the researcher.
//!
//! ```toml
//! [[questionnaires]]
//! name = "workload"
//! nasa_tlx = true                    # the six raw NASA-TLX scales, 0 to 100 in steps of 5
//! [[questionnaires]]
//! name = "experience"
//! items = [
//!   { id = "clear", likert = "The task was clear.", points = 7 },
//!   { id = "comments", text = "Anything else you would like to tell us?" },
//!   { id = "attention", likert = "Choose 2.", points = 5, required = 2 },   # an attention check
//! ]
//! ```
//!
//! An item with `required` is an attention check: another answer is stored like any, and fails
//! the check (`fails_check`); the required answer is never sent to the page.

use super::aggregate::SessionProgress;
use crate::bad_input::bad_input;
use crate::stats::Summary;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

/// The longest free-text answer, in characters (a message is at most 4,096 bytes).
pub const MAX_TEXT_CHARS: usize = 2_000;

/// What an item asks for.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum ItemKind {
    /// One of `points` ordered answers, 1 to `points`.
    Likert {
        /// How many (2 to 11).
        points: u32,
    },
    /// A number on a scale from `min` to `max` in steps of `step`, with its two anchors.
    Scale {
        /// The lowest value.
        min: f64,
        /// The highest value.
        max: f64,
        /// The step.
        step: f64,
        /// What the lowest value means.
        low: String,
        /// What the highest value means.
        high: String,
    },
    /// Free text, at most [`MAX_TEXT_CHARS`] characters.
    Text,
}

/// One question.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Item {
    /// Its id, unique in its questionnaire.
    pub id: String,
    /// What it asks.
    pub prompt: String,
    /// What it takes.
    #[serde(flatten)]
    pub kind: ItemKind,
    /// An attention check's required answer (never sent to the page): another answer fails it.
    #[serde(skip)]
    pub required: Option<AnswerValue>,
}

/// A questionnaire: a name and its items.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Questionnaire {
    /// Its name, unique in the study.
    pub name: String,
    /// Its items, in order.
    pub items: Vec<Item>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawQuestionnaire {
    name: String,
    #[serde(default)]
    nasa_tlx: bool,
    #[serde(default)]
    items: Vec<RawItem>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawItem {
    id: String,
    #[serde(default)]
    likert: Option<String>,
    #[serde(default)]
    points: Option<u32>,
    #[serde(default)]
    text: Option<String>,
    /// An attention check: the one answer that passes (a Likert point, or a text).
    #[serde(default)]
    required: Option<AnswerValue>,
}

/// The six scales of the NASA Task Load Index (Hart and Staveland 1988), as raw TLX: each 0 to
/// 100 in steps of 5, unweighted.
fn nasa_tlx() -> Vec<Item> {
    let scale = |id: &str, prompt: &str, low: &str, high: &str| Item {
        id: id.into(),
        prompt: prompt.into(),
        kind: ItemKind::Scale { min: 0.0, max: 100.0, step: 5.0, low: low.into(), high: high.into() },
        required: None,
    };
    vec![
        scale("mental", "Mental demand: how mentally demanding was the task?", "very low", "very high"),
        scale("physical", "Physical demand: how physically demanding was the task?", "very low", "very high"),
        scale("temporal", "Temporal demand: how hurried or rushed was the pace of the task?", "very low", "very high"),
        scale(
            "performance",
            "Performance: how successful were you in accomplishing what you were asked to do?",
            "perfect",
            "failure",
        ),
        scale(
            "effort",
            "Effort: how hard did you have to work to accomplish your level of performance?",
            "very low",
            "very high",
        ),
        scale(
            "frustration",
            "Frustration: how insecure, discouraged, irritated, stressed and annoyed were you?",
            "very low",
            "very high",
        ),
    ]
}

impl RawQuestionnaire {
    /// Checks a declared questionnaire.
    pub(super) fn check(self) -> anyhow::Result<Questionnaire> {
        let name = self.name;
        let bad = |m: String| bad_input(format!("study file: questionnaire {name:?}: {m}"));
        let mut items = if self.nasa_tlx { nasa_tlx() } else { Vec::new() };
        for raw in self.items {
            let kind = match (&raw.likert, &raw.text, raw.points) {
                (Some(_), None, points) => {
                    let points = points.unwrap_or(7);
                    if !(2..=11).contains(&points) {
                        return Err(bad(format!("item {:?}: points = {points}: give 2 to 11", raw.id)));
                    }
                    ItemKind::Likert { points }
                }
                (None, Some(_), None) => ItemKind::Text,
                _ => {
                    return Err(bad(format!(
                        "item {:?}: give likert = \"...\" (with points) or text = \"...\"",
                        raw.id
                    )))
                }
            };
            let prompt = raw.likert.or(raw.text).unwrap_or_default();
            if raw.id.trim().is_empty() || items.iter().any(|i: &Item| i.id == raw.id) {
                return Err(bad(format!("item ids must be given and unique ({:?})", raw.id)));
            }
            let item = Item { id: raw.id, prompt, kind, required: None };
            if let Some(required) = &raw.required {
                check_answer(
                    &[Questionnaire { name: name.clone(), items: vec![item.clone()] }],
                    &name,
                    &item.id,
                    required,
                )
                .map_err(|e| bad(format!("item {:?}: required = {required:?}: {e}", item.id)))?;
            }
            items.push(Item { required: raw.required, ..item });
        }
        if items.is_empty() {
            return Err(bad("give items = [...] or nasa_tlx = true".into()));
        }
        Ok(Questionnaire { name, items })
    }
}

/// An answer's value: a number (Likert, scale) or text.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum AnswerValue {
    /// A Likert point or a scale value.
    Number(f64),
    /// Free text.
    Text(String),
}

impl AnswerValue {
    /// The value as a person reads it in a message: a number as written, text quoted (cut
    /// after 40 characters).
    pub fn shown(&self) -> String {
        match self {
            Self::Number(v) => v.to_string(),
            Self::Text(t) if t.chars().count() > 40 => format!("{:?}...", t.chars().take(40).collect::<String>()),
            Self::Text(t) => format!("{t:?}"),
        }
    }
}

/// Checks an answer against the study's questionnaires: the item exists and the value fits it.
pub fn check_answer(all: &[Questionnaire], questionnaire: &str, item: &str, value: &AnswerValue) -> Result<(), String> {
    let q = all
        .iter()
        .find(|q| q.name == questionnaire)
        .ok_or_else(|| format!("questionnaire = {questionnaire:?} is not one of this study's"))?;
    let it = q
        .items
        .iter()
        .find(|i| i.id == item)
        .ok_or_else(|| format!("item = {item:?} is not in questionnaire {questionnaire:?}"))?;
    let out = |expected: String| Err(format!("{questionnaire}/{item} = {value:?} is out of range: {expected}"));
    match (&it.kind, value) {
        (ItemKind::Likert { points }, AnswerValue::Number(v)) => {
            if v.fract() == 0.0 && (1.0..=f64::from(*points)).contains(v) {
                Ok(())
            } else {
                out(format!("a whole number from 1 to {points}"))
            }
        }
        (ItemKind::Scale { min, max, step, .. }, AnswerValue::Number(v)) => {
            let k = (v - min) / step;
            if v.is_finite() && (*min..=*max).contains(v) && (k - k.round()).abs() < 1e-9 {
                Ok(())
            } else {
                out(format!("{min} to {max} in steps of {step}"))
            }
        }
        (ItemKind::Text, AnswerValue::Text(t)) => {
            if t.chars().count() <= MAX_TEXT_CHARS {
                Ok(())
            } else {
                out(format!("text of at most {MAX_TEXT_CHARS} characters"))
            }
        }
        (ItemKind::Text, _) => out("text".into()),
        (_, _) => out("a number".into()),
    }
}

/// Whether an answer fails an attention check: the item requires another answer.
pub fn fails_check(all: &[Questionnaire], questionnaire: &str, item: &str, value: &AnswerValue) -> bool {
    all.iter()
        .filter(|q| q.name == questionnaire)
        .flat_map(|q| &q.items)
        .any(|i| i.id == item && i.required.as_ref().is_some_and(|r| r != value))
}

/// The ids of the NASA-TLX scales.
fn is_tlx_scale(item: &str) -> bool {
    nasa_tlx().iter().any(|i| i.id == item)
}

/// Per condition, questionnaire and item: how many answered, and for numbers their median and
/// quartiles (the stored answer of each session counts: its last revision). With NASA-TLX, also
/// the raw TLX (the mean of the six scales) of each session that answered all six, summarised
/// per condition; and one row per session that answered any scale, with its raw TLX (none when
/// a scale is unanswered: the TLX of an incomplete form is not computed). Summary rows have
/// `session` null and no `value`; a session's row has its `session`, the scales it answered as
/// `answers` and its raw TLX as `value`.
pub fn summarise(sessions: &[SessionProgress]) -> Vec<Value> {
    use std::collections::BTreeMap;
    // (condition, questionnaire, item) -> the numbers, and the count of answers.
    let mut numbers: BTreeMap<(String, String, String), (Vec<f64>, usize)> = BTreeMap::new();
    let mut per_session = Vec::new();
    for s in sessions {
        let mut last: BTreeMap<(&str, &str), &AnswerValue> = BTreeMap::new();
        for (q, item, value) in &s.answers {
            last.insert((q.as_str(), item.as_str()), value);
        }
        let mut tlx: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
        for ((q, item), value) in &last {
            let entry = numbers.entry((s.condition.clone(), q.to_string(), item.to_string())).or_default();
            entry.1 += 1;
            if let AnswerValue::Number(v) = value {
                entry.0.push(*v);
                if is_tlx_scale(item) {
                    tlx.entry(q).or_default().push(*v);
                }
            }
        }
        for (q, values) in tlx {
            let raw = (values.len() == 6).then(|| values.iter().sum::<f64>() / 6.0);
            if let Some(raw) = raw {
                let entry = numbers.entry((s.condition.clone(), q.to_string(), "raw_tlx".to_string())).or_default();
                entry.1 += 1;
                entry.0.push(raw);
            }
            per_session
                .push(json!({"condition": s.condition, "session": s.session, "questionnaire": q, "item": "raw_tlx",
                                    "answers": values.len(), "value": raw}));
        }
    }
    let mut rows: Vec<Value> = numbers
        .into_iter()
        .map(|((condition, questionnaire, item), (values, n))| {
            let s = Summary::of(&values);
            json!({"condition": condition, "session": null, "questionnaire": questionnaire, "item": item, "answers": n,
                   "median": s.map(|s| s.median), "p25": s.map(|s| s.p25), "p75": s.map(|s| s.p75)})
        })
        .collect();
    rows.extend(per_session);
    rows
}

/// [`summarise`] as CSV: the summary rows (session empty), then each session's raw TLX.
pub fn to_csv(rows: &[Value]) -> String {
    let mut out = String::from("condition,session,questionnaire,item,answers,value,median,p25,p75\n");
    let num = |v: &Value| v.as_f64().map_or(String::new(), |x| x.to_string());
    let text = |v: &Value| v.as_str().unwrap_or("").replace('"', "\"\"");
    for r in rows {
        out.push_str(&format!(
            "\"{}\",{},\"{}\",\"{}\",{},{},{},{},{}\n",
            text(&r["condition"]),
            r["session"].as_i64().map_or(String::new(), |s| s.to_string()),
            text(&r["questionnaire"]),
            text(&r["item"]),
            r["answers"],
            num(&r["value"]),
            num(&r["median"]),
            num(&r["p25"]),
            num(&r["p75"])
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> anyhow::Result<Questionnaire> {
        let raw: RawQuestionnaire = toml::from_str(text).map_err(|e| anyhow::anyhow!("{e}"))?;
        raw.check()
    }

    #[test]
    fn declared_items_and_the_built_in_nasa_tlx_check_their_answers() {
        let q = parse("name = \"w\"\nnasa_tlx = true\nitems = [{ id = \"clear\", likert = \"Clear?\", points = 5 }, { id = \"c\", text = \"Else?\" }]").unwrap();
        assert_eq!(q.items.len(), 8);
        let all = [q];
        assert!(check_answer(&all, "w", "mental", &AnswerValue::Number(55.0)).is_ok());
        assert!(check_answer(&all, "w", "mental", &AnswerValue::Number(52.0)).unwrap_err().contains("steps of 5"));
        assert!(check_answer(&all, "w", "mental", &AnswerValue::Number(105.0)).is_err());
        assert!(check_answer(&all, "w", "clear", &AnswerValue::Number(5.0)).is_ok());
        assert!(check_answer(&all, "w", "clear", &AnswerValue::Number(6.0)).unwrap_err().contains("1 to 5"));
        assert!(check_answer(&all, "w", "clear", &AnswerValue::Number(2.5)).is_err());
        assert!(check_answer(&all, "w", "c", &AnswerValue::Text("fine".into())).is_ok());
        assert!(check_answer(&all, "w", "c", &AnswerValue::Number(1.0)).is_err());
        assert!(check_answer(&all, "w", "nope", &AnswerValue::Number(1.0)).unwrap_err().contains("not in"));
        assert!(check_answer(&all, "x", "c", &AnswerValue::Number(1.0)).unwrap_err().contains("not one of"));
        assert!(parse("name = \"e\"").unwrap_err().to_string().contains("give items"));
        assert!(parse("name = \"e\"\nitems = [{ id = \"a\", likert = \"?\", points = 1 }]").is_err());
        assert!(parse("name = \"e\"\nitems = [{ id = \"a\", likert = \"?\" }, { id = \"a\", text = \"?\" }]").is_err());
    }

    #[test]
    fn the_summary_counts_answers_and_gives_the_raw_tlx_per_condition() {
        let answers = |mental: f64| -> Vec<(String, String, AnswerValue)> {
            let mut list: Vec<_> = ["mental", "physical", "temporal", "performance", "effort", "frustration"]
                .iter()
                .map(|i| ("w".to_string(), i.to_string(), AnswerValue::Number(30.0)))
                .collect();
            list[0].2 = AnswerValue::Number(mental);
            list.push(("w".into(), "note".into(), AnswerValue::Text("ok".into())));
            list
        };
        let session = |session, answers| SessionProgress {
            session,
            condition: "a".into(),
            answers,
            ..SessionProgress::default()
        };
        let mut incomplete = answers(60.0);
        incomplete.remove(1);
        let rows = summarise(&[session(1, answers(90.0)), session(2, answers(30.0)), session(3, incomplete)]);
        let find = |item: &str| rows.iter().find(|r| r["item"] == item && r["session"].is_null()).unwrap().clone();
        assert_eq!(find("mental")["median"], 60.0);
        assert_eq!(find("note")["answers"], 3);
        assert_eq!(find("note")["median"], Value::Null);
        assert_eq!(find("raw_tlx")["answers"], 2);
        assert_eq!(find("raw_tlx")["median"], 35.0, "(40 + 30) / 2: the mean of six scales, per session");
        let mine: Vec<(i64, u64, Option<f64>)> = rows
            .iter()
            .filter(|r| !r["session"].is_null())
            .map(|r| (r["session"].as_i64().unwrap(), r["answers"].as_u64().unwrap(), r["value"].as_f64()))
            .collect();
        assert_eq!(
            mine,
            vec![(1, 6, Some(40.0)), (2, 6, Some(30.0)), (3, 5, None)],
            "each session's raw TLX, none for five scales of six"
        );
        let csv = to_csv(&rows);
        assert!(
            csv.starts_with("condition,session,questionnaire,item,answers,value,median,p25,p75\n\"a\",,\"w\","),
            "{csv}"
        );
        assert!(csv.contains("\n\"a\",1,\"w\",\"raw_tlx\",6,40,,,\n\"a\",2,\"w\",\"raw_tlx\",6,30,,,\n\"a\",3,\"w\",\"raw_tlx\",5,,,,\n"), "{csv}");
    }
}
