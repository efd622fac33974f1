//! A QR code read back from a page the way a phone would, independent of the encoder: the
//! page's inline SVG is parsed here (roxmltree; its `<path>`s' axis-aligned squares, in the
//! `viewBox`'s units), drawn into a greyscale raster at 4 pixels a unit, and decoded by `rqrr`
//! (a decoder that shares no code with the `qrcode` crate that drew it).
#![allow(dead_code)]

/// What the decoder read.
pub struct Decoded {
    pub text: String,
    /// The QR version the decoder found.
    pub version: usize,
    /// The format bits' error correction level (ISO/IEC 18004 Table 12: M is 0b00, L 0b01,
    /// H 0b10, Q 0b11).
    pub ecc_bits: u16,
}

/// The `<svg>…</svg>` that follows `marker` (an element id) in `html`.
pub fn svg_after<'a>(html: &'a str, marker: &str) -> &'a str {
    let at = html
        .find(marker)
        .unwrap_or_else(|| panic!("no {marker} in the page"));
    let start = at + html[at..].find("<svg").expect("an <svg> after the marker");
    let end = start + html[start..].find("</svg>").expect("the svg closes") + "</svg>".len();
    &html[start..end]
}

/// The axis-aligned rectangles of an SVG path made of `M x y` and `h`/`v`/`H`/`V` moves,
/// each closed by `z` (what a QR code's module squares are drawn as); panics on anything else.
fn rects(d: &str) -> Vec<(f64, f64, f64, f64)> {
    let mut out = Vec::new();
    let b = d.as_bytes();
    let mut i = 0;
    let (mut x, mut y) = (0.0f64, 0.0f64);
    let mut pts: Vec<(f64, f64)> = Vec::new();
    let num = |i: &mut usize| -> f64 {
        while *i < b.len() && (b[*i] == b' ' || b[*i] == b',') {
            *i += 1;
        }
        let s = *i;
        while *i < b.len() && (b[*i] == b'-' || b[*i] == b'.' || b[*i].is_ascii_digit()) {
            *i += 1;
        }
        d[s..*i]
            .parse()
            .unwrap_or_else(|_| panic!("a number at {s} of the path"))
    };
    while i < b.len() {
        let c = b[i];
        i += 1;
        match c {
            b' ' => {}
            b'M' => {
                x = num(&mut i);
                y = num(&mut i);
                pts = vec![(x, y)];
            }
            b'h' => {
                x += num(&mut i);
                pts.push((x, y));
            }
            b'v' => {
                y += num(&mut i);
                pts.push((x, y));
            }
            b'H' => {
                x = num(&mut i);
                pts.push((x, y));
            }
            b'V' => {
                y = num(&mut i);
                pts.push((x, y));
            }
            b'z' | b'Z' => {
                let xs = pts.iter().map(|p| p.0);
                let ys = pts.iter().map(|p| p.1);
                let (x0, x1) = (
                    xs.clone().fold(f64::MAX, f64::min),
                    xs.fold(f64::MIN, f64::max),
                );
                let (y0, y1) = (
                    ys.clone().fold(f64::MAX, f64::min),
                    ys.fold(f64::MIN, f64::max),
                );
                // Every corner of a rectangle is one of its bounding box's.
                assert!(
                    pts.iter()
                        .all(|&(px, py)| (px == x0 || px == x1) && (py == y0 || py == y1)),
                    "a subpath that is not an axis-aligned rectangle: {pts:?}"
                );
                out.push((x0, y0, x1, y1));
                pts.clear();
            }
            other => panic!("unexpected path command {:?}", other as char),
        }
    }
    out
}

/// Rasterise the SVG (4 px a unit) and decode the one QR code in it.
pub fn decode_svg(svg: &str) -> Decoded {
    let doc = roxmltree::Document::parse(svg).expect("the QR svg is XML");
    let root = doc.root_element();
    let vb: Vec<f64> = root
        .attribute("viewBox")
        .expect("a viewBox")
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    const SCALE: f64 = 4.0;
    let (w, h) = ((vb[2] * SCALE) as usize, (vb[3] * SCALE) as usize);
    // Unpainted canvas is white, as paper.
    let mut px = vec![255u8; w * h];
    for p in root.descendants().filter(|n| n.has_tag_name("path")) {
        let fill = p.attribute("fill").unwrap_or("#000");
        let shade = match fill {
            "#fff" | "#ffffff" | "white" => 255,
            "#000" | "#000000" | "black" => 0,
            other => panic!("unexpected fill {other}"),
        };
        for (x0, y0, x1, y1) in rects(p.attribute("d").expect("a path's d")) {
            let to = |v: f64, o: f64| (((v - o) * SCALE).round().max(0.0)) as usize;
            for yy in to(y0, vb[1])..to(y1, vb[1]).min(h) {
                for xx in to(x0, vb[0])..to(x1, vb[0]).min(w) {
                    px[yy * w + xx] = shade;
                }
            }
        }
    }
    let mut img = rqrr::PreparedImage::prepare_from_greyscale(w, h, |x, y| px[y * w + x]);
    let grids = img.detect_grids();
    assert_eq!(grids.len(), 1, "one QR code found in the raster");
    let (meta, text) = grids[0].decode().expect("the QR code decodes");
    Decoded {
        text,
        version: meta.version.0,
        ecc_bits: meta.ecc_level,
    }
}
