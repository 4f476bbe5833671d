//! A heatmap: a metric over two axes, one cell per pair of axis values,
//! each cell coloured on a viridis scale and labelled with its value, a
//! colour bar with tick values and the metric's name and unit, and cells
//! without a value drawn light grey with a cross and named in a legend;
//! the colour bar and that legend sit right of the cells.
//!
//! An axis is drawn as equal cells, one per value, except a numeric axis
//! on a log scale (positive values spanning ≥ 10×, [`super::axis_scale`]):
//! there each cell is centred on log₁₀ of its value and reaches halfway
//! (in log₁₀) to its neighbours, so η = 30, 150, 600 sit where a log axis
//! puts them, and the axis label says "log scale".

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::line::axis_description;
use super::scale::TickedRange;
use super::{PlotError, Scale, compact, wrap_label};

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
    /// The values of the columns, when the x axis is numeric (one per
    /// tick; else empty).
    pub(crate) x_numbers: Vec<f64>,
    /// The values of the rows, when the y axis is numeric.
    pub(crate) y_numbers: Vec<f64>,
    /// Scale of the x axis: [`Scale::Log`] places the columns at log₁₀ of
    /// `x_numbers` (when there is one positive number per column).
    pub(crate) x_scale: Scale,
    /// Scale of the y axis.
    pub(crate) y_scale: Scale,
}

/// Where the cells of an axis lie: each cell's centre, its edges
/// (`edges[k]`, `edges[k + 1]`), in axis coordinates, and the scale used. Equal cells at 0, 1,
/// … unless `scale` is log and every one of the `count` cells has a
/// positive number: then centres at log₁₀ of the numbers (ascending),
/// edges halfway between neighbours and, at the ends, as far out as the
/// half gap to the one neighbour.
pub(crate) fn cell_layout(
    count: usize,
    numbers: &[f64],
    scale: Scale,
) -> (Vec<f64>, Vec<f64>, Scale) {
    let logs: Vec<f64> = numbers.iter().map(|&v| scale.to_axis(v)).collect();
    let usable = scale == Scale::Log
        && count >= 2
        && logs.len() == count
        && logs.iter().all(|v| v.is_finite())
        && logs.windows(2).all(|w| w[0] < w[1]);
    let centres: Vec<f64> = if usable {
        logs
    } else {
        (0..count).map(|k| k as f64).collect()
    };
    let mut edges = Vec::with_capacity(count + 1);
    for k in 0..=count {
        edges.push(
            match (k.checked_sub(1).map(|i| centres[i]), centres.get(k)) {
                (Some(a), Some(&b)) => f64::midpoint(a, b),
                (None, Some(&b)) => b - centres.get(1).map_or(0.5, |&n| (n - b) / 2.0),
                (Some(a), None) => a + k.checked_sub(2).map_or(0.5, |i| (a - centres[i]) / 2.0),
                (None, None) => 0.0,
            },
        );
    }
    (
        centres,
        edges,
        if usable { Scale::Log } else { Scale::Linear },
    )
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
            let (x_centres, x_edges, x_scale) = cell_layout(nx, &self.x_numbers, self.x_scale);
            let (y_centres, y_edges, y_scale) = cell_layout(ny, &self.y_numbers, self.y_scale);
            let tick = |centres: &[f64], ticks: &[String], v: f64| {
                centres
                    .iter()
                    .position(|&c| (c - v).abs() < 1e-9)
                    .and_then(|k| ticks.get(k).cloned())
                    .unwrap_or_default()
            };
            let mut chart = ChartBuilder::on(&main)
                .caption(&self.title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(
                    TickedRange::at((x_edges[0], x_edges[nx]), &x_centres),
                    TickedRange::at((y_edges[0], y_edges[ny]), &y_centres),
                )
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc(axis_description(&self.x_label, x_scale))
                .y_desc(axis_description(&self.y_label, y_scale))
                .x_label_formatter(&|v| tick(&x_centres, &self.x_ticks, *v))
                .y_label_formatter(&|v| tick(&y_centres, &self.y_ticks, *v))
                .draw()
                .map_err(err)?;
            for (iy, row) in self.values.iter().enumerate() {
                for (ix, v) in row.iter().enumerate() {
                    let corners = [
                        (x_edges[ix], y_edges[iy + 1]),
                        (x_edges[ix + 1], y_edges[iy]),
                    ];
                    let centre = (x_centres[ix], y_centres[iy]);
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
                                    compact(v),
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
                    compact(value),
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
            ..Heatmap::default()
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
            "0.05",
            "0.01",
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
        assert!(has_text(&svg, "0.03"), "{svg}");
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
    fn a_log_axis_centres_the_cells_on_the_log_of_their_values() {
        // η = 30, 150, 600: log₁₀ = 1.4771, 2.1761, 2.7782; edges halfway
        // between, the ends as far out as the half gap inside.
        let (centres, edges, scale) = cell_layout(3, &[30.0, 150.0, 600.0], Scale::Log);
        assert_eq!(scale, Scale::Log);
        assert_eq!(centres, vec![30f64.log10(), 150f64.log10(), 600f64.log10()]);
        let (l30, l150, l600) = (centres[0], centres[1], centres[2]);
        let want = [
            l30 - (l150 - l30) / 2.0,
            (l30 + l150) / 2.0,
            (l150 + l600) / 2.0,
            l600 + (l600 - l150) / 2.0,
        ];
        for (e, w) in edges.iter().zip(want) {
            assert!((e - w).abs() < 1e-15, "{edges:?}");
        }
        // Linear, text, or a value ≤ 0: equal cells at 0, 1, 2.
        let equal = (
            vec![0.0, 1.0, 2.0],
            vec![-0.5, 0.5, 1.5, 2.5],
            Scale::Linear,
        );
        assert_eq!(cell_layout(3, &[1.0, 2.0, 3.0], Scale::Linear), equal);
        assert_eq!(cell_layout(3, &[], Scale::Log), equal);
        assert_eq!(cell_layout(3, &[0.0, 10.0, 100.0], Scale::Log), equal);
        assert_eq!(
            cell_layout(1, &[5.0], Scale::Log),
            (vec![0.0], vec![-0.5, 0.5], Scale::Linear)
        );
        // The SVG says so, and the ticks keep the values' text.
        let h = Heatmap {
            x_numbers: vec![30.0, 150.0, 600.0],
            x_scale: Scale::Log,
            ..sample()
        };
        let svg = h.to_svg(900, 650).unwrap();
        assert!(has_text(&svg, "eta [-] (log scale)"), "{svg}");
        assert!(has_text(&svg, "150") && !has_text(&svg, "mass factor [-] (log scale)"));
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
        assert_eq!(svg_texts(&svg).iter().filter(|t| *t == "0.5").count(), 2);
    }
}
