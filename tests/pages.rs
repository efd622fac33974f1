//! The pages in a real headless browser (Debian's `chromium`): the real server on a free port
//! with a fresh database solves a crossing; its report and its permit's page are fetched over
//! HTTP, rendered at desktop (1280 px) and phone (390 px) widths with screenshots kept in
//! `target/page-artefacts/` (not committed), read back as the browser's DOM, and the permit
//! printed to PDF. Asserted: no console errors (a page that tried to fetch or run anything
//! would log a Content-Security-Policy refusal), every SVG parses as XML, the verdict and the
//! utilisation the browser shows are the JSON summary's, the budget line is limit × depth −
//! draft computed here from the JSON result, and the permit prints on one A4 sheet.
//!
//! Without chromium the test says so loudly and passes, except under CI (`CI` set), where
//! `.ci/run` installs chromium and the test must run.

mod service_common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use serde_json::Value;
use service_common::{beam_request, start};

fn chromium() -> Option<PathBuf> {
    let candidates = ["/usr/bin/chromium", "/usr/bin/chromium-browser"];
    let found = candidates.iter().map(PathBuf::from).find(|p| p.exists());
    if found.is_none() {
        assert!(
            std::env::var_os("CI").is_none(),
            "chromium is required under CI (.ci/run installs it: apt-get install -y chromium)"
        );
        eprintln!(
            "\n!!!!!!!! SKIPPED: chromium not installed (apt-get install -y chromium); the page tests did not run !!!!!!!!\n"
        );
    }
    found
}

fn artefacts() -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/page-artefacts");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// One headless run with a fresh profile; returns (stdout, stderr).
fn run_chromium(bin: &Path, args: &[String]) -> (String, String) {
    let profile = tempfile::tempdir().unwrap();
    let out = Command::new(bin)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-extensions",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(args)
        .output()
        .expect("chromium runs");
    let (o, e) = (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    );
    assert!(out.status.success(), "chromium failed: {e}");
    (o, e)
}

/// The page's console messages. The pages run no script, so any message is an error: chromium
/// logs each as `…:CONSOLE:…` with its source — a Content-Security-Policy violation ("Executing
/// inline script violates …", "Loading the image … violates …") at INFO level, an exception as
/// "Uncaught …" (both seen when a script and a remote image were planted in a report by hand).
fn console_errors(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| {
            l.contains(":CONSOLE")
                || l.contains("Uncaught")
                || l.contains("violates the following Content Security Policy")
        })
        .collect()
}

/// Render `file` at desktop and phone widths (screenshots) and return the DOM as rendered.
fn render(bin: &Path, file: &Path, name: &str) -> String {
    let url = format!("file://{}", file.display());
    for (w, tag) in [(1280, "desktop"), (390, "phone")] {
        let shot = artefacts().join(format!("{name}-{tag}.png"));
        let (_, err) = run_chromium(
            bin,
            &[
                format!("--window-size={w},2400"),
                format!("--screenshot={}", shot.display()),
                url.clone(),
            ],
        );
        assert!(
            console_errors(&err).is_empty(),
            "{name} at {w} px: console errors {:?}",
            console_errors(&err)
        );
        let png = std::fs::read(&shot).expect("screenshot written");
        assert!(
            png.starts_with(b"\x89PNG") && png.len() > 5_000,
            "{name} {tag}"
        );
    }
    let (dom, err) = run_chromium(bin, &["--dump-dom".into(), url]);
    assert!(
        console_errors(&err).is_empty(),
        "{name}: {:?}",
        console_errors(&err)
    );
    dom
}

/// Every `<svg>…</svg>` of a page, each parsed as XML; returns how many.
fn parse_svgs(html: &str) -> usize {
    let mut n = 0;
    let mut rest = html;
    while let Some(i) = rest.find("<svg") {
        let end = rest[i..].find("</svg>").expect("svg closed") + i + "</svg>".len();
        let svg = &rest[i..end];
        let doc = roxmltree::Document::parse(svg).unwrap_or_else(|e| {
            panic!(
                "SVG {n} does not parse: {e}\n{}",
                &svg[..svg.len().min(300)]
            )
        });
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        n += 1;
        rest = &rest[end..];
    }
    n
}

/// The text of the element with `id="…"` in a DOM dump (tags stripped).
fn text_of(dom: &str, id: &str) -> String {
    let start = dom
        .find(&format!("id=\"{id}\""))
        .unwrap_or_else(|| panic!("no #{id}"));
    let open_end = dom[start..].find('>').unwrap() + start + 1;
    let close = dom[open_end..].find("</").unwrap() + open_end;
    dom[open_end..close].to_string()
}

/// The `<dd>` following the `<dt>` whose text is `term`.
fn fact(dom: &str, term: &str) -> String {
    let i = dom
        .find(&format!("<dt>{term}</dt>"))
        .unwrap_or_else(|| panic!("no fact {term}"));
    let dd = dom[i..].find("<dd>").unwrap() + i + 4;
    let end = dom[dd..].find("</dd>").unwrap() + dd;
    dom[dd..end].to_string()
}

/// Pages of a PDF (`/Type /Page` objects, not `/Pages`) and the first MediaBox.
fn pdf_pages(pdf: &[u8]) -> (usize, Vec<f64>) {
    let text = String::from_utf8_lossy(pdf);
    let mut pages = 0;
    for (i, _) in text.match_indices("/Type /Page") {
        let next = text[i + "/Type /Page".len()..].chars().next();
        if next != Some('s') {
            pages += 1;
        }
    }
    let mbox = text
        .find("/MediaBox [")
        .map(|i| {
            let s = &text[i + "/MediaBox [".len()..];
            s[..s.find(']').unwrap()]
                .split_whitespace()
                .filter_map(|x| x.parse().ok())
                .collect()
        })
        .unwrap_or_default();
    (pages, mbox)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn report_and_permit_pages_render_in_a_headless_browser() {
    let Some(bin) = chromium() else { return };
    let s = start(1).await;
    // The cheap beam with a sprung vehicle (the default model), so the vehicle's acceleration
    // has a history to plot.
    let mut req = beam_request(10.0);
    req["vehicles"] = serde_json::json!([{"mass_t": 10}]);
    let id = s.submit(&req).await;
    let v = s.wait(&id, Duration::from_secs(120)).await;
    assert_eq!(v["status"], "succeeded", "{v}");
    let summary = &v["summary"];
    let href = v["report_href"]
        .as_str()
        .expect("report_href once succeeded");
    assert_eq!(href, format!("/v1/assessments/{id}/report"));

    // No key, no page (the pages are viewer routes like the JSON).
    let anon = reqwest::get(s.url(href)).await.unwrap();
    assert_eq!(anon.status(), 401);
    // The report route, and the resource itself with a browser's Accept header: one page.
    let r = s.client.get(s.url(href)).send().await.unwrap();
    assert_eq!(r.status(), 200);
    assert!(
        r.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/html")
    );
    assert!(
        r.headers()["content-security-policy"]
            .to_str()
            .unwrap()
            .contains("default-src 'none'")
    );
    let report = r.text().await.unwrap();
    let negotiated = s
        .client
        .get(s.url(&format!("/v1/assessments/{id}")))
        .header("accept", "text/html,application/xhtml+xml,*/*;q=0.8")
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert_eq!(negotiated, report);
    // Plots: deflection, moment, mid-span history, accelerations, and the robust verdict's
    // tornado.
    assert_eq!(parse_svgs(&report), 5);

    let file = artefacts().join("report.html");
    std::fs::write(&file, &report).unwrap();
    let dom = render(&bin, &file, "report");
    assert_eq!(parse_svgs(&dom), 5, "the browser kept every chart");
    // What the browser shows is what the JSON says.
    let verdict = summary["verdict"].as_str().unwrap();
    assert!(dom.contains(&format!("data-verdict=\"{verdict}\"")));
    assert!(text_of(&dom, "verdict").starts_with(&format!("{verdict}:")));
    let shown: f64 = fact(&dom, "Freeboard utilisation").parse().unwrap();
    let json_u = summary["freeboard_utilisation"].as_f64().unwrap();
    assert!((shown - json_u).abs() <= 5e-5, "{shown} vs {json_u}");
    let pct = format!("{:.1} %", json_u * 100.0);
    assert!(text_of(&dom, "verdict").contains(&pct), "{pct}");
    // The budget line: limit × depth − self-weight draft, from the governing case's JSON.
    let (_, res, _) = s.get(&format!("/v1/assessments/{id}/result")).await;
    let budget = res["freeboard_limit"].as_f64().unwrap() * res["depth_m"].as_f64().unwrap()
        - res["self_weight_draft_m"].as_f64().unwrap();
    assert!(
        dom.contains(&format!("budget {budget:.3} m")),
        "budget {budget:.3}"
    );
    // Every solved case is a row of its table, every input of the box one of the robust
    // verdict's (each table with its header row).
    let cases = summary["cases"].as_array().unwrap().len()
        + summary["refined_cases"].as_array().map_or(0, Vec::len);
    let inputs = summary["robust"]["box"].as_array().map_or(0, Vec::len);
    assert_eq!(dom.matches("<tr").count() - 2, cases + inputs);

    // The permit's page: screen, phone, and one A4 sheet in print.
    let permit = summary["permit_id"].as_str().expect("a GO issues a permit");
    let (_, pj, _) = s.get(&format!("/v1/permits/{permit}")).await;
    assert_eq!(pj["links"]["page"], format!("/v1/permits/{permit}/page"));
    let page = s.text(&format!("/v1/permits/{permit}/page")).await;
    let file = artefacts().join("permit.html");
    std::fs::write(&file, &page).unwrap();
    let dom = render(&bin, &file, "permit");
    assert_eq!(text_of(&dom, "permit-id"), permit);
    assert_eq!(text_of(&dom, "state"), "VALID");
    let (_, key, _) = s.get("/v1/permit-signing-key").await;
    assert_eq!(fact(&dom, "Key id"), key["key_id"].as_str().unwrap());
    // The fingerprint is SHA-256 of the public key; its first 8 bytes are the key id.
    let fp = fact(&dom, "Key fingerprint (SHA-256)");
    assert_eq!(fp.len(), 64);
    assert_eq!(
        format!("ed25519:{}", &fp[..16]),
        key["key_id"].as_str().unwrap()
    );
    let pdf = artefacts().join("permit.pdf");
    let (_, err) = run_chromium(
        &bin,
        &[
            "--no-pdf-header-footer".into(),
            format!("--print-to-pdf={}", pdf.display()),
            format!("file://{}", file.display()),
        ],
    );
    assert!(console_errors(&err).is_empty(), "{err}");
    let (pages, mbox) = pdf_pages(&std::fs::read(&pdf).unwrap());
    assert_eq!(pages, 1, "the permit prints on one sheet");
    // A4 is 210 × 297 mm = 595.3 × 841.9 pt.
    assert_eq!(mbox.len(), 4, "{mbox:?}");
    assert!((mbox[2] - mbox[0] - 595.3).abs() < 2.0, "{mbox:?}");
    assert!((mbox[3] - mbox[1] - 841.9).abs() < 2.0, "{mbox:?}");

    // `pontoon assess --report` writes the same kind of page for the same verdict.
    let dir = tempfile::tempdir().unwrap();
    let req = dir.path().join("req.json");
    std::fs::write(&req, beam_request(10.0).to_string()).unwrap();
    let out_html = dir.path().join("out.html");
    let out = Command::new(env!("CARGO_BIN_EXE_pontoon"))
        .args(["assess", req.to_str().unwrap(), "--report"])
        .arg(&out_html)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed: Value = serde_json::from_slice(&out.stdout).unwrap();
    let cli = std::fs::read_to_string(&out_html).unwrap();
    assert!(cli.contains(&format!(
        "data-verdict=\"{}\"",
        printed["verdict"].as_str().unwrap()
    )));
    assert_eq!(parse_svgs(&cli), 5);
}

/// The console check can fail: a report with a script and a remote image planted in it (both
/// refused by the page's own Content-Security-Policy) is caught.
#[test]
fn the_console_check_catches_a_planted_script_and_fetch() {
    let Some(bin) = chromium() else { return };
    let dir = tempfile::tempdir().unwrap();
    let page = pontoon::report::card::render(
        "planted",
        "none",
        &serde_json::from_value(serde_json::json!({"classes": [], "card": [],
            "cases_solved": 0, "cases_reused": 0, "wall_s": 0.0}))
        .unwrap(),
    )
    .replace(
        "</body>",
        "<script>undefinedFn()</script><img src=\"http://127.0.0.1:9/x.png\"></body>",
    );
    let file = dir.path().join("planted.html");
    std::fs::write(&file, page).unwrap();
    let (_, err) = run_chromium(
        &bin,
        &["--dump-dom".into(), format!("file://{}", file.display())],
    );
    let found = console_errors(&err);
    assert!(found.iter().any(|l| l.contains("inline script")), "{err}");
    assert!(
        found.iter().any(|l| l.contains("Loading the image")),
        "{err}"
    );
}

/// Where the hull lifts out of the water the report shades it on the envelopes and says where:
/// the hinged bridge under 50 t at 30 km/h lifts (thesis Table 4.5's case; its default-water
/// deflection exceeds the linear one in docs/validation). The stretch printed is the result's.
#[test]
fn a_lifted_hull_is_shaded_and_stated() {
    let req = pontoon::request::parse_request(
        r#"{"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 50, "axle_count": 1}],
            "speed_kmh": 30, "verify_envelope": false}"#,
    )
    .unwrap();
    let plan = pontoon::plan::plan(&req).unwrap();
    let solved = pontoon::plan::execute(&plan, &Default::default()).unwrap();
    let summary = pontoon::plan::summarise(&plan, &solved);
    let o = &solved.governing().outcome;
    let w = o.hull_lifted_out.as_ref().expect("the hull lifts out");
    let html = pontoon::report::assessment::render(&pontoon::report::assessment::Assessment {
        id: None,
        summary: &summary,
        governing: o,
    });
    let said = text_of(&html, "lift-off");
    assert!(
        said.contains(&format!("between {:.1} m and {:.1} m", w.from_m, w.to_m)),
        "{said}"
    );
    // Shaded (and in the legend) on both envelope charts.
    assert_eq!(html.matches(">\nhull out of the water\n</text>").count(), 2);
    assert_eq!(parse_svgs(&html), 5);
    assert!(
        html.contains("data-verdict=\"NO-GO\"") == (summary.verdict == pontoon::fem::Verdict::NoGo)
    );
}

/// The crossing card of a real (small) capacity study, rendered in the browser: MLC 30T under
/// `risk` on the hinged 84 m bridge (2.5 km/h and the 4.8 km/h cap). What the page shows is
/// what the study's JSON says: the heaviest tracked class and its permitted speed, and the
/// same page again from `GET /v1/bridges/{id}/card` with a browser's Accept header.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_crossing_card_page_renders_in_a_headless_browser() {
    let Some(bin) = chromium() else { return };
    let s = start(2).await;
    let body = serde_json::json!({"bridge": "ribbon-84-hinged-steel",
        "vehicle_classes": ["MLC30T"], "conditions": ["risk"]});
    let (st, v, _) = s.post("/v1/capacity-studies", &body).await;
    assert_eq!(st, 202, "{v}");
    let id = v["id"].as_str().unwrap().to_string();
    let t0 = std::time::Instant::now();
    let done = loop {
        let (_, v, _) = s.get(&format!("/v1/capacity-studies/{id}")).await;
        if ["succeeded", "failed", "cancelled"].contains(&v["status"].as_str().unwrap()) {
            break v;
        }
        assert!(t0.elapsed() < Duration::from_secs(300), "{v}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    assert_eq!(done["status"], "succeeded", "{done}");
    let href = done["links"]["report"].as_str().expect("links.report");
    assert_eq!(href, format!("/v1/capacity-studies/{id}/report"));
    let fetch = |path: String, accept: &'static str| {
        let r = s.client.get(s.url(&path)).header("accept", accept).send();
        async move { r.await.unwrap().text().await.unwrap() }
    };
    let page = fetch(href.to_string(), "text/html").await;
    let negotiated = fetch(
        "/v1/bridges/ribbon-84-hinged-steel/card".into(),
        "text/html,application/xhtml+xml,*/*;q=0.8",
    )
    .await;
    assert_eq!(
        page, negotiated,
        "the bridge's card is its latest study's page"
    );

    let file = artefacts().join("card.html");
    std::fs::write(&file, &page).unwrap();
    let dom = render(&bin, &file, "card");
    // The class's utilisation and DAF against speed: two charts.
    assert!(parse_svgs(&dom) >= 2, "the card's plots");
    assert!(dom.contains("utilisation against speed"));
    let card = &done["result"]["card"][0];
    let expected = match card["heaviest_tracked"].as_object() {
        Some(t) => format!(
            "{} at up to {:.1} km/h",
            t["vehicle_class"].as_str().unwrap(),
            t["max_speed_kmh"].as_f64().unwrap()
        ),
        None => "none permitted".into(),
    };
    assert!(dom.contains(&expected), "{expected}");
    let class = &done["result"]["classes"][0];
    if let Some(u) = class["utilisation"].as_f64() {
        assert!(dom.contains(&format!("{u:.4}")), "utilisation {u:.4}");
    }
    // The curve the plots draw covers both risk speeds (2.5 km/h and the 4.8 km/h cap), and
    // when the class is permitted at the cap its worst point (the nominal inputs) is no more
    // than the class's utilisation, the robust one the verdict rests on.
    let speeds = class["speeds"].as_array().expect("speeds");
    let at = |v: f64| {
        speeds
            .iter()
            .any(|p| (p["speed_kmh"].as_f64().unwrap() - v).abs() < 1e-9)
    };
    assert!(at(2.5) && at(4.8), "{speeds:?}");
    if class["max_speed_kmh"].as_f64() == Some(4.8) {
        let worst = speeds
            .iter()
            .map(|p| p["utilisation"].as_f64().unwrap())
            .fold(f64::MIN, f64::max);
        assert!(
            worst <= class["utilisation"].as_f64().unwrap(),
            "{speeds:?}"
        );
    }
}
