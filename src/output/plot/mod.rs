//! SVG plots of a report (plotters' SVG backend; text is left to the
//! viewer's fonts, so nothing needs system fonts at build or run time).
//!
//! - [`line`]: line plots with per-point error bars, shaded bands, points
//!   with CI crosses, vertical markers, crosses and a frame that clips what
//!   leaves it;
//! - [`heatmap`]: a metric over two axes with a labelled colour scale;
//! - [`scale`]: when an axis is logarithmic, its ticks, and the compact
//!   text of numbers (`1e7`, `0.05`, `2.5e-4`);
//! - [`legend`]: the legend panel right of a line plot's data;
//! - [`pareto`]: the non-dominated points of an error–effort trade-off.
//!
//! Every plot has a title, axis labels (with units: the caller's text) and a
//! legend, outside the data area.

pub(crate) mod heatmap;
pub(crate) mod legend;
pub(crate) mod line;
pub(crate) mod pareto;
pub(crate) mod scale;

pub(crate) use heatmap::Heatmap;
pub(crate) use legend::Marker;
pub(crate) use line::{ErrorBar, LinePlot, Series, VerticalMarker, decimate};
pub(crate) use pareto::pareto_front;
pub(crate) use scale::{Scale, axis_scale, compact, metric_scale};

use plotters::style::RGBColor;

/// A plot of either kind, as the report writes them.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Plot {
    /// Lines against a numeric axis.
    Line(LinePlot),
    /// A metric over two axes.
    Heatmap(Heatmap),
}

/// Why a plot cannot be drawn.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub(crate) enum PlotError {
    /// A line plot with no finite point and no fixed frame.
    #[error("nothing finite to plot")]
    NothingFinite,
    /// A heatmap whose values do not form `rows` × `columns` cells.
    #[error("a heatmap needs {rows} rows of {columns} values (one per pair of axis values)")]
    HeatmapShape {
        /// The number of y ticks.
        rows: usize,
        /// The number of x ticks.
        columns: usize,
    },
    /// A heatmap with no value in any cell.
    #[error("no cell has a value to plot")]
    NoValue,
    /// plotters failed to draw (its message).
    #[error("{0}")]
    Draw(String),
}

impl Plot {
    /// Render to an SVG document of `width`×`height` pixels.
    pub(crate) fn to_svg(&self, width: u32, height: u32) -> Result<String, PlotError> {
        match self {
            Plot::Line(p) => p.to_svg(width, height),
            Plot::Heatmap(h) => h.to_svg(width, height),
        }
    }
}

/// Line colours, in order (matplotlib's "tab10").
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// `[lo, hi]` widened by 5 % of its span on each side (a span of zero
/// counts as 1e-9, so a single value still gets a range).
pub(crate) fn padded(lo: f64, hi: f64) -> (f64, f64) {
    let span = (hi - lo).abs().max(1e-9);
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// `label` in lines of at most `width` characters: broken at spaces, and a
/// word longer than a line after its `_` or `.` (or, failing those, cut).
pub(crate) fn wrap_label(label: &str, width: usize) -> Vec<String> {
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

/// The text elements of an SVG document, trimmed (plotters writes each
/// text on its own line between `<text …>` and `</text>`), with the
/// entities `&amp;`, `&lt;` and `&gt;` decoded.
#[cfg(test)]
pub(crate) fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|s| {
            let body = &s[s.find('>')? + 1..s.find("</text>")?];
            Some(
                body.trim()
                    .replace("&lt;", "<")
                    .replace("&gt;", ">")
                    .replace("&amp;", "&"),
            )
        })
        .collect()
}

/// Whether `text` reads in the SVG document's text elements joined by
/// spaces (a legend entry wrapped over lines).
#[cfg(test)]
pub(crate) fn has_words(svg: &str, text: &str) -> bool {
    svg_texts(svg).join(" ").contains(text)
}

/// Whether the SVG document has a text element reading exactly `text`.
#[cfg(test)]
pub(crate) fn has_text(svg: &str, text: &str) -> bool {
    svg_texts(svg).iter().any(|t| t == text)
}
