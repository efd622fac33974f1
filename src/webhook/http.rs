//! One outbound POST of a delivery, made so that no check can be bypassed: the host is
//! resolved here, once; every address it resolves to is checked by the classifier
//! (`super::address`) unless the host is on the allow-list; the connection is made to a
//! checked address (no second lookup, so a name cannot rebind between check and connect);
//! redirects are never followed (a 3xx fails the attempt); an `https://` destination is spoken
//! to through TLS with its certificate verified for the URL's host (`super::tls`); connecting
//! (with the TLS handshake) and the answer each have a timeout and the answer's body is read to
//! a bound.

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use axum::body::Bytes;
use http_body_util::{BodyExt, Full};
use hyper_util::rt::TokioIo;
use tokio::io::{AsyncRead, AsyncWrite};
use tokio_rustls::TlsConnector;
use tokio_rustls::rustls::ClientConfig;

use super::target::{AllowList, Destination};
use crate::config::WebhookConfig;

/// How an attempt went.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Answer {
    /// The receiver's status, if it answered.
    pub status: Option<u16>,
    /// Why the attempt failed; `None`: a 2xx.
    pub error: Option<String>,
}

impl Answer {
    fn failed(error: String) -> Self {
        Self {
            status: None,
            error: Some(error),
        }
    }
}

/// The addresses to connect to: `d`'s literal address or what its host resolves to (once),
/// each checked unless the host is listed. Any refused address refuses the destination.
pub async fn resolve(
    d: &Destination,
    allow: &AllowList,
    timeout: Duration,
) -> Result<Vec<SocketAddr>, String> {
    if let Some(why) = allow.refusal(d) {
        return Err(why);
    }
    let addrs: Vec<SocketAddr> = match d.ip() {
        Some(ip) => vec![SocketAddr::new(ip, d.port)],
        None => tokio::time::timeout(timeout, tokio::net::lookup_host((d.host.as_str(), d.port)))
            .await
            .map_err(|_| format!("resolving {} timed out", d.host))?
            .map_err(|e| format!("cannot resolve {}: {e}", d.host))?
            .take(crate::limits::MAX_WEBHOOK_ADDRESSES)
            .collect(),
    };
    if addrs.is_empty() {
        return Err(format!("{} resolves to no address", d.host));
    }
    if !allow.lists(d) {
        for a in &addrs {
            if let Some(why) = super::address::refusal(a.ip()) {
                return Err(format!(
                    "{} resolves to {}, {why}: refused unless the host is on \
                     PONTOON_WEBHOOK_ALLOWED_HOSTS",
                    d.host,
                    a.ip()
                ));
            }
        }
    }
    Ok(addrs)
}

/// POST `body` to `d` with `headers`, connecting only to `addrs` (from [`resolve`]); through
/// TLS with `tls` when `d` is `https://`.
pub async fn post(
    d: &Destination,
    addrs: &[SocketAddr],
    headers: &[(&str, String)],
    body: String,
    cfg: &WebhookConfig,
    tls: &Arc<ClientConfig>,
) -> Answer {
    let mut stream = None;
    let mut last = String::from("no address");
    for a in addrs {
        match tokio::time::timeout(cfg.connect_timeout, tokio::net::TcpStream::connect(a)).await {
            Ok(Ok(s)) => {
                stream = Some(s);
                break;
            }
            Ok(Err(e)) => last = format!("cannot connect to {a}: {e}"),
            Err(_) => last = format!("connecting to {a} timed out"),
        }
    }
    let Some(stream) = stream else {
        return Answer::failed(last);
    };
    let answer = if d.tls {
        let name = match super::tls::server_name(&d.host) {
            Ok(n) => n,
            Err(e) => return Answer::failed(e),
        };
        let handshake = TlsConnector::from(tls.clone()).connect(name, stream);
        match tokio::time::timeout(cfg.connect_timeout, handshake).await {
            Err(_) => return Answer::failed("the TLS handshake timed out".into()),
            Ok(Err(e)) => return Answer::failed(format!("TLS: {e}")),
            Ok(Ok(s)) => {
                tokio::time::timeout(cfg.response_timeout, exchange(s, d, headers, body)).await
            }
        }
    } else {
        tokio::time::timeout(cfg.response_timeout, exchange(stream, d, headers, body)).await
    };
    answer.unwrap_or_else(|_| {
        Answer::failed(format!(
            "no answer within {} ms",
            cfg.response_timeout.as_millis()
        ))
    })
}

async fn exchange<S: AsyncRead + AsyncWrite + Unpin + Send + 'static>(
    stream: S,
    d: &Destination,
    headers: &[(&str, String)],
    body: String,
) -> Answer {
    let (mut send, conn) =
        match hyper::client::conn::http1::handshake::<_, Full<Bytes>>(TokioIo::new(stream)).await {
            Ok(x) => x,
            Err(e) => return Answer::failed(format!("HTTP handshake: {e}")),
        };
    let driver = tokio::spawn(conn);
    let mut req = hyper::Request::post(d.path.as_str())
        .header(hyper::header::HOST, d.authority.as_str())
        .header(hyper::header::CONTENT_TYPE, "application/json")
        .header(
            hyper::header::USER_AGENT,
            concat!("pontoon-webhooks/", env!("CARGO_PKG_VERSION")),
        );
    for (k, v) in headers {
        req = req.header(*k, v.as_str());
    }
    let req = match req.body(Full::new(Bytes::from(body))) {
        Ok(r) => r,
        Err(e) => return Answer::failed(format!("request: {e}")),
    };
    let answer = match send.send_request(req).await {
        Err(e) => Answer::failed(format!("sending: {e}")),
        Ok(resp) => {
            let status = resp.status();
            let location = resp
                .headers()
                .get(hyper::header::LOCATION)
                .and_then(|l| l.to_str().ok())
                .map(str::to_string);
            // Read a bounded part of the body (the receiver's answer is not used).
            let mut body = resp.into_body();
            let mut read = 0usize;
            while read < crate::limits::MAX_WEBHOOK_RESPONSE_BYTES {
                match body.frame().await {
                    Some(Ok(f)) => read += f.data_ref().map_or(0, |b| b.len()),
                    _ => break,
                }
            }
            let error = if status.is_success() {
                None
            } else if status.is_redirection() {
                Some(format!(
                    "HTTP {status}: redirects are not followed (Location: {})",
                    location.as_deref().unwrap_or("none")
                ))
            } else {
                Some(format!("HTTP {status}"))
            };
            Answer {
                status: Some(status.as_u16()),
                error,
            }
        }
    };
    driver.abort();
    answer
}
