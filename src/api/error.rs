//! The API's one error type: every failure a handler can return, each mapped to an RFC 9457
//! `application/problem+json` body with a stable `type` and `title`, a `detail` for people and
//! `errors: [{field, message}]` naming what was wrong. Internal errors are logged in full and
//! answered with a generic 500 that carries only the request id.
//!
//! [`problem_middleware`] gives responses that did not come from here (axum's 405, a panic
//! caught by `CatchPanicLayer`) the same shape, and adds `instance` and `request_id` to all.

use axum::body::Body;
use axum::extract::Request;
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use serde_json::{Value, json};

use crate::input::request::FieldError;
use crate::store::StoreError;

pub const PROBLEM_JSON: &str = "application/problem+json";

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The body parsed but its values are not acceptable (422).
    #[error("validation failed")]
    Validation(Vec<FieldError>),
    /// The body is not JSON (400).
    #[error("malformed JSON: {0}")]
    MalformedJson(String),
    /// Bad query parameters or headers (400).
    #[error("bad request")]
    BadRequest(Vec<FieldError>),
    #[error("not found: {field}")]
    NotFound { field: String, message: String },
    #[error("conflict: {field}")]
    Conflict { field: String, message: String },
    /// Same Idempotency-Key, different body (422).
    #[error("idempotency key reused")]
    KeyReused(String),
    #[error("unsupported media type")]
    UnsupportedMediaType(String),
    #[error("payload too large")]
    PayloadTooLarge,
    /// The queue is full (503 with `Retry-After`).
    #[error("overloaded: {message}")]
    Overloaded { message: String, retry_after_s: u64 },
    /// The body did not arrive within the body read timeout (408).
    #[error("request timeout")]
    RequestTimeout(String),
    /// The Host header names a host this service does not answer for (400).
    #[error("host not allowed")]
    HostNotAllowed(String),
    /// No key, or a key that is unknown or revoked (401 with `WWW-Authenticate: Bearer`).
    #[error("unauthenticated: {message}")]
    Unauthenticated { message: String, token_given: bool },
    /// The key's role does not allow this (403).
    #[error("forbidden: {0}")]
    Forbidden(String),
    /// The key's rate limit is used up (429 with `Retry-After`).
    #[error("rate limited")]
    RateLimited { retry_after_s: u64 },
    /// The key holds as much queued work as one key may (429 with `Retry-After`).
    #[error("key queue full: {message}")]
    KeyQueueFull { message: String, retry_after_s: u64 },
    /// The key holds as many open event streams as one key may (429 with `Retry-After`).
    #[error("too many event streams: {message}")]
    TooManyStreams { message: String, retry_after_s: u64 },
    #[error("internal error: {0}")]
    Internal(String),
}

impl From<StoreError> for Error {
    fn from(e: StoreError) -> Self {
        match e {
            StoreError::Conflict(m) => Error::Conflict {
                field: "id".into(),
                message: m,
            },
            other => Error::Internal(other.to_string()),
        }
    }
}

fn field(field: &str, message: impl Into<String>) -> FieldError {
    FieldError {
        field: field.into(),
        message: message.into(),
    }
}

impl Error {
    pub fn not_found(f: &str, message: impl Into<String>) -> Self {
        Error::NotFound {
            field: f.into(),
            message: message.into(),
        }
    }
    pub fn conflict(f: &str, message: impl Into<String>) -> Self {
        Error::Conflict {
            field: f.into(),
            message: message.into(),
        }
    }
    pub fn bad_param(f: &str, message: impl Into<String>) -> Self {
        Error::BadRequest(vec![field(f, message)])
    }

    fn parts(
        &self,
    ) -> (
        StatusCode,
        &'static str,
        &'static str,
        String,
        Vec<FieldError>,
    ) {
        match self {
            Error::Validation(errs) => (
                StatusCode::UNPROCESSABLE_ENTITY,
                "validation",
                "Invalid request",
                format!("{} field(s) are invalid; see errors", errs.len()),
                errs.clone(),
            ),
            Error::MalformedJson(m) => (
                StatusCode::BAD_REQUEST,
                "malformed-json",
                "Malformed JSON body",
                format!("the request body is not valid JSON: {m}"),
                vec![field("body", m.clone())],
            ),
            Error::BadRequest(errs) => (
                StatusCode::BAD_REQUEST,
                "bad-request",
                "Bad request",
                format!("{} parameter(s) are invalid; see errors", errs.len()),
                errs.clone(),
            ),
            Error::NotFound { field: f, message } => (
                StatusCode::NOT_FOUND,
                "not-found",
                "Not found",
                message.clone(),
                vec![field(f, message.clone())],
            ),
            Error::Conflict { field: f, message } => (
                StatusCode::CONFLICT,
                "conflict",
                "Conflict",
                message.clone(),
                vec![field(f, message.clone())],
            ),
            Error::KeyReused(m) => (
                StatusCode::UNPROCESSABLE_ENTITY,
                "idempotency-key-reused",
                "Idempotency-Key reused with a different body",
                m.clone(),
                vec![field("Idempotency-Key", m.clone())],
            ),
            Error::UnsupportedMediaType(m) => (
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "unsupported-media-type",
                "Unsupported media type",
                m.clone(),
                vec![field("Content-Type", m.clone())],
            ),
            Error::PayloadTooLarge => (
                StatusCode::PAYLOAD_TOO_LARGE,
                "payload-too-large",
                "Payload too large",
                "the request body exceeds the 2 MiB limit".into(),
                vec![field("body", "must be at most 2 MiB")],
            ),
            Error::Overloaded { message, .. } => (
                StatusCode::SERVICE_UNAVAILABLE,
                "overloaded",
                "Service overloaded",
                message.clone(),
                vec![field("queue", message.clone())],
            ),
            Error::KeyQueueFull { message, .. } => (
                StatusCode::TOO_MANY_REQUESTS,
                "key-queue-full",
                "Too much work queued for this key",
                message.clone(),
                vec![field("queue", message.clone())],
            ),
            Error::RequestTimeout(m) => (
                StatusCode::REQUEST_TIMEOUT,
                "request-timeout",
                "Request timeout",
                m.clone(),
                vec![field("body", m.clone())],
            ),
            Error::HostNotAllowed(m) => (
                StatusCode::BAD_REQUEST,
                "host-not-allowed",
                "Host not allowed",
                m.clone(),
                vec![field("Host", m.clone())],
            ),
            Error::Unauthenticated { message, .. } => (
                StatusCode::UNAUTHORIZED,
                "unauthenticated",
                "Authentication required",
                message.clone(),
                vec![field("Authorization", message.clone())],
            ),
            Error::Forbidden(m) => (
                StatusCode::FORBIDDEN,
                "forbidden",
                "Forbidden",
                m.clone(),
                vec![field("Authorization", m.clone())],
            ),
            Error::RateLimited { retry_after_s } => (
                StatusCode::TOO_MANY_REQUESTS,
                "rate-limited",
                "Too many requests",
                format!("this key's request rate limit is used up; retry after {retry_after_s} s"),
                vec![field(
                    "Authorization",
                    format!("rate limit of this key reached; retry after {retry_after_s} s"),
                )],
            ),
            Error::TooManyStreams { message, .. } => (
                StatusCode::TOO_MANY_REQUESTS,
                "too-many-streams",
                "Too many event streams",
                message.clone(),
                vec![field("Authorization", message.clone())],
            ),
            Error::Internal(_) => (
                StatusCode::INTERNAL_SERVER_ERROR,
                "internal",
                "Internal server error",
                "the server failed to handle the request; quote the request_id when reporting it"
                    .into(),
                vec![],
            ),
        }
    }
}

/// A problem+json response.
pub fn problem(
    status: StatusCode,
    kind: &str,
    title: &str,
    detail: &str,
    errors: &[FieldError],
    extra: Option<Value>,
) -> Response {
    let mut body = json!({
        "type": format!("urn:pontoon:problem:{kind}"),
        "title": title,
        "status": status.as_u16(),
        "detail": detail,
    });
    if !errors.is_empty() {
        body["errors"] = serde_json::to_value(errors).expect("errors serialise");
    }
    if let (Some(Value::Object(extra)), Value::Object(b)) = (extra, &mut body) {
        b.extend(extra);
    }
    let mut r = (status, body.to_string()).into_response();
    r.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
    r
}

impl IntoResponse for Error {
    fn into_response(self) -> Response {
        if let Error::Internal(m) = &self {
            tracing::error!(error = %m, "internal error");
        }
        let (status, kind, title, detail, errors) = self.parts();
        let mut r = problem(status, kind, title, &detail, &errors, None);
        match &self {
            Error::Unauthenticated { token_given, .. } => {
                let v = if *token_given {
                    "Bearer realm=\"pontoon\", error=\"invalid_token\""
                } else {
                    "Bearer realm=\"pontoon\""
                };
                r.headers_mut()
                    .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static(v));
            }
            Error::RateLimited { retry_after_s } => {
                r.headers_mut()
                    .insert(header::RETRY_AFTER, HeaderValue::from(*retry_after_s));
            }
            Error::Overloaded { retry_after_s, .. }
            | Error::KeyQueueFull { retry_after_s, .. }
            | Error::TooManyStreams { retry_after_s, .. } => {
                r.headers_mut()
                    .insert(header::RETRY_AFTER, HeaderValue::from(*retry_after_s));
            }
            _ => {}
        }
        r
    }
}

/// Give every error response the problem+json shape, with `instance` and `request_id`.
pub async fn problem_middleware(req: Request, next: Next) -> Response {
    let path = req.uri().path().to_string();
    let method = req.method().clone();
    let request_id = req
        .headers()
        .get("x-request-id")
        .and_then(|v| v.to_str().ok())
        .map(str::to_string);
    let resp = next.run(req).await;
    let status = resp.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return resp;
    }
    let is_problem = resp
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(PROBLEM_JSON.as_bytes()));
    let (mut parts, body) = resp.into_parts();
    let mut value: Value = if is_problem {
        match axum::body::to_bytes(body, 1 << 20).await {
            Ok(b) => serde_json::from_slice(&b).unwrap_or_else(|_| json!({})),
            Err(_) => json!({}),
        }
    } else {
        // Not ours: axum's 405, a caught panic, a layer's rejection.
        let (kind, title, errors) = match status {
            StatusCode::METHOD_NOT_ALLOWED => {
                let allow = allowed_methods(&path).join(", ");
                if let Ok(v) = HeaderValue::from_str(&allow) {
                    parts.headers.insert(header::ALLOW, v);
                }
                (
                    "method-not-allowed",
                    "Method not allowed",
                    vec![field(
                        "method",
                        format!("{method} is not allowed on {path}; allowed: {allow}"),
                    )],
                )
            }
            StatusCode::NOT_FOUND => (
                "not-found",
                "Not found",
                vec![field("path", format!("no route {path}"))],
            ),
            StatusCode::PAYLOAD_TOO_LARGE => (
                "payload-too-large",
                "Payload too large",
                vec![field("body", "must be at most 2 MiB")],
            ),
            s if s.is_server_error() => ("internal", "Internal server error", vec![]),
            _ => (
                "bad-request",
                "Bad request",
                vec![field(
                    "request",
                    status.canonical_reason().unwrap_or("bad request"),
                )],
            ),
        };
        let detail = errors
            .first()
            .map(|e| e.message.clone())
            .unwrap_or_else(|| {
                "the server failed to handle the request; quote the request_id when reporting it"
                    .into()
            });
        json!({
            "type": format!("urn:pontoon:problem:{kind}"),
            "title": title,
            "status": status.as_u16(),
            "detail": detail,
            "errors": errors,
        })
    };
    if let Value::Object(m) = &mut value {
        m.insert("instance".into(), Value::String(path));
        if let Some(id) = request_id {
            m.insert("request_id".into(), Value::String(id));
        }
        if m.get("errors")
            .is_some_and(|e| e.as_array().is_some_and(|a| a.is_empty()))
        {
            m.remove("errors");
        }
    }
    let bytes = value.to_string();
    parts
        .headers
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
    parts.headers.remove(header::CONTENT_LENGTH);
    Response::from_parts(parts, Body::from(bytes))
}

/// Methods served on `path`, from the route table (`{param}` segments match anything).
fn allowed_methods(path: &str) -> Vec<&'static str> {
    static TABLE: std::sync::OnceLock<Vec<(&'static str, &'static str)>> =
        std::sync::OnceLock::new();
    let table = TABLE.get_or_init(super::route_table);
    let segs: Vec<&str> = path.trim_end_matches('/').split('/').collect();
    let mut out: Vec<&'static str> = table
        .iter()
        .filter(|(_, pattern)| {
            let p: Vec<&str> = pattern.split('/').collect();
            p.len() == segs.len()
                && p.iter()
                    .zip(&segs)
                    .all(|(a, b)| a == b || (a.starts_with('{') && a.ends_with('}')))
        })
        .map(|(m, _)| *m)
        .collect();
    // /v1/permits/check also matches /v1/permits/{id}; both serve GET, so merging is exact.
    out.sort_unstable();
    out.dedup();
    out
}

/// Fallback for unknown routes.
pub async fn route_not_found(req: Request) -> Error {
    Error::not_found(
        "path",
        format!("no route {} {}", req.method(), req.uri().path()),
    )
}
