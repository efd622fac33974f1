//! The committed openapi/openapi.yaml matches what the server serves: the same (method, path)
//! pairs as the router's table, the same document at /v1/openapi.json, every documented
//! operation routed on a live server, and every documented query parameter accepted.

mod service_common;

use serde_json::Value;
use service_common::*;

#[test]
fn documented_operations_are_the_routes() {
    let doc = pontoon::api::openapi::document().expect("openapi.yaml parses");
    let documented = pontoon::api::openapi::documented_operations(&doc);
    let mut served: Vec<(String, String)> = pontoon::api::route_table()
        .into_iter()
        .map(|(m, p)| (m.to_string(), p.to_string()))
        .collect();
    served.sort();
    let missing: Vec<_> = served.iter().filter(|r| !documented.contains(r)).collect();
    let extra: Vec<_> = documented.iter().filter(|r| !served.contains(r)).collect();
    assert!(missing.is_empty(), "served but not documented: {missing:?}");
    assert!(extra.is_empty(), "documented but not served: {extra:?}");
}

/// The audit entry's `target.kind` enum is the store's list of target kinds, so no audit row the
/// server writes (a webhook redelivery, a signing-key rotation, ...) falls outside the schema.
#[test]
fn audit_target_kinds_are_documented() {
    let doc = pontoon::api::openapi::document().expect("openapi.yaml parses");
    let kind = &doc["components"]["schemas"]["AuditEntry"]["properties"]["target"]["properties"]["kind"]
        ["enum"];
    let mut documented: Vec<&str> = kind
        .as_array()
        .expect("AuditEntry.target.kind is an enum")
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let mut written: Vec<&str> = pontoon::store::AuditTarget::ALL
        .iter()
        .map(|t| t.as_str())
        .collect();
    documented.sort();
    written.sort();
    assert_eq!(documented, written);
}

/// `GET /v1/audit?action=` documents exactly the actions the store writes (and the server
/// accepts: the same list), so a filter on any recorded action is allowed.
#[test]
fn audit_actions_are_documented() {
    let doc = pontoon::api::openapi::document().expect("openapi.yaml parses");
    let params = doc["paths"]["/v1/audit"]["get"]["parameters"]
        .as_array()
        .expect("GET /v1/audit has parameters");
    let action = params
        .iter()
        .find(|p| p["name"] == "action")
        .expect("an action parameter");
    let mut documented: Vec<&str> = action["schema"]["enum"]
        .as_array()
        .expect("action is an enum")
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let mut written: Vec<&str> = pontoon::store::AuditAction::ALL
        .iter()
        .map(|a| a.as_str())
        .collect();
    documented.sort();
    written.sort();
    assert_eq!(documented, written);
}

fn sample(schema: &Value) -> String {
    if let Some(e) = schema["enum"].as_array() {
        return e[0]
            .as_str()
            .map(str::to_string)
            .unwrap_or_else(|| e[0].to_string());
    }
    match schema["type"].as_str() {
        Some("integer") | Some("number") => "1".into(),
        Some("boolean") => "true".into(),
        _ => "x".into(),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_live_server_serves_the_document() {
    let mut s = start(1).await;
    let doc = pontoon::api::openapi::document().unwrap();
    let (status, served, _) = s.get("/v1/openapi.json").await;
    assert_eq!(status, 200);
    assert_eq!(served, doc);

    let params = &doc["components"]["parameters"];
    for (method, path) in pontoon::api::openapi::documented_operations(&doc) {
        let url_path = path.replace("{id}", "x");
        let op = &doc["paths"][&path][method.to_lowercase()];
        let resp = s
            .client
            .request(method.parse().unwrap(), s.url(&url_path))
            .header("content-type", "application/json")
            .body("{}")
            .send()
            .await
            .unwrap();
        let (st, v, _) = split(resp).await;
        assert_ne!(st, 405, "{method} {path} not routed: {v}");
        let unrouted = st == 404 && v["errors"][0]["field"] == "path";
        assert!(!unrouted, "{method} {path} not routed: {v}");

        // Each documented query parameter is known to the handler.
        for p in op["parameters"].as_array().into_iter().flatten() {
            let p = match p["$ref"].as_str() {
                Some(r) => &params[r.rsplit('/').next().unwrap()],
                None => p,
            };
            if p["in"] != "query" {
                continue;
            }
            let name = p["name"].as_str().unwrap();
            let q = format!("{url_path}?{name}={}", sample(&p["schema"]));
            let (_, v, _) = s.get(&q).await;
            let unknown = v["errors"].as_array().into_iter().flatten().any(|e| {
                e["field"] == name
                    && e["message"]
                        .as_str()
                        .unwrap_or("")
                        .starts_with("unknown parameter")
            });
            assert!(
                !unknown,
                "{path}: documented parameter {name} is unknown to the server: {v}"
            );
        }
    }
    s.stop().await;
}

/// A comma in an unquoted YAML flow-mapping description (`{description: a, b}`) silently
/// splits it into keys with null values; no value of the document is null.
#[test]
fn no_description_is_split_into_keys() {
    fn nulls(v: &Value, path: &str, out: &mut Vec<String>) {
        match v {
            Value::Null => out.push(path.to_string()),
            Value::Object(m) => m
                .iter()
                .for_each(|(k, v)| nulls(v, &format!("{path}/{k}"), out)),
            Value::Array(a) => a
                .iter()
                .enumerate()
                .for_each(|(i, v)| nulls(v, &format!("{path}[{i}]"), out)),
            _ => {}
        }
    }
    let doc = pontoon::api::openapi::document().unwrap();
    let mut found = Vec::new();
    nulls(&doc, "", &mut found);
    assert!(
        found.is_empty(),
        "null values (split descriptions?): {found:?}"
    );
}

/// Every object of the assessment request that the document closes (`additionalProperties:
/// false`) is closed on the server too: an unknown field in it is a 422 naming the field. The
/// objects are read from the document, so a newly closed one is tested without editing this.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn closed_request_objects_refuse_unknown_fields() {
    let doc = pontoon::api::openapi::document().unwrap();
    let schemas = &doc["components"]["schemas"];
    let resolve = |s: &Value| -> Value {
        match s["$ref"].as_str() {
            Some(r) => schemas[r.rsplit('/').next().unwrap()].clone(),
            None => s.clone(),
        }
    };
    // The closed objects under ScenarioRequest, as (JSON path, schema); arrays take item 0,
    // a oneOf its object branches.
    fn closed(s: &Value, path: String, resolve: &dyn Fn(&Value) -> Value, out: &mut Vec<String>) {
        let s = resolve(s);
        if s["additionalProperties"] == Value::Bool(false) {
            out.push(path.clone());
        }
        for (k, p) in s["properties"].as_object().into_iter().flatten() {
            let sub = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            closed(p, sub.clone(), resolve, out);
            if let Some(items) = p.get("items") {
                closed(items, format!("{sub}[0]"), resolve, out);
            }
            for branch in p["oneOf"].as_array().into_iter().flatten() {
                closed(branch, sub.clone(), resolve, out);
            }
        }
    }
    let mut paths = Vec::new();
    closed(
        &schemas["ScenarioRequest"],
        String::new(),
        &resolve,
        &mut paths,
    );
    for expected in [
        "",
        "current",
        "analysis",
        "bridge",
        "bridge.section",
        "bridge.material",
        "bridge.water",
        "boats[0]",
        "vehicles[0]",
        "vehicles[0].vehicle_class",
        "vehicles[0].axles[0]",
    ] {
        assert!(
            paths.iter().any(|p| p == expected),
            "{expected} not closed: {paths:?}"
        );
    }

    // A valid request that holds every closed object (the inline bridge is the preset's own
    // spec, with its material and water as objects); each case adds one unknown field at one
    // of them.
    let mut bridge =
        serde_json::to_value(pontoon::presets::bridge("ribbon-84-hinged-steel").unwrap()).unwrap();
    bridge["material"] =
        serde_json::json!({"e_pa": 2.0e11, "g_pa": 0.793e11, "density_kg_m3": 7850.0});
    bridge["water"] = serde_json::json!({"density_kg_m3": 1000.0});
    let base = serde_json::json!({
        "bridge": bridge,
        "vehicles": [{"axle_count": 2, "axle_spacing_m": 4, "mass_t": 40}],
        "speed_kmh": 10,
        "convoy": {"count": 1},
        "analysis": {},
        "limits": {},
        "current": {"velocity_ms": 1.0},
        "boats": [{"position_m": 42.0, "force_kn": 1.0}],
    });
    // A vehicle's closed objects are each in one of its forms: a class given by its parts, and
    // a rigid model's axles.
    let class = serde_json::json!([{"vehicle_class": {"mlc": 70, "kind": "tracked"}}]);
    let rigid = serde_json::json!([{"model": "rigid", "body_mass_t": 40, "pitch_inertia_tm2": 100,
        "axles": [{"offset_m": -2, "stiffness_kn_m": 1000}, {"offset_m": 2, "stiffness_kn_m": 1000}]}]);
    let base_for = |path: &str| {
        let mut b = base.clone();
        if path.starts_with("vehicles[0].vehicle_class") {
            b["vehicles"] = class.clone();
        } else if path.starts_with("vehicles[0].axles") {
            b["vehicles"] = rigid.clone();
        }
        b
    };
    let mut s = start(1).await;
    for vehicles in [&base["vehicles"], &class, &rigid] {
        let mut b = base.clone();
        b["vehicles"] = vehicles.clone();
        let (st, v, _) = s.post("/v1/assessments", &b).await;
        assert_eq!(st, 202, "the base request is valid: {v}");
    }
    for path in &paths {
        let mut body = base_for(path);
        let mut at = &mut body;
        for part in path.split('.').filter(|p| !p.is_empty()) {
            at = match part.strip_suffix("[0]") {
                Some(name) => &mut at[name][0],
                None => &mut at[part],
            };
        }
        at["not_a_field"] = serde_json::json!(1);
        let (st, v, _) = s.post("/v1/assessments", &body).await;
        assert_eq!(st, 422, "{path}: an unknown field was accepted: {v}");
        let text = v["errors"].to_string();
        assert!(
            text.contains("not_a_field"),
            "{path}: the error does not name the field: {v}"
        );
    }
    s.stop().await;
}

/// Issue 27, item 9: where the document was looser than the server (schemathesis' ST202 and
/// ST201 hits), each case now agrees: the server's answer, and the document's constraint
/// judged by a regex engine written elsewhere (the `regex` crate) where it is a pattern.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_document_states_what_the_server_enforces() {
    let mut s = start(1).await;
    let doc = pontoon::api::openapi::document().unwrap();
    let schemas = &doc["components"]["schemas"];
    let op = |path: &str, method: &str| doc["paths"][path][method].clone();
    let body_schema = |path: &str| {
        op(path, "post")["requestBody"]["content"]["application/json"]["schema"].clone()
    };
    let matches = |schema: &Value, text: &str| {
        let mut pats: Vec<String> = schema["pattern"]
            .as_str()
            .map(String::from)
            .into_iter()
            .collect();
        for p in schema["allOf"].as_array().into_iter().flatten() {
            pats.extend(p["pattern"].as_str().map(String::from));
        }
        assert!(!pats.is_empty(), "no pattern in {schema}");
        pats.iter()
            .all(|p| regex::Regex::new(p).unwrap().is_match(text))
    };

    // An empty actor (or target) is a 400; the document asks for at least one character.
    let (st, v, h) = s.get("/v1/audit?actor=").await;
    assert_problem(st, 400, &v, &h, "actor");
    for p in op("/v1/audit", "get")["parameters"].as_array().unwrap() {
        if p["name"] == "actor" || p["name"] == "target" {
            assert_eq!(p["schema"]["minLength"], 1, "{p}");
        }
    }
    // Key names with control characters or only whitespace: 422, and outside the pattern.
    let name = &body_schema("/v1/keys")["properties"]["name"];
    for bad in ["ops\u{7}", "a\u{85}b", "   "] {
        let (st, v, h) = s
            .post(
                "/v1/keys",
                &serde_json::json!({"name": bad, "role": "viewer"}),
            )
            .await;
        assert_problem(st, 422, &v, &h, "name");
        assert!(!matches(name, bad), "{bad:?} matches the document");
    }
    assert!(matches(name, "ops planner 1"));
    // A revocation reason: at most 500 characters as sent, not all whitespace.
    let reason = &body_schema("/v1/permits/{id}/revoke")["properties"]["reason"];
    assert_eq!(reason["maxLength"], 500);
    assert!(!matches(reason, "   ") && matches(reason, " damaged "));
    // Hinge fields: one or the other, not both; pontoons or a plain beam.
    let bridge = &schemas["BridgeSpec"];
    assert_eq!(
        bridge["not"]["required"],
        serde_json::json!(["hinge_every", "hinge_positions_m"])
    );
    assert_eq!(bridge["oneOf"].as_array().unwrap().len(), 2);
    let mut both = beam_request(5.0);
    both["bridge"] = serde_json::json!({"pontoon_count": 4, "pontoon_length_m": 7, "hinge_every": 2,
        "hinge_positions_m": [14], "width_m": 4, "depth_m": 1,
        "section": {"area_m2": 0.1, "iz_m4": 0.01, "iy_m4": 0.05, "j_m4": 0.02}, "material": "steel"});
    let (st, v, h) = s.post("/v1/assessments", &both).await;
    assert_problem(st, 422, &v, &h, "bridge.hinge_every");
    // Vehicle classes: the pattern admits exactly the catalogue's ids (in the spellings the
    // server accepts) and the server refuses what it does not.
    let class = &schemas["StudyRequest"]["properties"]["vehicle_classes"]["items"];
    for c in pontoon::catalogue::ids() {
        assert!(matches(class, c), "{c}");
        assert!(matches(class, &c.to_ascii_lowercase()), "{c}");
    }
    assert!(matches(class, "mlc 70-t"));
    for bad in ["", "MLC70", "MLC71T", "MLC70X", "MLC1200T"] {
        assert!(!matches(class, bad), "{bad:?}");
        let (st, v, h) = s
            .post(
                "/v1/capacity-studies",
                &serde_json::json!({"bridge": "ribbon-84-hinged-steel", "vehicle_classes": [bad]}),
            )
            .await;
        assert_problem(st, 422, &v, &h, "vehicle_classes[0]");
    }
    // Page tokens: base64url only in the document; another token is the documented 400.
    let token = &doc["components"]["parameters"]["page_token"]["schema"];
    assert!(!matches(token, "not a token!") && matches(token, "eyJjIjoxfQ"));
    let (st, v, h) = s.get("/v1/assessments?page_token=eyJjIjoxfQ").await;
    assert_problem(st, 400, &v, &h, "page_token");
    // Only application/json is JSON where the document requires application/json.
    for ct in [
        "application/evil+json",
        "application/problem+json",
        "text/json",
    ] {
        let r = s
            .client
            .post(s.url("/v1/assessments"))
            .header("content-type", ct)
            .body(beam_request(5.0).to_string())
            .send()
            .await
            .unwrap();
        let (st, v, h) = split(r).await;
        assert_problem(st, 415, &v, &h, "Content-Type");
    }
    let r = s
        .client
        .post(s.url("/v1/assessments"))
        .header("content-type", "application/json; charset=utf-8")
        .body(beam_request(5.0).to_string())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    s.stop().await;
}
