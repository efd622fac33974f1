//! HTTP hygiene against browsers driving a local instance: the Host header check (DNS
//! rebinding) and CORS (off unless origins are configured). JSON bodies require
//! `Content-Type: application/json` ([`super::extract::JsonBody`]), so a page cannot send a
//! "simple" cross-origin POST without a preflight, and without CORS the preflight fails.

use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{HeaderValue, Method, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use tower_http::cors::{AllowOrigin, CorsLayer};

use super::error::Error;

/// Which Host header values the service answers.
///
/// Accepted: any IP literal (a rebinding page reaches us only under its own DNS name, so an
/// IP literal cannot be one), `localhost`, the listening address, and the configured names
/// (`PONTOON_ALLOWED_HOSTS`; `*` accepts any). The rule applies to what names the target: a
/// request needs exactly one Host header, and a request in absolute form
/// (`GET http://name/v1/… HTTP/1.1`, which a server must answer for its URI's authority and
/// not its Host, RFC 9112 §3.2.2) must name an allowed host in its URI as well.
#[derive(Debug, Clone)]
pub struct HostPolicy {
    any: bool,
    names: Vec<String>,
}

impl HostPolicy {
    pub fn new(addr: SocketAddr, allowed: &[String]) -> Self {
        let mut names: Vec<String> = vec!["localhost".into(), addr.ip().to_string()];
        let mut any = false;
        for a in allowed {
            let a = a.trim().to_ascii_lowercase();
            if a == "*" {
                any = true;
            } else if !a.is_empty() {
                names.push(a);
            }
        }
        Self { any, names }
    }

    /// Whether `host` (a Host header value, `name[:port]` or `[v6][:port]`) is allowed.
    pub fn allows(&self, host: &str) -> bool {
        if self.any {
            return true;
        }
        let host = host.trim().to_ascii_lowercase();
        if self.names.contains(&host) {
            return true;
        }
        let name = strip_port(&host);
        if name
            .trim_matches(|c| c == '[' || c == ']')
            .parse::<IpAddr>()
            .is_ok()
        {
            return true;
        }
        self.names.iter().any(|n| n == name)
    }
}

/// `name:port` → `name`, `[::1]:port` → `[::1]`.
fn strip_port(host: &str) -> &str {
    if host.starts_with('[') {
        return match host.find(']') {
            Some(i) => &host[..=i],
            None => host,
        };
    }
    match host.rsplit_once(':') {
        Some((n, p)) if p.bytes().all(|b| b.is_ascii_digit()) => n,
        _ => host,
    }
}

/// Why a request's target host is not served, if it is not: its Host header (missing, repeated
/// or not allowed) or its absolute-form URI's authority.
pub fn host_refusal(
    policy: &HostPolicy,
    headers: &axum::http::HeaderMap,
    uri: &axum::http::Uri,
) -> Option<String> {
    let mut hosts = headers.get_all(header::HOST).iter();
    let Some(h) = hosts.next() else {
        return Some(
            "the request has no Host header; send the host name (or address) of this service"
                .into(),
        );
    };
    if hosts.next().is_some() {
        return Some("more than one Host header: send exactly one".into());
    }
    let h = h.to_str().unwrap_or("\u{fffd}");
    if !policy.allows(h) {
        return Some(format!(
            "host {h:?} is not served here; add it to PONTOON_ALLOWED_HOSTS if it names this service"
        ));
    }
    match uri.authority() {
        Some(a) if !policy.allows(a.as_str()) || a.as_str().contains('@') => Some(format!(
            "the request URI names host {:?}, which is not served here; add it to PONTOON_ALLOWED_HOSTS if it names this service",
            a.as_str()
        )),
        _ => None,
    }
}

/// Middleware: refuse requests whose target host is not allowed (400 problem+json).
pub async fn check_host(
    State(policy): State<Arc<HostPolicy>>,
    req: Request,
    next: Next,
) -> Response {
    match host_refusal(&policy, req.headers(), req.uri()) {
        Some(why) => Error::HostNotAllowed(why).into_response(),
        None => next.run(req).await,
    }
}

/// CORS for the configured origins; `None` (no CORS headers at all) when there are none.
pub fn cors(origins: &[String]) -> Option<CorsLayer> {
    let list: Vec<HeaderValue> = origins
        .iter()
        .filter_map(|o| HeaderValue::from_str(o.trim()).ok())
        .collect();
    if list.is_empty() {
        return None;
    }
    Some(
        CorsLayer::new()
            .allow_origin(AllowOrigin::list(list))
            .allow_methods([Method::GET, Method::POST])
            .allow_headers([
                header::CONTENT_TYPE,
                header::AUTHORIZATION,
                header::HeaderName::from_static("idempotency-key"),
            ])
            .expose_headers([
                header::LOCATION,
                header::RETRY_AFTER,
                header::HeaderName::from_static("x-request-id"),
            ]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hosts() {
        let p = HostPolicy::new(
            "127.0.0.1:8080".parse().unwrap(),
            &["bridge.example".into()],
        );
        for ok in [
            "127.0.0.1:8080",
            "localhost:8080",
            "localhost",
            "10.0.0.5:8080",
            "[::1]:8080",
            "bridge.example",
            "Bridge.Example:443",
        ] {
            assert!(p.allows(ok), "{ok}");
        }
        for bad in [
            "evil.example",
            "evil.example:8080",
            "localhost.evil.example",
            "127.0.0.1.nip.io",
        ] {
            assert!(!p.allows(bad), "{bad}");
        }
        assert!(HostPolicy::new("127.0.0.1:1".parse().unwrap(), &["*".into()]).allows("x.y"));
    }

    /// Issue 27, item 8: no Host, two Hosts, and an absolute-form URI naming a foreign host
    /// (with an allowed Host header beside it) are refused; an absolute-form URI naming this
    /// service is served.
    #[test]
    fn the_host_rule_covers_missing_hosts_and_absolute_uris() {
        use axum::http::{HeaderMap, HeaderValue, Uri};
        let p = HostPolicy::new("127.0.0.1:8080".parse().unwrap(), &[]);
        let headers = |hs: &[&str]| {
            let mut m = HeaderMap::new();
            for h in hs {
                m.append(header::HOST, HeaderValue::from_str(h).unwrap());
            }
            m
        };
        let origin: Uri = "/v1/health".parse().unwrap();
        let foreign: Uri = "http://evil.example/v1/health".parse().unwrap();
        let ours: Uri = "http://127.0.0.1:8080/v1/health".parse().unwrap();
        let userinfo: Uri = "http://evil.example@127.0.0.1:8080/v1/health"
            .parse()
            .unwrap();
        assert_eq!(
            host_refusal(&p, &headers(&["127.0.0.1:8080"]), &origin),
            None
        );
        assert_eq!(host_refusal(&p, &headers(&["127.0.0.1:8080"]), &ours), None);
        let why = host_refusal(&p, &headers(&[]), &origin).unwrap();
        assert!(why.contains("no Host header"), "{why}");
        let why = host_refusal(&p, &headers(&["localhost", "localhost"]), &origin).unwrap();
        assert!(why.contains("more than one Host"), "{why}");
        let why = host_refusal(&p, &headers(&["127.0.0.1:8080"]), &foreign).unwrap();
        assert!(why.contains("\"evil.example\""), "{why}");
        assert!(host_refusal(&p, &headers(&["127.0.0.1:8080"]), &userinfo).is_some());
        assert!(host_refusal(&p, &headers(&["evil.example"]), &ours).is_some());
    }
}
