//! Line plots as SVG (plotters' SVG backend; text is left to the viewer's
//! fonts, so nothing needs system fonts at build or run time).

use plotters::prelude::*;

/// One named line.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Series {
    /// Legend text.
    pub(crate) label: String,
    /// (x, y) points, in order.
    pub(crate) points: Vec<(f64, f64)>,
    /// Draw dashed-looking thin black (for a reference) instead of a palette colour.
    pub(crate) is_reference: bool,
}

/// A plot: title, axis labels and lines.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LinePlot {
    /// Caption above the plot.
    pub(crate) title: String,
    /// Label of the horizontal axis, with unit.
    pub(crate) x_label: String,
    /// Label of the vertical axis, with unit.
    pub(crate) y_label: String,
    /// The lines.
    pub(crate) series: Vec<Series>,
    /// Give both axes the same scale (for paths in the plane).
    pub(crate) equal_aspect: bool,
}

/// Keep at most `max` points, evenly spaced, always including the last.
pub(crate) fn decimate(points: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    if points.len() <= max || max < 2 {
        return points.to_vec();
    }
    let stride = points.len().div_ceil(max - 1);
    let mut out: Vec<_> = points.iter().step_by(stride).copied().collect();
    if out.last() != points.last() {
        out.extend(points.last());
    }
    out
}

fn bounds(series: &[Series]) -> Option<((f64, f64), (f64, f64))> {
    let finite = series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|(x, y)| x.is_finite() && y.is_finite());
    let mut b: Option<((f64, f64), (f64, f64))> = None;
    for &(x, y) in finite {
        let ((x0, x1), (y0, y1)) = b.unwrap_or(((x, x), (y, y)));
        b = Some(((x0.min(x), x1.max(x)), (y0.min(y), y1.max(y))));
    }
    b
}

fn padded(lo: f64, hi: f64) -> (f64, f64) {
    let span = (hi - lo).abs().max(1e-9);
    (lo - 0.05 * span, hi + 0.05 * span)
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

impl LinePlot {
    /// Render to an SVG document of `width`×`height` pixels.
    pub(crate) fn to_svg(&self, width: u32, height: u32) -> Result<String, String> {
        let ((mut x0, mut x1), (mut y0, mut y1)) =
            bounds(&self.series).ok_or_else(|| "nothing finite to plot".to_string())?;
        (x0, x1) = padded(x0, x1);
        (y0, y1) = padded(y0, y1);
        if self.equal_aspect {
            // Widen the narrower range so one metre is as long on both axes.
            let plot_ratio = f64::from(width - 80) / f64::from(height - 90);
            let (w, h) = (x1 - x0, y1 - y0);
            if w / h < plot_ratio {
                let extra = (h * plot_ratio - w) / 2.0;
                (x0, x1) = (x0 - extra, x1 + extra);
            } else {
                let extra = (w / plot_ratio - h) / 2.0;
                (y0, y1) = (y0 - extra, y1 + extra);
            }
        }
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
            let err = |e: DrawingAreaErrorKind<_>| e.to_string();
            root.fill(&WHITE).map_err(err)?;
            let mut chart = ChartBuilder::on(&root)
                .caption(&self.title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc(&self.x_label)
                .y_desc(&self.y_label)
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(err)?;
            let mut colour = 0;
            for s in &self.series {
                let style = if s.is_reference {
                    ShapeStyle::from(&BLACK).stroke_width(1)
                } else {
                    let c = PALETTE[colour % PALETTE.len()];
                    colour += 1;
                    ShapeStyle::from(&c).stroke_width(2)
                };
                let points = s
                    .points
                    .iter()
                    .copied()
                    .filter(|(x, y)| x.is_finite() && y.is_finite());
                chart
                    .draw_series(LineSeries::new(points, style))
                    .map_err(err)?
                    .label(s.label.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(err)?;
            root.present().map_err(err)?;
        }
        Ok(svg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimate_keeps_ends_and_bounds_the_count() {
        let points: Vec<_> = (0..1001).map(|i| (i as f64, 0.0)).collect();
        let d = decimate(&points, 100);
        assert!(d.len() <= 101);
        assert_eq!(d.first(), points.first());
        assert_eq!(d.last(), points.last());
        assert_eq!(decimate(&points[..5], 100).len(), 5);
    }

    #[test]
    fn svg_has_one_path_per_series_and_the_labels() {
        let plot = LinePlot {
            title: "paths".into(),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            series: vec![
                Series {
                    label: "reference".into(),
                    points: vec![(0.0, 0.0), (1.0, 1.0)],
                    is_reference: true,
                },
                Series {
                    label: "run a".into(),
                    points: vec![(0.0, 0.1), (1.0, 0.9), (f64::NAN, 1.0)],
                    is_reference: false,
                },
            ],
            equal_aspect: true,
        };
        let svg = plot.to_svg(640, 480).unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("run a") && svg.contains("reference") && svg.contains("x [m]"));
        assert!(svg.matches("<polyline").count() >= 2, "{svg}");
    }

    #[test]
    fn nothing_finite_is_an_error_not_a_panic() {
        let plot = LinePlot {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![Series {
                label: "nan".into(),
                points: vec![(f64::NAN, 0.0)],
                is_reference: false,
            }],
            equal_aspect: false,
        };
        assert!(plot.to_svg(300, 200).is_err());
    }
}
