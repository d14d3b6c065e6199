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

const ASSETS: &[(&str, &str, &str)] = &[
    ("studio.css", "text/css; charset=utf-8", include_str!("../../../../web/studio.css")),
    ("common.js", "text/javascript; charset=utf-8", include_str!("../../../../web/common.js")),
    ("apprenticeship.js", "text/javascript; charset=utf-8", include_str!("../../../../web/apprenticeship.js")),
    ("instruction.js", "text/javascript; charset=utf-8", include_str!("../../../../web/instruction.js")),
    ("demonstration.js", "text/javascript; charset=utf-8", include_str!("../../../../web/demonstration.js")),
    ("researcher.js", "text/javascript; charset=utf-8", include_str!("../../../../web/researcher.js")),
];

/// The participant page of a case study.
pub fn page_for(kind: &str) -> &'static str {
    match kind {
        "apprenticeship" => APPRENTICESHIP,
        "instruction" => INSTRUCTION,
        _ => DEMONSTRATION,
    }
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
