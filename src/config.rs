//! Typed configuration of the job service.
//!
//! Layering: the defaults here, then environment variables, then command-line flags (clap
//! reads both in `main.rs`; a flag wins over its variable). Tests build a [`Config`] directly.

use std::time::Duration;

/// Everything `pontoon serve` can be told.
#[derive(Debug, Clone)]
pub struct Config {
    /// `sqlite://path` (the file is created on first start).
    pub database_url: String,
    /// Worker tasks, each solving at most one job at a time.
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
    /// Requests a second per key, on average (0: unlimited).
    pub rate_limit_per_s: f64,
    /// Requests a key may make in a burst.
    pub rate_limit_burst: f64,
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
            rate_limit_per_s: 50.0,
            rate_limit_burst: 200.0,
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

    /// Reject settings the service cannot run with.
    pub fn check(&self) -> Result<(), String> {
        if self.workers == 0 || self.workers > 256 {
            return Err(format!("workers must be 1 to 256, got {}", self.workers));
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
        if !self.database_url.starts_with("sqlite:") {
            return Err(format!(
                "database url must start with sqlite: (the only adapter so far), got {:?}",
                self.database_url
            ));
        }
        Ok(())
    }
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
            workers: 0,
            ..Config::default()
        };
        assert!(bad.check().is_err());
    }
}
