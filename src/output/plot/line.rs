//! Line plots: lines (optionally with per-point error bars or a shaded
//! band), points with crosses of error bars, vertical markers with a label,
//! and an optional frame (fixed axis ranges) that clips the lines and marks
//! where they leave it. Either axis may be logarithmic
//! ([`Scale`](super::Scale)); the legend sits in a panel right of the
//! plotting area, never over the data.

use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::legend::{self, Entry, Glyph, Marker};
use super::scale::{Scale, Tick, TickedRange, round_ticks, ticks_at};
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
    /// colour (e.g. the 95 % CI of the mean over replicates).
    pub(crate) band: Vec<ErrorBar>,
    /// Horizontal error bars, at height `x` (the field) from `low` to
    /// `high` along the horizontal axis (with `error_bars`: CI crosses).
    pub(crate) x_error_bars: Vec<ErrorBar>,
    /// A marker at every point.
    pub(crate) marker: Marker,
    /// Points only: no line through them.
    pub(crate) no_line: bool,
    /// A small text next to each point (same order as `points`; empty: none).
    pub(crate) point_labels: Vec<String>,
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
/// 5 % padding; what lies outside is clipped. (After
/// [`LinePlot::ranges`]: in axis coordinates, i.e. log₁₀ on a log axis.)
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
    /// Scale of the horizontal axis (a log axis says so in its label).
    pub(crate) x_scale: Scale,
    /// Scale of the vertical axis.
    pub(crate) y_scale: Scale,
    /// Ticks of the horizontal axis at these values (e.g. the grid's
    /// values of the axis); empty: round values (1, 2, 5 × 10ᵏ).
    pub(crate) x_ticks: Vec<f64>,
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
        for e in &s.x_error_bars {
            add(&mut b, e.low, e.x);
            add(&mut b, e.high, e.x);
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

/// The label of the tick nearest `v` (the formatter of an axis whose key
/// points are exactly its ticks).
fn tick_label(ticks: &[Tick], v: f64) -> String {
    ticks
        .iter()
        .min_by(|a, b| (a.position - v).abs().total_cmp(&(b.position - v).abs()))
        .map(|t| t.label.clone())
        .unwrap_or_default()
}

/// An axis label, saying so when the axis is logarithmic.
pub(crate) fn axis_description(label: &str, scale: Scale) -> String {
    match scale {
        Scale::Linear => label.to_string(),
        Scale::Log if label.is_empty() => "log scale".into(),
        Scale::Log => format!("{label} (log scale)"),
    }
}

/// The lower end of an error bar or band on an axis: on a log axis a value
/// ≤ 0 is −∞ (drawn to the axis' lower edge).
fn lower_end(scale: Scale, v: f64) -> f64 {
    if scale == Scale::Log && v <= 0.0 {
        f64::NEG_INFINITY
    } else {
        scale.to_axis(v)
    }
}

impl LinePlot {
    /// The colour of each series: black for a reference, its palette
    /// colour, or the next palette colour in order.
    fn colours(&self) -> Vec<RGBColor> {
        let mut next = 0;
        self.series
            .iter()
            .map(|s| {
                if s.is_reference {
                    BLACK
                } else if let Some(k) = s.colour {
                    PALETTE[k % PALETTE.len()]
                } else {
                    next += 1;
                    PALETTE[(next - 1) % PALETTE.len()]
                }
            })
            .collect()
    }

    /// The legend: one entry per series, per marker line for which
    /// `marker_shown` holds, the exit crosses when `exits`, then the notes.
    fn legend_entries(
        &self,
        marker_shown: impl Fn(&VerticalMarker) -> bool,
        exits: bool,
    ) -> Vec<Entry> {
        let mut entries: Vec<Entry> = self
            .series
            .iter()
            .zip(self.colours())
            .map(|(s, colour)| Entry {
                glyph: Some(Glyph {
                    dashed: s.dashed,
                    band: !s.band.is_empty(),
                    bar: !s.error_bars.is_empty(),
                    marker: s.marker,
                    ..Glyph::line(
                        colour,
                        match (s.no_line, s.is_reference) {
                            (true, _) => 0,
                            (false, true) => 1,
                            (false, false) => 2,
                        },
                    )
                }),
                text: s.label.clone(),
            })
            .collect();
        for m in self.vertical_markers.iter().filter(|m| marker_shown(m)) {
            entries.push(Entry {
                glyph: Some(Glyph {
                    dashed: true,
                    ..Glyph::line(MARKER_GREY, 1)
                }),
                text: m.label.clone(),
            });
        }
        if let Some(label) = self.exit_label.as_ref().filter(|_| exits) {
            entries.push(Entry {
                glyph: Some(Glyph {
                    cross: true,
                    ..Glyph::line(BLACK, 0)
                }),
                text: label.clone(),
            });
        }
        entries.extend(self.legend_notes.iter().map(|n| Entry {
            glyph: None,
            text: n.clone(),
        }));
        entries
    }

    /// The width of the legend panel right of the plotting area at a plot
    /// width of `width` px (room for every entry the legend may have).
    pub(crate) fn legend_width(&self, width: u32) -> u32 {
        legend::panel_width(&self.legend_entries(|_| true, true), width)
    }

    /// This plot in axis coordinates: each value through its axis' scale
    /// (log₁₀ on a log axis, where a point ≤ 0 becomes NaN, which breaks
    /// the line, and the lower end of an error bar or band ≤ 0 becomes −∞:
    /// it is drawn to the lower edge). A frame that a log axis cannot hold
    /// is dropped.
    fn in_axis_coordinates(&self) -> LinePlot {
        let (sx, sy) = (self.x_scale, self.y_scale);
        let bar = |e: &ErrorBar| ErrorBar {
            x: sx.to_axis(e.x),
            low: lower_end(sy, e.low),
            high: sy.to_axis(e.high),
        };
        let x_bar = |e: &ErrorBar| ErrorBar {
            x: sy.to_axis(e.x),
            low: lower_end(sx, e.low),
            high: sx.to_axis(e.high),
        };
        let frame = self
            .frame
            .map(|((x0, x1), (y0, y1))| {
                (
                    (sx.to_axis(x0), sx.to_axis(x1)),
                    (sy.to_axis(y0), sy.to_axis(y1)),
                )
            })
            .filter(|((a, b), (c, d))| [a, b, c, d].iter().all(|v| v.is_finite()));
        LinePlot {
            series: self
                .series
                .iter()
                .map(|s| Series {
                    points: s
                        .points
                        .iter()
                        .map(|&(x, y)| (sx.to_axis(x), sy.to_axis(y)))
                        .collect(),
                    error_bars: s.error_bars.iter().map(bar).collect(),
                    band: s.band.iter().map(bar).collect(),
                    x_error_bars: s.x_error_bars.iter().map(x_bar).collect(),
                    ..s.clone()
                })
                .collect(),
            vertical_markers: self
                .vertical_markers
                .iter()
                .map(|m| VerticalMarker {
                    x: sx.to_axis(m.x),
                    label: m.label.clone(),
                })
                .collect(),
            frame,
            ..self.clone()
        }
    }

    /// The axis ranges the plot is drawn with at `width`×`height` pixels,
    /// in axis coordinates (log₁₀ of the value on a log axis): the frame
    /// or the bounds of everything drawn, padded by 5 % of the span on each
    /// side, and with `equal_aspect` the narrower range widened about its
    /// centre so one unit is as long on both axes (the plotting area is
    /// estimated as `width` − legend − 80 by `height` − 90 px).
    pub(crate) fn ranges(&self, width: u32, height: u32) -> Result<Frame, PlotError> {
        let plot = self.in_axis_coordinates();
        let ((x0, x1), (y0, y1)) = match plot.frame {
            Some(f) => f,
            None => bounds(&plot).ok_or(PlotError::NothingFinite)?,
        };
        let (mut x0, mut x1) = padded(x0, x1);
        let (mut y0, mut y1) = padded(y0, y1);
        if self.equal_aspect {
            let main = width.saturating_sub(self.legend_width(width));
            let plot_ratio = f64::from(main.saturating_sub(80).max(1))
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

    /// The ticks of both axes over `frame` (axis coordinates).
    fn ticks(&self, frame: Frame) -> (Vec<Tick>, Vec<Tick>) {
        let ((x0, x1), (y0, y1)) = frame;
        let at_values = ticks_at(&self.x_ticks, self.x_scale, (x0, x1));
        let x_ticks = if at_values.is_empty() {
            round_ticks(self.x_scale, (x0, x1))
        } else {
            at_values
        };
        (x_ticks, round_ticks(self.y_scale, (y0, y1)))
    }

    /// Render to an SVG document of `width`×`height` pixels.
    pub(crate) fn to_svg(&self, width: u32, height: u32) -> Result<String, PlotError> {
        let frame = self.ranges(width, height)?;
        let plot = self.in_axis_coordinates();
        let ((x0, x1), (y0, y1)) = frame;
        let (x_ticks, y_ticks) = self.ticks(frame);
        let colours = self.colours();
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
            let err = |e: DrawingAreaErrorKind<_>| PlotError::Draw(e.to_string());
            root.fill(&WHITE).map_err(err)?;
            let legend_width = self.legend_width(width);
            let (main, side) = root.split_horizontally(width.saturating_sub(legend_width));
            let mut chart = ChartBuilder::on(&main)
                .caption(&self.title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(
                    TickedRange::new((x0, x1), &x_ticks),
                    TickedRange::new((y0, y1), &y_ticks),
                )
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc(axis_description(&self.x_label, self.x_scale))
                .y_desc(axis_description(&self.y_label, self.y_scale))
                .x_label_formatter(&|v| tick_label(&x_ticks, *v))
                .y_label_formatter(&|v| tick_label(&y_ticks, *v))
                .bold_line_style(BLACK.mix(0.08))
                .draw()
                .map_err(err)?;
            let mut any_exit = false;
            let inside = |&(x, y): &(f64, f64)| (x0..=x1).contains(&x) && (y0..=y1).contains(&y);
            for (s, &c) in plot.series.iter().zip(&colours) {
                let style = ShapeStyle::from(&c).stroke_width(if s.is_reference { 1 } else { 2 });
                let visible = |p: &&ErrorBar, (lo, hi): (f64, f64)| {
                    p.x.is_finite()
                        && p.high.is_finite()
                        && !p.low.is_nan()
                        && (lo..=hi).contains(&p.x)
                };
                // The band first, so the line is drawn over it.
                let band: Vec<ErrorBar> = s
                    .band
                    .iter()
                    .filter(|p| visible(p, (x0, x1)))
                    .map(|p| ErrorBar {
                        x: p.x,
                        low: p.low.clamp(y0, y1),
                        high: p.high.clamp(y0, y1),
                    })
                    .collect();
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
                if !s.no_line {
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
                                .draw_series(std::iter::once(PathElement::new(
                                    piece.clone(),
                                    style,
                                )))
                                .map_err(err)?;
                        }
                    }
                    if self.exit_label.is_some() && !exits.is_empty() {
                        any_exit = true;
                        chart
                            .draw_series(exits.iter().map(|&p| Cross::new(p, 6, style)))
                            .map_err(err)?;
                    }
                }
                // Vertical error bars; an end cut at the frame gets no cap.
                let cap = 0.006 * (x1 - x0);
                for e in s.error_bars.iter().filter(|p| visible(p, (x0, x1))) {
                    let (low, high) = (e.low.clamp(y0, y1), e.high.clamp(y0, y1));
                    let mut strokes = vec![PathElement::new(vec![(e.x, low), (e.x, high)], style)];
                    if e.low >= y0 {
                        strokes.push(PathElement::new(
                            vec![(e.x - cap, low), (e.x + cap, low)],
                            style,
                        ));
                    }
                    if e.high <= y1 {
                        strokes.push(PathElement::new(
                            vec![(e.x - cap, high), (e.x + cap, high)],
                            style,
                        ));
                    }
                    chart.draw_series(strokes).map_err(err)?;
                }
                // Horizontal error bars (x is their height).
                let cap = 0.009 * (y1 - y0);
                for e in s.x_error_bars.iter().filter(|p| visible(p, (y0, y1))) {
                    let (low, high) = (e.low.clamp(x0, x1), e.high.clamp(x0, x1));
                    let mut strokes = vec![PathElement::new(vec![(low, e.x), (high, e.x)], style)];
                    if e.low >= x0 {
                        strokes.push(PathElement::new(
                            vec![(low, e.x - cap), (low, e.x + cap)],
                            style,
                        ));
                    }
                    if e.high <= x1 {
                        strokes.push(PathElement::new(
                            vec![(high, e.x - cap), (high, e.x + cap)],
                            style,
                        ));
                    }
                    chart.draw_series(strokes).map_err(err)?;
                }
                let shown: Vec<(f64, f64)> = s.points.iter().copied().filter(inside).collect();
                match s.marker {
                    Marker::None => {}
                    Marker::Dot => {
                        chart
                            .draw_series(shown.iter().map(|&p| Circle::new(p, 4, c.filled())))
                            .map_err(err)?;
                    }
                    Marker::Ring => {
                        chart
                            .draw_series(
                                shown.iter().map(|&p| {
                                    Circle::new(p, 7, ShapeStyle::from(&c).stroke_width(2))
                                }),
                            )
                            .map_err(err)?;
                    }
                }
                for (&p, label) in s.points.iter().zip(&s.point_labels) {
                    if inside(&p) && !label.is_empty() {
                        chart
                            .draw_series(std::iter::once(
                                EmptyElement::at(p)
                                    + Text::new(
                                        label.clone(),
                                        (7, -4),
                                        ("sans-serif", 11)
                                            .into_font()
                                            .color(&c)
                                            .pos(Pos::new(HPos::Left, VPos::Bottom)),
                                    ),
                            ))
                            .map_err(err)?;
                    }
                }
            }
            for m in plot
                .vertical_markers
                .iter()
                .filter(|m| (x0..=x1).contains(&m.x))
            {
                let style = ShapeStyle::from(&MARKER_GREY).stroke_width(1);
                chart
                    .draw_series(std::iter::once(DashedPathElement::new(
                        vec![(m.x, y0), (m.x, y1)],
                        6,
                        4,
                        style,
                    )))
                    .map_err(err)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        m.label.clone(),
                        (m.x, y1),
                        ("sans-serif", 12).into_font().color(&MARKER_GREY),
                    )))
                    .map_err(err)?;
            }
            let marker_shown = |m: &VerticalMarker| (x0..=x1).contains(&self.x_scale.to_axis(m.x));
            legend::draw(&side, &self.legend_entries(marker_shown, any_exit))?;
            root.present().map_err(err)?;
        }
        Ok(svg)
    }
}

/// The colour of marker lines and their labels.
const MARKER_GREY: RGBColor = RGBColor(90, 90, 90);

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
        // Square data [0,1]² padded to [-0.05, 1.05]; at 900×650 with a
        // legend panel of 150 px the plot area ratio is 670/560, so x
        // widens to 1.1·670/560 about 0.5.
        let ((x0, x1), (y0, y1)) = paths().ranges(900, 650).unwrap();
        let want = 1.1 * 670.0 / 560.0;
        assert!(((x1 - x0) - want).abs() < 1e-12, "{x0} {x1}");
        assert!(((x0 + x1) / 2.0 - 0.5).abs() < 1e-12);
        assert!((y0 + 0.05).abs() < 1e-12 && (y1 - 1.05).abs() < 1e-12);
    }

    /// The x of each text element reading exactly `text`.
    fn text_xs(svg: &str, text: &str) -> Vec<f64> {
        svg.split("<text")
            .skip(1)
            .filter(|s| {
                s.find('>')
                    .zip(s.find("</text>"))
                    .is_some_and(|(a, b)| s[a + 1..b].trim() == text)
            })
            .filter_map(|s| {
                let rest = &s[s.find("x=\"")? + 3..];
                rest[..rest.find('"')?].parse().ok()
            })
            .collect()
    }

    #[test]
    fn the_legend_sits_right_of_the_data() {
        let plot = LinePlot {
            x_label: "t [s]".into(),
            legend_notes: vec!["a note that is long enough to be wrapped over lines".into()],
            ..paths()
        };
        // "a note …" is 51 characters: the widest panel, 270 px.
        assert_eq!(plot.legend_width(900), 270);
        let svg = plot.to_svg(900, 650).unwrap();
        let panel = 900.0 - 270.0;
        for label in ["reference", "run a"] {
            let xs = text_xs(&svg, label);
            assert_eq!(xs.len(), 1, "{label}: {svg}");
            assert!(xs[0] > panel, "{label} at {xs:?}");
        }
        // The note is wrapped to the panel: (270 − 50)/7 = 31 characters a line.
        assert!(has_text(&svg, "a note that is long enough to"));
        assert!(has_text(&svg, "be wrapped over lines"));
        // The axis label is centred under the plotting area, left of it.
        assert!(text_xs(&svg, "t [s]")[0] < panel);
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
        let svg = plot.to_svg(900, 500).unwrap();
        assert!(has_text(&svg, "diverged, leaves the frame"));
        let red = "#D62728";
        let without_exits = LinePlot {
            exit_label: None,
            ..plot.clone()
        }
        .to_svg(900, 500)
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
            &only_ok.to_svg(900, 500).unwrap(),
            "diverged, leaves the frame"
        ));
    }
}
