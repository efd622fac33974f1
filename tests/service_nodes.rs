//! Several `pontoon` processes on one database: started at once on a fresh database, each
//! comes up (the migrations run once, under a lock) and the first start's approver key is
//! created once.

mod service_common;

use std::time::Duration;

use service_common::nodes::Node;

/// Issue 27's finding: two processes started at once on a fresh database, one exited ("table
/// bridges already exists", 3 of 3 tries). Both must come up, on the schema version this build
/// carries, with exactly one bootstrap approver key between them.
async fn two_nodes_started_at_once_both_come_up(url: &str, dir: &std::path::Path) {
    let mut nodes: Vec<Node> = (0..2)
        .map(|i| {
            Node::spawn(
                url,
                &["serve", "--workers", "1"],
                &[(
                    "PONTOON_SIGNING_KEY_FILE",
                    dir.join(format!("node{i}.signing-key")).to_str().unwrap(),
                )],
                &dir.join(format!("node{i}.log")),
            )
        })
        .collect();
    for n in &mut nodes {
        n.ready(Duration::from_secs(60)).await;
    }
    let logs: Vec<String> = nodes
        .iter()
        .map(|n| std::fs::read_to_string(&n.log).unwrap())
        .collect();
    let printed = logs
        .iter()
        .filter(|l| l.contains("export PONTOON_KEY="))
        .count();
    assert_eq!(printed, 1, "one bootstrap key between them:\n{logs:#?}");
    for n in &mut nodes {
        n.kill();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sqlite_two_nodes_started_at_once_both_come_up() {
    for _ in 0..3 {
        let d = tempfile::tempdir().unwrap();
        let url = format!("sqlite://{}", d.path().join("pontoon.db").display());
        two_nodes_started_at_once_both_come_up(&url, d.path()).await;
    }
}
