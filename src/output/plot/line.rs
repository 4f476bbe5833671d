//! Line plots: lines (optionally with per-point error bars or a shaded
//! band), crosses, vertical markers with a label, and an optional frame
//! (fixed axis ranges) that clips the lines and marks where they leave it.

use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::{PALETTE, PlotError, padded};

/// A vertical error bar at `x` from `low` to `high` (e.g. the 95 %
/// confidence interval of a mean).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ErrorBar {
    /// Position on the horizontal axis.
    pub(crate) x: f64,
    /// Lower end.
    pub(crate) low: f64,
    /// Upper end.
    pub(crate) high: f64,
}

/// One named line.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct Series {
    /// Legend text.
    pub(crate) label: String,
    /// (x, y) points, in order; a non-finite point breaks the line.
    pub(crate) points: Vec<(f64, f64)>,
    /// Draw thin black (for a reference) instead of a palette colour.
    pub(crate) is_reference: bool,
    /// Draw dashed (e.g. a variant that does not depend on the x axis).
    pub(crate) dashed: bool,
    /// Palette index to draw with (so a variant keeps its colour from plot
    /// to plot); None: the next colour in order.
    pub(crate) colour: Option<usize>,
    /// Per-point error bars, in the line's colour.
    pub(crate) error_bars: Vec<ErrorBar>,
    /// A shaded band (x, low, high) under the line, in a light shade of its
    /// colour (e.g. mean ± 1 std over replicates).
    pub(crate) band: Vec<ErrorBar>,
}

impl Series {
    /// A plain line.
    pub(crate) fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            ..Self::default()
        }
    }
}

/// A labelled vertical line across the plot (e.g. the time of a mass change).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct VerticalMarker {
    /// Where, on the horizontal axis.
    pub(crate) x: f64,
    /// Legend text (also written next to the line, at its top).
    pub(crate) label: String,
}

/// Fixed data ranges of a plot ((x_min, x_max), (y_min, y_max)), before the
/// 5 % padding; what lies outside is clipped.
pub(crate) type Frame = ((f64, f64), (f64, f64));

/// A plot: title, axis labels, lines and markers.
#[derive(Debug, Clone, PartialEq, Default)]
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
    /// Vertical marker lines.
    pub(crate) vertical_markers: Vec<VerticalMarker>,
    /// Fixed ranges instead of ones that hold every point; lines are cut
    /// at the frame's (padded) edge.
    pub(crate) frame: Option<Frame>,
    /// With a frame: where a line leaves it gets a cross in the line's
    /// colour, and the legend this text next to a black cross.
    pub(crate) exit_label: Option<String>,
    /// Extra legend lines without a glyph (e.g. "error bars: 95 % CI of the mean").
    pub(crate) legend_notes: Vec<String>,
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

/// The smallest ranges holding every finite value the plot draws (points,
/// error bars, bands, markers); None when there is none.
fn bounds(plot: &LinePlot) -> Option<Frame> {
    fn add(b: &mut Option<Frame>, x: f64, y: f64) {
        if x.is_finite() && y.is_finite() {
            let ((x0, x1), (y0, y1)) = b.unwrap_or(((x, x), (y, y)));
            *b = Some(((x0.min(x), x1.max(x)), (y0.min(y), y1.max(y))));
        }
    }
    let mut b: Option<Frame> = None;
    for s in &plot.series {
        for &(x, y) in &s.points {
            add(&mut b, x, y);
        }
        for e in s.error_bars.iter().chain(&s.band) {
            add(&mut b, e.x, e.low);
            add(&mut b, e.x, e.high);
        }
    }
    if let Some((_, (y0, _))) = b {
        for m in &plot.vertical_markers {
            add(&mut b, m.x, y0);
        }
    }
    b
}

/// Clip `[a, b]` to the rectangle: the parameters `(t0, t1)` in [0, 1] of
/// the part inside (Liang–Barsky), None when it misses the rectangle.
fn clip_segment(a: (f64, f64), b: (f64, f64), frame: Frame) -> Option<(f64, f64)> {
    let ((x0, x1), (y0, y1)) = frame;
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// Points in order.
pub(crate) type Polyline = Vec<(f64, f64)>;

/// A polyline cut to `frame`: the pieces inside it, and the points on the
/// frame's edge where the line goes from inside to outside. A non-finite
/// point ends a piece (without an exit).
pub(crate) fn clip_polyline(points: &[(f64, f64)], frame: Frame) -> (Vec<Polyline>, Polyline) {
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut exits = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let lerp =
        |a: (f64, f64), b: (f64, f64), t: f64| (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let ((x0, x1), (y0, y1)) = frame;
    let inside = |p: (f64, f64)| (x0..=x1).contains(&p.0) && (y0..=y1).contains(&p.1);
    let mut flush = |current: &mut Vec<(f64, f64)>| {
        if !current.is_empty() {
            pieces.push(std::mem::take(current));
        }
    };
    if let Some(&p) = points.first()
        && finite(&p)
        && inside(p)
    {
        current.push(p);
    }
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        if !finite(&a) || !finite(&b) {
            flush(&mut current);
            if finite(&b) && inside(b) {
                current.push(b);
            }
            continue;
        }
        match clip_segment(a, b, frame) {
            None => flush(&mut current),
            Some((t0, t1)) => {
                if current.is_empty() || t0 > 0.0 {
                    flush(&mut current);
                    current.push(lerp(a, b, t0));
                }
                if t1 < 1.0 {
                    let exit = lerp(a, b, t1);
                    current.push(exit);
                    exits.push(exit);
                    flush(&mut current);
                } else {
                    current.push(b);
                }
            }
        }
    }
    flush(&mut current);
    (pieces, exits)
}

/// The corners a legend can go to, in the order they are preferred.
const CORNERS: [SeriesLabelPosition; 4] = [
    SeriesLabelPosition::UpperRight,
    SeriesLabelPosition::UpperLeft,
    SeriesLabelPosition::LowerRight,
    SeriesLabelPosition::LowerLeft,
];

impl LinePlot {
    /// Number of legend lines.
    fn legend_entries(&self) -> usize {
        let exits = usize::from(self.exit_label.is_some());
        self.series.len() + self.vertical_markers.len() + exits + self.legend_notes.len()
    }

    /// The corner of the plot (an index into [`CORNERS`]) where the legend
    /// covers the fewest drawn points: its box is estimated from the
    /// longest legend line (7 px per character + 40 px) and the number of
    /// lines (18 px each + 10 px), as a fraction of the plot area
    /// (`width` − 80 by `height` − 90 px); points along each line are
    /// sampled every 1/200 of the ranges. Ties go to the earlier corner.
    pub(crate) fn legend_corner(&self, frame: Frame, width: u32, height: u32) -> usize {
        let ((x0, x1), (y0, y1)) = frame;
        let labels = self
            .series
            .iter()
            .map(|s| s.label.chars().count())
            .chain(
                self.vertical_markers
                    .iter()
                    .map(|m| m.label.chars().count()),
            )
            .chain(self.exit_label.iter().map(|l| l.chars().count()))
            .chain(self.legend_notes.iter().map(|l| l.chars().count()))
            .max()
            .unwrap_or(0);
        let w = ((7 * labels + 40) as f64 / f64::from(width.saturating_sub(80).max(1))).min(1.0);
        let h = ((18 * self.legend_entries() + 10) as f64
            / f64::from(height.saturating_sub(90).max(1)))
        .min(1.0);
        let mut counts = [0usize; 4];
        let mut count = |x: f64, y: f64| {
            let (fx, fy) = ((x - x0) / (x1 - x0), (y - y0) / (y1 - y0));
            if !(0.0..=1.0).contains(&fx) || !(0.0..=1.0).contains(&fy) {
                return;
            }
            let (right, left, top, bottom) = (fx >= 1.0 - w, fx <= w, fy >= 1.0 - h, fy <= h);
            for (k, inside) in [right && top, left && top, right && bottom, left && bottom]
                .into_iter()
                .enumerate()
            {
                counts[k] += usize::from(inside);
            }
        };
        let (sx, sy) = ((x1 - x0) / 200.0, (y1 - y0) / 200.0);
        for s in &self.series {
            for seg in s.points.windows(2) {
                let (a, b) = (seg[0], seg[1]);
                let steps = ((b.0 - a.0).abs() / sx).max((b.1 - a.1).abs() / sy);
                let steps = if steps.is_finite() {
                    steps.ceil().clamp(1.0, 400.0) as usize
                } else {
                    1
                };
                for k in 0..steps {
                    let t = k as f64 / steps as f64;
                    count(a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
                }
            }
            for &(x, y) in s.points.last().into_iter() {
                count(x, y);
            }
            for e in s.error_bars.iter().chain(&s.band) {
                for k in 0..=10 {
                    count(e.x, e.low + f64::from(k) / 10.0 * (e.high - e.low));
                }
            }
        }
        // A marker line, and its label at the top (never covered: that
        // would hide what the line means).
        for m in &self.vertical_markers {
            for k in 0..=200 {
                count(m.x, y0 + f64::from(k) / 200.0 * (y1 - y0));
            }
        }
        for m in &self.vertical_markers {
            let fx = (m.x - x0) / (x1 - x0);
            if (0.0..=1.0).contains(&fx) {
                counts[0] += usize::from(fx >= 1.0 - w) << 30;
                counts[1] += usize::from(fx <= w) << 30;
            }
        }
        (0..4).min_by_key(|&k| counts[k]).unwrap_or(0)
    }

    /// The axis ranges the plot is drawn with at `width`×`height` pixels:
    /// the frame or the bounds of everything drawn, padded by 5 % of the
    /// span on each side, and with `equal_aspect` the narrower range
    /// widened about its centre so one unit is as long on both axes.
    pub(crate) fn ranges(&self, width: u32, height: u32) -> Result<Frame, PlotError> {
        let ((x0, x1), (y0, y1)) = match self.frame {
            Some(f) => f,
            None => bounds(self).ok_or(PlotError::NothingFinite)?,
        };
        let (mut x0, mut x1) = padded(x0, x1);
        let (mut y0, mut y1) = padded(y0, y1);
        if self.equal_aspect {
            let plot_ratio = f64::from(width.saturating_sub(80).max(1))
                / f64::from(height.saturating_sub(90).max(1));
            let (w, h) = (x1 - x0, y1 - y0);
            if w / h < plot_ratio {
                let extra = (h * plot_ratio - w) / 2.0;
                (x0, x1) = (x0 - extra, x1 + extra);
            } else {
                let extra = (w / plot_ratio - h) / 2.0;
                (y0, y1) = (y0 - extra, y1 + extra);
            }
        }
        Ok(((x0, x1), (y0, y1)))
    }

    /// Render to an SVG document of `width`×`height` pixels.
    pub(crate) fn to_svg(&self, width: u32, height: u32) -> Result<String, PlotError> {
        let frame = self.ranges(width, height)?;
        let ((x0, x1), (y0, y1)) = frame;
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
            let err = |e: DrawingAreaErrorKind<_>| PlotError::Draw(e.to_string());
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
            let mut any_exit = false;
            for s in &self.series {
                let c = if s.is_reference {
                    BLACK
                } else if let Some(k) = s.colour {
                    PALETTE[k % PALETTE.len()]
                } else {
                    colour += 1;
                    PALETTE[(colour - 1) % PALETTE.len()]
                };
                let style = ShapeStyle::from(&c).stroke_width(if s.is_reference { 1 } else { 2 });
                let clipped = |p: &ErrorBar| ErrorBar {
                    x: p.x,
                    low: p.low.clamp(y0, y1),
                    high: p.high.clamp(y0, y1),
                };
                let visible = |p: &&ErrorBar| {
                    p.x.is_finite()
                        && p.low.is_finite()
                        && p.high.is_finite()
                        && (x0..=x1).contains(&p.x)
                };
                // The band first, so the line is drawn over it.
                let band: Vec<ErrorBar> = s.band.iter().filter(visible).map(clipped).collect();
                if band.len() >= 2 {
                    let outline: Vec<(f64, f64)> = band
                        .iter()
                        .map(|e| (e.x, e.high))
                        .chain(band.iter().rev().map(|e| (e.x, e.low)))
                        .collect();
                    chart
                        .draw_series(std::iter::once(Polygon::new(outline, c.mix(0.2).filled())))
                        .map_err(err)?;
                }
                let (pieces, exits) = clip_polyline(&s.points, frame);
                for piece in &pieces {
                    if s.dashed {
                        chart
                            .draw_series(std::iter::once(DashedPathElement::new(
                                piece.clone(),
                                8,
                                5,
                                style,
                            )))
                            .map_err(err)?;
                    } else {
                        chart
                            .draw_series(std::iter::once(PathElement::new(piece.clone(), style)))
                            .map_err(err)?;
                    }
                }
                for e in s.error_bars.iter().filter(visible).map(clipped) {
                    let cap = 0.006 * (x1 - x0);
                    chart
                        .draw_series([
                            PathElement::new(vec![(e.x, e.low), (e.x, e.high)], style),
                            PathElement::new(vec![(e.x - cap, e.low), (e.x + cap, e.low)], style),
                            PathElement::new(vec![(e.x - cap, e.high), (e.x + cap, e.high)], style),
                        ])
                        .map_err(err)?;
                }
                if self.exit_label.is_some() && !exits.is_empty() {
                    any_exit = true;
                    chart
                        .draw_series(exits.iter().map(|&p| Cross::new(p, 6, style)))
                        .map_err(err)?;
                }
                // One legend entry per series: an empty series carries it.
                let has_bars = !s.error_bars.is_empty();
                let has_band = !s.band.is_empty();
                let dashed = s.dashed;
                chart
                    .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                    .map_err(err)?
                    .label(s.label.clone())
                    .legend(move |(x, y)| {
                        let line = if dashed {
                            vec![(0, 0), (6, 0), (12, 0), (18, 0)]
                        } else {
                            vec![(0, 0), (18, 0)]
                        };
                        let bar = if has_bars {
                            style
                        } else {
                            ShapeStyle::from(&WHITE.mix(0.0))
                        };
                        EmptyElement::at((x, y))
                            + Rectangle::new(
                                [(0, -5), (18, 5)],
                                if has_band {
                                    c.mix(0.2).filled()
                                } else {
                                    WHITE.mix(0.0).filled()
                                },
                            )
                            + PathElement::new(line, style)
                            + PathElement::new(vec![(9, -6), (9, 6)], bar)
                    });
            }
            for m in &self.vertical_markers {
                if !(x0..=x1).contains(&m.x) {
                    continue;
                }
                let style = ShapeStyle::from(&RGBColor(90, 90, 90)).stroke_width(1);
                chart
                    .draw_series(std::iter::once(DashedPathElement::new(
                        vec![(m.x, y0), (m.x, y1)],
                        6,
                        4,
                        style,
                    )))
                    .map_err(err)?
                    .label(m.label.clone())
                    .legend(move |(x, y)| {
                        DashedPathElement::new(vec![(x, y), (x + 18, y)], 6, 4, style)
                    });
                chart
                    .draw_series(std::iter::once(Text::new(
                        m.label.clone(),
                        (m.x, y1),
                        ("sans-serif", 12).into_font().color(&RGBColor(90, 90, 90)),
                    )))
                    .map_err(err)?;
            }
            if let Some(label) = self.exit_label.as_ref().filter(|_| any_exit) {
                chart
                    .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                    .map_err(err)?
                    .label(label.clone())
                    .legend(|(x, y)| {
                        Cross::new((x + 9, y), 6, ShapeStyle::from(&BLACK).stroke_width(2))
                    });
            }
            for note in &self.legend_notes {
                chart
                    .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                    .map_err(err)?
                    .label(note.clone());
            }
            let corner = CORNERS[self.legend_corner(frame, width, height)].clone();
            chart
                .configure_series_labels()
                .position(corner)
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
    use crate::output::plot::{has_text, svg_texts};

    #[test]
    fn decimate_keeps_ends_and_bounds_the_count() {
        let points: Vec<_> = (0..1001).map(|i| (i as f64, 0.0)).collect();
        let d = decimate(&points, 100);
        assert!(d.len() <= 101);
        assert_eq!(d.first(), points.first());
        assert_eq!(d.last(), points.last());
        assert_eq!(decimate(&points[..5], 100).len(), 5);
    }

    fn paths() -> LinePlot {
        LinePlot {
            title: "paths".into(),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            series: vec![
                Series {
                    is_reference: true,
                    ..Series::line("reference", vec![(0.0, 0.0), (1.0, 1.0)])
                },
                Series::line("run a", vec![(0.0, 0.1), (1.0, 0.9), (f64::NAN, 1.0)]),
            ],
            equal_aspect: true,
            ..LinePlot::default()
        }
    }

    #[test]
    fn svg_has_a_path_per_series_and_the_labels() {
        let svg = paths().to_svg(640, 480).unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(has_text(&svg, "run a") && has_text(&svg, "reference") && has_text(&svg, "x [m]"));
        assert!(has_text(&svg, "y [m]") && has_text(&svg, "paths"));
        assert!(svg.matches("<polyline").count() >= 2, "{svg}");
    }

    #[test]
    fn nothing_finite_is_an_error_not_a_panic() {
        let plot = LinePlot {
            title: "t".into(),
            series: vec![Series::line("nan", vec![(f64::NAN, 0.0)])],
            ..LinePlot::default()
        };
        assert!(plot.to_svg(300, 200).is_err());
    }

    #[test]
    fn ranges_are_the_bounds_padded_by_five_percent() {
        // x in [0, 10], y in [-1, 3]: spans 10 and 4, so ±0.5 and ±0.2.
        let plot = LinePlot {
            series: vec![Series {
                error_bars: vec![ErrorBar {
                    x: 5.0,
                    low: -1.0,
                    high: 3.0,
                }],
                ..Series::line("a", vec![(0.0, 0.0), (10.0, 1.0)])
            }],
            ..LinePlot::default()
        };
        let ((x0, x1), (y0, y1)) = plot.ranges(900, 650).unwrap();
        assert!((x0 + 0.5).abs() < 1e-12 && (x1 - 10.5).abs() < 1e-12);
        assert!((y0 + 1.2).abs() < 1e-12 && (y1 - 3.2).abs() < 1e-12);
        // A frame replaces the bounds: [0, 2]² padded by 0.1.
        let framed = LinePlot {
            frame: Some(((0.0, 2.0), (0.0, 2.0))),
            ..plot
        };
        let ((x0, x1), (y0, y1)) = framed.ranges(900, 650).unwrap();
        assert!((x0 + 0.1).abs() < 1e-12 && (x1 - 2.1).abs() < 1e-12);
        assert!((y0 + 0.1).abs() < 1e-12 && (y1 - 2.1).abs() < 1e-12);
    }

    #[test]
    fn equal_aspect_widens_the_narrower_range() {
        // Square data [0,1]² padded to [-0.05, 1.05]; at 900×650 the plot
        // area ratio is 820/560, so x widens to 1.1·820/560 about 0.5.
        let ((x0, x1), (y0, y1)) = paths().ranges(900, 650).unwrap();
        let want = 1.1 * 820.0 / 560.0;
        assert!(((x1 - x0) - want).abs() < 1e-12, "{x0} {x1}");
        assert!(((x0 + x1) / 2.0 - 0.5).abs() < 1e-12);
        assert!((y0 + 0.05).abs() < 1e-12 && (y1 - 1.05).abs() < 1e-12);
    }

    #[test]
    fn the_legend_goes_to_the_emptiest_corner() {
        let frame = ((0.0, 1.0), (0.0, 1.0));
        let rising = LinePlot {
            series: vec![Series::line("a", vec![(0.0, 0.0), (1.0, 1.0)])],
            ..LinePlot::default()
        };
        // The diagonal passes through the upper right and lower left: upper left.
        assert_eq!(rising.legend_corner(frame, 900, 650), 1);
        let falling = LinePlot {
            series: vec![Series::line("a", vec![(0.0, 1.0), (1.0, 0.0)])],
            ..LinePlot::default()
        };
        assert_eq!(falling.legend_corner(frame, 900, 650), 0);
        let high = LinePlot {
            series: vec![Series::line("a", vec![(0.0, 0.97), (1.0, 0.97)])],
            ..LinePlot::default()
        };
        // The box is 28/560 = 0.05 high: a line at 0.97 is under both top corners.
        assert_eq!(high.legend_corner(frame, 900, 650), 2);
    }

    #[test]
    fn clipping_cuts_at_the_edge_and_reports_the_exit() {
        let frame = ((0.0, 2.0), (0.0, 2.0));
        // In, out through x = 2 at y = 1.5, back in through y = 2 at x = 1.
        let points = [(1.0, 1.0), (3.0, 2.0), (0.0, 3.0), (1.0, 1.0)];
        let (pieces, exits) = clip_polyline(&points, frame);
        assert_eq!(exits, vec![(2.0, 1.5)]);
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0], vec![(1.0, 1.0), (2.0, 1.5)]);
        // (0, 3) → (1, 1) enters at y = 2, t = 0.5: x = 0.5.
        assert_eq!(pieces[1], vec![(0.5, 2.0), (1.0, 1.0)]);
        // All inside: one piece, no exit; a NaN breaks the line without one.
        let (pieces, exits) = clip_polyline(
            &[(0.0, 0.0), (1.0, 1.0), (f64::NAN, 0.0), (2.0, 2.0)],
            frame,
        );
        assert_eq!(pieces, vec![vec![(0.0, 0.0), (1.0, 1.0)], vec![(2.0, 2.0)]]);
        assert!(exits.is_empty());
    }

    #[test]
    fn error_bars_band_marker_and_notes_are_drawn_and_in_the_legend() {
        let plot = LinePlot {
            title: "rms vs factor".into(),
            x_label: "mass factor [-]".into(),
            y_label: "RMS position error [m]".into(),
            series: vec![
                Series {
                    error_bars: vec![
                        ErrorBar {
                            x: 1.0,
                            low: 0.5,
                            high: 1.5,
                        },
                        ErrorBar {
                            x: 2.0,
                            low: 1.0,
                            high: 3.0,
                        },
                    ],
                    ..Series::line("ff+pd", vec![(1.0, 1.0), (2.0, 2.0)])
                },
                Series {
                    band: vec![
                        ErrorBar {
                            x: 1.0,
                            low: 0.0,
                            high: 0.4,
                        },
                        ErrorBar {
                            x: 2.0,
                            low: 0.1,
                            high: 0.5,
                        },
                    ],
                    ..Series::line("ff (mean ± 1 std)", vec![(1.0, 0.2), (2.0, 0.3)])
                },
            ],
            vertical_markers: vec![VerticalMarker {
                x: 1.5,
                label: "mass × 2 at 10 s".into(),
            }],
            legend_notes: vec!["error bars: 95 % CI of the mean".into()],
            ..LinePlot::default()
        };
        let svg = plot.to_svg(900, 650).unwrap();
        for text in [
            "rms vs factor",
            "mass factor [-]",
            "RMS position error [m]",
            "ff+pd",
            "ff (mean ± 1 std)",
            "mass × 2 at 10 s",
            "error bars: 95 % CI of the mean",
        ] {
            assert!(has_text(&svg, text), "{text} missing");
        }
        // The band is a filled polygon in the second colour (tab10 red).
        assert!(svg.contains("<polygon") && svg.contains("#D62728"), "{svg}");
        // 2 error bars × 3 strokes, the line, the marker line (dashed: many
        // segments) — at least 8 paths in the first colour.
        assert!(svg.matches("#1F77B4").count() >= 8);
        // The marker label appears twice: next to the line and in the legend.
        assert_eq!(
            svg_texts(&svg)
                .iter()
                .filter(|t| *t == "mass × 2 at 10 s")
                .count(),
            2
        );
    }

    #[test]
    fn a_frame_marks_the_exits_with_crosses_and_a_legend_entry() {
        let plot = LinePlot {
            title: "paths".into(),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            series: vec![
                Series::line("ok", vec![(0.0, 0.0), (1.0, 1.0)]),
                Series::line("gone", vec![(0.0, 0.0), (100.0, -60.0)]),
            ],
            frame: Some(((0.0, 1.0), (0.0, 1.0))),
            exit_label: Some("diverged, leaves the frame".into()),
            ..LinePlot::default()
        };
        let svg = plot.to_svg(600, 500).unwrap();
        assert!(has_text(&svg, "diverged, leaves the frame"));
        let red = "#D62728";
        let without_exits = LinePlot {
            exit_label: None,
            ..plot.clone()
        }
        .to_svg(600, 500)
        .unwrap();
        assert!(!has_text(&without_exits, "diverged, leaves the frame"));
        // The cross at the exit: two more strokes in the line's colour.
        assert_eq!(
            svg.matches(red).count(),
            without_exits.matches(red).count() + 2,
            "{svg}"
        );
        // The ok run leaves nothing: no exit, no legend entry.
        let only_ok = LinePlot {
            series: vec![plot.series[0].clone()],
            ..plot.clone()
        };
        assert!(!has_text(
            &only_ok.to_svg(600, 500).unwrap(),
            "diverged, leaves the frame"
        ));
    }
}
