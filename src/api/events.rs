//! Event streams (`text/event-stream`): `GET /v1/assessments/{id}/events` and
//! `GET /v1/capacity-studies/{id}/events`.
//!
//! A stream replays the resource's events from the event log (written in the transaction of
//! each state change, `store::sql::events`) after the `Last-Event-ID` the client sends, then
//! follows new ones until a final status, and ends. Each SSE event's `id` is the event's
//! global sequence number, so a client that reconnects with the last id it saw gets every
//! later event once: the log, not this connection, holds them. A comment line every
//! `event_heartbeat` (`PONTOON_EVENT_HEARTBEAT`, 15 s, at most half the idle timeout) keeps
//! proxies and the server's own idle timeout from closing a quiet stream. A key holds at most
//! [`MAX_EVENT_STREAMS_PER_KEY`](crate::limits::MAX_EVENT_STREAMS_PER_KEY) open streams on
//! one node (429 beyond).
//!
//! Authorisation is the resource's: the routes are GETs under the resource, so the viewer role
//! reads them like the resource itself.

use std::collections::HashMap;
use std::convert::Infallible;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::Extension;
use axum::extract::{Path, State};
use axum::http::HeaderMap;
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use futures_util::stream::{self, Stream};

use super::error::Error;
use super::{ApiContext, Routes};
use crate::auth::Principal;
use crate::limits::{EVENT_STREAM_BATCH, EVENT_STREAM_POLL_MS, MAX_EVENT_STREAMS_PER_KEY};
use crate::store::{Event as StoredEvent, ResourceKind as EventKind};

pub fn routes() -> Routes {
    Routes::new()
        .add("GET", "/v1/assessments/{id}/events", get(assessment_events))
        .add("GET", "/v1/capacity-studies/{id}/events", get(study_events))
}

/// Open streams per key on this node.
#[derive(Default)]
pub struct StreamCounts(Mutex<HashMap<String, usize>>);

/// One open stream's place in [`StreamCounts`], given back when the stream is dropped.
struct StreamSlot {
    counts: Arc<StreamCounts>,
    key: String,
}

impl StreamCounts {
    fn take(self: &Arc<Self>, key: &str) -> Result<StreamSlot, Error> {
        let mut m = self.0.lock().expect("stream counts");
        let n = m.entry(key.to_string()).or_default();
        if *n >= MAX_EVENT_STREAMS_PER_KEY {
            return Err(Error::TooManyStreams {
                message: format!(
                    "this key has {MAX_EVENT_STREAMS_PER_KEY} event streams open, as many as one key may; close one, or poll"
                ),
                retry_after_s: 5,
            });
        }
        *n += 1;
        Ok(StreamSlot {
            counts: self.clone(),
            key: key.to_string(),
        })
    }
}

impl Drop for StreamSlot {
    fn drop(&mut self) {
        let mut m = self.counts.0.lock().expect("stream counts");
        if let Some(n) = m.get_mut(&self.key) {
            *n -= 1;
            if *n == 0 {
                m.remove(&self.key);
            }
        }
    }
}

/// The sequence number after which to resume: `Last-Event-ID` (as a browser's EventSource
/// sends it on reconnecting), or 0 for the whole log.
fn resume_after(headers: &HeaderMap) -> Result<i64, Error> {
    let Some(v) = headers.get("last-event-id") else {
        return Ok(0);
    };
    v.to_str()
        .ok()
        .map(str::trim)
        .and_then(|s| s.parse::<i64>().ok())
        .filter(|n| *n >= 0)
        .ok_or_else(|| {
            Error::bad_param(
                "Last-Event-ID",
                "must be the id of an event this stream sent: a whole number ≥ 0",
            )
        })
}

async fn assessment_events(
    State(ctx): State<ApiContext>,
    Extension(who): Extension<Principal>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, Error> {
    let after = resume_after(&headers)?;
    if ctx.store.get_assessment(&id).await?.is_none() {
        return Err(Error::not_found(
            "id",
            format!("no assessment with id {id:?}"),
        ));
    }
    open(ctx, &who, EventKind::Assessment, id, after)
}

async fn study_events(
    State(ctx): State<ApiContext>,
    Extension(who): Extension<Principal>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, Error> {
    let after = resume_after(&headers)?;
    if ctx.store.get_study(&id).await?.is_none() {
        return Err(Error::not_found(
            "id",
            format!("no capacity study with id {id:?}"),
        ));
    }
    open(ctx, &who, EventKind::CapacityStudy, id, after)
}

fn open(
    ctx: ApiContext,
    who: &Principal,
    kind: EventKind,
    id: String,
    after: i64,
) -> Result<Response, Error> {
    let slot = ctx.streams.take(&who.key_id)?;
    let heartbeat = ctx.config.stream_heartbeat();
    let stream = follow(ctx, kind, id, after, slot);
    Ok(Sse::new(stream)
        .keep_alive(KeepAlive::new().interval(heartbeat).text("heartbeat"))
        .into_response())
}

/// Where a stream is: the last sequence number sent, events read but not yet sent, whether
/// the final event has been sent.
struct Cursor {
    ctx: ApiContext,
    kind: EventKind,
    id: String,
    after: i64,
    pending: std::collections::VecDeque<StoredEvent>,
    done: bool,
    _slot: StreamSlot,
}

fn follow(
    ctx: ApiContext,
    kind: EventKind,
    id: String,
    after: i64,
    slot: StreamSlot,
) -> impl Stream<Item = Result<Event, Infallible>> {
    let cursor = Cursor {
        ctx,
        kind,
        id,
        after,
        pending: Default::default(),
        done: false,
        _slot: slot,
    };
    stream::unfold(cursor, |mut c| async move {
        loop {
            if let Some(e) = c.pending.pop_front() {
                c.after = e.seq;
                c.done = kind_is_final(&e.event_type);
                return Some((Ok(sse_event(&e)), c));
            }
            if c.done || *c.ctx.shutdown.borrow() {
                return None;
            }
            match c
                .ctx
                .store
                .events_for(c.kind, &c.id, c.after, EVENT_STREAM_BATCH)
                .await
            {
                Ok(batch) if !batch.is_empty() => c.pending.extend(batch),
                Ok(_) => {
                    // Nothing new. A resource that reached a final status without a final
                    // event in the log (written before the log existed) would hold the
                    // stream open for ever: end it once its record says it is final.
                    if final_without_event(&c).await {
                        return None;
                    }
                    tokio::select! {
                        _ = tokio::time::sleep(Duration::from_millis(EVENT_STREAM_POLL_MS)) => {}
                        _ = shut(c.ctx.shutdown.clone()) => return None,
                    }
                }
                Err(e) => {
                    tracing::warn!(error = %e, resource = %c.id, "event stream: reading the log failed; ending the stream");
                    return None;
                }
            }
        }
    })
}

/// Resolves once the service begins to shut down.
async fn shut(mut rx: tokio::sync::watch::Receiver<bool>) {
    while !*rx.borrow_and_update() {
        if rx.changed().await.is_err() {
            return;
        }
    }
}

/// The resource's record is in a final status and the log, read after it, still has no event
/// past the cursor.
async fn final_without_event(c: &Cursor) -> bool {
    let status = match c.kind {
        EventKind::Assessment => match c.ctx.store.get_assessment(&c.id).await {
            Ok(Some(r)) => r.status(),
            _ => return true,
        },
        EventKind::CapacityStudy => match c.ctx.store.get_study(&c.id).await {
            Ok(Some(r)) => r.status(),
            _ => return true,
        },
        EventKind::Permit => return true,
    };
    if !status.is_terminal() {
        return false;
    }
    matches!(
        c.ctx.store.events_for(c.kind, &c.id, c.after, 1).await,
        Ok(v) if v.is_empty()
    )
}

/// The event types after which a resource's stream has nothing more to say.
fn kind_is_final(event_type: &str) -> bool {
    matches!(
        event_type.rsplit('.').next(),
        Some("succeeded" | "failed" | "cancelled")
    )
}

fn sse_event(e: &StoredEvent) -> Event {
    Event::default()
        .id(e.seq.to_string())
        .event(e.event_type.clone())
        .data(e.body())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn last_event_id_is_a_whole_number() {
        let mut h = HeaderMap::new();
        assert_eq!(resume_after(&h).unwrap(), 0);
        h.insert("last-event-id", "42".parse().unwrap());
        assert_eq!(resume_after(&h).unwrap(), 42);
        for bad in ["-1", "4.2", "abc", ""] {
            h.insert("last-event-id", bad.parse().unwrap());
            assert!(resume_after(&h).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn final_event_types() {
        for t in [
            "assessment.succeeded",
            "assessment.failed",
            "assessment.cancelled",
            "capacity_study.succeeded",
            "capacity_study.failed",
        ] {
            assert!(kind_is_final(t), "{t}");
        }
        for t in ["assessment.running", "assessment.progress", "permit.issued"] {
            assert!(!kind_is_final(t), "{t}");
        }
    }

    #[test]
    fn a_key_holds_a_bounded_number_of_streams() {
        let counts = Arc::new(StreamCounts::default());
        let slots: Vec<_> = (0..MAX_EVENT_STREAMS_PER_KEY)
            .map(|_| counts.take("key-a").unwrap())
            .collect();
        assert!(counts.take("key-a").is_err());
        assert!(counts.take("key-b").is_ok(), "another key is not counted");
        drop(slots);
        assert!(
            counts.take("key-a").is_ok(),
            "closed streams give their slot back"
        );
    }
}
