//! A heatmap: a metric over two axes, one cell per pair of axis values
//! (drawn as equal cells, so uneven values such as η = 30, 150, 600 stay
//! readable), each cell coloured on a viridis scale and labelled with its
//! value, a colour bar with tick values and the metric's name and unit,
//! and cells without a value drawn light grey with a cross and named in a
//! legend.

use plotters::coord::ranged1d::SegmentValue;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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

    /// Render to an SVG document of `width`×`height` pixels.
    pub(crate) fn to_svg(&self, width: u32, height: u32) -> Result<String, String> {
        let (nx, ny) = (self.x_ticks.len(), self.y_ticks.len());
        if nx == 0
            || ny == 0
            || self.values.len() != ny
            || self.values.iter().any(|r| r.len() != nx)
        {
            return Err(format!(
                "a heatmap needs {ny} rows of {nx} values (one per pair of axis values)"
            ));
        }
        let (lo, hi) = self
            .value_range()
            .ok_or_else(|| "no cell has a value to plot".to_string())?;
        let (bar_lo, bar_hi) = if hi > lo {
            (lo, hi)
        } else {
            (lo - 0.5, hi + 0.5)
        };
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
            let err = |e: DrawingAreaErrorKind<_>| e.to_string();
            root.fill(&WHITE).map_err(err)?;
            let (main, side) = root.split_horizontally(width.saturating_sub(170));
            let x_ticks = self.x_ticks.clone();
            let y_ticks = self.y_ticks.clone();
            let mut chart = ChartBuilder::on(&main)
                .caption(&self.title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(
                    (0..nx as i32).into_segmented(),
                    (0..ny as i32).into_segmented(),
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
            // The colour bar: a column of thin cells from the lowest to the
            // highest value, with the axis's ticks and the metric's name.
            let (bar_area, legend_area) = side.split_vertically(height.saturating_sub(70));
            let mut bar = ChartBuilder::on(&bar_area)
                .margin_top(40)
                .margin_bottom(52)
                .margin_right(60)
                .y_label_area_size(90)
                .build_cartesian_2d(0.0..1.0, bar_lo..bar_hi)
                .map_err(err)?;
            bar.configure_mesh()
                .disable_mesh()
                .disable_x_axis()
                .y_desc(&self.value_label)
                .y_labels(6)
                .draw()
                .map_err(err)?;
            const STEPS: usize = 64;
            let step = (bar_hi - bar_lo) / STEPS as f64;
            bar.draw_series((0..STEPS).map(|k| {
                let a = bar_lo + k as f64 * step;
                let t = (k as f64 + 0.5) / STEPS as f64;
                Rectangle::new([(0.0, a), (1.0, a + step)], colour_at(t).filled())
            }))
            .map_err(err)?;
            if self.has_missing() {
                legend_area
                    .draw(&Rectangle::new([(10, 10), (28, 28)], MISSING.filled()))
                    .map_err(err)?;
                legend_area
                    .draw(&Cross::new((19, 19), 6, BLACK.mix(0.5)))
                    .map_err(err)?;
                legend_area
                    .draw(&Text::new(
                        self.missing_label.clone(),
                        (34, 13),
                        ("sans-serif", 13),
                    ))
                    .map_err(err)?;
            }
            root.present().map_err(err)?;
        }
        Ok(svg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::plot::has_text;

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
        // Colour bar ticks: some value between the min and the max (e.g. 0.03).
        assert!(has_text(&svg, "0.03") || has_text(&svg, "0.030"), "{svg}");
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
        assert!(h.to_svg(900, 650).unwrap_err().contains("2 rows of 3"));
        let mut h = sample();
        h.values = vec![vec![None; 3]; 2];
        assert!(h.to_svg(900, 650).is_err());
    }
}
