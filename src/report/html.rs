//! The page shell every page shares: escaping, one inline style sheet (screen, phone and
//! print), tables, number formatting. No scripts, no external resources.

use std::fmt::Write;

/// Text for HTML element content and attribute values.
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// `v` with `digits` decimals, "–" when absent or not finite.
pub fn num(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(v) if v.is_finite() => format!("{v:.digits$}"),
        _ => "–".into(),
    }
}

/// The page may use its inline style and nothing else (no scripts, nothing fetched), also when
/// opened from a file; the service sends the same policy as a header.
pub const CSP: &str = "default-src 'none'; style-src 'unsafe-inline'; img-src data:; base-uri 'none'; form-action 'none'";

const STYLE: &str = r#"
:root{--go:#0a6b2d;--nogo:#b00020;--ink:#1a1a1a;--muted:#555;--rule:#ccc}
*{box-sizing:border-box}
body{font:15px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;color:var(--ink);margin:0 auto;max-width:1100px;padding:16px}
h1{font-size:1.6em;margin:.2em 0}h2{font-size:1.2em;margin:1.4em 0 .4em;border-bottom:1px solid var(--rule)}
.verdict{font-size:1.3em;padding:.6em .8em;border-radius:6px;color:#fff;margin:.6em 0}
.verdict.go{background:var(--go)}.verdict.nogo{background:var(--nogo)}
.muted{color:var(--muted)}
table{border-collapse:collapse;width:100%;margin:.4em 0}
th,td{border-bottom:1px solid var(--rule);padding:4px 6px;text-align:left;vertical-align:top}
td.n,th.n{text-align:right;font-variant-numeric:tabular-nums}
tr.governing{background:#fff4d6;font-weight:600}
.scroll{overflow-x:auto}
dl.facts{display:grid;grid-template-columns:max-content 1fr;gap:2px 16px;margin:.4em 0}
dl.facts dt{color:var(--muted)}dl.facts dd{margin:0;overflow-wrap:anywhere}
figure{margin:.6em 0;break-inside:avoid}
figure svg{width:100%;height:auto;display:block}
code,.mono{font-family:ui-monospace,Menlo,Consolas,monospace;font-size:.9em;word-break:break-all}
@media (max-width:600px){body{padding:8px;font-size:14px}dl.facts{grid-template-columns:1fr}dl.facts dt{margin-top:4px}}
@media print{body{max-width:none;padding:0}a{color:inherit;text-decoration:none}.verdict{-webkit-print-color-adjust:exact;print-color-adjust:exact}}
"#;

/// A whole document: `title`, the body's class, the shared style plus `extra_style`, `body`.
pub fn page(title: &str, class: &str, extra_style: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
         <meta http-equiv=\"Content-Security-Policy\" content=\"{CSP}\">\
         <title>{}</title><style>{STYLE}{extra_style}</style></head>\n<body class=\"{}\">\n{body}\n</body></html>\n",
        esc(title),
        esc(class)
    )
}

/// A definition list of `(term, value)`; values are escaped.
pub fn facts(rows: &[(&str, String)]) -> String {
    let mut s = String::from("<dl class=\"facts\">");
    for (k, v) in rows {
        let _ = write!(s, "<dt>{}</dt><dd>{}</dd>", esc(k), esc(v));
    }
    s.push_str("</dl>");
    s
}

/// A table: `head` cells (a leading `#` marks a numeric column), rows of escaped cells, and
/// per row whether it is highlighted (the governing case).
pub fn table(head: &[&str], rows: &[(bool, Vec<String>)]) -> String {
    let numeric: Vec<bool> = head.iter().map(|h| h.starts_with('#')).collect();
    let mut s = String::from("<div class=\"scroll\"><table><thead><tr>");
    for (h, n) in head.iter().zip(&numeric) {
        let _ = write!(
            s,
            "<th{}>{}</th>",
            if *n { " class=\"n\"" } else { "" },
            esc(h.trim_start_matches('#'))
        );
    }
    s.push_str("</tr></thead><tbody>");
    for (hl, cells) in rows {
        s.push_str(if *hl {
            "<tr class=\"governing\">"
        } else {
            "<tr>"
        });
        for (i, c) in cells.iter().enumerate() {
            let n = numeric.get(i).copied().unwrap_or(false);
            let _ = write!(
                s,
                "<td{}>{}</td>",
                if n { " class=\"n\"" } else { "" },
                esc(c)
            );
        }
        s.push_str("</tr>");
    }
    s.push_str("</tbody></table></div>");
    s
}

/// A figure holding a chart, or a note that there was nothing to draw.
pub fn figure(svg: Option<String>, caption: &str) -> String {
    match svg {
        Some(svg) => format!(
            "<figure>{svg}<figcaption class=\"muted\">{}</figcaption></figure>",
            esc(caption)
        ),
        None => format!("<p class=\"muted\">{}: not recorded.</p>", esc(caption)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_covers_markup_and_quotes() {
        assert_eq!(
            esc("<a href=\"x\">&'"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
    }

    #[test]
    fn numbers_absent_or_not_finite_read_as_a_dash() {
        assert_eq!(num(Some(0.12345), 3), "0.123");
        assert_eq!(num(None, 3), "–");
        assert_eq!(num(Some(f64::NAN), 3), "–");
    }
}
