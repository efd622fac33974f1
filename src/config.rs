//! Typed configuration of the job service.
//!
//! Layering: the defaults here, then environment variables, then command-line flags (clap
//! reads both in `main.rs`; a flag wins over its variable). Tests build a [`Config`] directly.

use std::time::Duration;

/// Everything `pontoon serve` can be told.
#[derive(Debug, Clone)]
pub struct Config {
    /// `sqlite://path` (the file is created on first start) or `postgres://…`.
    pub database_url: String,
    /// Worker tasks, each solving at most one job at a time (0: an API-only node).
    pub workers: usize,
    /// How long a permit stays valid after it is issued.
    pub permit_validity: Duration,
    /// How long a claimed job belongs to its worker without a heartbeat.
    pub lease: Duration,
    /// How often a running job renews its lease and stores its progress.
    pub heartbeat: Duration,
    /// How often upkeep (lease expiry, retry limit, idempotency-key expiry) runs.
    pub upkeep_interval: Duration,
    /// How long an idle worker waits before looking for work again (a POST wakes it sooner).
    pub idle_poll: Duration,
    /// How long finished idempotency keys are remembered.
    pub idempotency_ttl: Duration,
    /// `Retry-After` sent while a job is not finished [s].
    pub retry_after_s: u64,
    /// Require an API key on every route but health and readiness. Off is allowed only on a
    /// loopback address (`PONTOON_AUTH=off`, local development).
    pub auth: bool,
    /// The permit signing key (Ed25519 seed); `None`: beside the database file.
    pub signing_key_file: Option<std::path::PathBuf>,
    /// Create a new signing key even though the key file is missing while permits signed by
    /// the lost key are still valid (`PONTOON_NEW_SIGNING_KEY`); without it such a start is
    /// refused.
    pub new_signing_key: bool,
    /// Requests a second per key, on average (0: unlimited).
    pub rate_limit_per_s: f64,
    /// Requests a key may make in a burst.
    pub rate_limit_burst: f64,

    // Limits on work and connections (see `crate::limits` and docs/service.md "Limits").
    /// Wall time one job may solve before it is failed (`PONTOON_JOB_TIMEOUT`).
    pub job_timeout: Duration,
    /// Queued jobs beyond which submissions get 503 + `Retry-After` (`PONTOON_MAX_QUEUED`).
    pub max_queued: u64,
    /// Crossings one API key may hold queued or running (`PONTOON_MAX_QUEUED_CROSSINGS_PER_KEY`):
    /// its assessments' bounds and its studies' unfinished lines' estimates.
    pub max_key_crossings: u64,
    /// `Retry-After` sent with a 503 for a full queue [s].
    pub queue_full_retry_after_s: u64,
    /// Time from when the server waits for a request (new or kept-alive connection) to the end
    /// of its header (`PONTOON_HEADER_TIMEOUT`).
    pub header_read_timeout: Duration,
    /// Time to receive a request body (`PONTOON_BODY_TIMEOUT`).
    pub body_read_timeout: Duration,
    /// A connection with no bytes read or written for this long is closed (`PONTOON_IDLE_TIMEOUT`).
    pub idle_timeout: Duration,
    /// Open connections served at once (`PONTOON_MAX_CONNECTIONS`); past it, or past
    /// `max_connections_per_peer`, a connection gets only the probe lane (`api::server`).
    pub max_connections: usize,
    /// Connections one client address may hold of `max_connections`; 0: no per-client cap
    /// (`PONTOON_MAX_CONNECTIONS_PER_PEER`).
    pub max_connections_per_peer: usize,
    /// How long finished jobs' results are kept (`PONTOON_RESULT_RETENTION`); a valid permit's
    /// evidence is kept while the permit is valid.
    pub result_retention: Duration,
    /// Origins allowed by CORS (`PONTOON_CORS_ORIGINS`, comma-separated); empty: CORS off.
    pub cors_origins: Vec<String>,
    /// Host header values accepted besides the listening address and localhost
    /// (`PONTOON_ALLOWED_HOSTS`, comma-separated host or host:port; `*` accepts any).
    pub allowed_hosts: Vec<String>,
    /// How often an open event stream sends a heartbeat comment (`PONTOON_EVENT_HEARTBEAT`);
    /// at most half the idle timeout ([`Config::stream_heartbeat`]).
    pub event_heartbeat: Duration,
    /// Webhook delivery: destinations, retries, timeouts (`PONTOON_WEBHOOK_*`).
    pub webhooks: WebhookConfig,
    /// Tests only: called on the blocking thread before a job's solve. Not reachable from a
    /// request or the environment; lets a test make a solve panic.
    pub solve_hook: SolveHook,
}

/// How webhooks are delivered (docs/service.md, *Webhooks*).
#[derive(Debug, Clone, PartialEq)]
pub struct WebhookConfig {
    /// Hosts (`host` or `host:port`) webhooks may be sent to (`PONTOON_WEBHOOK_ALLOWED_HOSTS`,
    /// comma-separated). Empty: any host whose every address is public; listed: only these,
    /// and a listed host may resolve to a private or loopback address.
    pub allowed_hosts: Vec<String>,
    /// Attempts of a delivery before its dead letter (`PONTOON_WEBHOOK_MAX_ATTEMPTS`).
    pub max_attempts: u32,
    /// The wait after the first failed attempt; each later one doubles it, up to `retry_max`,
    /// less a random part of up to a quarter (`PONTOON_WEBHOOK_RETRY_BASE`).
    pub retry_base: Duration,
    /// The longest wait between attempts (`PONTOON_WEBHOOK_RETRY_MAX`).
    pub retry_max: Duration,
    /// Connecting to the receiver (`PONTOON_WEBHOOK_CONNECT_TIMEOUT`).
    pub connect_timeout: Duration,
    /// The receiver's answer after connecting, headers and bounded body
    /// (`PONTOON_WEBHOOK_TIMEOUT`).
    pub response_timeout: Duration,
    /// How often the dispatcher looks for due deliveries.
    pub poll: Duration,
    /// PEM certificates trusted for `https://` receivers besides the built-in Mozilla roots
    /// (`PONTOON_WEBHOOK_CA_FILE`; a private CA).
    pub ca_file: Option<std::path::PathBuf>,
}

impl Default for WebhookConfig {
    fn default() -> Self {
        Self {
            allowed_hosts: Vec::new(),
            max_attempts: 10,
            retry_base: Duration::from_secs(30),
            retry_max: Duration::from_secs(6 * 3600),
            connect_timeout: Duration::from_secs(5),
            response_timeout: Duration::from_secs(10),
            poll: Duration::from_millis(500),
            ca_file: None,
        }
    }
}

impl WebhookConfig {
    /// Reject settings the dispatcher cannot run with.
    pub fn check(&self) -> Result<(), String> {
        let most = crate::limits::MAX_WEBHOOK_ATTEMPTS;
        if self.max_attempts == 0 || self.max_attempts > most {
            return Err(format!(
                "webhook max attempts must be 1 to {most}, got {}",
                self.max_attempts
            ));
        }
        if self.retry_base.is_zero() || self.retry_max < self.retry_base {
            return Err(format!(
                "the webhook retry base ({:?}) must be positive and at most the retry maximum ({:?})",
                self.retry_base, self.retry_max
            ));
        }
        if self.connect_timeout.is_zero() || self.response_timeout.is_zero() || self.poll.is_zero()
        {
            return Err("webhook timeouts and poll interval must be positive".into());
        }
        self.trust_roots()?;
        Ok(())
    }

    /// The roots `https://` receivers are verified against: the built-in Mozilla roots
    /// (`webpki-roots`) and every certificate of `ca_file`, at least one, the file at most
    /// `limits::MAX_WEBHOOK_CA_FILE_BYTES`, each accepted as a root.
    pub fn trust_roots(&self) -> Result<tokio_rustls::rustls::RootCertStore, String> {
        use tokio_rustls::rustls::pki_types::{CertificateDer, pem::PemObject};
        let mut roots = tokio_rustls::rustls::RootCertStore {
            roots: webpki_roots::TLS_SERVER_ROOTS.to_vec(),
        };
        let Some(path) = &self.ca_file else {
            return Ok(roots);
        };
        let most = crate::limits::MAX_WEBHOOK_CA_FILE_BYTES;
        let bad = |why: String| format!("PONTOON_WEBHOOK_CA_FILE {}: {why}", path.display());
        let len = std::fs::metadata(path)
            .map_err(|e| bad(e.to_string()))?
            .len();
        if len > most {
            return Err(bad(format!("{len} bytes, at most {most}")));
        }
        let pem = std::fs::read(path).map_err(|e| bad(e.to_string()))?;
        let certs = CertificateDer::pem_slice_iter(&pem)
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| bad(format!("not PEM certificates: {e}")))?;
        if certs.is_empty() {
            return Err(bad(
                "holds no certificate (-----BEGIN CERTIFICATE-----)".into()
            ));
        }
        for (n, c) in certs.into_iter().enumerate() {
            roots
                .add(c)
                .map_err(|e| bad(format!("certificate {}: {e}", n + 1)))?;
        }
        Ok(roots)
    }
}

/// A test hook run before each solve with the job id (see [`Config::solve_hook`]).
#[derive(Clone, Default)]
pub struct SolveHook(pub Option<std::sync::Arc<HookFn>>);

/// The hook's signature: called with the job id.
pub type HookFn = dyn Fn(&str) + Send + Sync;

impl std::fmt::Debug for SolveHook {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "SolveHook(set)"
        } else {
            "SolveHook(none)"
        })
    }
}

impl Default for Config {
    fn default() -> Self {
        Self {
            database_url: "sqlite://pontoon.db".into(),
            workers: default_workers(),
            permit_validity: Duration::from_secs(72 * 3600),
            lease: Duration::from_secs(30),
            heartbeat: Duration::from_secs(2),
            upkeep_interval: Duration::from_secs(10),
            idle_poll: Duration::from_millis(500),
            idempotency_ttl: Duration::from_secs(24 * 3600),
            retry_after_s: 2,
            auth: true,
            signing_key_file: None,
            new_signing_key: false,
            rate_limit_per_s: 50.0,
            rate_limit_burst: 200.0,
            job_timeout: Duration::from_secs(crate::limits::DEFAULT_JOB_TIMEOUT_S),
            max_queued: crate::limits::DEFAULT_MAX_QUEUED,
            max_key_crossings: crate::limits::DEFAULT_MAX_KEY_CROSSINGS,
            queue_full_retry_after_s: 30,
            header_read_timeout: Duration::from_secs(10),
            body_read_timeout: Duration::from_secs(30),
            idle_timeout: Duration::from_secs(60),
            max_connections: 512,
            max_connections_per_peer: crate::limits::DEFAULT_MAX_CONNECTIONS_PER_PEER,
            result_retention: Duration::from_secs(30 * 86_400),
            cors_origins: Vec::new(),
            allowed_hosts: Vec::new(),
            event_heartbeat: Duration::from_secs(15),
            webhooks: WebhookConfig::default(),
            solve_hook: SolveHook::default(),
        }
    }
}

/// The number of cores, or 1 if unknown.
pub fn default_workers() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl Config {
    /// A configuration for a fresh SQLite file at `path` (tests, tools).
    pub fn for_database_file(path: &std::path::Path) -> Self {
        Self {
            database_url: format!("sqlite://{}", path.display()),
            ..Self::default()
        }
    }

    /// The signing key file: as configured, or `<database stem>.signing-key` beside the
    /// database file.
    pub fn signing_key_path(&self) -> Result<std::path::PathBuf, String> {
        if let Some(p) = &self.signing_key_file {
            return Ok(p.clone());
        }
        let db = database_file(&self.database_url).ok_or_else(|| {
            format!(
                "database {:?} is not a file: set PONTOON_SIGNING_KEY_FILE",
                self.database_url
            )
        })?;
        let stem = db
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "pontoon".into());
        Ok(db.with_file_name(format!("{stem}.signing-key")))
    }

    /// The heartbeat an event stream sends: `event_heartbeat`, but at most half the idle
    /// timeout, so the server's own idle timeout never closes a quiet stream.
    pub fn stream_heartbeat(&self) -> Duration {
        self.event_heartbeat.min(self.idle_timeout / 2)
    }

    /// Reject settings the service cannot run with.
    pub fn check(&self) -> Result<(), String> {
        if self.workers > 256 {
            return Err(format!(
                "workers must be 0 (an API-only node) to 256, got {}",
                self.workers
            ));
        }
        if self.heartbeat.is_zero() || self.heartbeat * 3 > self.lease {
            return Err(format!(
                "the lease ({:?}) must be at least three heartbeats ({:?})",
                self.lease, self.heartbeat
            ));
        }
        if self.upkeep_interval.is_zero() || self.idle_poll.is_zero() {
            return Err("the upkeep interval and idle poll must be positive".into());
        }
        if self.permit_validity.is_zero() {
            return Err("permit validity must be positive".into());
        }
        if self.job_timeout.is_zero() {
            return Err("the job timeout must be positive".into());
        }
        if self.max_queued == 0 {
            return Err("the queue-depth limit must be at least 1".into());
        }
        if self.max_key_crossings == 0 {
            return Err("the crossings one key may hold queued must be at least 1".into());
        }
        if self.max_connections == 0 || self.max_connections > 65_536 {
            return Err(format!(
                "max connections must be 1 to 65536, got {}",
                self.max_connections
            ));
        }
        if self.header_read_timeout.is_zero()
            || self.body_read_timeout.is_zero()
            || self.idle_timeout.is_zero()
        {
            return Err("header, body and idle timeouts must be positive".into());
        }
        if self.event_heartbeat.is_zero() {
            return Err("the event-stream heartbeat must be positive".into());
        }
        if self.result_retention < Duration::from_secs(3600) {
            return Err(format!(
                "result retention must be at least 1h, got {:?}",
                self.result_retention
            ));
        }
        if !self.rate_limit_per_s.is_finite()
            || self.rate_limit_per_s < 0.0
            || !self.rate_limit_burst.is_finite()
            || self.rate_limit_burst < 1.0
        {
            return Err(format!(
                "rate limit must be >= 0 per second with a burst >= 1, got {} per second, burst {}",
                self.rate_limit_per_s, self.rate_limit_burst
            ));
        }
        self.webhooks.check()?;
        if !self.database_url.starts_with("sqlite:") && !is_postgres(&self.database_url) {
            return Err(format!(
                "database url must start with sqlite: (one file, the embedded default) or postgres:// (a deployment of several nodes), got {:?}",
                self.database_url
            ));
        }
        Ok(())
    }
}

/// A comma-separated list (environment), blanks dropped.
pub fn parse_list(s: &str) -> Vec<String> {
    s.split(',')
        .map(str::trim)
        .filter(|x| !x.is_empty())
        .map(str::to_string)
        .collect()
}

/// Whether `url` names a PostgreSQL database.
pub fn is_postgres(url: &str) -> bool {
    url.starts_with("postgres://") || url.starts_with("postgresql://")
}

/// The file of a `sqlite:` URL (`None` for in-memory databases).
pub fn database_file(url: &str) -> Option<std::path::PathBuf> {
    let rest = url
        .strip_prefix("sqlite://")
        .or_else(|| url.strip_prefix("sqlite:"))?;
    let path = rest.split('?').next().unwrap_or("");
    if path.is_empty() || path == ":memory:" {
        return None;
    }
    Some(std::path::PathBuf::from(path))
}

/// Parse durations like `72h`, `30m`, `45s`, `500ms` (flags and environment).
pub fn parse_duration(s: &str) -> Result<Duration, String> {
    let s = s.trim();
    let (num, unit) = s
        .find(|c: char| !c.is_ascii_digit() && c != '.')
        .map_or((s, "s"), |i| (&s[..i], &s[i..]));
    let n: f64 = num
        .parse()
        .map_err(|_| format!("expected a duration like 72h, 30m, 45s or 500ms, got {s:?}"))?;
    let secs = match unit {
        "ms" => n / 1000.0,
        "s" => n,
        "m" => n * 60.0,
        "h" => n * 3600.0,
        "d" => n * 86400.0,
        _ => {
            return Err(format!(
                "unknown duration unit {unit:?} in {s:?} (ms, s, m, h, d)"
            ));
        }
    };
    if !secs.is_finite() || secs < 0.0 {
        return Err(format!("duration must be non-negative, got {s:?}"));
    }
    Ok(Duration::from_secs_f64(secs))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `PONTOON_WEBHOOK_CA_FILE` is read at start: a missing, empty, non-PEM or oversized file,
    /// or one whose PEM holds no certificate a root can be made of, stops the server with the
    /// variable named; a PEM certificate (made here by rcgen) is added to the built-in roots.
    #[test]
    fn the_webhook_ca_file_is_checked_at_start() {
        let dir = tempfile::tempdir().unwrap();
        let with = |name: &str, content: Option<&[u8]>| {
            let path = dir.path().join(name);
            if let Some(c) = content {
                std::fs::write(&path, c).unwrap();
            }
            WebhookConfig {
                ca_file: Some(path),
                ..WebhookConfig::default()
            }
        };
        assert!(WebhookConfig::default().check().is_ok());
        let cert = rcgen::generate_simple_self_signed(vec!["ca.example".to_string()]).unwrap();
        let good = with("ca.pem", Some(cert.cert.pem().as_bytes()));
        assert!(good.check().is_ok());
        assert_eq!(
            good.trust_roots().unwrap().len(),
            webpki_roots::TLS_SERVER_ROOTS.len() + 1
        );
        let big = vec![b'#'; crate::limits::MAX_WEBHOOK_CA_FILE_BYTES as usize + 1];
        for (c, why) in [
            (with("missing.pem", None), "No such file"),
            (with("empty.pem", Some(b"")), "no certificate"),
            (
                with(
                    "junk.pem",
                    Some(b"-----BEGIN CERTIFICATE-----\n@@@\n-----END CERTIFICATE-----\n"),
                ),
                "not PEM",
            ),
            (with("big.pem", Some(&big)), "at most"),
            // Valid PEM around bytes that are no certificate (DER of an INTEGER).
            (
                with(
                    "notcert.pem",
                    Some(b"-----BEGIN CERTIFICATE-----\nMAMCAQA=\n-----END CERTIFICATE-----\n"),
                ),
                "certificate 1",
            ),
        ] {
            let e = c.check().unwrap_err();
            assert!(
                e.contains("PONTOON_WEBHOOK_CA_FILE") && e.contains(why),
                "{e}"
            );
        }
    }

    #[test]
    fn durations() {
        assert_eq!(parse_duration("72h").unwrap(), Duration::from_secs(259_200));
        assert_eq!(parse_duration("500ms").unwrap(), Duration::from_millis(500));
        assert_eq!(parse_duration("90").unwrap(), Duration::from_secs(90));
        assert!(parse_duration("3 weeks").is_err());
        assert!(parse_duration("h").is_err());
    }

    #[test]
    fn defaults_are_sane() {
        let c = Config::default();
        assert!(c.check().is_ok());
        assert_eq!(c.permit_validity, Duration::from_secs(72 * 3600));
        let bad = Config {
            workers: 257,
            ..Config::default()
        };
        assert!(bad.check().is_err());
    }

    /// A quiet event stream must write before the idle timeout (60 s by default) would close
    /// it: the heartbeat is the configured one, or half the idle timeout when that is shorter.
    #[test]
    fn the_stream_heartbeat_beats_the_idle_timeout() {
        let c = Config::default();
        assert_eq!(c.stream_heartbeat(), Duration::from_secs(15));
        let short_idle = Config {
            idle_timeout: Duration::from_secs(2),
            ..Config::default()
        };
        assert!(short_idle.check().is_ok());
        assert_eq!(short_idle.stream_heartbeat(), Duration::from_secs(1));
    }
}
