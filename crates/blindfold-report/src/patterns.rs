//! Pattern columns (the paper's Figs. 7 and 12): one column per pattern, six bars per column
//! rising from 0.5 (zero) for positive components and falling for negative ones.

use crate::style::{COMPONENT_COLOURS, GUIDE, INK, LegendMark, de, draw_legend_row, text, tick};
use blindfold_core::motion::PrimitiveMotion;
use blindfold_core::record::{PatternRecord, Provenance};
use blindfold_core::wrench::COMPONENT_NAMES;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A group of columns sharing a label at the top (a motion).
#[derive(Debug, Clone)]
pub(crate) struct ColumnGroup {
    /// Label over the group.
    pub label: String,
    /// Label used when the group is too narrow for `label`.
    pub short: String,
    /// The patterns and the caption under each.
    pub columns: Vec<([f64; 6], String)>,
}

/// The PKB as groups: one column per pattern, labelled with its motion, captioned 1..n.
pub(crate) fn pkb_groups(pkb: &[PatternRecord]) -> Vec<ColumnGroup> {
    pkb.iter()
        .enumerate()
        .map(|(i, p)| ColumnGroup {
            label: p.motion.name().to_string(),
            short: p.motion.name().to_string(),
            columns: vec![(p.pattern, format!("{}", i + 1))],
        })
        .collect()
}

/// Learned patterns grouped by motion (PKB order), each group in learning order, each column
/// captioned with the insertion that learned it.
pub(crate) fn learned_groups(learned: &[PatternRecord]) -> Vec<ColumnGroup> {
    PrimitiveMotion::ALL
        .iter()
        .filter_map(|m| {
            let columns: Vec<([f64; 6], String)> = learned
                .iter()
                .filter(|p| p.motion == *m)
                .map(|p| {
                    let caption = match &p.provenance {
                        Provenance::Learned { insertion, .. } => format!("{insertion}"),
                        Provenance::Pkb => "PKB".to_string(),
                    };
                    (p.pattern, caption)
                })
                .collect();
            (!columns.is_empty()).then(|| ColumnGroup {
                label: format!("{} ({})", m.name(), columns.len()),
                short: m.name().to_string(),
                columns,
            })
        })
        .collect()
}

/// Half-height of the value axis around 0.5 that shows every component of `patterns`: the
/// largest deviation from 0.5 with a margin, rounded up to 0.05, 0.1, 0.2, 0.3 or 0.5. Real
/// patterns are often small (a few newtons of a ±15 lbf range); zooming keeps them readable,
/// and the PKB and learned figures share one scale when given the same patterns.
pub(crate) fn value_half_range<'a>(patterns: impl Iterator<Item = &'a [f64; 6]>) -> f64 {
    let dev = patterns.flat_map(|p| p.iter()).filter(|v| v.is_finite()).map(|v| (v - 0.5).abs()).fold(0.0, f64::max);
    [0.05, 0.1, 0.2, 0.3, 0.5].into_iter().find(|r| dev * 1.1 <= *r).unwrap_or(0.5)
}

/// Pixels of the figure's width outside the plotting area of a pattern-column chart: the margins
/// (10 left, 24 right) and the value axis' label area (70).
const CHART_FRAME_PX: f64 = 10.0 + 24.0 + 70.0;

/// Where a group goes on the column axis: its slot's width in column units and whether its full
/// label (with the count) is shown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Slot {
    pub width: f64,
    pub full_label: bool,
}

/// Slot of each group: as wide as its columns, or as its label (`label_px`: full and short label
/// widths in pixels) when that is wider, on a plot `plot_px` wide with `gap` units between groups
/// and half a gap at each end. Widening one slot narrows every column, so the scale is found by
/// iterating; the full label is dropped for the short one only when the full labels cannot all
/// be given room while columns keep at least half of their even share of the width.
pub(crate) fn group_slots(groups: &[ColumnGroup], label_px: &[(f64, f64)], plot_px: f64, gap: f64) -> Vec<Slot> {
    let n_columns: f64 = groups.iter().map(|g| g.columns.len() as f64).sum();
    let even_units = n_columns + gap * groups.len() as f64;
    let layout = |full: bool| {
        let mut units = even_units.max(1.0);
        let mut slots = Vec::new();
        for _ in 0..20 {
            let ppu = plot_px / units;
            slots = groups
                .iter()
                .zip(label_px)
                .map(|(g, (l, s))| {
                    let label = if full { *l } else { *s };
                    // A little air either side of the label (0.3 of a column).
                    Slot { width: (g.columns.len() as f64).max(label / ppu + 0.3), full_label: full }
                })
                .collect();
            let next = (slots.iter().map(|s| s.width).sum::<f64>() + gap * groups.len() as f64).max(1.0);
            if (next - units).abs() < 1e-6 {
                break;
            }
            units = next;
        }
        (slots, units)
    };
    let (slots, units) = layout(true);
    if units <= 2.0 * even_units.max(1.0) { slots } else { layout(false).0 }
}

/// Draws pattern columns with a title, a legend of the six components and axis labels; the
/// value axis spans `0.5 ± half_range`.
pub(crate) fn draw_pattern_columns<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_desc: &str,
    groups: &[ColumnGroup],
    empty_note: &str,
    half_range: f64,
) -> Result<(), String> {
    let r = half_range;
    let (lo, hi) = (0.5 - r, 0.5 + r);
    let area = root.titled(title, text(22.0)).map_err(de)?;
    let (legend, body) = area.split_vertically(34);
    let entries: Vec<(LegendMark, String)> =
        COMPONENT_NAMES.iter().zip(COMPONENT_COLOURS).map(|(n, c)| (LegendMark::Swatch(c), n.to_string())).collect();
    draw_legend_row(&legend, &entries, 90, 14)?;

    const GAP: f64 = 0.6;
    let label_size = if groups.len() > 14 { 11.0 } else { 15.0 };
    let label_style = text(label_size).pos(Pos::new(HPos::Center, VPos::Center));
    // Every column is one unit wide in every group; a group whose label is wider than its columns
    // gets a wider slot with its columns centred in it, so the last group (often a single
    // column) keeps its count instead of being cut to the short label at the plot's edge.
    let plot_px = (body.dim_in_pixel().0 as f64 - CHART_FRAME_PX).max(1.0);
    let label_px: Vec<(f64, f64)> = groups
        .iter()
        .map(|g| {
            let w = |s: &str| body.estimate_text_size(s, &label_style).map(|(w, _)| w as f64).map_err(de);
            Ok((w(&g.label)?, w(&g.short)?))
        })
        .collect::<Result<_, String>>()?;
    let slots = group_slots(groups, &label_px, plot_px, GAP);
    let mut starts = Vec::new();
    let mut x = 0.0;
    for (g, slot) in groups.iter().zip(&slots) {
        let first = x + (slot.width - g.columns.len() as f64) / 2.0;
        starts.push((first, first + g.columns.len() as f64, x, x + slot.width));
        x += slot.width + GAP;
    }
    let x_max = (x - GAP).max(1.0);
    let n_columns: usize = groups.iter().map(|g| g.columns.len()).sum();

    let mut chart = ChartBuilder::on(&body)
        .margin(10)
        .margin_right(24)
        .x_label_area_size(34)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.3..x_max + 0.3, lo - 0.16 * r..hi + 0.28 * r)
        .map_err(de)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_labels(11)
        .y_label_formatter(&|v| {
            if (lo - 1e-9..=hi + 1e-9).contains(v) { tick(*v, if r < 0.25 { 2 } else { 1 }) } else { String::new() }
        })
        .y_desc("scaled component (0.5 = zero; 0 and 1 = -15 and +15 lbf)")
        .x_desc(x_desc)
        .label_style(text(13.0))
        .axis_desc_style(text(15.0))
        .light_line_style(RGBColor(0xee, 0xee, 0xee))
        .bold_line_style(RGBColor(0xdd, 0xdd, 0xdd))
        .draw()
        .map_err(de)?;

    if n_columns == 0 {
        chart
            .draw_series(std::iter::once(Text::new(
                empty_note.to_string(),
                (x_max / 2.0, 0.5 + 0.3 * r),
                text(18.0).pos(Pos::new(HPos::Center, VPos::Center)),
            )))
            .map_err(de)?;
    }
    // The zero line.
    chart.draw_series(LineSeries::new([(-0.3, 0.5), (x_max + 0.3, 0.5)], INK.stroke_width(1))).map_err(de)?;

    const PAD: f64 = 0.1;
    const BAR: f64 = (1.0 - 2.0 * PAD) / 6.0;
    for (k, colour) in COMPONENT_COLOURS.iter().enumerate() {
        let bars = groups.iter().zip(&starts).flat_map(|(g, (first, ..))| {
            g.columns.iter().enumerate().map(move |(j, (pattern, _))| {
                let x0 = first + j as f64 + PAD + k as f64 * BAR;
                let v = if pattern[k].is_finite() { pattern[k].clamp(lo, hi) } else { 0.5 };
                let (top, bottom) = if v >= 0.5 { (v, 0.5) } else { (0.5, v) };
                Rectangle::new([(x0, top), (x0 + BAR * 0.85, bottom)], colour.filled())
            })
        });
        chart.draw_series(bars).map_err(de)?;
    }

    let px_per_column = plot_px / (x_max + 0.6);
    let caption_size = (px_per_column * 0.6).clamp(8.0, 14.0);
    let caption_style = text(caption_size).pos(Pos::new(HPos::Center, VPos::Center));
    for ((g, (first, _, slot_start, slot_end)), slot) in groups.iter().zip(&starts).zip(&slots) {
        chart
            .draw_series(std::iter::once(Text::new(
                if slot.full_label { g.label.clone() } else { g.short.clone() },
                ((slot_start + slot_end) / 2.0, hi + 0.15 * r),
                label_style.clone(),
            )))
            .map_err(de)?;
        chart
            .draw_series(g.columns.iter().enumerate().map(|(j, (_, caption))| {
                Text::new(caption.clone(), (first + j as f64 + 0.5, lo - 0.08 * r), caption_style.clone())
            }))
            .map_err(de)?;
        if *slot_end < x_max - 1e-9 {
            let sep = slot_end + GAP / 2.0;
            chart
                .draw_series(LineSeries::new([(sep, lo - 0.16 * r), (sep, hi + 0.28 * r)], GUIDE.stroke_width(1)))
                .map_err(de)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_range_zooms_on_small_patterns_and_caps_at_the_full_scale() {
        let small = [[0.55, 0.5, 0.47, 0.5, 0.5, 0.5]];
        assert_eq!(value_half_range(small.iter()), 0.1);
        let full = [[0.0, 1.0, 0.5, 0.5, 0.5, 0.5]];
        assert_eq!(value_half_range(full.iter()), 0.5);
        assert_eq!(value_half_range([[0.5; 6]].iter()), 0.05);
        assert_eq!(value_half_range(std::iter::empty()), 0.05);
    }

    #[test]
    fn a_group_narrower_than_its_label_gets_a_wider_slot() {
        let group = |n: usize, label: &str| ColumnGroup {
            label: label.to_string(),
            short: label.split(' ').next().unwrap_or("").to_string(),
            columns: vec![([0.5; 6], String::new()); n],
        };
        let groups = [group(16, "X+ (16)"), group(1, "Y- (1)")];
        // 60 px of label, 20 of short label, on 900 px.
        let slots = group_slots(&groups, &[(60.0, 20.0), (60.0, 20.0)], 900.0, 0.6);
        assert_eq!(slots[0].width, 16.0);
        assert!(slots.iter().all(|s| s.full_label));
        let units = slots.iter().map(|s| s.width).sum::<f64>() + 1.2;
        assert!(slots[1].width * 900.0 / units >= 60.0, "{slots:?}");
        // Labels that cannot all fit fall back to the short ones.
        let many: Vec<ColumnGroup> = (0..12).map(|_| group(1, "Rz- (1)")).collect();
        let slots = group_slots(&many, &[(400.0, 20.0); 12], 900.0, 0.6);
        assert!(slots.iter().all(|s| !s.full_label));
    }
}
