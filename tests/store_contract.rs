//! The store's contract, held on every backend: the same test bodies run on a fresh SQLite
//! file and on a fresh database of a real PostgreSQL server started for this test binary
//! (`store_common::pg`). The expected values are the protocol's rules themselves (the lease
//! rules of `store::lease`, the idempotency draft's replay rules, one permit per assessment),
//! not numbers read back from the code.

mod store_common;

use pontoon::store::db::{Backend, Exec, q};
use pontoon::store::*;
use store_common::{Fixture, fixture_pg, fixture_sqlite, iso};

fn job(id: &str, t: &str) -> NewAssessment {
    NewAssessment {
        id: id.into(),
        request_json: "{}".into(),
        bridge_spec_json: None,
        bridge_key: "b".into(),
        vehicle_id: "v".into(),
        vehicle_label: "v".into(),
        vehicle_class: None,
        convoy_count: 1,
        spacing_m: 30.5,
        speed_kmh: Some(10.0),
        eccentricity_m: 0.0,
        current_ms: 0.0,
        verify_envelope: false,
        case_count: 1,
        created_at: t.into(),
        created_by: None,
        crossings: 1,
    }
}

fn completion(permit_id: &str, assessment: &str) -> Completion {
    Completion {
        verdict: "GO".into(),
        summary_json: "{}".into(),
        results: vec![],
        permit: Some(PermitRecord {
            id: permit_id.into(),
            assessment_id: assessment.into(),
            bridge_key: "b".into(),
            vehicle_id: "v".into(),
            vehicle_label: "v".into(),
            vehicle_class: None,
            min_speed_kmh: 10.0,
            max_speed_kmh: 10.0,
            spacing_m: 30.5,
            max_vehicles: 1,
            min_eccentricity_m: 0.0,
            max_eccentricity_m: 0.0,
            min_current_ms: 0.0,
            max_current_ms: 0.0,
            freeboard_utilisation: 0.5,
            freeboard_limit: 0.8,
            coverage_json: "{}".into(),
            issued_at: "2025-01-01T00:00:00.000000Z".into(),
            valid_until: "2025-01-04T00:00:00.000000Z".into(),
            seal: PermitSeal::default(),
        }),
    }
}

fn study(id: &str, t: &str, lines: i64) -> NewStudy {
    NewStudy {
        id: id.into(),
        request_json: "{}".into(),
        bridge_spec_json: None,
        bridge_key: "b".into(),
        line_count: lines,
        line_case_estimates: (0..lines as u64).map(|i| 10 + i).collect(),
        created_at: t.into(),
        created_by: None,
    }
}

const T0: &str = "2025-01-01T00:00:00.000000Z";

/// Room for every submission these tests make.
const ROOM: Admission = Admission {
    max_queued: 1000,
    max_key_crossings: 1_000_000,
};

/// A lease's holder claimed at t = 0 for 30 s, then stalled: after upkeep requeued the unit
/// and another worker claimed it (generation 2), every write of the first — heartbeat,
/// completion, failure, release — changes nothing, and only the second's permit exists.
async fn a_worker_that_lost_its_lease_writes_nothing<B: Backend>(f: &Fixture<B>) {
    let s = &f.store;
    s.create_assessment(&job("a", T0), None, &ROOM)
        .await
        .unwrap();
    let c = s
        .claim(&Kind::JOBS, "n1/w0", T0, &iso(30))
        .await
        .unwrap()
        .unwrap();
    assert_eq!(c.lease.unit, Unit::Assessment("a".into()));
    assert_eq!((c.attempts, c.lease.generation), (1, 1));
    let later = iso(60);
    let e = s.expire(&later).await.unwrap();
    assert_eq!((e.failed, e.requeued), (0, 1));
    let c2 = s
        .claim(&Kind::JOBS, "n2/w0", &later, &iso(90))
        .await
        .unwrap()
        .unwrap();
    assert_eq!((c2.attempts, c2.lease.generation), (2, 2));
    let stale = &c.lease;
    assert_eq!(
        s.renew(stale, &later, &later, Progress::default())
            .await
            .unwrap(),
        Renewal::Lost
    );
    assert_eq!(
        s.complete(stale, &later, &completion("p1", "a"))
            .await
            .unwrap(),
        Completed::LeaseLost
    );
    assert!(!s.fail(stale, &later, "x").await.unwrap());
    assert!(!s.release(stale, &later).await.unwrap());
    assert!(!s.cancelled(stale, &later).await.unwrap());
    // The same owner name with the old generation is refused too: the generation fences.
    let same_owner_old_generation = Lease {
        owner: c2.lease.owner.clone(),
        ..c.lease.clone()
    };
    assert_eq!(
        s.complete(&same_owner_old_generation, &later, &completion("p1", "a"))
            .await
            .unwrap(),
        Completed::LeaseLost
    );
    assert_eq!(
        s.complete(&c2.lease, &later, &completion("p2", "a"))
            .await
            .unwrap(),
        Completed::Succeeded
    );
    assert_eq!(
        s.permit_for_assessment("a").await.unwrap().unwrap().id,
        "p2"
    );
    let rec = s.get_assessment("a").await.unwrap().unwrap();
    assert_eq!((rec.status(), rec.attempts), (Status::Succeeded, 2));
}

/// A lease whose deadline passed refuses writes even before upkeep has requeued the unit:
/// the writer that was cut off and comes back late cannot store a result.
async fn an_expired_lease_writes_nothing_before_upkeep<B: Backend>(f: &Fixture<B>) {
    let s = &f.store;
    s.create_assessment(&job("a", T0), None, &ROOM)
        .await
        .unwrap();
    let c = s
        .claim(&Kind::JOBS, "n1/w0", T0, &iso(30))
        .await
        .unwrap()
        .unwrap();
    // At 29 s the heartbeat holds; at 31 s, with no heartbeat since, nothing does.
    assert_eq!(
        s.renew(&c.lease, &iso(29), &iso(30), Progress::default())
            .await
            .unwrap(),
        Renewal::Held {
            cancel_requested: false
        }
    );
    assert_eq!(
        s.complete(&c.lease, &iso(31), &completion("p1", "a"))
            .await
            .unwrap(),
        Completed::LeaseLost
    );
    assert!(s.permit_for_assessment("a").await.unwrap().is_none());
    let rec = s.get_assessment("a").await.unwrap().unwrap();
    assert_eq!(rec.status(), Status::Running);
}

/// One permit per assessment is the schema's rule: even a forged second completion (the row
/// put back to running under a lease) cannot add a second, and its transaction rolls back
/// whole.
async fn a_second_permit_for_one_assessment_is_refused<B: Backend>(f: &Fixture<B>) {
    let s = &f.store;
    s.create_assessment(&job("a", T0), None, &ROOM)
        .await
        .unwrap();
    let c = s
        .claim(&Kind::JOBS, "w1", T0, &iso(30))
        .await
        .unwrap()
        .unwrap();
    s.complete(&c.lease, T0, &completion("p1", "a"))
        .await
        .unwrap();
    s.backend()
        .w()
        .execute(q(
            "UPDATE assessments SET status = 'running', lease_owner = 'w1', \
             lease_expires_at = '2025-01-01T00:00:30.000000Z' WHERE id = 'a'",
        ))
        .await
        .unwrap();
    assert!(
        s.complete(&c.lease, T0, &completion("p2", "a"))
            .await
            .is_err()
    );
    let n: i64 = s
        .backend()
        .r()
        .scalar(q("SELECT COUNT(*) FROM permits"))
        .await
        .unwrap();
    assert_eq!(n, 1);
    assert_eq!(
        s.permit_for_assessment("a").await.unwrap().unwrap().id,
        "p1"
    );
}

/// `max_attempts` is 3: the third expired lease fails the job with the count in its error,
/// and nothing is claimed after.
async fn leases_lost_three_times_fail_the_job<B: Backend>(f: &Fixture<B>) {
    let s = &f.store;
    s.create_assessment(&job("a", T0), None, &ROOM)
        .await
        .unwrap();
    for attempt in 1..=3 {
        let t = 60 * (attempt - 1);
        let c = s
            .claim(&Kind::JOBS, "w", &iso(t), &iso(t + 30))
            .await
            .unwrap()
            .unwrap();
        assert_eq!(c.attempts, attempt);
        let e = s.expire(&iso(t + 60)).await.unwrap();
        assert_eq!(
            (e.failed, e.requeued),
            if attempt < 3 { (0, 1) } else { (1, 0) }
        );
    }
    let rec = s.get_assessment("a").await.unwrap().unwrap();
    assert_eq!(rec.status(), Status::Failed);
    assert!(rec.error.unwrap().contains("3 attempts"));
    assert!(
        s.claim(&Kind::JOBS, "w", &iso(200), &iso(230))
            .await
            .unwrap()
            .is_none()
    );
}

/// A study's lines are claimed longest first (the most expected crossings), under the same
/// lease rules: a released line keeps its attempt count, a stale line's result is refused, a
/// line that lost its worker three times fails its study.
async fn lines_follow_the_same_lease_protocol<B: Backend>(f: &Fixture<B>) {
    let s = &f.store;
    s.create_study(&study("st", T0, 3), None, &ROOM)
        .await
        .unwrap();
    let line = |c: &Claim| match &c.lease.unit {
        Unit::Line { index, .. } => *index,
        u => panic!("not a line: {u:?}"),
    };
    // Estimates 10, 11, 12: line 2 first.
    let c = s
        .claim(&[Kind::Line], "w1", T0, &iso(30))
        .await
        .unwrap()
        .unwrap();
    assert_eq!((line(&c), c.attempts, c.lease.generation), (2, 1, 1));
    assert!(s.release(&c.lease, &iso(1)).await.unwrap());
    let c = s
        .claim(&[Kind::Line], "w1", &iso(1), &iso(31))
        .await
        .unwrap()
        .unwrap();
    assert_eq!((line(&c), c.attempts, c.lease.generation), (2, 1, 2));
    let p = Progress {
        solved: 4,
        reused: 1,
        ..Progress::default()
    };
    assert_eq!(
        s.renew(&c.lease, &iso(2), &iso(32), p).await.unwrap(),
        Renewal::Held {
            cancel_requested: false
        }
    );
    let st = s.get_study("st").await.unwrap().unwrap();
    assert_eq!(
        (
            st.status(),
            st.cases_solved,
            st.cases_reused,
            st.cases_progressed
        ),
        (Status::Running, 4, 1, 5)
    );
    // Expired and claimed again: the first holder's result is refused.
    assert_eq!(s.expire(&iso(40)).await.unwrap().requeued, 1);
    let c2 = s
        .claim(&[Kind::Line], "w2", &iso(40), &iso(70))
        .await
        .unwrap()
        .unwrap();
    assert_eq!((line(&c2), c2.attempts), (2, 2));
    assert_eq!(
        s.finish_line(&c.lease, &iso(41), "{}", 1, 0).await.unwrap(),
        LineFinished::Lost
    );
    assert_eq!(
        s.finish_line(&c2.lease, &iso(41), "{\"r\":2}", 5, 1)
            .await
            .unwrap(),
        LineFinished::Done { remaining: 2 }
    );
    // Line 1 loses its worker on each of its three attempts: the study fails.
    for k in 0..3 {
        let t = 100 + 60 * k;
        let c = s
            .claim(&[Kind::Line], "w3", &iso(t), &iso(t + 30))
            .await
            .unwrap()
            .unwrap();
        assert_eq!((line(&c), c.attempts), (1, k + 1));
        s.expire(&iso(t + 60)).await.unwrap();
    }
    let st = s.get_study("st").await.unwrap().unwrap();
    assert_eq!(st.status(), Status::Failed, "{:?}", st.error);
    assert!(st.error.unwrap().contains("stopped responding"));
    // A failed study's lines are not claimed.
    assert!(
        s.claim(&[Kind::Line], "w3", &iso(400), &iso(430))
            .await
            .unwrap()
            .is_none()
    );
    assert_eq!(
        s.line_results("st").await.unwrap(),
        vec![(2, "{\"r\":2}".into())]
    );
}

/// A cancelled study stops its lines at their next heartbeat, and they leave their lease.
async fn a_cancelled_studys_line_sees_it_and_stops<B: Backend>(f: &Fixture<B>) {
    let s = &f.store;
    s.create_study(&study("st", T0, 2), None, &ROOM)
        .await
        .unwrap();
    let c = s
        .claim(&[Kind::Line], "w1", T0, &iso(30))
        .await
        .unwrap()
        .unwrap();
    assert!(matches!(
        s.cancel_study("st", &iso(1), "k").await.unwrap(),
        StudyCancel::Cancelled(_)
    ));
    assert_eq!(
        s.renew(&c.lease, &iso(2), &iso(32), Progress::default())
            .await
            .unwrap(),
        Renewal::Held {
            cancel_requested: true
        }
    );
    assert_eq!(
        s.finish_line(&c.lease, &iso(3), "{}", 0, 0).await.unwrap(),
        LineFinished::Lost
    );
    assert!(s.cancelled(&c.lease, &iso(3)).await.unwrap());
    assert!(
        s.claim(&[Kind::Line], "w1", &iso(4), &iso(34))
            .await
            .unwrap()
            .is_none()
    );
}

/// The idempotency draft's rules: a key with the same body replays the stored response, a
/// different body is a mismatch, a retry while the first is in flight is told so; a
/// reservation purged as stale cannot complete into an unrecorded job.
async fn idempotency_reservations<B: Backend>(f: &Fixture<B>) {
    let s = &f.store;
    assert_eq!(
        s.reserve_idempotency_key("", "k", "h1", T0).await.unwrap(),
        Reservation::Reserved
    );
    assert_eq!(
        s.reserve_idempotency_key("", "k", "h1", T0).await.unwrap(),
        Reservation::InFlight
    );
    assert_eq!(
        s.reserve_idempotency_key("", "k", "h2", T0).await.unwrap(),
        Reservation::Mismatch
    );
    let resp = IdempotentResponse {
        principal: "".into(),
        key: "k".into(),
        status: 202,
        body: "{\"id\":\"a\"}".into(),
    };
    s.create_assessment(&job("a", T0), Some(&resp), &ROOM)
        .await
        .unwrap();
    assert_eq!(
        s.reserve_idempotency_key("", "k", "h1", T0).await.unwrap(),
        Reservation::Replay {
            status: 202,
            body: resp.body.clone()
        }
    );
    s.reserve_idempotency_key("", "k2", "h", T0).await.unwrap();
    assert_eq!(
        s.purge_idempotency_keys(T0, "2025-01-01T00:10:00.000000Z")
            .await
            .unwrap(),
        1
    );
    let resp2 = IdempotentResponse {
        key: "k2".into(),
        ..resp
    };
    assert!(
        s.create_assessment(&job("b", T0), Some(&resp2), &ROOM)
            .await
            .is_err()
    );
    assert!(s.get_assessment("b").await.unwrap().is_none());
}

/// The outcome cache's two columns: an entry stored without a detail (a study's) reads with
/// none; a later store with a detail (an assessment's) adds it and keeps the first outcome; a
/// third store changes nothing; a read without the detail never returns it.
async fn an_outcome_entry_gains_its_detail_once<B: Backend>(f: &Fixture<B>) {
    let s = &f.store;
    let some = |o: &str, d: Option<&str>| Some((o.to_string(), d.map(str::to_string)));
    assert_eq!(s.get_outcome("k", true).await.unwrap(), None);
    s.put_outcome("k", "{\"a\":1}", None, T0).await.unwrap();
    assert_eq!(
        s.get_outcome("k", true).await.unwrap(),
        some("{\"a\":1}", None)
    );
    s.put_outcome("k", "{\"a\":2}", Some("[1]"), T0)
        .await
        .unwrap();
    assert_eq!(
        s.get_outcome("k", true).await.unwrap(),
        some("{\"a\":1}", Some("[1]"))
    );
    s.put_outcome("k", "{\"a\":3}", Some("[2]"), T0)
        .await
        .unwrap();
    s.put_outcome("k", "{\"a\":4}", None, T0).await.unwrap();
    assert_eq!(
        s.get_outcome("k", true).await.unwrap(),
        some("{\"a\":1}", Some("[1]"))
    );
    assert_eq!(
        s.get_outcome("k", false).await.unwrap(),
        some("{\"a\":1}", None)
    );
}

/// Issue 27's finding: 64 submitters against a queue-depth limit overshot it (1,025 queued
/// against 1,000). The count and the insert are one step, so exactly the limit is queued.
async fn concurrent_admissions_never_overshoot_the_queue_limit<B: Backend>(f: &Fixture<B>) {
    let s = &f.store;
    let limit = Admission {
        max_queued: 20,
        ..ROOM
    };
    let mut tasks = tokio::task::JoinSet::new();
    for i in 0..64 {
        let s = s.clone();
        tasks.spawn(async move {
            s.create_assessment(&job(&format!("a{i:02}"), T0), None, &limit)
                .await
        });
    }
    let results = tasks.join_all().await;
    let accepted = results.iter().filter(|r| r.is_ok()).count();
    let full = results
        .iter()
        .filter(|r| matches!(r, Err(StoreError::QueueFull { limit: 20, .. })))
        .count();
    assert_eq!((accepted, full), (20, 44), "{results:?}");
    assert_eq!(s.queued_count().await.unwrap(), 20);
    // A queued study counts as one submission: the queue stays full for studies too.
    assert!(matches!(
        s.create_study(&study("st", T0, 2), None, &limit).await,
        Err(StoreError::QueueFull { queued: 20, .. })
    ));
}

fn key(id: &str, public: &str, t: &str) -> SigningKeyRecord {
    SigningKeyRecord {
        key_id: id.into(),
        public_key: public.into(),
        created_at: t.into(),
        created_by: Some("n1".into()),
        retired_at: None,
        revoked_at: None,
        revoked_by: None,
    }
}

/// The node table: a registered node is live while its heartbeat is within the window, holds
/// the units its workers (`<id>/w<n>`) lease, and leaves the list when stopped; old rows are
/// forgotten.
async fn nodes_register_heartbeat_and_hold_units<B: Backend>(f: &Fixture<B>) {
    let s = &f.store;
    let node = |id: &str, role: &str| NodeRecord {
        id: id.into(),
        role: role.into(),
        build: "b".into(),
        hostname: "h".into(),
        pid: 1,
        addr: None,
        workers: 2,
        signing_key_id: None,
        started_at: T0.into(),
        heartbeat_at: T0.into(),
        stopped_at: None,
    };
    s.register_node(&node("aaaa", "worker")).await.unwrap();
    s.register_node(&node("bbbb", "api")).await.unwrap();
    assert!(s.heartbeat_node("aaaa", &iso(20)).await.unwrap());
    let live = s.live_nodes(&iso(10), 10).await.unwrap();
    assert_eq!(
        live.iter().map(|n| n.id.as_str()).collect::<Vec<_>>(),
        ["aaaa"]
    );
    s.create_assessment(&job("a", T0), None, &ROOM)
        .await
        .unwrap();
    s.create_study(&study("st", T0, 1), None, &ROOM)
        .await
        .unwrap();
    s.claim(&Kind::JOBS, "aaaa/w0", &iso(21), &iso(51))
        .await
        .unwrap()
        .unwrap();
    s.claim(&Kind::JOBS, "aaaa/w1", &iso(21), &iso(51))
        .await
        .unwrap()
        .unwrap();
    let held = s.held_units("aaaa").await.unwrap();
    let kinds: Vec<(&str, &str, Option<i64>)> = held
        .iter()
        .map(|h| (h.kind.as_str(), h.id.as_str(), h.line_index))
        .collect();
    assert_eq!(kinds, [("assessment", "a", None), ("line", "st", Some(0))]);
    assert!(s.held_units("bbbb").await.unwrap().is_empty());
    s.stop_node("aaaa", &iso(30)).await.unwrap();
    assert!(!s.heartbeat_node("aaaa", &iso(31)).await.unwrap());
    assert!(s.live_nodes(&iso(10), 10).await.unwrap().is_empty());
    assert_eq!(
        s.purge_nodes(&iso(25)).await.unwrap(),
        1,
        "bbbb, last seen at 0"
    );
}

/// The keyring: a key registers once (a second registration keeps the first row); a retired
/// key is listed while a permit it signed is valid; a revoked one never.
async fn signing_keys_register_retire_and_revoke<B: Backend>(f: &Fixture<B>) {
    let s = &f.store;
    let k1 = s.register_signing_key(&key("k1", "P1", T0)).await.unwrap();
    assert_eq!(k1, key("k1", "P1", T0));
    let again = s
        .register_signing_key(&key("k1", "P2", &iso(5)))
        .await
        .unwrap();
    assert_eq!(again.public_key, "P1", "the first registration stands");
    s.register_signing_key(&key("k2", "P2", &iso(10)))
        .await
        .unwrap();
    let ids = |v: Vec<SigningKeyRecord>| v.into_iter().map(|k| k.key_id).collect::<Vec<_>>();
    assert_eq!(
        ids(s.valid_signing_keys(&iso(20), 10).await.unwrap()),
        ["k2", "k1"]
    );
    // k1 signed a permit valid until 2025-01-04.
    s.create_assessment(&job("a", T0), None, &ROOM)
        .await
        .unwrap();
    let c = s
        .claim(&Kind::JOBS, "w", T0, &iso(30))
        .await
        .unwrap()
        .unwrap();
    let mut done = completion("p1", "a");
    done.permit.as_mut().unwrap().seal.signing_key_id = Some("k1".into());
    s.complete(&c.lease, &iso(1), &done).await.unwrap();
    assert!(s.retire_signing_key("k1", &iso(20), "cli").await.unwrap());
    assert!(!s.retire_signing_key("k1", &iso(21), "cli").await.unwrap());
    assert_eq!(
        ids(s.valid_signing_keys(&iso(30), 10).await.unwrap()),
        ["k2", "k1"]
    );
    // After the permit expires the retired key is no longer listed.
    let later = "2025-01-05T00:00:00.000000Z";
    assert_eq!(ids(s.valid_signing_keys(later, 10).await.unwrap()), ["k2"]);
    assert!(s.revoke_signing_key("k2", &iso(40), "cli").await.unwrap());
    assert_eq!(
        ids(s.valid_signing_keys(&iso(41), 10).await.unwrap()),
        ["k1"]
    );
    let k2 = s.signing_key("k2").await.unwrap().unwrap();
    assert_eq!(
        (k2.revoked_at.as_deref(), k2.revoked_by.as_deref()),
        (Some(iso(40).as_str()), Some("cli"))
    );
    let audit = s
        .list_audit(&AuditFilter {
            limit: 10,
            ..AuditFilter::default()
        })
        .await
        .unwrap();
    let actions: Vec<&str> = audit.iter().map(|a| a.action.as_str()).collect();
    assert!(actions.contains(&"signing_key.retire") && actions.contains(&"signing_key.revoke"));
}

/// What one key holds is bounded: an assessment counts its crossings while queued or running,
/// a study its unfinished lines' estimates; another key is not affected; finished work frees
/// its share.
async fn one_key_holds_at_most_its_share<B: Backend>(f: &Fixture<B>) {
    let s = &f.store;
    let share = Admission {
        max_queued: 1000,
        max_key_crossings: 100,
    };
    let mine = |id: &str, crossings: i64| NewAssessment {
        created_by: Some("key-a".into()),
        crossings,
        ..job(id, T0)
    };
    s.create_assessment(&mine("a1", 60), None, &share)
        .await
        .unwrap();
    let r = s.create_assessment(&mine("a2", 41), None, &share).await;
    assert!(
        matches!(
            r,
            Err(StoreError::KeyQueueFull {
                held: 60,
                adding: 41,
                limit: 100
            })
        ),
        "{r:?}"
    );
    // A study of estimates 10 + 11 + 12 = 33 fits beside 60.
    let st = NewStudy {
        created_by: Some("key-a".into()),
        ..study("st", T0, 3)
    };
    s.create_study(&st, None, &share).await.unwrap();
    // Another key has its own share.
    let theirs = NewAssessment {
        created_by: Some("key-b".into()),
        crossings: 90,
        ..job("b1", T0)
    };
    s.create_assessment(&theirs, None, &share).await.unwrap();
    // Finishing the assessment frees its 60; a finished line frees its estimate.
    let c = s
        .claim(&[Kind::Assessment], "w", T0, &iso(30))
        .await
        .unwrap()
        .unwrap();
    assert_eq!(c.lease.unit, Unit::Assessment("a1".into()));
    s.fail(&c.lease, &iso(1), "x").await.unwrap();
    let l = s
        .claim(&[Kind::Line], "w", &iso(2), &iso(32))
        .await
        .unwrap()
        .unwrap();
    s.finish_line(&l.lease, &iso(3), "{}", 1, 0).await.unwrap();
    // Held now: the study's lines 0 and 1 (10 + 11 = 21); 79 more fit, 80 do not.
    assert!(matches!(
        s.create_assessment(&mine("a3", 80), None, &share).await,
        Err(StoreError::KeyQueueFull { held: 21, .. })
    ));
    s.create_assessment(&mine("a4", 79), None, &share)
        .await
        .unwrap();
}

macro_rules! contract {
    ($($name:ident),* $(,)?) => {
        mod sqlite {
            $(
                #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
                async fn $name() {
                    super::$name(&super::fixture_sqlite().await).await;
                }
            )*
        }
        mod postgres {
            $(
                #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
                async fn $name() {
                    let Some(f) = super::fixture_pg().await else { return };
                    super::$name(&f).await;
                }
            )*
        }
    };
}

contract!(
    a_worker_that_lost_its_lease_writes_nothing,
    an_expired_lease_writes_nothing_before_upkeep,
    a_second_permit_for_one_assessment_is_refused,
    leases_lost_three_times_fail_the_job,
    lines_follow_the_same_lease_protocol,
    a_cancelled_studys_line_sees_it_and_stops,
    idempotency_reservations,
    an_outcome_entry_gains_its_detail_once,
    concurrent_admissions_never_overshoot_the_queue_limit,
    concurrent_claims_take_each_unit_once,
    nodes_register_heartbeat_and_hold_units,
    signing_keys_register_retire_and_revoke,
    one_key_holds_at_most_its_share,
    events_are_written_with_their_state_changes,
    a_handed_back_job_is_told_as_queued_again,
    a_pages_latest_studies_are_each_bridges_latest,
);

/// PostgreSQL: every node draws from one rate-limit bucket per key (burst 3 at 0.5/s: two
/// stores together get 3 requests at once, the fourth waits 2 s — the token bucket of
/// `auth::RateLimiter`, whose own test gives the same numbers); SQLite keeps none.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn postgres_nodes_share_one_rate_limit_bucket_per_key() {
    let lite = fixture_sqlite().await;
    assert_eq!(
        lite.store
            .take_rate_token("k", 0.5, 3.0, 100.0)
            .await
            .unwrap(),
        None
    );
    let Some(url) = store_common::pg::fresh_database().await else {
        return;
    };
    let a = PgStore::open(&url).await.unwrap();
    let b = PgStore::open(&url).await.unwrap();
    let t = 1_000.0;
    assert_eq!(
        a.take_rate_token("k", 0.5, 3.0, t).await.unwrap(),
        Some(Ok(()))
    );
    assert_eq!(
        b.take_rate_token("k", 0.5, 3.0, t).await.unwrap(),
        Some(Ok(()))
    );
    assert_eq!(
        a.take_rate_token("k", 0.5, 3.0, t).await.unwrap(),
        Some(Ok(()))
    );
    let Some(Err(wait)) = b.take_rate_token("k", 0.5, 3.0, t).await.unwrap() else {
        panic!("the fourth request at once is refused");
    };
    assert!((wait - 2.0).abs() < 1e-9, "{wait}");
    // Another key has its own bucket; half a second later... two seconds later one is back.
    assert_eq!(
        b.take_rate_token("other", 0.5, 3.0, t).await.unwrap(),
        Some(Ok(()))
    );
    assert_eq!(
        a.take_rate_token("k", 0.5, 3.0, t + 2.0).await.unwrap(),
        Some(Ok(()))
    );
    assert!(matches!(
        b.take_rate_token("k", 0.5, 3.0, t + 2.0).await.unwrap(),
        Some(Err(_))
    ));
}

/// Four stores opening one fresh SQLite file at once all open it, on the schema this build
/// carries (the migrations ran once, under the lock file).
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn sqlite_stores_opened_at_once_on_a_fresh_file_all_open() {
    let dir = tempfile::tempdir().unwrap();
    let url = format!("sqlite://{}", dir.path().join("t.db").display());
    let mut opens = tokio::task::JoinSet::new();
    for _ in 0..4 {
        let url = url.clone();
        opens.spawn(async move { SqliteStore::open(&url).await });
    }
    for s in opens.join_all().await {
        let s = s.expect("every open succeeds");
        assert!(s.schema_state().await.unwrap().up_to_date());
        s.close().await;
    }
}

/// Many workers claiming at once each get a different unit, and every unit is claimed:
/// 400 queued assessments, 16 claim loops (PostgreSQL: `FOR UPDATE SKIP LOCKED`; SQLite: the
/// one writer).
async fn concurrent_claims_take_each_unit_once<B: Backend>(f: &Fixture<B>) {
    let s = &f.store;
    for i in 0..400 {
        s.create_assessment(&job(&format!("a{i:03}"), &iso(i)), None, &ROOM)
            .await
            .unwrap();
    }
    let mut loops = tokio::task::JoinSet::new();
    for w in 0..16 {
        let s = s.clone();
        loops.spawn(async move {
            let mut mine = Vec::new();
            while let Some(c) = s
                .claim(&Kind::JOBS, &format!("n/w{w}"), &iso(500), &iso(530))
                .await
                .unwrap()
            {
                mine.push(c.lease.unit);
            }
            mine
        });
    }
    let mut all: Vec<Unit> = loops.join_all().await.into_iter().flatten().collect();
    assert_eq!(all.len(), 400);
    all.sort_by_key(|u| format!("{u}"));
    all.dedup();
    assert_eq!(all.len(), 400, "no unit claimed twice");
}

/// PostgreSQL: a unit queued through one node's store wakes the idle workers another node's
/// store listens for (`LISTEN`/`NOTIFY`), within a second.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn postgres_queued_work_wakes_listeners_on_other_nodes() {
    let Some(url) = store_common::pg::fresh_database().await else {
        return;
    };
    let a = PgStore::open(&url).await.unwrap();
    let b = PgStore::open(&url).await.unwrap();
    let wake = std::sync::Arc::new(tokio::sync::Notify::new());
    let listener = a.listen_for_work(wake.clone()).expect("PostgreSQL listens");
    // The listener subscribes in the background; queue until a notification arrives.
    let mut woke = false;
    for i in 0..20 {
        b.create_assessment(&job(&format!("a{i}"), T0), None, &ROOM)
            .await
            .unwrap();
        if tokio::time::timeout(std::time::Duration::from_millis(500), wake.notified())
            .await
            .is_ok()
        {
            woke = true;
            break;
        }
    }
    assert!(woke, "no notification reached the other store");
    listener.abort();
}

/// PostgreSQL: four stores opening one fresh database at once all open on the expected schema
/// (sqlx's advisory lock around the migrations).
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn postgres_stores_opened_at_once_on_a_fresh_database_all_open() {
    let Some(url) = store_common::pg::fresh_database().await else {
        return;
    };
    let mut opens = tokio::task::JoinSet::new();
    for _ in 0..4 {
        let url = url.clone();
        opens.spawn(async move { PgStore::open(&url).await });
    }
    for s in opens.join_all().await {
        let s = s.expect("every open succeeds");
        assert!(s.schema_state().await.unwrap().up_to_date());
        s.close().await;
    }
}

/// The two dialects' migrations are kept in step: the same versions, and after all of them
/// the same tables with the same columns, each column's type the other's counterpart
/// (INTEGER ↔ BIGINT or BOOLEAN, REAL ↔ DOUBLE PRECISION, TEXT ↔ TEXT), the same nullability,
/// and the same indexes — but for `rate_buckets`, the per-key rate limit only PostgreSQL
/// keeps (SQLite nodes keep it in memory; `migrations/20261224100000_cluster.sql`).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn both_dialects_migrations_are_kept_in_step() {
    let versions = |m: &sqlx::migrate::Migrator| -> Vec<(i64, String)> {
        m.iter()
            .map(|m| (m.version, m.description.to_string()))
            .collect()
    };
    assert_eq!(
        versions(&pontoon::store::sqlite::MIGRATOR),
        versions(&pontoon::store::postgres::MIGRATOR)
    );
    let Some(pg) = fixture_pg().await else {
        return;
    };
    let lite = fixture_sqlite().await;
    type Col = (String, String, String, bool);
    let tables: Vec<(String,)> = lite
        .store
        .backend()
        .r()
        .all(q(
            "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' \
             AND name <> '_sqlx_migrations' ORDER BY name",
        ))
        .await
        .unwrap();
    let mut sqlite_cols: Vec<Col> = Vec::new();
    for (t,) in &tables {
        let cols: Vec<(String, String, bool)> = lite
            .store
            .backend()
            .r()
            .all(pontoon::store::db::qf(format!(
                "SELECT name, type, \"notnull\" = 0 AND pk = 0 FROM pragma_table_info('{t}')"
            )))
            .await
            .unwrap();
        for (c, ty, nullable) in cols {
            let ty = match ty.as_str() {
                "INTEGER" => "integer",
                "REAL" => "real",
                "TEXT" => "text",
                other => panic!("{t}.{c}: SQLite type {other}"),
            };
            sqlite_cols.push((t.clone(), c, ty.into(), nullable));
        }
    }
    let pg_cols: Vec<(String, String, String, String)> = pg
        .store
        .backend()
        .r()
        .all(q(
            "SELECT table_name::TEXT, column_name::TEXT, data_type::TEXT, is_nullable::TEXT \
             FROM information_schema.columns WHERE table_schema = 'public' \
             AND table_name NOT IN ('_sqlx_migrations', 'rate_buckets') \
             ORDER BY table_name, ordinal_position",
        ))
        .await
        .unwrap();
    let mut pg_cols: Vec<Col> = pg_cols
        .into_iter()
        .map(|(t, c, ty, nullable)| {
            let ty = match ty.as_str() {
                "bigint" | "boolean" => "integer",
                "double precision" => "real",
                "text" => "text",
                other => panic!("{t}.{c}: PostgreSQL type {other}"),
            };
            (t, c, ty.to_string(), nullable == "YES")
        })
        .collect();
    // SQLite's column order is the order of its ALTERs, like PostgreSQL's; compare as sets.
    sqlite_cols.sort();
    pg_cols.sort();
    assert_eq!(sqlite_cols, pg_cols);
    let lite_idx: Vec<(String,)> = lite
        .store
        .backend()
        .r()
        .all(q(
            "SELECT name FROM sqlite_master WHERE type = 'index' AND sql IS NOT NULL ORDER BY name",
        ))
        .await
        .unwrap();
    let pg_idx: Vec<(String,)> = pg
        .store
        .backend()
        .r()
        .all(q(
            "SELECT indexname::TEXT FROM pg_indexes WHERE schemaname = 'public' \
             AND indexname NOT IN (SELECT conname FROM pg_constraint) \
             AND tablename NOT IN ('_sqlx_migrations', 'rate_buckets') ORDER BY indexname",
        ))
        .await
        .unwrap();
    assert_eq!(lite_idx, pg_idx);
}

fn data(e: &Event) -> serde_json::Value {
    serde_json::from_str(&e.payload_json).unwrap()
}

/// The map's one query for a page of bridges (`latest_studies_for_bridges`) gives for each
/// bridge what the one-bridge query gives: the study finished last among its succeeded ones;
/// a bridge whose only study did not succeed, and one with none, have no row.
async fn a_pages_latest_studies_are_each_bridges_latest<B: Backend>(f: &Fixture<B>) {
    let s = &f.store;
    // Each study is made, its one line claimed and the study completed, before the next.
    for (n, (id, bridge)) in [("s1", "b1"), ("s2", "b1"), ("s3", "b2")]
        .iter()
        .enumerate()
    {
        let mut st = study(id, &iso(10 * n as i64), 1);
        st.bridge_key = bridge.to_string();
        s.create_study(&st, None, &ROOM).await.unwrap();
        let c = s
            .claim(&[Kind::Line], "w1", &iso(10 * n as i64 + 1), &iso(600))
            .await
            .unwrap()
            .unwrap();
        assert!(matches!(&c.lease.unit, Unit::Line { study, .. } if study == id));
        assert!(
            s.complete_study(id, &iso(10 * n as i64 + 2), "{}", &[])
                .await
                .unwrap()
        );
    }
    let mut queued = study("s4", &iso(40), 1);
    queued.bridge_key = "b3".into();
    s.create_study(&queued, None, &ROOM).await.unwrap();
    let keys: Vec<String> = ["b1", "b2", "b3", "b-none"].map(String::from).to_vec();
    let mut batch: Vec<(String, String)> = s
        .latest_studies_for_bridges(&keys)
        .await
        .unwrap()
        .into_iter()
        .map(|r| (r.bridge_key, r.id))
        .collect();
    batch.sort();
    assert_eq!(
        batch,
        [("b1".into(), "s2".into()), ("b2".into(), "s3".into())]
    );
    for k in &keys {
        let one = s.latest_study_for_bridge(k).await.unwrap().map(|r| r.id);
        let many = batch.iter().find(|(b, _)| b == k).map(|(_, id)| id.clone());
        assert_eq!(one, many, "{k}");
    }
    assert!(s.latest_studies_for_bridges(&[]).await.unwrap().is_empty());
}

/// A running job handed back (a stopping node's `release`) is back in the queue, and its
/// events say so: queued, running, queued again with `reason: released`, running — attempt 1
/// again, since a hand-back gives its attempt back (`GIVE_BACK` in `store::sql::queue`).
async fn a_handed_back_job_is_told_as_queued_again<B: Backend>(f: &Fixture<B>) {
    let s = &f.store;
    s.create_assessment(&job("r", T0), None, &ROOM)
        .await
        .unwrap();
    let c = s
        .claim(&Kind::JOBS, "n1/w0", T0, &iso(30))
        .await
        .unwrap()
        .unwrap();
    assert!(s.release(&c.lease, &iso(1)).await.unwrap());
    // A second hand-back of the same lease changes nothing and tells nothing.
    assert!(!s.release(&c.lease, &iso(2)).await.unwrap());
    s.claim(&Kind::JOBS, "n1/w0", &iso(3), &iso(30))
        .await
        .unwrap()
        .unwrap();
    let events = s
        .events_for(ResourceKind::Assessment, "r", 0, 100)
        .await
        .unwrap();
    let types: Vec<&str> = events.iter().map(|e| e.event_type.as_str()).collect();
    assert_eq!(
        types,
        [
            "assessment.queued",
            "assessment.running",
            "assessment.queued",
            "assessment.running"
        ]
    );
    assert_eq!(data(&events[2])["reason"], "released");
    assert_eq!(data(&events[2])["status"], "queued");
    assert_eq!(data(&events[3])["attempt"], 1);
}

/// The event log (`store::events`): every state change writes its event in its own
/// transaction, a resource's events in `seq` order; progress at most once per whole percent
/// step (the rule of `limits::PROGRESS_EVENT_STEPS`); a fenced completion writes none; and a
/// subscription's delivery is queued with the event, claimed under the one lease protocol,
/// retried and logged.
async fn events_are_written_with_their_state_changes<B: Backend>(f: &Fixture<B>) {
    let s = &f.store;
    let hook = Webhook {
        record: WebhookRecord {
            id: "wh_1".into(),
            url: "http://127.0.0.1:9/hook".into(),
            description: None,
            secret: "whsec_c2VjcmV0".into(),
            created_at: T0.into(),
            created_by: "k1".into(),
            updated_at: T0.into(),
        },
        event_types: vec!["assessment.succeeded".into(), "permit.issued".into()],
    };
    assert_eq!(
        s.create_webhook(&hook, 1, 10).await.unwrap(),
        WebhookCreated::Created
    );
    // The per-key bound (1) refuses a second of the same key.
    let mut second = hook.clone();
    second.record.id = "wh_2".into();
    assert_eq!(
        s.create_webhook(&second, 1, 10).await.unwrap(),
        WebhookCreated::TooMany {
            held: 1,
            limit: 1,
            per_key: true
        }
    );
    s.create_assessment(&job("a", T0), None, &ROOM)
        .await
        .unwrap();
    let c1 = s
        .claim(&Kind::JOBS, "n1/w0", T0, &iso(30))
        .await
        .unwrap()
        .unwrap();
    // 0.423 → 42 %; 0.425 is the same step (no event); 0.5 → 50 %.
    for (t, fraction) in [(1, 0.423), (2, 0.425), (3, 0.5)] {
        s.renew(
            &c1.lease,
            &iso(t),
            &iso(30),
            Progress {
                fraction,
                ..Progress::default()
            },
        )
        .await
        .unwrap();
    }
    // The first worker stalls; upkeep requeues, a second worker claims (generation 2).
    s.expire(&iso(31)).await.unwrap();
    let c2 = s
        .claim(&Kind::JOBS, "n2/w0", &iso(32), &iso(60))
        .await
        .unwrap()
        .unwrap();
    // The first worker's late success is fenced: no event, no delivery.
    assert_eq!(
        s.complete(&c1.lease, &iso(33), &completion("p0", "a"))
            .await
            .unwrap(),
        Completed::LeaseLost
    );
    // Its transaction rolled back whole: no event, so no delivery for the subscription.
    assert!(
        s.list_deliveries("wh_1", None, 10)
            .await
            .unwrap()
            .is_empty()
    );
    // A progress below the step already reported (the retry starts at 0) reports nothing.
    s.renew(
        &c2.lease,
        &iso(34),
        &iso(60),
        Progress {
            fraction: 0.3,
            ..Progress::default()
        },
    )
    .await
    .unwrap();
    let mut c = completion("p1", "a");
    c.summary_json = r#"{"verdict":"GO","freeboard_utilisation":0.5,"freeboard_limit":0.8}"#.into();
    assert_eq!(
        s.complete(&c2.lease, &iso(35), &c).await.unwrap(),
        Completed::Succeeded
    );
    let events = s
        .events_for(ResourceKind::Assessment, "a", 0, 100)
        .await
        .unwrap();
    let types: Vec<&str> = events.iter().map(|e| e.event_type.as_str()).collect();
    assert_eq!(
        types,
        [
            "assessment.queued",
            "assessment.running",
            "assessment.progress",
            "assessment.progress",
            "assessment.queued",
            "assessment.running",
            "assessment.succeeded"
        ]
    );
    assert!(events.windows(2).all(|w| w[0].seq < w[1].seq));
    assert_eq!(data(&events[2])["progress_pct"], 42);
    assert_eq!(data(&events[3])["progress_pct"], 50);
    // The stalled worker's lease expired: back in the queue, said so.
    assert!(data(&events[0]).get("requeued").is_none());
    assert_eq!(data(&events[4])["requeued"], true);
    assert_eq!(data(&events[4])["reason"], "lease_expired");
    assert_eq!(data(&events[5])["attempt"], 2);
    let done = data(&events[6]);
    assert_eq!(done["verdict"], "GO");
    assert_eq!(done["freeboard_utilisation"], 0.5);
    assert_eq!(done["permit_id"], "p1");
    // After a seq: only what follows.
    let after = s
        .events_for(ResourceKind::Assessment, "a", events[3].seq, 100)
        .await
        .unwrap();
    assert_eq!(after, events[4..].to_vec());
    let permit = s
        .events_for(ResourceKind::Permit, "p1", 0, 100)
        .await
        .unwrap();
    assert_eq!(permit.len(), 1);
    assert_eq!(permit[0].event_type, "permit.issued");
    assert!(
        s.events_for(ResourceKind::Permit, "p0", 0, 100)
            .await
            .unwrap()
            .is_empty()
    );

    // Two deliveries (the succeeded assessment and its permit), queued with their events.
    let list = s.list_deliveries("wh_1", None, 10).await.unwrap();
    assert_eq!(list.len(), 2);
    assert!(list.iter().all(|d| d.status == "queued" && d.attempts == 0));
    // Claimed under the lease protocol; a failed attempt is queued again and logged.
    let d = s
        .claim(&[Kind::Delivery], "n1/d0", &iso(40), &iso(70))
        .await
        .unwrap()
        .unwrap();
    let Unit::Delivery(id) = d.lease.unit.clone() else {
        panic!("{:?}", d.lease.unit)
    };
    let target = s.delivery_target(&id).await.unwrap().unwrap();
    assert_eq!(target.url, "http://127.0.0.1:9/hook");
    let attempt = Attempt {
        at: iso(41),
        duration_ms: 3,
        http_status: Some(500),
        error: None,
    };
    assert!(
        s.finish_delivery(&d.lease, &attempt, &DeliveryNext::RetryAt(iso(45)))
            .await
            .unwrap()
    );
    // The same lease again: fenced (the delivery is queued, not running under it).
    assert!(
        !s.finish_delivery(&d.lease, &attempt, &DeliveryNext::Succeeded)
            .await
            .unwrap()
    );
    // Not due before its time (44 s: the other delivery is; then none).
    let other = s
        .claim(&[Kind::Delivery], "n1/d0", &iso(44), &iso(70))
        .await
        .unwrap()
        .unwrap();
    assert_ne!(other.lease.unit, d.lease.unit);
    assert!(
        s.claim(&[Kind::Delivery], "n1/d0", &iso(44), &iso(70))
            .await
            .unwrap()
            .is_none()
    );
    let again = s
        .claim(&[Kind::Delivery], "n1/d0", &iso(45), &iso(70))
        .await
        .unwrap()
        .unwrap();
    assert_eq!(again.lease.unit, d.lease.unit);
    assert_eq!(again.attempts, 2);
    assert!(
        s.finish_delivery(
            &again.lease,
            &Attempt {
                at: iso(46),
                http_status: Some(204),
                ..attempt.clone()
            },
            &DeliveryNext::Succeeded
        )
        .await
        .unwrap()
    );
    let log = s
        .delivery_attempts(std::slice::from_ref(&id), 10)
        .await
        .unwrap();
    assert_eq!(
        log.iter()
            .map(|a| (a.attempt, a.http_status))
            .collect::<Vec<_>>(),
        [(1, Some(500)), (2, Some(204))]
    );
    // The other delivery's dispatcher stopped: upkeep queues it again at once.
    s.expire(&iso(71)).await.unwrap();
    let Unit::Delivery(other_id) = &other.lease.unit else {
        panic!()
    };
    let o = s.get_delivery("wh_1", other_id).await.unwrap().unwrap();
    assert_eq!((o.status.as_str(), o.attempts), ("queued", 1));
    // A delivered one may be redelivered by hand: queued now, attempts afresh.
    let r = s.redeliver("wh_1", &id, &iso(80), "k1").await.unwrap();
    assert!(matches!(r, Redelivery::Queued(ref d) if d.status == "queued" && d.attempts == 0));
    // Deleting the subscription takes its deliveries with it.
    assert!(s.delete_webhook("wh_1", &iso(90), "k1").await.unwrap());
    assert!(
        s.list_deliveries("wh_1", None, 10)
            .await
            .unwrap()
            .is_empty()
    );
    assert!(
        s.claim(&[Kind::Delivery], "n1/d0", &iso(95), &iso(120))
            .await
            .unwrap()
            .is_none()
    );
}
