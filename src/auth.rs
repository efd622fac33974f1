//! Who may do what: API keys (bearer tokens), roles, the route policy and per-key rate limits.
//!
//! A key is `pnt_` followed by 32 random bytes (base64url): 256 bits, so it is stored only as
//! its SHA-256 ([`token_hash`]); a slow password hash buys nothing against a random token.
//! Roles are ordered, each including the one below: `viewer` reads, `planner` also submits
//! assessments, registers bridges and cancels its own jobs, `approver` also revokes permits,
//! manages keys, cancels any job and reads the audit. [`access`] is the one table saying which
//! role each route needs; a route missing from it is refused (fail closed).
//!
//! No I/O here: the HTTP side is `api::auth`, the keys are stored by `store`.

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use base64::Engine;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    Viewer,
    Planner,
    Approver,
}

impl Role {
    pub const ALL: [Role; 3] = [Role::Viewer, Role::Planner, Role::Approver];
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Viewer => "viewer",
            Role::Planner => "planner",
            Role::Approver => "approver",
        }
    }
    pub fn parse(s: &str) -> Option<Role> {
        Role::ALL.into_iter().find(|r| r.as_str() == s)
    }
}

/// Who is making a request.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Principal {
    /// The key id (`key-…`), recorded as owner and in the audit.
    pub key_id: String,
    pub name: String,
    pub role: Role,
}

impl Principal {
    /// The principal of every request when authentication is off (local development only).
    pub fn local_development() -> Self {
        Self {
            key_id: "local-dev".into(),
            name: "authentication off".into(),
            role: Role::Approver,
        }
    }
    pub fn may(&self, role: Role) -> bool {
        self.role >= role
    }
}

pub const TOKEN_PREFIX: &str = "pnt_";
/// A token is the prefix and 43 base64url characters; anything longer is refused unread.
pub const MAX_TOKEN_LEN: usize = 128;

/// A new key: (token shown once, its hash to store, key id).
pub fn new_token() -> (String, String, String) {
    let mut secret = [0u8; 32];
    getrandom::fill(&mut secret).expect("the operating system's random source works");
    let token = format!(
        "{TOKEN_PREFIX}{}",
        base64::engine::general_purpose::URL_SAFE_NO_PAD.encode(secret)
    );
    let mut idb = [0u8; 6];
    getrandom::fill(&mut idb).expect("the operating system's random source works");
    let id = format!(
        "key-{}",
        idb.iter().map(|b| format!("{b:02x}")).collect::<String>()
    );
    let hash = token_hash(&token);
    (token, hash, id)
}

/// Lower-case hex SHA-256 of a token.
pub fn token_hash(token: &str) -> String {
    Sha256::digest(token.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// What a route needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// No key (health and readiness probes).
    Public,
    Needs(Role),
}

/// The role each route needs, by method and route pattern (`None`: no route matched, e.g.
/// a 404; a viewer key is still needed, so unknown paths reveal nothing to strangers).
pub fn access(method: &str, pattern: Option<&str>) -> Access {
    use Role::*;
    let Some(p) = pattern else {
        return Access::Needs(Viewer);
    };
    let role = match (method, p) {
        ("GET", "/v1/health" | "/v1/ready") => return Access::Public,
        ("GET" | "HEAD", "/v1/audit" | "/v1/keys" | "/v1/nodes") => Approver,
        // Webhooks (their URLs and delivery logs too), every method: approvers only.
        (_, p) if p.starts_with("/v1/webhooks") => Approver,
        ("POST", "/v1/keys" | "/v1/keys/{id}/revoke" | "/v1/permits/{id}/revoke") => Approver,
        // Planners may cancel only their own jobs: the handler checks the owner.
        ("POST", "/v1/assessments" | "/v1/bridges" | "/v1/assessments/{id}/cancel") => Planner,
        ("POST", "/v1/capacity-studies" | "/v1/capacity-studies/{id}/cancel") => Planner,
        // A bridge's site, as registering it.
        ("PUT", "/v1/bridges/{id}/site") => Planner,
        ("GET" | "HEAD", _) => Viewer,
        // Fail closed: a new write route must be added here to be reachable.
        _ => Approver,
    };
    Access::Needs(role)
}

/// Per-key token buckets: `per_s` requests a second on average, bursts of `burst`.
pub struct RateLimiter {
    per_s: f64,
    burst: f64,
    buckets: Mutex<HashMap<String, (f64, Instant)>>,
}

impl RateLimiter {
    /// `per_s <= 0` disables limiting.
    pub fn new(per_s: f64, burst: f64) -> Self {
        Self {
            per_s,
            burst: burst.max(1.0),
            buckets: Mutex::new(HashMap::new()),
        }
    }

    /// Take one token for `key`, or say how long until one is available.
    pub fn take(&self, key: &str, now: Instant) -> Result<(), Duration> {
        if self.per_s <= 0.0 {
            return Ok(());
        }
        let mut b = self.buckets.lock().expect("rate limiter");
        // Keys are few (created by approvers); still, never let the map grow without bound.
        if b.len() > 10_000 {
            b.clear();
        }
        let (tokens, last) = b.entry(key.to_string()).or_insert((self.burst, now));
        let elapsed = now.saturating_duration_since(*last).as_secs_f64();
        *tokens = (*tokens + elapsed * self.per_s).min(self.burst);
        *last = now;
        if *tokens >= 1.0 {
            *tokens -= 1.0;
            Ok(())
        } else {
            Err(Duration::from_secs_f64((1.0 - *tokens) / self.per_s))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_random_and_hashed() {
        let (t1, h1, id1) = new_token();
        let (t2, h2, id2) = new_token();
        assert_ne!(t1, t2);
        assert_ne!(id1, id2);
        assert!(t1.starts_with(TOKEN_PREFIX));
        // 32 bytes in unpadded base64url.
        assert_eq!(t1.len(), TOKEN_PREFIX.len() + 43);
        assert_eq!(h1, token_hash(&t1));
        assert_ne!(h1, h2);
        // SHA-256("abc") from FIPS 180-2, appendix B.1.
        assert_eq!(
            token_hash("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn every_route_has_a_policy_and_writes_need_more_than_viewer() {
        for (m, p) in crate::api::route_table() {
            let a = access(m, Some(p));
            if m != "GET" {
                assert!(
                    matches!(a, Access::Needs(r) if r >= Role::Planner),
                    "{m} {p}: {a:?}"
                );
            }
            if a == Access::Public {
                assert!(p == "/v1/health" || p == "/v1/ready", "{m} {p} public");
            }
        }
        assert_eq!(
            access("POST", Some("/v1/permits/{id}/revoke")),
            Access::Needs(Role::Approver)
        );
        assert_eq!(access("GET", None), Access::Needs(Role::Viewer));
        // The pages read what a viewer may read as JSON; never public.
        for p in ["/v1/assessments/{id}/report", "/v1/permits/{id}/page"] {
            assert_eq!(access("GET", Some(p)), Access::Needs(Role::Viewer), "{p}");
        }
        assert_eq!(
            access("DELETE", Some("/v1/x")),
            Access::Needs(Role::Approver)
        );
    }

    #[test]
    fn token_bucket_refills_at_its_rate() {
        let l = RateLimiter::new(2.0, 3.0);
        let t0 = Instant::now();
        for _ in 0..3 {
            assert!(l.take("k", t0).is_ok());
        }
        let wait = l.take("k", t0).unwrap_err();
        assert!((wait.as_secs_f64() - 0.5).abs() < 1e-9, "{wait:?}");
        // Another key has its own bucket.
        assert!(l.take("other", t0).is_ok());
        // Half a second later one token is back.
        assert!(l.take("k", t0 + Duration::from_millis(500)).is_ok());
        assert!(l.take("k", t0 + Duration::from_millis(500)).is_err());
        assert!(RateLimiter::new(0.0, 1.0).take("k", t0).is_ok());
    }
}
