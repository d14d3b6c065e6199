//! The studio's static pages, embedded from `web/` at build time (plain HTML, CSS and
//! JavaScript, no build step), and the asset route that serves them with their content types.

use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};

/// The landing page.
pub const INDEX: &str = include_str!("../../../../web/index.html");
/// The researcher's page.
pub const RESEARCHER: &str = include_str!("../../../../web/researcher.html");
const APPRENTICESHIP: &str = include_str!("../../../../web/apprenticeship.html");
const INSTRUCTION: &str = include_str!("../../../../web/instruction.html");
const DEMONSTRATION: &str = include_str!("../../../../web/demonstration.html");
/// The researcher's replay loader: the same page for every session id (module doc of `serve`).
pub const REPLAY: &str = include_str!("../../../../web/replay.html");
const MESSAGE: &str = include_str!("../../../../web/message.html");

const ASSETS: &[(&str, &str, &str)] = &[
    ("studio.css", "text/css; charset=utf-8", include_str!("../../../../web/studio.css")),
    ("common.js", "text/javascript; charset=utf-8", include_str!("../../../../web/common.js")),
    ("apprenticeship.js", "text/javascript; charset=utf-8", include_str!("../../../../web/apprenticeship.js")),
    ("instruction.js", "text/javascript; charset=utf-8", include_str!("../../../../web/instruction.js")),
    ("demonstration.js", "text/javascript; charset=utf-8", include_str!("../../../../web/demonstration.js")),
    ("researcher.js", "text/javascript; charset=utf-8", include_str!("../../../../web/researcher.js")),
    ("replay.js", "text/javascript; charset=utf-8", include_str!("../../../../web/replay.js")),
];

/// The participant page of a case study.
pub fn page_for(kind: &str) -> &'static str {
    match kind {
        "apprenticeship" => APPRENTICESHIP,
        "instruction" => INSTRUCTION,
        _ => DEMONSTRATION,
    }
}

/// The participant page of a case study named exactly, if it is one.
pub fn study_page(kind: &str) -> Option<&'static str> {
    match kind {
        "apprenticeship" | "instruction" | "demonstration" => Some(page_for(kind)),
        _ => None,
    }
}

/// A page for a person saying what went wrong: `title` and `text`, HTML-escaped.
pub fn message_page(title: &str, text: &str) -> String {
    message_page_with_link(title, text, None)
}

/// [`message_page`] with a link under the text (`(address, label)`, e.g. to resume a session).
pub fn message_page_with_link(title: &str, text: &str, link: Option<(&str, &str)>) -> String {
    let escape = |s: &str| s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;");
    let link = link.map_or(String::new(), |(href, label)| {
        format!("<p><a id=\"continue\" href=\"{}\">{}</a></p>", escape(href), escape(label))
    });
    MESSAGE.replace("{title}", &escape(title)).replace("{text}", &escape(text)).replace("{link}", &link)
}

/// A stylesheet or script by file name.
pub fn asset(file: &str) -> Response {
    match ASSETS.iter().find(|(name, ..)| *name == file) {
        Some((_, mime, body)) => {
            ([(header::CONTENT_TYPE, *mime), (header::CACHE_CONTROL, "no-cache")], *body).into_response()
        }
        None => (StatusCode::NOT_FOUND, "not found").into_response(),
    }
}
