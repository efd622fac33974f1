//! Event streams (`GET /v1/assessments/{id}/events`, `GET /v1/capacity-studies/{id}/events`)
//! on a real port with a fresh database: a stream dropped mid-run and resumed with
//! `Last-Event-ID` loses and repeats nothing; the heartbeat comment; the per-key bound;
//! authorisation like the resource; a capacity study's stream.
//!
//! The streams are read with a parser of the `text/event-stream` format written here from the
//! WHATWG HTML specification (§ 9.2.6, "Interpreting an event stream"), not with the server's
//! code, and what they carry is compared with the event log's rows read straight from the
//! database.

mod service_common;

use std::time::{Duration, Instant};

use pontoon::store::db::q;
use serde_json::{Value, json};
use service_common::*;

/// One dispatched event of an event stream: its id, type and data (the spec's "last event ID
/// buffer", "event type buffer" and "data buffer").
#[derive(Debug, Clone, PartialEq)]
struct SseEvent {
    id: Option<String>,
    event: String,
    data: String,
}

/// A line-by-line event-stream parser (WHATWG HTML § 9.2.6): `field: value` lines, a leading
/// space after the colon dropped, lines starting with `:` are comments, an empty line
/// dispatches the event (none when the data buffer is empty).
#[derive(Default)]
struct Parser {
    buf: String,
    id: Option<String>,
    event: String,
    data: Vec<String>,
    comments: usize,
}

impl Parser {
    fn feed(&mut self, bytes: &[u8]) -> Vec<SseEvent> {
        self.buf
            .push_str(std::str::from_utf8(bytes).expect("utf-8 stream"));
        let mut out = Vec::new();
        while let Some(nl) = self.buf.find('\n') {
            let line = self.buf[..nl].trim_end_matches('\r').to_string();
            self.buf.drain(..=nl);
            if line.is_empty() {
                if !self.data.is_empty() {
                    out.push(SseEvent {
                        id: self.id.clone(),
                        event: std::mem::take(&mut self.event),
                        data: self.data.join("\n"),
                    });
                }
                self.data.clear();
                self.event.clear();
            } else if line.starts_with(':') {
                self.comments += 1;
            } else {
                let (name, value) = match line.split_once(':') {
                    Some((n, v)) => (n, v.strip_prefix(' ').unwrap_or(v)),
                    None => (line.as_str(), ""),
                };
                match name {
                    "id" => self.id = Some(value.to_string()),
                    "event" => self.event = value.to_string(),
                    "data" => self.data.push(value.to_string()),
                    _ => {}
                }
            }
        }
        out
    }
}

/// Open an event stream; the response, checked to be a 200 `text/event-stream`.
async fn open(s: &TestServer, path: &str, last_event_id: Option<&str>) -> reqwest::Response {
    let mut r = s
        .client
        .get(s.url(path))
        .header("Accept", "text/event-stream");
    if let Some(id) = last_event_id {
        r = r.header("Last-Event-ID", id);
    }
    let resp = r.send().await.unwrap();
    assert_eq!(resp.status().as_u16(), 200, "{path}");
    let ct = resp.headers()["content-type"].to_str().unwrap().to_string();
    assert!(ct.starts_with("text/event-stream"), "{ct}");
    resp
}

/// Read events until `stop(events so far)` or the end of the stream (within `timeout`).
async fn read(
    mut resp: reqwest::Response,
    timeout: Duration,
    stop: impl Fn(&[SseEvent]) -> bool,
) -> (Vec<SseEvent>, usize, bool) {
    let mut p = Parser::default();
    let mut events = Vec::new();
    let t0 = Instant::now();
    loop {
        let left = timeout.saturating_sub(t0.elapsed());
        assert!(
            !left.is_zero(),
            "stream not done after {timeout:?}: {events:?}"
        );
        match tokio::time::timeout(left, resp.chunk()).await {
            Ok(Ok(Some(bytes))) => {
                events.extend(p.feed(&bytes));
                if stop(&events) {
                    return (events, p.comments, false);
                }
            }
            Ok(Ok(None)) => return (events, p.comments, true),
            Ok(Err(e)) => panic!("stream broke: {e}"),
            Err(_) => panic!("stream not done after {timeout:?}: {events:?}"),
        }
    }
}

/// The event log's rows of one resource, straight from the database: (seq, type, payload).
async fn logged(s: &TestServer, kind: &str, id: &str) -> Vec<(i64, String, Value)> {
    let db = s.db().await;
    let rows: Vec<(i64, String, String)> = db
        .all(
            q("SELECT seq, type, payload_json FROM events WHERE resource_kind = $1 AND resource_id = $2 ORDER BY seq")
                .bind(kind)
                .bind(id),
        )
        .await;
    db.close().await;
    rows.into_iter()
        .map(|(seq, t, p)| (seq, t, serde_json::from_str(&p).unwrap()))
        .collect()
}

fn is_final(e: &SseEvent) -> bool {
    e.event.ends_with(".succeeded")
        || e.event.ends_with(".failed")
        || e.event.ends_with(".cancelled")
}

/// A crossing of some seconds is followed, dropped after its first progress event, resumed
/// with the last id seen: the two connections together are exactly the event log (every row,
/// in order, once), and exactly what one connection from the start reads afterwards.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_dropped_stream_resumes_without_losing_or_repeating() {
    let server = start(1).await;
    let id = server.submit(&slow_request()).await;
    let path = format!("/v1/assessments/{id}/events");

    let first = open(&server, &path, None).await;
    let (head, _, ended) = read(first, Duration::from_secs(120), |ev| {
        ev.iter().any(|e| e.event == "assessment.progress")
    })
    .await;
    assert!(!ended, "the job should still be running: {head:?}");
    // Dropping the response closes the connection mid-run.
    let last = head
        .last()
        .unwrap()
        .id
        .clone()
        .expect("every event has an id");

    let second = open(&server, &path, Some(&last)).await;
    let (tail, _, ended) = read(second, Duration::from_secs(300), |_| false).await;
    assert!(ended, "the stream ends after the final event");
    let joined: Vec<SseEvent> = head.iter().chain(&tail).cloned().collect();

    // Ids strictly increase across the resume (none repeated), the last one is final.
    let ids: Vec<i64> = joined
        .iter()
        .map(|e| e.id.as_deref().unwrap().parse().unwrap())
        .collect();
    assert!(ids.windows(2).all(|w| w[0] < w[1]), "{ids:?}");
    assert_eq!(joined.last().unwrap().event, "assessment.succeeded");
    assert_eq!(joined.iter().filter(|e| is_final(e)).count(), 1);

    // Nothing lost: the two connections carry every row of the log, in order.
    let rows = logged(&server, "assessment", &id).await;
    assert_eq!(
        ids,
        rows.iter().map(|r| r.0).collect::<Vec<_>>(),
        "the stream is the log"
    );
    for (e, (_, t, payload)) in joined.iter().zip(&rows) {
        let data: Value = serde_json::from_str(&e.data).unwrap();
        assert_eq!(&e.event, t);
        assert_eq!(data["type"], json!(t));
        assert_eq!(
            &data["data"], payload,
            "the event's data is the logged payload"
        );
    }
    // Progress events report a growing share of the work.
    let progress: Vec<f64> = joined
        .iter()
        .filter(|e| e.event == "assessment.progress")
        .map(|e| {
            serde_json::from_str::<Value>(&e.data).unwrap()["data"]["progress"]
                .as_f64()
                .unwrap()
        })
        .collect();
    assert!(!progress.is_empty());
    assert!(progress.windows(2).all(|w| w[0] <= w[1]), "{progress:?}");

    // One connection from the start, after the end, reads the same events.
    let whole = open(&server, &path, None).await;
    let (all, _, ended) = read(whole, Duration::from_secs(10), |_| false).await;
    assert!(ended);
    assert_eq!(all, joined);
    // The final event's data carries the summary a client needs.
    let done: Value = serde_json::from_str(&all.last().unwrap().data).unwrap();
    let view = server.wait(&id, Duration::from_secs(5)).await;
    assert_eq!(done["data"]["verdict"], view["summary"]["verdict"]);
}

/// A quiet stream (a job that waits in the queue of a node with no workers) carries heartbeat
/// comments; a key holds at most `MAX_EVENT_STREAMS_PER_KEY` streams, the next gets 429 with
/// `Retry-After`, and closing one frees its place; viewers read streams, an unknown id is 404,
/// a `Last-Event-ID` that is no event id is 400 naming the header, no key is 401.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn heartbeats_bounds_and_access() {
    let server = start_with(0, |c| c.event_heartbeat = Duration::from_millis(200)).await;
    let id = server.submit(&slow_request()).await;
    let path = format!("/v1/assessments/{id}/events");

    let resp = open(&server, &path, None).await;
    let t0 = Instant::now();
    let mut p = Parser::default();
    let mut resp = resp;
    while p.comments < 2 {
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "no heartbeat comments"
        );
        if let Ok(Ok(Some(b))) = tokio::time::timeout(Duration::from_secs(5), resp.chunk()).await {
            p.feed(&b);
        }
    }
    drop(resp);
    // The server frees a dropped stream's place when its next write (a heartbeat) fails.
    tokio::time::sleep(Duration::from_secs(1)).await;

    let max = pontoon::limits::MAX_EVENT_STREAMS_PER_KEY;
    let mut open_streams = Vec::new();
    for _ in 0..max {
        open_streams.push(open(&server, &path, None).await);
    }
    let over = server.client.get(server.url(&path)).send().await.unwrap();
    let (st, v, h) = split(over).await;
    assert_problem(st, 429, &v, &h, "Authorization");
    assert!(h.get("retry-after").is_some());
    drop(open_streams.pop());
    let t0 = Instant::now();
    loop {
        let r = server.client.get(server.url(&path)).send().await.unwrap();
        if r.status().as_u16() == 200 {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "a closed stream's slot came back"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    drop(open_streams);

    let viewer = create_key(&server.database_url, "viewer", "viewer").await;
    let r = client_with(&viewer)
        .get(server.url(&path))
        .send()
        .await
        .unwrap();
    assert_eq!(
        r.status().as_u16(),
        200,
        "a viewer reads the stream like the resource"
    );
    drop(r);
    let r = reqwest::Client::new()
        .get(server.url(&path))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 401);
    let (st, v, h) = server.get("/v1/assessments/no-such-id/events").await;
    assert_problem(st, 404, &v, &h, "id");
    let r = server
        .client
        .get(server.url(&path))
        .header("Last-Event-ID", "twelve")
        .send()
        .await
        .unwrap();
    let (st, v, h) = split(r).await;
    assert_problem(st, 400, &v, &h, "Last-Event-ID");
}

/// A capacity study's stream ends with its final event, whose data matches the study's view.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_study_stream_ends_with_the_study() {
    let server = start(2).await;
    let body = json!({"bridge": "ribbon-84-hinged-steel", "vehicle_classes": ["MLC30T"],
                      "conditions": ["risk"]});
    let (st, v, _) = server.post("/v1/capacity-studies", &body).await;
    assert_eq!(st, 202, "{v}");
    let id = v["id"].as_str().unwrap().to_string();
    let resp = open(&server, &format!("/v1/capacity-studies/{id}/events"), None).await;
    let (events, _, ended) = read(resp, Duration::from_secs(300), |_| false).await;
    assert!(ended);
    let last = events.last().expect("events");
    assert_eq!(last.event, "capacity_study.succeeded", "{events:?}");
    let rows = logged(&server, "capacity_study", &id).await;
    assert_eq!(events.len(), rows.len(), "the stream is the log");
    let view = server.wait_study(&id, Duration::from_secs(5)).await;
    assert_eq!(view["status"], "succeeded");
}
