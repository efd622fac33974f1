//! Request extraction that fails as problem+json naming the field: JSON bodies ([`JsonBody`]),
//! query parameters ([`Params`], which also rejects unknown parameters) and opaque page tokens.

use std::collections::HashSet;

use axum::body::Bytes;
use axum::extract::{FromRequest, Request};
use axum::http::{StatusCode, header};
use base64::Engine;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::error::Error;
use crate::input::request::FieldError;

/// A JSON body, decoded to a value (typed decoding is the handler's, with field paths).
///
/// `Content-Type: application/json` (parameters such as `charset` aside) is required, as the
/// document says: 415 otherwise (another `+json` type too), also when
/// it is missing (a browser page can send a cross-origin POST without a preflight only with
/// a non-JSON type). The body must arrive within the [`BodyTimeout`] (408 otherwise).
pub struct JsonBody(pub Value);

/// How long a request body may take to arrive (set per request by the app, from the config).
#[derive(Debug, Clone, Copy)]
pub struct BodyTimeout(pub std::time::Duration);

impl<S: Send + Sync> FromRequest<S> for JsonBody {
    type Rejection = Error;

    async fn from_request(req: Request, state: &S) -> Result<Self, Error> {
        let essence = match req.headers().get(header::CONTENT_TYPE) {
            Some(ct) => {
                let ct = ct.to_str().unwrap_or("").to_ascii_lowercase();
                ct.split(';').next().unwrap_or("").trim().to_string()
            }
            None => String::new(),
        };
        if essence != "application/json" {
            return Err(Error::UnsupportedMediaType(if essence.is_empty() {
                "required: Content-Type: application/json".into()
            } else {
                format!("must be application/json, got {essence:?}")
            }));
        }
        let limit = req
            .extensions()
            .get::<BodyTimeout>()
            .map_or(std::time::Duration::from_secs(30), |t| t.0);
        let read = tokio::time::timeout(limit, Bytes::from_request(req, state))
            .await
            .map_err(|_| {
                Error::RequestTimeout(format!(
                    "the body did not arrive within {} s (PONTOON_BODY_TIMEOUT)",
                    limit.as_secs_f64()
                ))
            })?;
        let bytes = read.map_err(|e| {
            if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
                Error::PayloadTooLarge
            } else {
                Error::MalformedJson(e.body_text())
            }
        })?;
        if bytes.iter().all(u8::is_ascii_whitespace) {
            return Err(Error::MalformedJson("the body is empty".into()));
        }
        let value: Value =
            serde_json::from_slice(&bytes).map_err(|e| Error::MalformedJson(e.to_string()))?;
        // No request schema allows null: omitting a field gives its default, and an explicit
        // null would be stored and echoed where the document promises a value.
        if let Some(path) = first_null(&value, String::new()) {
            return Err(Error::Validation(vec![FieldError {
                field: if path.is_empty() { "body".into() } else { path },
                message: "must not be null: omit the field to get its default".into(),
            }]));
        }
        Ok(JsonBody(value))
    }
}

/// The JSON path (`a.b[2].c`) of the first null in `v`, if any.
fn first_null(v: &Value, path: String) -> Option<String> {
    match v {
        Value::Null => Some(path),
        Value::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, x)| first_null(x, format!("{path}[{i}]"))),
        Value::Object(m) => m.iter().find_map(|(k, x)| {
            first_null(
                x,
                if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                },
            )
        }),
        _ => None,
    }
}

/// Query parameters, read one by one with their allowed ranges.
pub struct Params {
    pairs: Vec<(String, String)>,
    used: HashSet<String>,
    errors: Vec<FieldError>,
}

impl Params {
    pub fn parse(raw: Option<&str>) -> Result<Self, Error> {
        let pairs: Vec<(String, String)> = serde_urlencoded::from_str(raw.unwrap_or(""))
            .map_err(|e| Error::bad_param("query", format!("unreadable query string: {e}")))?;
        Ok(Self {
            pairs,
            used: HashSet::new(),
            errors: Vec::new(),
        })
    }

    fn fail(&mut self, name: &str, message: String) {
        self.errors.push(FieldError {
            field: name.into(),
            message,
        });
    }

    /// The raw value, if given once. An empty value is an error (omit the parameter instead).
    pub fn str(&mut self, name: &str) -> Option<String> {
        self.used.insert(name.to_string());
        let vals: Vec<&String> = self
            .pairs
            .iter()
            .filter(|(k, _)| k == name)
            .map(|(_, v)| v)
            .collect();
        match vals.as_slice() {
            [] => None,
            [v] if v.is_empty() => {
                self.fail(name, "must not be empty: omit the parameter instead".into());
                None
            }
            [v] => Some((*v).clone()),
            _ => {
                self.fail(name, "give this parameter at most once".into());
                None
            }
        }
    }

    pub fn required(&mut self, name: &str, what: &str) -> Option<String> {
        let v = self.str(name);
        if v.is_none() && !self.errors.iter().any(|e| e.field == name) {
            self.fail(name, format!("required: {what}"));
        }
        v
    }

    /// A number in `lo..=hi`.
    pub fn f64_in(&mut self, name: &str, lo: f64, hi: f64, required: bool) -> Option<f64> {
        let v = if required {
            self.required(name, &format!("a number from {lo} to {hi}"))
        } else {
            self.str(name)
        }?;
        match v.parse::<f64>() {
            Ok(x) if x.is_finite() && x >= lo && x <= hi => Some(x),
            _ => {
                self.fail(
                    name,
                    format!("must be a number from {lo} to {hi}, got {v:?}"),
                );
                None
            }
        }
    }

    /// A speed-like number in `(lo, hi]`.
    pub fn f64_above(&mut self, name: &str, lo: f64, hi: f64, required: bool) -> Option<f64> {
        let v = if required {
            self.required(name, &format!("a number > {lo} and <= {hi}"))
        } else {
            self.str(name)
        }?;
        match v.parse::<f64>() {
            Ok(x) if x.is_finite() && x > lo && x <= hi => Some(x),
            _ => {
                self.fail(
                    name,
                    format!("must be a number > {lo} and <= {hi}, got {v:?}"),
                );
                None
            }
        }
    }

    pub fn int_in(&mut self, name: &str, lo: i64, hi: i64) -> Option<i64> {
        let v = self.str(name)?;
        match v.parse::<i64>() {
            Ok(x) if (lo..=hi).contains(&x) => Some(x),
            _ => {
                self.fail(
                    name,
                    format!("must be an integer from {lo} to {hi}, got {v:?}"),
                );
                None
            }
        }
    }

    pub fn one_of(&mut self, name: &str, allowed: &[&str]) -> Option<String> {
        let v = self.str(name)?;
        if allowed.contains(&v.as_str()) {
            Some(v)
        } else {
            self.fail(
                name,
                format!("must be one of {}, got {v:?}", allowed.join(", ")),
            );
            None
        }
    }

    pub fn bool(&mut self, name: &str) -> Option<bool> {
        match self.str(name)?.as_str() {
            "true" | "1" => Some(true),
            "false" | "0" => Some(false),
            other => {
                self.fail(name, format!("must be true or false, got {other:?}"));
                None
            }
        }
    }

    /// `page_size` (1–100, default 20).
    pub fn page_size(&mut self) -> i64 {
        self.int_in("page_size", 1, 100).unwrap_or(20)
    }

    /// Reject unknown parameters and report everything found wrong.
    pub fn finish(mut self) -> Result<(), Error> {
        let unknown: Vec<String> = self
            .pairs
            .iter()
            .map(|(k, _)| k.clone())
            .filter(|k| !self.used.contains(k))
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let mut known: Vec<&String> = self.used.iter().collect();
        known.sort();
        let known = known
            .iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join(", ");
        for k in unknown {
            self.fail(&k, format!("unknown parameter; allowed: {known}"));
        }
        if self.errors.is_empty() {
            Ok(())
        } else {
            Err(Error::BadRequest(self.errors))
        }
    }
}

/// An opaque page token: the keyset position plus a fingerprint of the filters it was made
/// for (a token is refused with other filters).
#[derive(Debug, Serialize, Deserialize)]
struct Token<C> {
    c: C,
    f: String,
}

/// One page of a keyset listing whose rows were fetched with `limit + 1`: the first `limit`
/// rows, and when there were more, the next page's token from the last row shown.
pub fn keyset_page<'a, T, C: Serialize>(
    rows: &'a [T],
    limit: i64,
    filters: &str,
    cursor: impl Fn(&T) -> C,
) -> (&'a [T], Option<String>) {
    let limit = usize::try_from(limit).unwrap_or(0);
    let shown = &rows[..rows.len().min(limit)];
    let next = (rows.len() > limit)
        .then(|| shown.last())
        .flatten()
        .map(|r| encode_token(&cursor(r), filters));
    (shown, next)
}

pub fn encode_token<C: Serialize>(cursor: &C, filters: &str) -> String {
    let t = Token {
        c: cursor,
        f: crate::permit::short_hash(filters.as_bytes(), 6),
    };
    base64::engine::general_purpose::URL_SAFE_NO_PAD
        .encode(serde_json::to_vec(&t).expect("token serialises"))
}

pub fn decode_token<C: for<'de> Deserialize<'de>>(
    token: Option<String>,
    filters: &str,
) -> Result<Option<C>, Error> {
    let Some(token) = token else {
        return Ok(None);
    };
    let bad = || {
        Error::bad_param(
            "page_token",
            "not a page token from this listing with these filters; start again without page_token",
        )
    };
    let bytes = base64::engine::general_purpose::URL_SAFE_NO_PAD
        .decode(token.as_bytes())
        .map_err(|_| bad())?;
    let t: Token<C> = serde_json::from_slice(&bytes).map_err(|_| bad())?;
    if t.f != crate::permit::short_hash(filters.as_bytes(), 6) {
        return Err(bad());
    }
    Ok(Some(t.c))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// limit + 1 rows fetched: `limit` shown and a token that decodes to the last one shown;
    /// exactly `limit` (or fewer): no token; a token is bound to its filters.
    #[test]
    fn a_keyset_page_cuts_and_points_past_its_last_row() {
        let rows = [10, 11, 12];
        let (shown, next) = keyset_page(&rows, 2, "f", |r| *r);
        assert_eq!(shown, [10, 11]);
        let after: Option<i32> = decode_token(next.clone(), "f").unwrap();
        assert_eq!(after, Some(11));
        assert!(decode_token::<i32>(next, "other filters").is_err());
        assert_eq!(keyset_page(&rows[..2], 2, "f", |r| *r), (&rows[..2], None));
        assert_eq!(keyset_page(&rows[..0], 2, "f", |r| *r), (&rows[..0], None));
    }
}
