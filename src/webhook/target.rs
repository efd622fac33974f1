//! A webhook's destination: its URL parsed and checked (scheme, host, port, size), and the
//! allow-list of hosts (`PONTOON_WEBHOOK_ALLOWED_HOSTS`). Pure; the addresses a host resolves
//! to are checked at each attempt (the outbound path, `http.rs`), by `super::address`.

use std::net::IpAddr;

/// A parsed destination.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Destination {
    /// Lowercase, without an IPv6 literal's brackets.
    pub host: String,
    pub port: u16,
    /// The `Host` header (the URL's authority).
    pub authority: String,
    /// Path and query, `/` at least.
    pub path: String,
    /// `https://`: the connection is TLS, the certificate verified for `host` (`super::tls`).
    pub tls: bool,
}

impl Destination {
    /// The host as an IP address, when the URL names one.
    pub fn ip(&self) -> Option<IpAddr> {
        self.host.parse().ok()
    }
}

/// Parse a subscription's `url`: `https://host[:port]/path[?query]` (or `http://`), without
/// user info or a fragment, at most `limits::MAX_WEBHOOK_URL_BYTES`.
pub fn parse(url: &str) -> Result<Destination, String> {
    let most = crate::limits::MAX_WEBHOOK_URL_BYTES;
    if url.len() > most {
        return Err(format!("at most {most} bytes, got {}", url.len()));
    }
    if url.contains('#') {
        return Err("a fragment (#…) is never sent: remove it".into());
    }
    let uri: hyper::Uri = url.parse().map_err(|e| {
        format!("not an absolute URL ({e}); e.g. http://receiver.example:8080/hooks")
    })?;
    let tls = match uri.scheme_str() {
        Some("https") => true,
        Some("http") => false,
        _ => return Err("the scheme must be https or http".into()),
    };
    let authority = uri
        .authority()
        .ok_or("a host is required, e.g. http://receiver.example/hooks")?;
    if authority.as_str().contains('@') {
        return Err("user info (user:password@) is not allowed in the URL".into());
    }
    let host = authority
        .host()
        .trim_start_matches('[')
        .trim_end_matches(']')
        .to_ascii_lowercase();
    if host.is_empty() {
        return Err("a host is required".into());
    }
    let port = match authority.port_u16() {
        Some(0) => return Err("port 0 cannot be connected to".into()),
        Some(p) => p,
        None if authority.as_str().ends_with(':') => {
            return Err("an empty port: give one or leave out the colon".into());
        }
        None if tls => 443,
        None => 80,
    };
    let path = uri
        .path_and_query()
        .map_or("/".to_string(), |p| p.as_str().to_string());
    Ok(Destination {
        host,
        port,
        authority: authority.as_str().to_string(),
        path: if path.is_empty() { "/".into() } else { path },
        tls,
    })
}

/// The hosts webhooks may be sent to.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct AllowList {
    /// `(host, port)`; `None`: any port of the host.
    entries: Vec<(String, Option<u16>)>,
}

impl AllowList {
    /// From the configured entries (`host` or `host:port`, an IPv6 literal in brackets).
    pub fn new(entries: &[String]) -> Result<Self, String> {
        let mut out = Vec::new();
        for e in entries {
            let e = e.trim().to_ascii_lowercase();
            let (host, port) = match e.rsplit_once(':') {
                Some((h, p)) if !h.is_empty() && (!h.contains(':') || h.ends_with(']')) => {
                    let port = p
                        .parse::<u16>()
                        .map_err(|_| format!("PONTOON_WEBHOOK_ALLOWED_HOSTS: bad port in {e:?}"))?;
                    (h.to_string(), Some(port))
                }
                _ => (e.clone(), None),
            };
            let host = host
                .trim_start_matches('[')
                .trim_end_matches(']')
                .to_string();
            if host.is_empty() {
                return Err(format!(
                    "PONTOON_WEBHOOK_ALLOWED_HOSTS: empty host in {e:?}"
                ));
            }
            out.push((host, port));
        }
        Ok(Self { entries: out })
    }

    /// No list: any host, its addresses public.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// `d`'s host (and port) is on the list.
    pub fn lists(&self, d: &Destination) -> bool {
        self.entries
            .iter()
            .any(|(h, p)| *h == d.host && p.is_none_or(|p| p == d.port))
    }

    /// Why `d` may not be a destination at all (before any address is looked at).
    pub fn refusal(&self, d: &Destination) -> Option<String> {
        if !self.is_empty() && !self.lists(d) {
            return Some(format!(
                "{}:{} is not on the allow-list of webhook hosts (PONTOON_WEBHOOK_ALLOWED_HOSTS)",
                d.host, d.port
            ));
        }
        // A literal address is checked now; a name's addresses at each attempt.
        if let Some(ip) = d.ip()
            && !self.lists(d)
            && let Some(why) = super::address::refusal(ip)
        {
            return Some(format!(
                "{ip} is {why}: refused unless its host is on PONTOON_WEBHOOK_ALLOWED_HOSTS"
            ));
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_parse_into_host_port_and_path() {
        let d = parse("http://Receiver.Example:8080/hooks?x=1").unwrap();
        assert_eq!(
            (
                d.host.as_str(),
                d.port,
                d.path.as_str(),
                d.authority.as_str()
            ),
            (
                "receiver.example",
                8080,
                "/hooks?x=1",
                "Receiver.Example:8080"
            )
        );
        assert_eq!(parse("http://[::1]:9/").unwrap().host, "::1");
        assert_eq!(parse("http://h").unwrap().port, 80);
        let secure = parse("https://h/x").unwrap();
        assert_eq!((secure.port, secure.tls), (443, true));
        assert!(!parse("http://h:443/").unwrap().tls);
        for bad in [
            "ftp://h/",
            "/relative",
            "http://user:pw@h/",
            "http://h:0/",
            "http://h/#frag",
            "not a url",
        ] {
            assert!(parse(bad).is_err(), "{bad}");
        }
        let long = format!(
            "http://h/{}",
            "a".repeat(crate::limits::MAX_WEBHOOK_URL_BYTES)
        );
        assert!(parse(&long).unwrap_err().contains("bytes"));
    }

    #[test]
    fn the_allow_list_decides_hosts_and_private_literals() {
        let open = AllowList::default();
        assert!(
            open.refusal(&parse("http://hooks.example/").unwrap())
                .is_none()
        );
        // Literal private or loopback addresses are refused without a list entry.
        for url in ["http://127.0.0.1:9/", "http://10.0.0.1/", "http://[::1]/"] {
            assert!(open.refusal(&parse(url).unwrap()).is_some(), "{url}");
        }
        let list = AllowList::new(&["127.0.0.2:8080".into(), "Hooks.Example".into()]).unwrap();
        assert!(
            list.refusal(&parse("http://127.0.0.2:8080/").unwrap())
                .is_none()
        );
        assert!(
            list.refusal(&parse("http://127.0.0.2:8081/").unwrap())
                .is_some()
        );
        assert!(
            list.refusal(&parse("http://hooks.example:1234/").unwrap())
                .is_none()
        );
        assert!(
            list.refusal(&parse("http://other.example/").unwrap())
                .is_some()
        );
        let v6 = AllowList::new(&["[::1]:9".into()]).unwrap();
        assert!(v6.refusal(&parse("http://[::1]:9/").unwrap()).is_none());
        assert!(AllowList::new(&["h:x".into()]).is_err());
    }
}
