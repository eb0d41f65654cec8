//! The pattern space (the paper's Fig. 13): a 2-D principal-component projection of the 6-D
//! patterns, with the PKB prototypes as big markers and the learned patterns as small ones.

use crate::style::{GUIDE, INK, LegendMark, Marker, de, draw_legend_row, marker, motion_style, text, tick};
use blindfold_core::motion::PrimitiveMotion;
use blindfold_core::record::CampaignRecord;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A linear projection of the 6-D pattern space onto two principal axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Projection {
    /// Mean of the patterns the projection was fitted on.
    pub mean: [f64; 6],
    /// The two unit principal axes, largest variance first. The sign of each is fixed so that
    /// its largest-magnitude component is positive, which keeps the picture stable across runs.
    pub axes: [[f64; 6]; 2],
    /// Fraction of the total variance along each axis (0 when the patterns have none).
    pub explained: [f64; 2],
}

impl Projection {
    /// Principal-component analysis of `patterns` (non-finite patterns are ignored). With fewer
    /// than two distinct patterns, falls back to the `(fx, fy)` plane.
    pub fn fit(patterns: &[[f64; 6]]) -> Projection {
        let finite: Vec<&[f64; 6]> = patterns.iter().filter(|p| p.iter().all(|v| v.is_finite())).collect();
        let n = finite.len().max(1) as f64;
        let mut mean = [0.0; 6];
        for p in &finite {
            for k in 0..6 {
                mean[k] += p[k] / n;
            }
        }
        let mut cov = [[0.0; 6]; 6];
        for p in &finite {
            for i in 0..6 {
                for j in 0..6 {
                    cov[i][j] += (p[i] - mean[i]) * (p[j] - mean[j]) / n;
                }
            }
        }
        let total: f64 = (0..6).map(|i| cov[i][i]).sum();
        if total <= 1e-15 {
            let mut axes = [[0.0; 6]; 2];
            axes[0][0] = 1.0;
            axes[1][1] = 1.0;
            return Projection { mean, axes, explained: [0.0, 0.0] };
        }
        let (values, vectors) = jacobi_eigen(cov);
        let mut order: Vec<usize> = (0..6).collect();
        // Largest eigenvalue first; ties broken by index so the result is deterministic.
        order.sort_by(|&a, &b| values[b].total_cmp(&values[a]).then(a.cmp(&b)));
        let axis = |i: usize| {
            let mut v: [f64; 6] = std::array::from_fn(|k| vectors[k][order[i]]);
            let big = (0..6).max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()).then(b.cmp(&a))).unwrap_or(0);
            if v[big] < 0.0 {
                v.iter_mut().for_each(|x| *x = -*x);
            }
            v
        };
        Projection {
            mean,
            axes: [axis(0), axis(1)],
            explained: [values[order[0]].max(0.0) / total, values[order[1]].max(0.0) / total],
        }
    }

    /// Coordinates of `p` on the two axes.
    pub fn project(&self, p: &[f64; 6]) -> (f64, f64) {
        let d: [f64; 6] = std::array::from_fn(|k| p[k] - self.mean[k]);
        let dot = |a: &[f64; 6]| (0..6).map(|k| a[k] * d[k]).sum::<f64>();
        (dot(&self.axes[0]), dot(&self.axes[1]))
    }
}

/// Eigen-decomposition of a symmetric 6x6 matrix by cyclic Jacobi rotations: returns the
/// eigenvalues and the matrix whose columns are the eigenvectors.
// Index loops keep the rotation readable as the textbook's matrix formulas.
#[allow(clippy::needless_range_loop)]
fn jacobi_eigen(mut a: [[f64; 6]; 6]) -> ([f64; 6], [[f64; 6]; 6]) {
    let mut v = [[0.0; 6]; 6];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _sweep in 0..100 {
        let off: f64 = (0..6)
            .flat_map(|i| (0..6).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        if off < 1e-30 {
            break;
        }
        for p in 0..6 {
            for q in p + 1..6 {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..6 {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..6 {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in v.iter_mut() {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
    }
    (std::array::from_fn(|i| a[i][i]), v)
}

/// The projection the report uses: fitted on the PKB and the learned patterns together.
pub(crate) fn campaign_projection(record: &CampaignRecord) -> Projection {
    let all: Vec<[f64; 6]> = record.pkb.iter().chain(&record.learned).map(|p| p.pattern).collect();
    Projection::fit(&all)
}

/// An axis-aligned box in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Box2 {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl Box2 {
    fn around(c: (i32, i32), r: f64) -> Box2 {
        Box2 { x0: c.0 as f64 - r, y0: c.1 as f64 - r, x1: c.0 as f64 + r, y1: c.1 as f64 + r }
    }

    fn grown(self, d: f64) -> Box2 {
        Box2 { x0: self.x0 - d, y0: self.y0 - d, x1: self.x1 + d, y1: self.y1 + d }
    }

    /// Area shared with `o` (0 when apart).
    fn overlap(&self, o: &Box2) -> f64 {
        let w = self.x1.min(o.x1) - self.x0.max(o.x0);
        let h = self.y1.min(o.y1) - self.y0.max(o.y0);
        if w > 0.0 && h > 0.0 { w * h } else { 0.0 }
    }

    fn inside(&self, o: &Box2) -> bool {
        self.x0 >= o.x0 && self.y0 >= o.y0 && self.x1 <= o.x1 && self.y1 <= o.y1
    }
}

/// Offset `(dx, dy)` of the top-left corner of a `size` label from its marker at `anchor`, and
/// whether it is far enough to need a leader line: the first of the places around the marker
/// (right, left, above, below, then the diagonals, then the same further out) whose box is inside
/// `bounds` and overlaps no obstacle; when every place is taken, the one with the least overlap.
pub(crate) fn place_label(anchor: (i32, i32), size: (f64, f64), obstacles: &[Box2], bounds: Box2) -> (f64, f64, bool) {
    let (w, h) = size;
    let (ax, ay) = (anchor.0 as f64, anchor.1 as f64);
    let mut best = (11.0, -h / 2.0, false);
    let mut best_cost = f64::INFINITY;
    for ring in 0..8 {
        let d = 11.0 + 14.0 * ring as f64;
        let candidates = [
            (d, -h / 2.0),
            (-d - w, -h / 2.0),
            (-w / 2.0, -d - h),
            (-w / 2.0, d),
            (d * 0.8, -d * 0.8 - h),
            (-d * 0.8 - w, -d * 0.8 - h),
            (d * 0.8, d * 0.8),
            (-d * 0.8 - w, d * 0.8),
        ];
        for (dx, dy) in candidates {
            let b = Box2 { x0: ax + dx, y0: ay + dy, x1: ax + dx + w, y1: ay + dy + h };
            let mut cost: f64 = obstacles.iter().map(|o| b.overlap(o)).sum();
            if !b.inside(&bounds) {
                cost += 1e6;
            }
            if cost == 0.0 {
                return (dx, dy, ring > 0);
            }
            if cost < best_cost {
                best_cost = cost;
                best = (dx, dy, ring > 0);
            }
        }
    }
    best
}

/// Draws the pattern-space scatter.
pub(crate) fn draw_pattern_space<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    record: &CampaignRecord,
) -> Result<(), String> {
    let title = format!(
        "Pattern space: {} PKB prototypes and {} learned patterns (PCA)",
        record.pkb.len(),
        record.learned.len()
    );
    let area = root.titled(&title, text(22.0)).map_err(de)?;
    let proj = campaign_projection(record);
    let pkb: Vec<(PrimitiveMotion, (f64, f64))> =
        record.pkb.iter().map(|p| (p.motion, proj.project(&p.pattern))).collect();
    let learned: Vec<(PrimitiveMotion, (f64, f64))> =
        record.learned.iter().map(|p| (p.motion, proj.project(&p.pattern))).collect();

    let mut entries = vec![(LegendMark::Point(INK, Marker::Dot, 7), "PKB prototype".to_string())];
    let present: Vec<PrimitiveMotion> =
        PrimitiveMotion::ALL.into_iter().filter(|m| learned.iter().any(|(lm, _)| lm == m)).collect();
    for m in &present {
        let (c, shape) = motion_style(m.index());
        let count = learned.iter().filter(|(lm, _)| lm == m).count();
        entries.push((LegendMark::Point(c, shape, 4), format!("learned {} ({count})", m.name())));
    }
    let rows = 1 + entries.len() / 7;
    let (legend, body) = area.split_vertically(14 + 22 * rows as u32);
    draw_legend_row(&legend, &entries, 90, 12)?;

    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (_, (x, y)) in pkb.iter().chain(&learned) {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (-0.5, 0.5, -0.5, 0.5);
    }
    let pad = |lo: f64, hi: f64| {
        let p = ((hi - lo) * 0.12).max(0.005);
        (lo - p, hi + p)
    };
    let (x0, x1) = pad(x0, x1);
    let (y0, y1) = pad(y0, y1);

    let mut chart = ChartBuilder::on(&body)
        .margin(10)
        .margin_right(30)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(de)?;
    chart
        .configure_mesh()
        .x_label_formatter(&|v| tick(*v, 2))
        .y_label_formatter(&|v| tick(*v, 2))
        .x_desc(format!("PC1 ({:.0}% of variance), scaled units", proj.explained[0] * 100.0))
        .y_desc(format!("PC2 ({:.0}% of variance), scaled units", proj.explained[1] * 100.0))
        .label_style(text(13.0))
        .axis_desc_style(text(15.0))
        .light_line_style(RGBColor(0xf2, 0xf2, 0xf2))
        .bold_line_style(RGBColor(0xe2, 0xe2, 0xe2))
        .draw()
        .map_err(de)?;

    // Thin spokes from each learned pattern to the prototype of its motion show the clusters.
    for (m, p) in &learned {
        if let Some((_, q)) = pkb.iter().find(|(pm, _)| pm == m) {
            chart.draw_series(LineSeries::new([*p, *q], GUIDE.stroke_width(1))).map_err(de)?;
        }
    }
    for m in &present {
        let (c, shape) = motion_style(m.index());
        chart
            .draw_series(learned.iter().filter(|(lm, _)| lm == m).map(|(_, p)| marker(shape, *p, 4, c)))
            .map_err(de)?;
    }
    chart.draw_series(pkb.iter().map(|(_, p)| Circle::new(*p, 8, INK.filled()))).map_err(de)?;
    // Labels beside the prototypes, each where its box overlaps no other label, no marker and
    // stays inside the plot: prototypes close together (or projected onto one spot) get their
    // labels around them, further out with a leader line when the near places are taken.
    let label_style = text(15.0).pos(Pos::new(HPos::Left, VPos::Top));
    let plot = chart.plotting_area();
    let (px_range, py_range) = plot.get_pixel_range();
    let bounds =
        Box2 { x0: px_range.start as f64, y0: py_range.start as f64, x1: px_range.end as f64, y1: py_range.end as f64 };
    let mut obstacles: Vec<Box2> = pkb.iter().map(|(_, p)| Box2::around(plot.map_coordinate(p), 9.0)).collect();
    obstacles.extend(learned.iter().map(|(_, p)| Box2::around(plot.map_coordinate(p), 5.0)));
    for (m, p) in &pkb {
        let name = m.name().to_string();
        let (w, h) = plot.estimate_text_size(&name, &label_style).map_err(de)?;
        let anchor = plot.map_coordinate(p);
        let (dx, dy, far) = place_label(anchor, (w as f64, h as f64), &obstacles, bounds);
        let label_box = Box2 {
            x0: anchor.0 as f64 + dx,
            y0: anchor.1 as f64 + dy,
            x1: anchor.0 as f64 + dx + w as f64,
            y1: anchor.1 as f64 + dy + h as f64,
        };
        if far {
            // A leader from the marker's edge to the label's nearest side.
            let cx = (anchor.0 as f64).clamp(label_box.x0, label_box.x1);
            let cy = (anchor.1 as f64).clamp(label_box.y0, label_box.y1);
            let leader = EmptyElement::at(*p)
                + PathElement::new(vec![(0, 0), ((cx - anchor.0 as f64) as i32, (cy - anchor.1 as f64) as i32)], GUIDE);
            plot.draw(&leader).map_err(de)?;
        }
        obstacles.push(label_box.grown(2.0));
        let label = EmptyElement::at(*p) + Text::new(name, (dx as i32, dy as i32), label_style.clone());
        plot.draw(&label).map_err(de)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pca_finds_the_direction_of_largest_spread() {
        // Points spread along (1, 1, 0, 0, 0, 0)/sqrt(2) with a little noise along fz.
        let pts: Vec<[f64; 6]> = (0..20)
            .map(|i| {
                let t = i as f64 / 19.0 - 0.5;
                [0.5 + 0.3 * t, 0.5 + 0.3 * t, 0.5 + 0.02 * (i % 3) as f64, 0.5, 0.5, 0.5]
            })
            .collect();
        let p = Projection::fit(&pts);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((p.axes[0][0] - h).abs() < 1e-2 && (p.axes[0][1] - h).abs() < 1e-2, "{:?}", p.axes);
        assert!(p.explained[0] > 0.95 && p.explained[0] <= 1.0, "{:?}", p.explained);
        let norm1: f64 = p.axes[1].iter().map(|v| v * v).sum();
        assert!((norm1 - 1.0).abs() < 1e-9);
        let dot: f64 = (0..6).map(|k| p.axes[0][k] * p.axes[1][k]).sum();
        assert!(dot.abs() < 1e-9);
        // Projection of the mean is the origin.
        let (x, y) = p.project(&p.mean);
        assert!(x.abs() < 1e-12 && y.abs() < 1e-12);
    }

    #[test]
    fn degenerate_inputs_fall_back_to_fx_fy() {
        let p = Projection::fit(&[[0.5; 6], [0.5; 6]]);
        assert_eq!(p.explained, [0.0, 0.0]);
        assert_eq!(p.project(&[0.7, 0.4, 0.5, 0.5, 0.5, 0.5]), (0.7 - 0.5, 0.4 - 0.5));
        let empty = Projection::fit(&[]);
        assert_eq!(empty.axes[0][0], 1.0);
    }

    #[test]
    fn labels_go_where_nothing_is_and_stay_inside() {
        let bounds = Box2 { x0: 0.0, y0: 0.0, x1: 200.0, y1: 200.0 };
        // Free space: right of the marker.
        assert_eq!(place_label((100, 100), (20.0, 10.0), &[], bounds), (11.0, -5.0, false));
        // Right taken: left.
        let right = [Box2 { x0: 105.0, y0: 80.0, x1: 160.0, y1: 120.0 }];
        let (dx, dy, far) = place_label((100, 100), (20.0, 10.0), &right, bounds);
        assert_eq!((dx, dy, far), (-31.0, -5.0, false));
        // At the right edge the label does not leave the plot.
        let (dx, _, _) = place_label((195, 100), (20.0, 10.0), &[], bounds);
        assert!(195.0 + dx + 20.0 <= 200.0);
        // Surrounded nearby: further out, with a leader.
        let ring = [Box2 { x0: 60.0, y0: 60.0, x1: 140.0, y1: 140.0 }];
        let (dx, dy, far) = place_label((100, 100), (20.0, 10.0), &ring, bounds);
        let b = Box2 { x0: 100.0 + dx, y0: 100.0 + dy, x1: 120.0 + dx, y1: 110.0 + dy };
        assert!(far && b.overlap(&ring[0]) == 0.0 && b.inside(&bounds), "{b:?}");
    }
}
