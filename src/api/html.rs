//! HTML responses for the pages of the report module: the media type, a Content-Security-Policy
//! that lets a page use nothing but itself (inline style, inline SVG; no scripts, no fetches),
//! and the `Accept` test for content negotiation on the JSON routes.

use axum::http::{HeaderMap, HeaderValue, header};
use axum::response::{IntoResponse, Response};

/// Allows the inline style sheet and nothing else: a page that tried to load anything, or to
/// run a script, would be refused by the browser (and the headless-browser test would see it).
/// The report module's policy plus `frame-ancestors` (which only a header can set).
pub fn csp() -> String {
    format!("{}; frame-ancestors 'none'", crate::report::CSP)
}

/// A rendered page.
pub fn page(body: String) -> Response {
    let mut r = body.into_response();
    let h = r.headers_mut();
    h.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/html; charset=utf-8"),
    );
    if let Ok(v) = HeaderValue::from_str(&csp()) {
        h.insert(header::CONTENT_SECURITY_POLICY, v);
    }
    h.insert(header::VARY, HeaderValue::from_static("Accept"));
    r
}

/// The client asked for HTML before JSON (a browser's `text/html,…`; `*/*` alone stays JSON).
pub fn wants_html(headers: &HeaderMap) -> bool {
    let Some(accept) = headers.get(header::ACCEPT).and_then(|v| v.to_str().ok()) else {
        return false;
    };
    let pos = |t: &str| {
        accept.split(',').position(|m| {
            m.split(';')
                .next()
                .unwrap_or("")
                .trim()
                .eq_ignore_ascii_case(t)
        })
    };
    match (pos("text/html"), pos("application/json")) {
        (Some(h), Some(j)) => h < j,
        (Some(_), None) => true,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn accept(v: &'static str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(header::ACCEPT, HeaderValue::from_static(v));
        h
    }

    #[test]
    fn browsers_get_html_and_api_clients_json() {
        // Chromium's navigation Accept header.
        assert!(wants_html(&accept(
            "text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8"
        )));
        assert!(!wants_html(&accept("application/json")));
        assert!(!wants_html(&accept("*/*")));
        assert!(!wants_html(&accept("application/json, text/html")));
        assert!(!wants_html(&HeaderMap::new()));
    }
}
