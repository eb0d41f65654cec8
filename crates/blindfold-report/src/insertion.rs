//! One insertion (the paper's Figs. 10 and 11): force and moment traces over the motion steps,
//! and under them the motion commanded at each step.

use crate::style::{
    ALERT, COMPONENT_COLOURS, COMPONENT_LABELS, GUIDE, INK, LegendMark, Marker, de, draw_legend_row, marker, text, tick,
};
use blindfold_core::motion::PrimitiveMotion;
use blindfold_core::record::{InsertionRecord, Outcome, Zone};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Colour of linear alignment bars (above the axis).
const LINEAR: RGBColor = RGBColor(0x0a, 0x1a, 0x40);
/// Colour of angular alignment bars (below the axis).
const ANGULAR: RGBColor = RGBColor(0xf0, 0xa0, 0x20);
/// Colour of learning-event markers.
const LEARNED: RGBColor = RGBColor(0x1b, 0x7a, 0x3a);
/// The note written beside an error-zone stop in the motion panel.
pub(crate) const STOP_NOTE: &str = "stopped: error zone";
/// Marker per axis of a panel (x, y, z), so traces separate in grey as well.
const TRACE_MARKERS: [Marker; 3] = [Marker::Dot, Marker::Triangle, Marker::Square];

/// Height of a motion's bar in the motion panel: linear motions above the axis (X+ 1 ... Z+ 5),
/// Z- on the axis (0), angular motions below (Rx+ -1 ... Rz- -6).
pub(crate) fn motion_level(m: PrimitiveMotion) -> i32 {
    let i = m.index() as i32;
    match m {
        PrimitiveMotion::ZMinus => 0,
        _ if m.axis().is_linear() => i + 1,
        _ => -(i - 5),
    }
}

/// The motion drawn at `level` (inverse of [`motion_level`]).
pub(crate) fn level_name(level: i32) -> &'static str {
    let index = match level {
        1..=5 => level - 1,
        0 => 5,
        -6..=-1 => 5 - level,
        _ => return "",
    };
    PrimitiveMotion::ALL[index as usize].name()
}

/// Steps where the insertion stopped in the error zone (the error-zone steps of the trace, or
/// the last step when the outcome says so but no step is marked).
pub(crate) fn error_steps(ins: &InsertionRecord) -> Vec<usize> {
    let mut steps: Vec<usize> = ins.trace.iter().filter(|s| s.zone == Zone::Error).map(|s| s.step).collect();
    if steps.is_empty() && matches!(ins.outcome, Outcome::ErrorZone { .. }) {
        steps.extend(ins.trace.last().map(|s| s.step));
    }
    steps
}

/// A short description of an outcome: its `Display`, one wording for the CLI and the report.
pub(crate) fn outcome_text(o: &Outcome) -> String {
    o.to_string()
}

/// The title of an insertion figure.
pub(crate) fn insertion_title(ins: &InsertionRecord) -> String {
    format!(
        "Insertion {} ({}, offset {:.2}, {:.2} mm, {:.1} deg, learning {})",
        ins.index,
        ins.geometry,
        ins.offset_mm[0],
        ins.offset_mm[1],
        ins.offset_deg,
        if ins.learning { "ON" } else { "OFF" }
    )
}

/// The six component traces: the reading before each step at x = step, and the reading after
/// the last motion at x = last step + 1.
pub(crate) fn traces(ins: &InsertionRecord) -> [Vec<(f64, f64)>; 6] {
    let mut out: [Vec<(f64, f64)>; 6] = Default::default();
    let mut push = |x: f64, c: [f64; 6]| {
        for (k, v) in c.into_iter().enumerate() {
            if v.is_finite() {
                out[k].push((x, v));
            }
        }
    };
    for s in &ins.trace {
        push(s.step as f64, s.wrench_before.components());
    }
    if let Some(last) = ins.trace.last()
        && let Some(w) = last.wrench_after
    {
        push(last.step as f64 + 1.0, w.components());
    }
    out
}

fn value_range<'a>(series: impl Iterator<Item = &'a Vec<(f64, f64)>>) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for s in series {
        for (_, v) in s {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    if hi - lo < 1e-9 {
        return (-1.0, 1.0);
    }
    let pad = 0.08 * (hi - lo);
    (lo - pad, hi + pad)
}

/// How densely the steps of an insertion lie on the figure, and what is thinned because of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Density {
    /// A trace marker every this many steps (1: at every step).
    pub marker_stride: usize,
    /// Steps per bin of the motion strips; 0 when every step gets its own bar.
    pub bin: usize,
}

/// Fewest pixels a step needs for a bar and a marker of its own.
const MIN_STEP_PX: f64 = 8.0;
/// At most this many markers per trace on a dense figure (enough to tell the lines apart).
const DENSE_MARKERS: usize = 30;
/// Narrowest bin of the motion strips, pixels.
const MIN_BIN_PX: f64 = 4.0;

impl Density {
    /// For `n_steps` steps on a plot `plot_px` pixels wide.
    pub(crate) fn of(n_steps: usize, plot_px: f64) -> Density {
        let px_per_step = plot_px / (n_steps as f64 + 1.6);
        if px_per_step >= MIN_STEP_PX {
            return Density { marker_stride: 1, bin: 0 };
        }
        Density {
            marker_stride: (n_steps + 1).div_ceil(DENSE_MARKERS).max(1),
            bin: (MIN_BIN_PX / px_per_step).ceil().max(1.0) as usize,
        }
    }

    /// Whether the steps are too close for a bar and a marker each.
    pub(crate) fn dense(&self) -> bool {
        self.bin > 0
    }
}

/// Runs of the motion panel on a dense figure: `(level, first step, last step)` for each motion,
/// covering the bins of `bin` steps in which it was commanded, consecutive bins merged.
pub(crate) fn motion_strips(ins: &InsertionRecord, bin: usize) -> Vec<(i32, usize, usize)> {
    let bin = bin.max(1);
    let mut strips: Vec<(i32, usize, usize)> = Vec::new();
    for m in PrimitiveMotion::ALL {
        let level = motion_level(m);
        let mut bins: Vec<usize> = ins.trace.iter().filter(|s| s.motion == Some(m)).map(|s| s.step / bin).collect();
        bins.dedup();
        let mut run: Option<(usize, usize)> = None;
        for b in bins {
            run = match run {
                Some((first, last)) if b == last + 1 => Some((first, b)),
                Some((first, last)) => {
                    strips.push((level, first * bin, last * bin + bin - 1));
                    Some((b, b))
                }
                None => Some((b, b)),
            };
        }
        if let Some((first, last)) = run {
            strips.push((level, first * bin, last * bin + bin - 1));
        }
    }
    strips
}

/// Draws the insertion figure.
pub(crate) fn draw_insertion<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    ins: &InsertionRecord,
) -> Result<(), String> {
    let area = root.titled(&insertion_title(ins), text(19.0)).map_err(de)?;
    let n_steps = ins.trace.last().map_or(1, |s| s.step + 1).max(1);
    // The plot spans the width less the margins (10, 24) and the value labels (70).
    let density = Density::of(n_steps, (area.dim_in_pixel().0 as f64 - 104.0).max(1.0));
    let (head, body) = area.split_vertically(if density.dense() { 88 } else { 70 });

    let learned_steps: Vec<usize> = ins.trace.iter().filter(|s| s.learned).map(|s| s.step).collect();
    let error_steps = error_steps(ins);
    let summary = format!(
        "{}: {} alignment / {} total motions, {} new pattern{}{}",
        outcome_text(&ins.outcome),
        ins.alignment_motions,
        ins.total_motions,
        ins.new_patterns,
        if ins.new_patterns == 1 { "" } else { "s" },
        if ins.learned_motions.is_empty() {
            String::new()
        } else {
            format!(" ({})", ins.learned_motions.iter().map(|m| m.name()).collect::<Vec<_>>().join(", "))
        }
    );
    head.draw(&Text::new(summary, (90, 0), text(15.0))).map_err(de)?;
    let mut entries: Vec<(LegendMark, String)> = (0..6)
        .map(|k| (LegendMark::Line(COMPONENT_COLOURS[k], TRACE_MARKERS[k % 3]), COMPONENT_LABELS[k].to_string()))
        .collect();
    entries.push((LegendMark::Swatch(LINEAR), "linear motion".into()));
    entries.push((LegendMark::Swatch(ANGULAR), "angular motion".into()));
    entries.push((LegendMark::Point(INK, Marker::Dot, 3), "Z- step".into()));
    entries.push((LegendMark::Point(LEARNED, Marker::Triangle, 6), "learned".into()));
    entries.push((LegendMark::Point(ALERT, Marker::Cross, 6), "error-zone stop".into()));
    draw_legend_row(&head, &entries, 90, 32)?;

    if density.dense() {
        let note = format!(
            "{n_steps} steps: trace markers every {} steps; motion strips in bins of {} step{}",
            density.marker_stride,
            density.bin,
            if density.bin == 1 { "" } else { "s" }
        );
        head.draw(&Text::new(note, (90, 66), text(13.0))).map_err(de)?;
    }
    let x_range = -0.8..n_steps as f64 + 0.8;
    let traces = traces(ins);
    let (force_panel, rest) = body.split_vertically((body.dim_in_pixel().1 as f64 * 0.34) as u32);
    let (moment_panel, motion_panel) = rest.split_vertically((rest.dim_in_pixel().1 as f64 * 0.45) as u32);

    for (panel, first, unit, what) in [(&force_panel, 0usize, "N", "force"), (&moment_panel, 3usize, "N m", "moment")] {
        let (lo, hi) = value_range(traces[first..first + 3].iter());
        let mut chart = ChartBuilder::on(panel)
            .margin_left(10)
            .margin_right(24)
            .margin_top(6)
            .x_label_area_size(22)
            .y_label_area_size(70)
            .build_cartesian_2d(x_range.clone(), lo..hi)
            .map_err(de)?;
        chart
            .configure_mesh()
            .x_labels(12)
            .y_labels(6)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| tick(*v, if hi - lo < 3.0 { 2 } else { 1 }))
            .y_desc(format!("{what} ({unit})"))
            .label_style(text(12.0))
            .axis_desc_style(text(14.0))
            .light_line_style(RGBColor(0xf0, 0xf0, 0xf0))
            .bold_line_style(RGBColor(0xe0, 0xe0, 0xe0))
            .draw()
            .map_err(de)?;
        for &s in &learned_steps {
            chart.draw_series(LineSeries::new([(s as f64, lo), (s as f64, hi)], GUIDE.stroke_width(1))).map_err(de)?;
        }
        for &s in &error_steps {
            chart.draw_series(LineSeries::new([(s as f64, lo), (s as f64, hi)], ALERT.stroke_width(2))).map_err(de)?;
        }
        chart.draw_series(LineSeries::new([(x_range.start, 0.0), (x_range.end, 0.0)], GUIDE)).map_err(de)?;
        for k in first..first + 3 {
            let colour = COMPONENT_COLOURS[k];
            let width = if density.dense() { 1 } else { 2 };
            chart.draw_series(LineSeries::new(traces[k].iter().copied(), colour.stroke_width(width))).map_err(de)?;
            // Every step keeps its point on the line; the markers that tell the lines apart in
            // grey are thinned to one every `marker_stride` steps, staggered per component.
            let shape = TRACE_MARKERS[k % 3];
            let stride = density.marker_stride;
            let offset = stride * (k % 3) / 3;
            chart
                .draw_series(traces[k].iter().skip(offset).step_by(stride).map(|&p| marker(shape, p, 3, colour)))
                .map_err(de)?;
        }
    }

    let mut chart = ChartBuilder::on(&motion_panel)
        .margin_left(10)
        .margin_right(24)
        .margin_top(6)
        .margin_bottom(4)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x_range.clone(), -7.0..7.0)
        .map_err(de)?;
    chart
        .configure_mesh()
        .x_labels(12)
        .y_labels(15)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v: &f64| {
            if (v - v.round()).abs() < 1e-6 { level_name(v.round() as i32).to_string() } else { String::new() }
        })
        .x_desc("motion step")
        .y_desc("motion commanded")
        .label_style(text(12.0))
        .axis_desc_style(text(14.0))
        .disable_y_mesh()
        .light_line_style(RGBColor(0xf0, 0xf0, 0xf0))
        .bold_line_style(RGBColor(0xe0, 0xe0, 0xe0))
        .draw()
        .map_err(de)?;
    chart.draw_series(LineSeries::new([(x_range.start, 0.0), (x_range.end, 0.0)], INK.stroke_width(1))).map_err(de)?;
    for &s in &learned_steps {
        chart.draw_series(LineSeries::new([(s as f64, -7.0), (s as f64, 7.0)], GUIDE.stroke_width(1))).map_err(de)?;
    }
    if density.dense() {
        // One bar per step would be bars a pixel or two wide, a solid band: instead each motion
        // gets a strip on its own level over the bins of `bin` steps where it was commanded, so a
        // run or an alternation (Y+ Y- Y+ ...) reads as one strip per motion.
        for (level, from, to) in motion_strips(ins, density.bin) {
            let colour = match level {
                0 => INK,
                l if l > 0 => LINEAR,
                _ => ANGULAR,
            };
            let (x0, x1) = (from as f64 - 0.5, to as f64 + 0.5);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, f64::from(level) + 0.3), (x1, f64::from(level) - 0.3)],
                    colour.filled(),
                )))
                .map_err(de)?;
        }
    } else {
        let half = 0.38;
        let bars = ins.trace.iter().filter_map(|s| s.motion.map(|m| (s.step as f64, motion_level(m))));
        chart
            .draw_series(bars.clone().filter(|(_, l)| *l != 0).map(|(x, l)| {
                let colour = if l > 0 { LINEAR } else { ANGULAR };
                let (top, bottom) = if l > 0 { (f64::from(l), 0.0) } else { (0.0, f64::from(l)) };
                Rectangle::new([(x - half, top), (x + half, bottom)], colour.filled())
            }))
            .map_err(de)?;
        chart
            .draw_series(bars.filter(|(_, l)| *l == 0).map(|(x, _)| Circle::new((x, 0.0), 2, INK.filled())))
            .map_err(de)?;
    }
    chart
        .draw_series(learned_steps.iter().map(|&s| marker(Marker::Triangle, (s as f64, 6.0), 6, LEARNED)))
        .map_err(de)?;
    for &s in &error_steps {
        chart.draw_series(std::iter::once(marker(Marker::Cross, (s as f64, 0.0), 8, ALERT))).map_err(de)?;
        let right = (s as f64) > n_steps as f64 * 0.6;
        let (anchor, dx) = if right { (HPos::Right, -1.0) } else { (HPos::Left, 1.0) };
        chart
            .draw_series(std::iter::once(Text::new(
                STOP_NOTE.to_string(),
                (s as f64 + dx, -5.0),
                text(13.0).color(&ALERT).pos(Pos::new(anchor, VPos::Center)),
            )))
            .map_err(de)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motion_levels_round_trip_and_split_linear_from_angular() {
        for m in PrimitiveMotion::ALL {
            let l = motion_level(m);
            assert_eq!(level_name(l), m.name());
            if m == PrimitiveMotion::ZMinus {
                assert_eq!(l, 0);
            } else if m.axis().is_linear() {
                assert!(l > 0, "{m}");
            } else {
                assert!(l < 0, "{m}");
            }
        }
        assert_eq!(level_name(7), "");
    }

    #[test]
    fn density_thins_only_when_a_step_has_too_few_pixels() {
        assert_eq!(Density::of(60, 896.0), Density { marker_stride: 1, bin: 0 });
        let d = Density::of(300, 896.0);
        assert!(d.dense());
        assert_eq!(d.marker_stride, 11, "301 points, at most 30 markers");
        assert_eq!(d.bin, 2, "about 3 px a step, bins of at least 4 px");
    }

    #[test]
    fn motion_strips_merge_runs_and_alternations() {
        let mut ins = crate::sample::sample_campaign().insertions.remove(0);
        let template = ins.trace[0].clone();
        ins.trace = (0..10)
            .map(|k| {
                let mut s = template.clone();
                s.step = k;
                s.motion = Some(match k {
                    0..=3 => PrimitiveMotion::ZMinus,
                    _ if k % 2 == 0 => PrimitiveMotion::YPlus,
                    _ => PrimitiveMotion::YMinus,
                });
                s
            })
            .collect();
        let y_plus = motion_level(PrimitiveMotion::YPlus);
        let y_minus = motion_level(PrimitiveMotion::YMinus);
        let mut strips = motion_strips(&ins, 2);
        strips.sort();
        let mut expected = vec![(0, 0, 3), (y_plus, 4, 9), (y_minus, 4, 9)];
        expected.sort();
        assert_eq!(strips, expected);
        // Bins of one step keep the alternation's gaps.
        assert_eq!(motion_strips(&ins, 1).iter().filter(|s| s.0 == y_plus).count(), 3);
    }
}
