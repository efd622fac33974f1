//! 50 jobs posted at once with 2 workers: all complete, never more than 2 solve at once
//! (the pool's own counter, and the jobs' stored start/finish times), one permit each, and
//! the listing pages through all of them.

mod service_common;

use std::collections::HashSet;
use std::time::Duration;

use service_common::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fifty_jobs_two_workers() {
    let mut server = start(2).await;
    let mut set = tokio::task::JoinSet::new();
    for i in 0..50 {
        let client = server.client.clone();
        let url = server.url("/v1/assessments");
        let body = beam_request(2.0 + f64::from(i) * 0.1);
        set.spawn(async move {
            let r = client.post(url).json(&body).send().await.unwrap();
            let (status, v, _) = split(r).await;
            assert_eq!(status, 202, "{v}");
            v["id"].as_str().unwrap().to_string()
        });
    }
    let ids: Vec<String> = set.join_all().await;
    assert_eq!(ids.iter().collect::<HashSet<_>>().len(), 50);

    let mut intervals = Vec::new();
    for id in &ids {
        let v = server.wait(id, Duration::from_secs(120)).await;
        assert_eq!(v["status"], "succeeded", "{v}");
        assert!(v["summary"]["permit_id"].is_string());
        let t = |k: &str| {
            chrono::DateTime::parse_from_rfc3339(v[k].as_str().unwrap())
                .unwrap()
                .timestamp_micros()
        };
        intervals.push((t("started_at"), t("finished_at")));
    }

    let (status, ready, _) = server.get("/v1/ready").await;
    assert_eq!(status, 200);
    let max_solving = ready["checks"]["workers"]["max_solving"].as_u64().unwrap();
    println!("max concurrent solves reported by the pool: {max_solving}");
    assert!((1..=2).contains(&max_solving), "{ready}");
    assert_eq!(ready["checks"]["workers"]["jobs_finished"], 50);

    // From the stored timestamps: at no job's start were more than 2 jobs in flight.
    let max_overlap = intervals
        .iter()
        .map(|&(s, _)| intervals.iter().filter(|&&(a, b)| a <= s && s < b).count())
        .max()
        .unwrap();
    println!("max overlapping jobs from stored timestamps: {max_overlap}");
    assert!(max_overlap <= 2, "{max_overlap} jobs overlapped");

    // 50 permits, one per job.
    let db = server.db().await;
    let (permits, distinct): (i64, i64) = db
        .one(pontoon::store::db::q(
            "SELECT COUNT(*), COUNT(DISTINCT assessment_id) FROM permits",
        ))
        .await;
    assert_eq!((permits, distinct), (50, 50));

    // Pagination: 20 + 20 + 10, no repeats, newest first.
    let mut seen = Vec::new();
    let mut token: Option<String> = None;
    let mut pages = 0;
    loop {
        let q = match &token {
            Some(t) => format!("/v1/assessments?status=succeeded&page_size=20&page_token={t}"),
            None => "/v1/assessments?status=succeeded&page_size=20".to_string(),
        };
        let (status, page, _) = server.get(&q).await;
        assert_eq!(status, 200, "{page}");
        pages += 1;
        for item in page["items"].as_array().unwrap() {
            seen.push(
                item["created_at"].as_str().unwrap().to_string() + item["id"].as_str().unwrap(),
            );
        }
        match page["next_page_token"].as_str() {
            Some(t) => token = Some(t.to_string()),
            None => break,
        }
    }
    assert_eq!(pages, 3);
    assert_eq!(seen.len(), 50);
    assert!(
        seen.windows(2).all(|w| w[0] > w[1]),
        "strictly newest first"
    );
    // A token is refused with other filters.
    let (_, first, _) = server.get("/v1/assessments?page_size=5").await;
    let t = first["next_page_token"].as_str().unwrap();
    let (status, v, h) = server
        .get(&format!(
            "/v1/assessments?page_size=5&verdict=GO&page_token={t}"
        ))
        .await;
    assert_problem(status, 400, &v, &h, "page_token");
    server.stop().await;
}
