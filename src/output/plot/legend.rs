//! The legend of a line plot, drawn in a panel of its own to the right of
//! the plotting area, so it never covers data: one entry per line (its
//! glyph: a line sample, solid or dashed, with the band's shade, an error
//! bar or a point marker), per marker line and note, each text wrapped to
//! the panel's width.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{PlotError, wrap_label};

/// A point marker of a series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) enum Marker {
    /// No marker.
    #[default]
    None,
    /// A filled dot.
    Dot,
    /// An open ring (e.g. a point on the Pareto front).
    Ring,
}

/// How a legend entry shows what it names.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Glyph {
    /// Colour of every part.
    pub(crate) colour: RGBColor,
    /// A line sample of this stroke width (0: none).
    pub(crate) line_width: u32,
    /// The line sample dashed.
    pub(crate) dashed: bool,
    /// A light shade behind it (the series has a band).
    pub(crate) band: bool,
    /// A vertical error bar across it.
    pub(crate) bar: bool,
    /// A point marker in its middle.
    pub(crate) marker: Marker,
    /// A cross (where a line leaves the frame).
    pub(crate) cross: bool,
}

impl Glyph {
    /// A line sample of `width` px in `colour`.
    pub(crate) fn line(colour: RGBColor, width: u32) -> Self {
        Self {
            colour,
            line_width: width,
            dashed: false,
            band: false,
            bar: false,
            marker: Marker::None,
            cross: false,
        }
    }
}

/// One legend entry: a glyph (None: a note of text only) and its text.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Entry {
    /// What it shows.
    pub(crate) glyph: Option<Glyph>,
    /// Its text.
    pub(crate) text: String,
}

/// Pixels per character of the 12 px legend text (an upper estimate).
const CHAR_PX: u32 = 7;
/// Pixels left of the text: the glyph and the gaps around it.
const TEXT_X: u32 = 38;
/// The panel's narrowest and widest.
const MIN_WIDTH: u32 = 150;
const MAX_WIDTH: u32 = 270;
/// Height of a text line, and the gap between entries.
const LINE_PX: i32 = 15;
const GAP_PX: i32 = 6;
/// Where the first entry starts (below the plot's caption).
const TOP_PX: i32 = 44;

/// The width of the legend panel of a plot `width` px wide: room for the
/// longest text (up to [`MAX_WIDTH`], at most a third of the plot; longer
/// texts are wrapped), 0 without entries.
pub(crate) fn panel_width(entries: &[Entry], width: u32) -> u32 {
    let Some(chars) = entries.iter().map(|e| e.text.chars().count()).max() else {
        return 0;
    };
    let want = (CHAR_PX * chars as u32 + TEXT_X + 12).clamp(MIN_WIDTH, MAX_WIDTH);
    want.min(width / 3)
}

fn draw_glyph(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    glyph: &Glyph,
    (x, y): (i32, i32),
) -> Result<(), PlotError> {
    let err = |e: DrawingAreaErrorKind<_>| PlotError::Draw(e.to_string());
    let c = glyph.colour;
    let style = ShapeStyle::from(&c).stroke_width(glyph.line_width.max(1));
    if glyph.band {
        area.draw(&Rectangle::new(
            [(x, y - 5), (x + 20, y + 5)],
            c.mix(0.2).filled(),
        ))
        .map_err(err)?;
    }
    if glyph.line_width > 0 {
        if glyph.dashed {
            area.draw(&DashedPathElement::new(
                vec![(x, y), (x + 20, y)],
                5,
                3,
                style,
            ))
            .map_err(err)?;
        } else {
            area.draw(&PathElement::new(vec![(x, y), (x + 20, y)], style))
                .map_err(err)?;
        }
    }
    if glyph.bar {
        area.draw(&PathElement::new(
            vec![(x + 10, y - 6), (x + 10, y + 6)],
            style,
        ))
        .map_err(err)?;
    }
    match glyph.marker {
        Marker::None => {}
        Marker::Dot => area
            .draw(&Circle::new((x + 10, y), 4, c.filled()))
            .map_err(err)?,
        Marker::Ring => area
            .draw(&Circle::new(
                (x + 10, y),
                6,
                ShapeStyle::from(&c).stroke_width(2),
            ))
            .map_err(err)?,
    }
    if glyph.cross {
        area.draw(&Cross::new(
            (x + 10, y),
            6,
            ShapeStyle::from(&c).stroke_width(2),
        ))
        .map_err(err)?;
    }
    Ok(())
}

/// Draw `entries` into `area` (the panel right of the plot), top down
/// inside a thin frame.
pub(crate) fn draw(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    entries: &[Entry],
) -> Result<(), PlotError> {
    if entries.is_empty() {
        return Ok(());
    }
    let err = |e: DrawingAreaErrorKind<_>| PlotError::Draw(e.to_string());
    let (width, _) = area.dim_in_pixel();
    let chars = (width.saturating_sub(TEXT_X + 12) / CHAR_PX).max(8) as usize;
    let mut y = TOP_PX;
    let mut placed = Vec::new();
    for entry in entries {
        let lines = wrap_label(&entry.text, chars);
        placed.push((entry, y, lines.clone()));
        y += LINE_PX * lines.len() as i32 + GAP_PX;
    }
    area.draw(&Rectangle::new(
        [(4, TOP_PX - 12), (width as i32 - 6, y - GAP_PX + 6)],
        ShapeStyle::from(&BLACK.mix(0.6)).stroke_width(1),
    ))
    .map_err(err)?;
    for (entry, top, lines) in placed {
        if let Some(glyph) = &entry.glyph {
            draw_glyph(area, glyph, (12, top))?;
        }
        for (k, line) in lines.iter().enumerate() {
            area.draw(&Text::new(
                line.clone(),
                (TEXT_X as i32, top + LINE_PX * k as i32),
                ("sans-serif", 12)
                    .into_font()
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(err)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_panel_fits_the_longest_text_within_its_bounds() {
        let entry = |t: &str| Entry {
            glyph: None,
            text: t.into(),
        };
        assert_eq!(panel_width(&[], 900), 0);
        // Short texts: the narrowest panel.
        assert_eq!(panel_width(&[entry("ff")], 900), MIN_WIDTH);
        // 20 characters: 7 · 20 + 38 + 12 = 190.
        assert_eq!(
            panel_width(&[entry("ff"), entry(&"a".repeat(20))], 900),
            190
        );
        // A long note is wrapped in the widest panel.
        assert_eq!(panel_width(&[entry(&"a ".repeat(60))], 900), MAX_WIDTH);
        // Never more than a third of the plot.
        assert_eq!(panel_width(&[entry(&"a".repeat(40))], 600), 200);
    }
}
