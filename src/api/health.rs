//! `/v1/health` (the process answers), `/v1/ready` (database reachable, migrations applied,
//! every worker alive; the node's role, id and build, the pool's counters including the largest
//! number of solves that ran at once), and `/v1/nodes` (approver): the live nodes on this
//! database, their build, workers and the units their workers hold.

use std::sync::atomic::Ordering;

use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use serde_json::json;

use super::error::problem;
use super::{ApiContext, Routes};

pub fn routes() -> Routes {
    Routes::new()
        .add("GET", "/v1/health", get(health))
        .add("GET", "/v1/ready", get(ready))
        .add("GET", "/v1/nodes", get(nodes))
}

/// Nodes listed at most (each with the units its workers hold: at most one per worker).
const MAX_NODES_LISTED: i64 = 500;

/// The live nodes: not stopped, heartbeat within one lease (a node that missed that many
/// heartbeats has lost its leases too).
async fn nodes(State(ctx): State<ApiContext>) -> Result<Response, super::error::Error> {
    let now = chrono::Utc::now();
    let since = crate::store::timestamp(
        now - chrono::Duration::from_std(ctx.config.lease).unwrap_or_default(),
    );
    let rows = ctx.store.live_nodes(&since, MAX_NODES_LISTED).await?;
    let mut items = Vec::with_capacity(rows.len());
    for n in rows {
        let holding = ctx.store.held_units(&n.id).await?;
        items.push(json!({
            "id": n.id, "role": n.role, "build": n.build, "hostname": n.hostname,
            "pid": n.pid, "addr": n.addr, "workers": n.workers,
            "signing_key_id": n.signing_key_id, "started_at": n.started_at,
            "heartbeat_at": n.heartbeat_at, "this_node": n.id == ctx.jobs.node.id,
            "holding": holding,
        }));
    }
    Ok(
        axum::Json(json!({"items": items, "live_within_s": ctx.config.lease.as_secs_f64()}))
            .into_response(),
    )
}

async fn health() -> Response {
    axum::Json(json!({"status": "ok"})).into_response()
}

async fn ready(State(ctx): State<ApiContext>) -> Response {
    let workers = ctx.jobs.stats.view();
    let workers_ok = ctx.jobs.stats.alive.load(Ordering::SeqCst) == ctx.jobs.stats.configured;
    let (database_ok, schema) = match ctx.store.schema_state().await {
        Ok(s) => (s.up_to_date(), json!(s)),
        Err(e) => {
            tracing::warn!(error = %e, "readiness: database check failed");
            (false, json!({"error": "database unreachable"}))
        }
    };
    let checks = json!({"database": database_ok, "schema": schema, "workers": workers, "workers_alive": workers_ok});
    let node = json!({"id": ctx.jobs.node.id, "role": ctx.jobs.node.role.as_str(),
                      "build": crate::jobs::cache::solver_build(), "started_at": ctx.jobs.node.started_at});
    if database_ok && workers_ok {
        axum::Json(json!({"status": "ready", "role": ctx.jobs.node.role.as_str(), "node": node, "checks": checks}))
            .into_response()
    } else {
        problem(
            StatusCode::SERVICE_UNAVAILABLE,
            "not-ready",
            "Not ready",
            "the database or the worker pool is not ready; see checks",
            &[],
            Some(json!({"role": ctx.jobs.node.role.as_str(), "node": node, "checks": checks})),
        )
    }
}
