//! Line charts as inline SVG, drawn with `plotters`' SVG backend (no fonts, no scripts: the
//! text is SVG `<text>` in the reader's sans-serif). One function, [`line_chart`], for every
//! plot of every page: a few series, horizontal reference lines (the freeboard budget) and
//! shaded stretches of the x axis (where the hull lifted out of the water).

use plotters::prelude::*;

/// The colours of the series, in order (colour-blind safe, Okabe–Ito).
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(230, 159, 0),
];
/// Reference lines (limits) are drawn in this red, dashed.
pub const LIMIT: RGBColor = RGBColor(200, 0, 0);

/// One curve: `x` and `y` of equal length; non-finite points are left out.
#[derive(Debug, Clone)]
pub struct Series<'a> {
    pub label: String,
    pub x: &'a [f64],
    pub y: Vec<f64>,
    pub dashed: bool,
}

impl<'a> Series<'a> {
    pub fn new(label: impl Into<String>, x: &'a [f64], y: Vec<f64>) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            dashed: false,
        }
    }

    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    fn points(&self) -> Vec<(f64, f64)> {
        self.x
            .iter()
            .zip(&self.y)
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|(&x, &y)| (x, y))
            .collect()
    }
}

/// A chart: labelled axes, series, horizontal lines `(y, label)` and shaded x ranges
/// `(from, to, label)`.
#[derive(Debug, Clone, Default)]
pub struct Chart<'a> {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series<'a>>,
    pub hlines: Vec<(f64, String)>,
    pub regions: Vec<(f64, f64, String)>,
}

/// Drawing size in SVG user units; the page scales it to the column width.
const SIZE: (u32, u32) = (720, 340);

/// `[lo, hi]` padded by 5 %, never empty.
fn range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return None;
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1e-3)
    };
    Some((lo - pad, hi + pad))
}

/// The chart as one `<svg>` element, or `None` when no series has a finite point.
pub fn line_chart(c: &Chart) -> Option<String> {
    let pts: Vec<Vec<(f64, f64)>> = c.series.iter().map(Series::points).collect();
    let (x0, x1) = range(
        pts.iter()
            .flatten()
            .map(|p| p.0)
            .chain(c.regions.iter().flat_map(|r| [r.0, r.1])),
    )?;
    let (y0, y1) = range(
        pts.iter()
            .flatten()
            .map(|p| p.1)
            .chain(c.hlines.iter().map(|h| h.0)),
    )?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).ok()?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&c.title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .ok()?;
        chart
            .configure_mesh()
            .x_desc(c.x_label.as_str())
            .y_desc(c.y_label.as_str())
            .label_style(("sans-serif", 13))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .ok()?;
        for (from, to, label) in &c.regions {
            let shade = RGBColor(255, 200, 120).mix(0.45);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(*from, y0), (*to, y1)],
                    shade.filled(),
                )))
                .ok()?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 16, y + 5)], shade.filled())
                });
        }
        for (y, label) in &c.hlines {
            chart
                .draw_series(DashedLineSeries::new(
                    [(x0, *y), (x1, *y)],
                    8,
                    5,
                    LIMIT.stroke_width(2),
                ))
                .ok()?
                .label(label.as_str())
                .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], LIMIT.stroke_width(2)));
        }
        for (i, (s, p)) in c.series.iter().zip(&pts).enumerate() {
            let colour = PALETTE[i % PALETTE.len()];
            let style = colour.stroke_width(2);
            let drawn = if s.dashed {
                chart.draw_series(DashedLineSeries::new(p.iter().copied(), 6, 4, style))
            } else {
                chart.draw_series(LineSeries::new(p.iter().copied(), style))
            };
            drawn
                .ok()?
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], style));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .ok()?;
        root.present().ok()?;
    }
    Some(svg)
}

/// One bar of a tornado chart: an input's name, the utilisation at its low and high range
/// ends (`None` where the range ends at the nominal value).
#[derive(Debug, Clone)]
pub struct Bar {
    pub label: String,
    pub low: Option<f64>,
    pub high: Option<f64>,
}

/// A tornado chart as one `<svg>` element: one horizontal bar per input from the nominal
/// utilisation to each end (low end in the first colour, high end in the second), largest
/// first as given, a dashed vertical line at the nominal value and a red one at the limit.
/// `None` without a bar.
pub fn tornado_chart(title: &str, bars: &[Bar], nominal: f64, limit: f64) -> Option<String> {
    if bars.is_empty() {
        return None;
    }
    let xs = bars
        .iter()
        .flat_map(|b| [b.low, b.high])
        .flatten()
        .chain([nominal, limit]);
    let (x0, x1) = range(xs)?;
    let n = bars.len();
    let height = (60 + 34 * n as u32).max(160);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (SIZE.0, height)).into_drawing_area();
        root.fill(&WHITE).ok()?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(180)
            .build_cartesian_2d(x0..x1, 0.0..n as f64)
            .ok()?;
        let labels: Vec<String> = bars.iter().map(|b| b.label.clone()).collect();
        chart
            .configure_mesh()
            .x_desc("freeboard utilisation")
            .y_labels(n * 2 + 1)
            .y_label_formatter(&|y| {
                // Bar k is drawn between y = n−k−1 and n−k; its label at its centre.
                let k = n as f64 - y - 0.5;
                if (k - k.round()).abs() < 0.01 && k >= -0.01 && (k.round() as usize) < n {
                    labels[k.round() as usize].clone()
                } else {
                    String::new()
                }
            })
            .label_style(("sans-serif", 13))
            .disable_y_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .ok()?;
        for (k, b) in bars.iter().enumerate() {
            let (lo, hi) = ((n - k - 1) as f64 + 0.2, (n - k) as f64 - 0.2);
            for (end, colour) in [(b.low, PALETTE[0]), (b.high, PALETTE[1])] {
                if let Some(u) = end.filter(|u| u.is_finite()) {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(nominal.min(u), lo), (nominal.max(u), hi)],
                            colour.filled(),
                        )))
                        .ok()?;
                }
            }
        }
        chart
            .draw_series(DashedLineSeries::new(
                [(nominal, 0.0), (nominal, n as f64)],
                4,
                4,
                BLACK.stroke_width(1),
            ))
            .ok()?
            .label("nominal")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK.stroke_width(1)));
        chart
            .draw_series(DashedLineSeries::new(
                [(limit, 0.0), (limit, n as f64)],
                8,
                5,
                LIMIT.stroke_width(2),
            ))
            .ok()?
            .label("limit")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], LIMIT.stroke_width(2)));
        for (colour, label) in [(PALETTE[0], "low end"), (PALETTE[1], "high end")] {
            chart
                .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
                .ok()?
                .label(label)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 16, y + 5)], colour.filled())
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::LowerLeft)
            .draw()
            .ok()?;
        root.present().ok()?;
    }
    Some(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chart_is_one_svg_element_with_its_labels() {
        let x = [0.0, 1.0, 2.0];
        let svg = line_chart(&Chart {
            title: "t <&>".into(),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            series: vec![Series::new("a", &x, vec![0.0, 1.0, 0.5])],
            hlines: vec![(0.8, "limit".into())],
            regions: vec![(0.5, 1.5, "lifted".into())],
        })
        .unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..40]);
        assert!(svg.trim_end().ends_with("</svg>"));
        // Text is escaped by the backend.
        assert!(svg.contains("t &lt;&amp;&gt;"));
        for l in ["limit", "lifted", "x [m]"] {
            assert!(svg.contains(l), "{l}");
        }
    }

    /// A tornado chart names every input and draws one rectangle per end given.
    #[test]
    fn a_tornado_chart_names_every_input() {
        let bars = [
            Bar {
                label: "damping_ratio 0.03–0.07".into(),
                low: Some(0.83),
                high: Some(0.78),
            },
            Bar {
                label: "vehicle_mass_scale 0.9–1".into(),
                low: Some(0.72),
                high: None,
            },
        ];
        let svg = tornado_chart("Tornado", &bars, 0.799, 0.8).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        for l in ["damping_ratio", "vehicle_mass_scale", "limit", "nominal"] {
            assert!(svg.contains(l), "{l}");
        }
        assert!(tornado_chart("t", &[], 0.5, 0.8).is_none());
    }

    #[test]
    fn no_finite_point_no_chart() {
        let x = [0.0, 1.0];
        let c = Chart {
            series: vec![Series::new("a", &x, vec![f64::NAN, f64::INFINITY])],
            ..Default::default()
        };
        assert!(line_chart(&c).is_none());
    }
}
