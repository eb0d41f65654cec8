//! Fonts, colours and markers shared by every figure.
//!
//! Colours are chosen so that they stay apart when printed in grey: each series differs in
//! lightness (checked by a test) and, for lines and points, also in marker shape.

use plotters::coord::types::RangedCoordf64;
use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters_backend::{BackendCoord, DrawingErrorKind};
use std::sync::Once;

/// The font family name the figures ask for; DejaVu Sans is registered under it.
pub(crate) const FONT: &str = "sans-serif";

/// DejaVu Sans (Bitstream Vera licence, `fonts/DejaVu-LICENSE.txt`), embedded so that rendering
/// never depends on the fonts of the machine it runs on.
static DEJAVU_SANS: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Registers the embedded font with plotters (once per process).
pub(crate) fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded bytes are a valid TrueType file (a test renders text with it), so a
        // failure here can only mean a corrupted build; figures would then fail with a clear
        // "font unavailable" drawing error rather than panic.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU_SANS);
    });
}

/// A text style of the figure font at `size` px.
pub(crate) fn text(size: f64) -> TextStyle<'static> {
    (FONT, size).into_font().color(&INK)
}

/// Near-black used for text, axes and the PKB prototypes.
pub(crate) const INK: RGBColor = RGBColor(0x1a, 0x1a, 0x1a);
/// Light grey for guides (learning-event lines, the 0.5 baseline).
pub(crate) const GUIDE: RGBColor = RGBColor(0xa0, 0xa0, 0xa0);
/// Red-brown used for the error-zone stop (also dark enough to read in grey).
pub(crate) const ALERT: RGBColor = RGBColor(0x9e, 0x1b, 0x1b);

/// Colours of the six F/T components `[fx, fy, fz, mx, my, mz]`.
///
/// Grey levels (0.299 R + 0.587 G + 0.114 B): fx 26, fy 100, fz 169 and mx 78, my 126, mz 214,
/// so each panel of three (forces or moments) spans dark, medium and light, and all six differ.
pub(crate) const COMPONENT_COLOURS: [RGBColor; 6] = [
    RGBColor(0x0a, 0x1a, 0x40),
    RGBColor(0xd0, 0x3a, 0x20),
    RGBColor(0xf0, 0xa0, 0x20),
    RGBColor(0x7b, 0x2a, 0x8f),
    RGBColor(0x3a, 0x9f, 0x8a),
    RGBColor(0xb8, 0xe0, 0xf0),
];

/// Component names with units for legends.
pub(crate) const COMPONENT_LABELS: [&str; 6] = ["fx (N)", "fy (N)", "fz (N)", "mx (N m)", "my (N m)", "mz (N m)"];

/// Grey level of a colour, 0-255 (ITU-R BT.601 luma).
#[cfg(test)]
pub(crate) fn grey_level(c: RGBColor) -> f64 {
    0.299 * f64::from(c.0) + 0.587 * f64::from(c.1) + 0.114 * f64::from(c.2)
}

/// A marker shape for points and legends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Marker {
    /// Filled circle.
    Dot,
    /// Hollow circle.
    Ring,
    /// Filled triangle.
    Triangle,
    /// Hollow square.
    Square,
    /// Diagonal cross.
    Cross,
    /// Filled square.
    Block,
}

/// Marker shapes in the order series use them.
pub(crate) const MARKERS: [Marker; 6] =
    [Marker::Dot, Marker::Triangle, Marker::Square, Marker::Cross, Marker::Ring, Marker::Block];

/// Series styles for the motions (12), used by the learned-pattern scatter: lightness and shape
/// both vary so that a printout in grey still separates them.
pub(crate) fn motion_style(index: usize) -> (RGBColor, Marker) {
    const SHADES: [RGBColor; 4] = [
        RGBColor(0x0a, 0x1a, 0x40),
        RGBColor(0xd0, 0x3a, 0x20),
        RGBColor(0x3a, 0x9f, 0x8a),
        RGBColor(0xe0, 0x90, 0x10),
    ];
    (SHADES[index % 4], MARKERS[(index / 2) % MARKERS.len()])
}

/// A marker at `c` (chart coordinates) of radius `size` px.
pub(crate) fn marker<C>(shape: Marker, c: C, size: i32, colour: RGBColor) -> MarkerElement<C> {
    MarkerElement { c, shape, size, colour }
}

/// A point marker element (plotters' own markers have one type each; this one has a shape).
pub(crate) struct MarkerElement<C> {
    c: C,
    shape: Marker,
    size: i32,
    colour: RGBColor,
}

impl<'a, C: 'a> PointCollection<'a, C> for &'a MarkerElement<C> {
    type Point = &'a C;
    type IntoIter = std::iter::Once<&'a C>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.c)
    }
}

impl<C, DB: DrawingBackend> Drawable<DB> for MarkerElement<C> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut points: I,
        backend: &mut DB,
        _parent_dim: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = points.next() else { return Ok(()) };
        let s = self.size;
        let filled = self.colour.filled();
        let stroke = self.colour.stroke_width(2);
        match self.shape {
            Marker::Dot => backend.draw_circle((x, y), s as u32, &filled, true),
            Marker::Ring => backend.draw_circle((x, y), s as u32, &stroke, false),
            Marker::Square => backend.draw_rect((x - s, y - s), (x + s, y + s), &stroke, false),
            Marker::Block => backend.draw_rect((x - s, y - s), (x + s, y + s), &filled, true),
            Marker::Triangle => {
                let h = s + 1;
                backend.fill_polygon([(x, y - h), (x - h, y + h * 3 / 4), (x + h, y + h * 3 / 4)], &filled)
            }
            Marker::Cross => {
                backend.draw_line((x - s, y - s), (x + s, y + s), &stroke)?;
                backend.draw_line((x - s, y + s), (x + s, y - s), &stroke)
            }
        }
    }
}

/// What a legend entry shows beside its text.
#[derive(Debug, Clone, Copy)]
pub(crate) enum LegendMark {
    /// A filled box.
    Swatch(RGBColor),
    /// A line with a marker on it.
    Line(RGBColor, Marker),
    /// A marker alone, of the given radius.
    Point(RGBColor, Marker, i32),
}

/// Draws a legend as rows of entries, left to right from `x0`, wrapping at the right edge of
/// `area` (pixel coordinates, `y` is the centre of the first row). Returns the y of the last row.
pub(crate) fn draw_legend_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    entries: &[(LegendMark, String)],
    x0: i32,
    y: i32,
) -> Result<i32, String> {
    let style = text(14.0);
    let width = area.dim_in_pixel().0 as i32;
    let (mut x, mut y) = (x0, y);
    for (mark, label) in entries {
        let (w, _) = area.estimate_text_size(label, &style).map_err(de)?;
        let advance = 28 + w as i32 + 22;
        if x > x0 && x + advance > width - 10 {
            x = x0;
            y += 22;
        }
        draw_legend_mark(area, *mark, x, y)?;
        area.draw(&Text::new(label.clone(), (x + 28, y), style.clone().pos(Pos::new(HPos::Left, VPos::Center))))
            .map_err(de)?;
        x += advance;
    }
    Ok(y)
}

fn draw_legend_mark<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    mark: LegendMark,
    x: i32,
    y: i32,
) -> Result<(), String> {
    match mark {
        LegendMark::Swatch(c) => {
            area.draw(&Rectangle::new([(x, y - 7), (x + 20, y + 7)], c.filled())).map_err(de)?;
            area.draw(&Rectangle::new([(x, y - 7), (x + 20, y + 7)], INK.stroke_width(1))).map_err(de)
        }
        LegendMark::Line(c, m) => {
            area.draw(&PathElement::new(vec![(x, y), (x + 22, y)], c.stroke_width(2))).map_err(de)?;
            area.draw(&marker(m, (x + 11, y), 4, c)).map_err(de)
        }
        LegendMark::Point(c, m, s) => area.draw(&marker(m, (x + 11, y), s, c)).map_err(de),
    }
}

/// A tick label with `decimals` decimals, never "-0.0".
pub(crate) fn tick(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// Maps any drawing error to its message.
pub(crate) fn de<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// The 2-D chart type every figure uses.
pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn component_colours_differ_in_grey() {
        let g: Vec<f64> = COMPONENT_COLOURS.iter().map(|c| grey_level(*c)).collect();
        for i in 0..6 {
            for j in 0..i {
                assert!((g[i] - g[j]).abs() >= 20.0, "{i} {j}: {g:?}");
            }
        }
        // Within each panel of three (forces, moments) the steps are larger.
        for p in [0, 3] {
            for i in p..p + 3 {
                for j in p..i {
                    assert!((g[i] - g[j]).abs() >= 45.0, "{i} {j}: {g:?}");
                }
            }
        }
    }

    #[test]
    fn ticks_have_no_negative_zero() {
        assert_eq!(tick(-1e-17, 1), "0.0");
        assert_eq!(tick(-0.25, 1), "-0.2");
        assert_eq!(tick(12.0, 0), "12");
    }

    #[test]
    fn motion_styles_are_distinct() {
        let styles: Vec<_> = (0..12).map(motion_style).collect();
        for i in 0..12 {
            for j in 0..i {
                assert_ne!(styles[i], styles[j], "{i} {j}");
            }
        }
    }
}
