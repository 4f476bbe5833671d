//! A heatmap: a metric over two axes, one cell per pair of axis values
//! (drawn as equal cells, so uneven values such as η = 30, 150, 600 stay
//! readable), each cell coloured on a viridis scale and labelled with its
//! value, a colour bar with tick values and the metric's name and unit,
//! and cells without a value drawn light grey with a cross and named in a
//! legend.

use plotters::coord::ranged1d::SegmentValue;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::PlotError;

/// The colour of a cell without a value.
pub(crate) const MISSING: RGBColor = RGBColor(224, 224, 224);

/// Viridis at 0, ¼, ½, ¾ and 1 (matplotlib), linearly interpolated between.
const VIRIDIS: [(u8, u8, u8); 5] = [
    (68, 1, 84),
    (59, 82, 139),
    (33, 145, 140),
    (94, 201, 98),
    (253, 231, 37),
];

/// The colour of `t` in [0, 1] (clamped; NaN counts as 0).
pub(crate) fn colour_at(t: f64) -> RGBColor {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let s = t * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A metric over two axes.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct Heatmap {
    /// Caption above the plot.
    pub(crate) title: String,
    /// Label of the horizontal axis, with unit.
    pub(crate) x_label: String,
    /// Label of the vertical axis, with unit.
    pub(crate) y_label: String,
    /// Tick text of each column, left to right.
    pub(crate) x_ticks: Vec<String>,
    /// Tick text of each row, bottom to top.
    pub(crate) y_ticks: Vec<String>,
    /// `values[row][column]`; None: no value (drawn grey with a cross).
    pub(crate) values: Vec<Vec<Option<f64>>>,
    /// The metric's name and unit, next to the colour bar.
    pub(crate) value_label: String,
    /// What a cell without a value means (e.g. "no ok run"), in the legend.
    pub(crate) missing_label: String,
}

impl Heatmap {
    /// The range of the finite values: (min, max).
    pub(crate) fn value_range(&self) -> Option<(f64, f64)> {
        self.values
            .iter()
            .flatten()
            .flatten()
            .filter(|v| v.is_finite())
            .fold(None, |r, &v| match r {
                None => Some((v, v)),
                Some((lo, hi)) => Some((f64::min(lo, v), f64::max(hi, v))),
            })
    }

    /// Whether some cell has no value.
    pub(crate) fn has_missing(&self) -> bool {
        self.values
            .iter()
            .flatten()
            .any(|v| !v.is_some_and(f64::is_finite))
    }

    /// The colour of a value on the plot's scale.
    pub(crate) fn colour_of(&self, v: f64) -> RGBColor {
        match self.value_range() {
            Some((lo, hi)) if hi > lo => colour_at((v - lo) / (hi - lo)),
            _ => colour_at(0.5),
        }
    }

    /// The colour bar's ticks: five values evenly from the lowest to the
    /// highest, each with its height on the bar (0 bottom, 1 top); one tick
    /// in the middle when every value is the same.
    pub(crate) fn colour_ticks(&self) -> Vec<(f64, f64)> {
        match self.value_range() {
            Some((lo, hi)) if hi > lo => (0..5)
                .map(|k| {
                    let f = f64::from(k) / 4.0;
                    (lo + f * (hi - lo), f)
                })
                .collect(),
            Some((lo, _)) => vec![(lo, 0.5)],
            None => Vec::new(),
        }
    }

    /// Render to an SVG document of `width`×`height` pixels.
    pub(crate) fn to_svg(&self, width: u32, height: u32) -> Result<String, PlotError> {
        let (nx, ny) = (self.x_ticks.len(), self.y_ticks.len());
        if nx == 0
            || ny == 0
            || self.values.len() != ny
            || self.values.iter().any(|r| r.len() != nx)
        {
            return Err(PlotError::HeatmapShape {
                rows: ny,
                columns: nx,
            });
        }
        let (lo, hi) = self.value_range().ok_or(PlotError::NoValue)?;
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
            let err = |e: DrawingAreaErrorKind<_>| PlotError::Draw(e.to_string());
            root.fill(&WHITE).map_err(err)?;
            let (main, side) = root.split_horizontally(width.saturating_sub(200));
            let x_ticks = self.x_ticks.clone();
            let y_ticks = self.y_ticks.clone();
            let mut chart = ChartBuilder::on(&main)
                .caption(&self.title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(
                    (0..nx as i32 - 1).into_segmented(),
                    (0..ny as i32 - 1).into_segmented(),
                )
                .map_err(err)?;
            let tick = |ticks: &[String], v: &SegmentValue<i32>| match v {
                SegmentValue::CenterOf(i) => ticks.get(*i as usize).cloned().unwrap_or_default(),
                _ => String::new(),
            };
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc(&self.x_label)
                .y_desc(&self.y_label)
                .x_labels(nx + 1)
                .y_labels(ny + 1)
                .x_label_formatter(&|v| tick(&x_ticks, v))
                .y_label_formatter(&|v| tick(&y_ticks, v))
                .draw()
                .map_err(err)?;
            for (iy, row) in self.values.iter().enumerate() {
                for (ix, v) in row.iter().enumerate() {
                    let (ix, iy) = (ix as i32, iy as i32);
                    let corners = [
                        (SegmentValue::Exact(ix), SegmentValue::Exact(iy + 1)),
                        (SegmentValue::Exact(ix + 1), SegmentValue::Exact(iy)),
                    ];
                    let centre = (SegmentValue::CenterOf(ix), SegmentValue::CenterOf(iy));
                    match v.filter(|v| v.is_finite()) {
                        Some(v) => {
                            let fill = self.colour_of(v);
                            let t = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
                            let ink = if t < 0.6 { WHITE } else { BLACK };
                            chart
                                .draw_series(std::iter::once(Rectangle::new(
                                    corners,
                                    fill.filled(),
                                )))
                                .map_err(err)?;
                            chart
                                .draw_series(std::iter::once(Text::new(
                                    crate::output::text::format_number(v),
                                    centre,
                                    ("sans-serif", 13)
                                        .into_font()
                                        .color(&ink)
                                        .pos(Pos::new(HPos::Center, VPos::Center)),
                                )))
                                .map_err(err)?;
                        }
                        None => {
                            chart
                                .draw_series(std::iter::once(Rectangle::new(
                                    corners,
                                    MISSING.filled(),
                                )))
                                .map_err(err)?;
                            chart
                                .draw_series(std::iter::once(Cross::new(centre, 8, BLACK.mix(0.5))))
                                .map_err(err)?;
                        }
                    }
                }
            }
            // The colour bar: a column of thin cells from the lowest value
            // (bottom) to the highest (top), tick values on its right, the
            // metric's name and unit above it.
            // The label is wrapped to the side panel's width (a long metric
            // name ran off the picture).
            let label_lines = wrap_label(&self.value_label, LABEL_CHARS);
            let lines = label_lines.len() as i32;
            let (bar_x, bar_top, bar_w) = (20, 44 + 16 * lines, 24);
            let bar_h = (height as i32 - 174 - 16 * lines).max(40);
            for (k, line) in label_lines.iter().enumerate() {
                side.draw(&Text::new(
                    line.clone(),
                    (bar_x - 10, bar_top - 10 - 16 * (lines - k as i32)),
                    ("sans-serif", 13),
                ))
                .map_err(err)?;
            }
            const STEPS: i32 = 64;
            for k in 0..STEPS {
                let y_lo = bar_top + bar_h - k * bar_h / STEPS;
                let y_hi = bar_top + bar_h - (k + 1) * bar_h / STEPS;
                let t = (f64::from(k) + 0.5) / f64::from(STEPS);
                side.draw(&Rectangle::new(
                    [(bar_x, y_hi), (bar_x + bar_w, y_lo)],
                    colour_at(t).filled(),
                ))
                .map_err(err)?;
            }
            side.draw(&Rectangle::new(
                [(bar_x, bar_top), (bar_x + bar_w, bar_top + bar_h)],
                BLACK,
            ))
            .map_err(err)?;
            for (value, frac) in self.colour_ticks() {
                let y = bar_top + bar_h - (frac * f64::from(bar_h)).round() as i32;
                side.draw(&PathElement::new(
                    vec![(bar_x + bar_w, y), (bar_x + bar_w + 5, y)],
                    BLACK,
                ))
                .map_err(err)?;
                side.draw(&Text::new(
                    crate::output::text::format_number(value),
                    (bar_x + bar_w + 8, y),
                    ("sans-serif", 12)
                        .into_font()
                        .color(&BLACK)
                        .pos(Pos::new(HPos::Left, VPos::Center)),
                ))
                .map_err(err)?;
            }
            if self.has_missing() {
                let y = bar_top + bar_h + 40;
                side.draw(&Rectangle::new(
                    [(bar_x, y), (bar_x + 18, y + 18)],
                    MISSING.filled(),
                ))
                .map_err(err)?;
                side.draw(&Cross::new((bar_x + 9, y + 9), 6, BLACK.mix(0.5)))
                    .map_err(err)?;
                // Two lines at most: the text before " (" and the rest.
                let (first, rest) = match self.missing_label.split_once(" (") {
                    Some((a, b)) => (a.to_string(), Some(format!("({b}"))),
                    None => (self.missing_label.clone(), None),
                };
                for (k, line) in std::iter::once(first).chain(rest).enumerate() {
                    side.draw(&Text::new(
                        line,
                        (bar_x + 24, y + 2 + 16 * k as i32),
                        ("sans-serif", 12),
                    ))
                    .map_err(err)?;
                }
            }
            root.present().map_err(err)?;
        }
        Ok(svg)
    }
}

/// Characters of 13 px text that fit the 200 px side panel beside the margin.
const LABEL_CHARS: usize = 24;

/// `label` in lines of at most `width` characters: broken at spaces, and a
/// word longer than a line after its `_` or `.` (or, failing those, cut).
fn wrap_label(label: &str, width: usize) -> Vec<String> {
    let mut pieces = Vec::new();
    for word in label.split_whitespace() {
        let mut rest = word;
        while rest.chars().count() > width {
            let head: String = rest.chars().take(width).collect();
            let cut = head
                .rfind(['_', '.'])
                .map(|i| i + 1)
                .filter(|&i| i > 1)
                .unwrap_or(head.len());
            pieces.push(rest[..cut].to_string());
            rest = &rest[cut..];
        }
        if !rest.is_empty() {
            pieces.push(rest.to_string());
        }
    }
    let mut lines: Vec<String> = Vec::new();
    for piece in pieces {
        match lines.last_mut() {
            Some(last)
                if !last.ends_with(['_', '.'])
                    && last.chars().count() + 1 + piece.chars().count() <= width =>
            {
                last.push(' ');
                last.push_str(&piece);
            }
            _ => lines.push(piece),
        }
    }
    if lines.is_empty() {
        lines.push(String::new());
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::plot::{has_text, svg_texts};

    fn hex(c: RGBColor) -> String {
        format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
    }

    fn sample() -> Heatmap {
        Heatmap {
            title: "ablation: RMS after change, ff+pd+fuzzy".into(),
            x_label: "eta [-]".into(),
            y_label: "mass factor [-]".into(),
            x_ticks: vec!["30".into(), "150".into(), "600".into()],
            y_ticks: vec!["1".into(), "2".into()],
            values: vec![
                vec![Some(0.01), Some(0.02), Some(0.03)],
                vec![Some(0.05), None, Some(0.04)],
            ],
            value_label: "RMS after change [m]".into(),
            missing_label: "no ok run".into(),
        }
    }

    #[test]
    fn the_colour_scale_runs_from_the_first_to_the_last_viridis_stop() {
        assert_eq!(colour_at(0.0), RGBColor(68, 1, 84));
        assert_eq!(colour_at(1.0), RGBColor(253, 231, 37));
        assert_eq!(colour_at(0.5), RGBColor(33, 145, 140));
        // Halfway between stops 0 and 1: (63.5, 41.5, 111.5) rounded.
        assert_eq!(colour_at(0.125), RGBColor(64, 42, 112));
        assert_eq!(colour_at(-3.0), colour_at(0.0));
        let h = sample();
        assert_eq!(h.value_range(), Some((0.01, 0.05)));
        assert_eq!(h.colour_of(0.01), colour_at(0.0));
        assert_eq!(h.colour_of(0.05), colour_at(1.0));
        // 0.02 is a quarter of the way from 0.01 to 0.05.
        assert_eq!(h.colour_of(0.02), RGBColor(59, 82, 139));
    }

    #[test]
    fn long_colour_bar_labels_are_wrapped_to_the_side_panel() {
        assert_eq!(wrap_label("mean RMS [m]", 24), vec!["mean RMS [m]"]);
        assert_eq!(
            wrap_label("mean rms_position_error_after_change [m]", 24),
            vec!["mean rms_position_error_", "after_change [m]"]
        );
        assert_eq!(wrap_label("a".repeat(30).as_str(), 24).len(), 2);
        for line in wrap_label("mean controller.fuzzy.eta_center_and_width [-]", 24) {
            assert!(line.chars().count() <= 24, "{line}");
        }
    }

    #[test]
    fn svg_has_title_labels_ticks_colour_bar_values_and_the_missing_legend() {
        let h = sample();
        let svg = h.to_svg(900, 650).unwrap();
        for text in [
            "ablation: RMS after change, ff+pd+fuzzy",
            "eta [-]",
            "mass factor [-]",
            "RMS after change [m]",
            "no ok run",
            "150",
            "600",
            "0.05000",
            "0.01000",
        ] {
            assert!(has_text(&svg, text), "{text} missing");
        }
        // The lowest and the highest cell have the ends of the scale.
        assert!(svg.contains(&hex(colour_at(0.0))) && svg.contains(&hex(colour_at(1.0))));
        // The missing cell is grey: once as the cell, once in the legend.
        assert_eq!(svg.matches(&hex(MISSING)).count(), 2, "{svg}");
        // Colour bar ticks: 0.01, 0.02, 0.03, 0.04, 0.05 (0.02 … 0.04 only
        // there: no cell has them).
        assert_eq!(
            h.colour_ticks(),
            vec![
                (0.01, 0.0),
                (0.02, 0.25),
                (0.03, 0.5),
                (0.04, 0.75),
                (0.05, 1.0)
            ]
        );
        assert!(has_text(&svg, "0.03000"), "{svg}");
        // One column per x value: the tick texts appear once each.
        assert_eq!(svg_texts(&svg).iter().filter(|t| *t == "150").count(), 1);
    }

    #[test]
    fn without_missing_cells_there_is_no_missing_legend() {
        let mut h = sample();
        h.values[1][1] = Some(0.045);
        let svg = h.to_svg(900, 650).unwrap();
        assert!(!has_text(&svg, "no ok run"));
        assert!(!svg.contains(&hex(MISSING)));
    }

    #[test]
    fn bad_shapes_and_no_values_are_errors() {
        let mut h = sample();
        h.values.pop();
        assert_eq!(
            h.to_svg(900, 650).unwrap_err().to_string(),
            "a heatmap needs 2 rows of 3 values (one per pair of axis values)"
        );
        let mut h = sample();
        h.values = vec![vec![None; 3]; 2];
        assert_eq!(h.to_svg(900, 650), Err(PlotError::NoValue));
        // One cell is a plot (one colour-bar tick, in the middle).
        let one = Heatmap {
            x_ticks: vec!["30".into()],
            y_ticks: vec!["1".into()],
            values: vec![vec![Some(0.5)]],
            ..sample()
        };
        assert_eq!(one.colour_ticks(), vec![(0.5, 0.5)]);
        let svg = one.to_svg(900, 650).unwrap();
        assert_eq!(svg_texts(&svg).iter().filter(|t| *t == "0.5000").count(), 2);
    }
}
