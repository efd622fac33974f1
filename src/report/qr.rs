//! A QR code as inline SVG for the printable pages (the compact signed permit, the card
//! reference): byte mode, error correction level M (15 % of the codewords recoverable), the
//! smallest version that holds the text, a 4-module quiet zone. Rendered by the `qrcode`
//! crate's SVG renderer: one `<path>` of unit squares in a `viewBox` of modules, drawn at a
//! fixed printed size by the page's style.

use qrcode::{EcLevel, QrCode, Version};

/// A rendered code and what a reader needs to know to scan it.
#[derive(Debug, Clone)]
pub struct Qr {
    /// `<svg …>…</svg>` (no XML declaration: it sits inside HTML).
    pub svg: String,
    /// The QR version (1–40): 17 + 4 × version modules a side.
    pub version: i16,
    /// The error correction level, `M`.
    pub ecc: &'static str,
    /// Bytes of the text encoded.
    pub bytes: usize,
    /// Modules a side, without the quiet zone.
    pub modules: usize,
}

/// Encode `text`; `Err` if it does not fit a QR code at level M.
pub fn render(text: &str) -> Result<Qr, String> {
    let code = QrCode::with_error_correction_level(text.as_bytes(), EcLevel::M)
        .map_err(|e| format!("the text does not fit a QR code: {e:?}"))?;
    let version = match code.version() {
        Version::Normal(v) | Version::Micro(v) => v,
    };
    let svg = code
        .render::<qrcode::render::svg::Color>()
        .module_dimensions(1, 1)
        .quiet_zone(true)
        .build();
    let svg = match svg.find("<svg") {
        Some(i) => svg[i..].to_string(),
        None => svg,
    };
    Ok(Qr {
        svg,
        version,
        ecc: "M",
        bytes: text.len(),
        modules: code.width(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ISO/IEC 18004 Table 7: version 20 at level M holds 666 bytes in byte mode, and 667
    /// need version 21; a version-v symbol is 17 + 4v modules a side.
    #[test]
    fn the_smallest_version_that_holds_the_text_is_chosen() {
        let q = render(&"a".repeat(666)).unwrap();
        assert_eq!((q.version, q.modules), (20, 97));
        assert_eq!(render(&"a".repeat(667)).unwrap().version, 21);
        assert!(q.svg.starts_with("<svg") && q.svg.ends_with("</svg>"));
    }
}
