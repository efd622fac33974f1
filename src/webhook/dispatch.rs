//! The dispatcher: a few loops per node that claim due deliveries under the one lease
//! protocol (`store::lease`, `Kind::Delivery`; several nodes on PostgreSQL take different
//! rows, `SKIP LOCKED`), attempt each once, and record the attempt with what follows — done, a
//! retry after an exponential backoff with jitter, or after the last attempt the dead letter —
//! in one fenced write. A node that dies mid-attempt leaves a lease that upkeep expires and the
//! delivery is attempted again with the same `webhook-id`: delivery is at least once.

use std::sync::Arc;
use std::time::{Duration, Instant};

use chrono::Utc;
use tokio::sync::watch;
use tracing::{info, warn};

use super::{http, sign, target, tls};
use crate::config::WebhookConfig;
use crate::store::{Attempt, Claim, DeliveryNext, Kind, Store, Unit, timestamp};

/// Dispatch loops per node: deliveries attempted at once (a slow receiver holds one).
pub const LOOPS: usize = 4;

/// The wait before attempt `attempts + 1`: `base` · 2^(attempts − 1), at most `max`, less a
/// random part of up to a quarter (`jitter` ∈ [0, 1)). So each wait is at least 1.5 times
/// the one before until the cap (0.75 · 2 = 1.5).
pub fn backoff(attempts: u32, base: Duration, max: Duration, jitter: f64) -> Duration {
    let doubled = base.saturating_mul(1u32 << attempts.saturating_sub(1).min(30));
    let cap = doubled.min(max);
    cap.mul_f64(1.0 - 0.25 * jitter.clamp(0.0, 1.0))
}

fn jitter() -> f64 {
    let mut b = [0u8; 4];
    getrandom::fill(&mut b).expect("the operating system's random source works");
    f64::from(u32::from_le_bytes(b)) / (f64::from(u32::MAX) + 1.0)
}

/// What every attempt of a node checks and connects with.
struct Outbound {
    allow: target::AllowList,
    tls: Arc<tokio_rustls::rustls::ClientConfig>,
}

fn outbound(cfg: &WebhookConfig) -> Result<Outbound, String> {
    Ok(Outbound {
        allow: target::AllowList::new(&cfg.allowed_hosts)?,
        tls: tls::client_config(cfg.trust_roots()?)?,
    })
}

/// Run `LOOPS` dispatch loops until `shutdown`, owners `<node>/d<n>`.
pub fn spawn(
    store: Arc<dyn Store>,
    cfg: WebhookConfig,
    node: &str,
    shutdown: watch::Receiver<bool>,
) -> Vec<tokio::task::JoinHandle<()>> {
    let out = match outbound(&cfg) {
        Ok(o) => Arc::new(o),
        Err(e) => {
            warn!(error = %e, "webhook settings unusable: no webhook is delivered");
            return Vec::new();
        }
    };
    (0..LOOPS)
        .map(|n| {
            tokio::spawn(run(
                store.clone(),
                cfg.clone(),
                out.clone(),
                format!("{node}/d{n}"),
                shutdown.clone(),
            ))
        })
        .collect()
}

async fn run(
    store: Arc<dyn Store>,
    cfg: WebhookConfig,
    out: Arc<Outbound>,
    owner: String,
    mut shutdown: watch::Receiver<bool>,
) {
    // The lease covers a whole attempt: resolving and connecting, then the answer.
    let lease = cfg.connect_timeout * 2 + cfg.response_timeout + Duration::from_secs(30);
    while !*shutdown.borrow() {
        let now = Utc::now();
        let until = now + chrono::Duration::from_std(lease).unwrap_or_default();
        match store
            .claim(
                &[Kind::Delivery],
                &owner,
                &timestamp(now),
                &timestamp(until),
            )
            .await
        {
            Ok(Some(claim)) => attempt(store.as_ref(), &cfg, &out, claim).await,
            Ok(None) => {
                tokio::select! {
                    _ = tokio::time::sleep(cfg.poll) => {}
                    _ = shutdown.changed() => {}
                }
            }
            Err(e) => {
                warn!(error = %e, "claiming a webhook delivery failed");
                tokio::time::sleep(cfg.poll).await;
            }
        }
    }
}

/// One attempt of a claimed delivery.
async fn attempt(store: &dyn Store, cfg: &WebhookConfig, out: &Outbound, c: Claim) {
    let Unit::Delivery(id) = &c.lease.unit else {
        return;
    };
    let t = match store.delivery_target(id).await {
        Ok(Some(t)) => t,
        Ok(None) => {
            // Its subscription was deleted since: nothing to deliver to.
            let _ = store.fail(&c.lease, &timestamp(Utc::now()), "gone").await;
            return;
        }
        Err(e) => {
            warn!(error = %e, delivery = %id, "reading a delivery failed; handing it back");
            let _ = store.release(&c.lease, &timestamp(Utc::now())).await;
            return;
        }
    };
    let started = Utc::now();
    let clock = Instant::now();
    let body = t.event.body();
    let answer = match target::parse(&t.url) {
        Err(e) => http::Answer {
            status: None,
            error: Some(format!("url: {e}")),
        },
        Ok(d) => match http::resolve(&d, &out.allow, cfg.connect_timeout).await {
            Err(e) => http::Answer {
                status: None,
                error: Some(e),
            },
            Ok(addrs) => {
                let ts = started.timestamp();
                let headers = [
                    ("webhook-id", id.clone()),
                    ("webhook-timestamp", ts.to_string()),
                    (
                        "webhook-signature",
                        sign::signature(&t.secret, id, ts, &body).unwrap_or_default(),
                    ),
                ];
                http::post(&d, &addrs, &headers, body, cfg, &out.tls).await
            }
        },
    };
    let attempts = u32::try_from(c.attempts).unwrap_or(u32::MAX);
    let next = if answer.error.is_none() {
        DeliveryNext::Succeeded
    } else if attempts >= cfg.max_attempts {
        DeliveryNext::Dead
    } else {
        let wait = backoff(attempts, cfg.retry_base, cfg.retry_max, jitter());
        DeliveryNext::RetryAt(timestamp(
            Utc::now() + chrono::Duration::from_std(wait).unwrap_or_default(),
        ))
    };
    let record = Attempt {
        at: timestamp(started),
        duration_ms: i64::try_from(clock.elapsed().as_millis()).unwrap_or(i64::MAX),
        http_status: answer.status.map(i64::from),
        error: answer.error.clone(),
    };
    match store.finish_delivery(&c.lease, &record, &next).await {
        Ok(true) => info!(
            delivery = %id,
            attempt = attempts,
            status = ?answer.status,
            error = ?answer.error,
            next = ?next,
            "webhook attempt"
        ),
        Ok(false) => warn!(delivery = %id, "webhook delivery's lease lost; attempt not recorded"),
        Err(e) => warn!(error = %e, delivery = %id, "recording a webhook attempt failed"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The schedule doubles from the base to the cap; the jitter takes at most a quarter, so
    /// each wait is at least 1.5 times the one before it until the cap.
    #[test]
    fn backoff_doubles_to_its_cap_with_a_bounded_jitter() {
        let (base, max) = (Duration::from_secs(30), Duration::from_secs(3600));
        let waits: Vec<u64> = (1..=9)
            .map(|n| backoff(n, base, max, 0.0).as_secs())
            .collect();
        assert_eq!(waits, [30, 60, 120, 240, 480, 960, 1920, 3600, 3600]);
        assert_eq!(backoff(1, base, max, 1.0), Duration::from_millis(22_500));
        for n in 1..7 {
            assert!(backoff(n + 1, base, max, 0.999) >= backoff(n, base, max, 0.0).mul_f64(1.5));
        }
        assert_eq!(backoff(60, base, max, 0.0), max);
    }
}
