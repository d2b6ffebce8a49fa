//! A circle configuration (seed 000) in the viewer: `handctl circles FILE
//! --rerun out.rrd`. Entities, under `circles/` (mm, in the
//! configuration's plane):
//!
//! * `circles/configuration/{T,R,I,O,O1,O2}`: each circle of the
//!   configuration at a root, as a closed strip, on the `root` timeline
//!   (the roots of eq. 3, 4 and 5 in the report's order);
//! * `circles/root/r_mm` and `circles/root/error_mm`: that root's R and the
//!   half-width of its enclosure, and a text log naming its equation and
//!   kind at `circles/log`;
//! * `circles/residual/eq{3,4,5}`: each residual over the search interval,
//!   on the `r_um` timeline (R in micrometres, 1200 samples), squashed as
//!   the SVG plot squashes it (`asinh(v / typical) / asinh(12)`, `typical`
//!   the median magnitude) so that a root shows as a zero crossing
//!   whatever the residual's scale. A pole leaves a gap.

use super::View;
use crate::files::circles::{CircleProblem, CircleReport};
use anyhow::Result;

/// Points of a circle drawn as a strip.
const CIRCLE_POINTS: usize = 96;

/// Samples of a residual over the search interval.
const RESIDUAL_SAMPLES: usize = 1200;

/// Colours of the four circles, in matrix order.
const COLOURS: [[u8; 3]; 4] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [148, 103, 189],
];

impl View {
    /// The configuration of `problem` at each root of `report`, and its
    /// residuals.
    pub fn circles(&mut self, problem: &CircleProblem, report: &CircleReport) -> Result<()> {
        let rec = &self.rec;
        for (k, root) in report.roots.iter().enumerate() {
            rec.set_time_sequence("root", k as i64);
            for ((circle, name), colour) in problem
                .circles_at(root.r_mm)
                .iter()
                .zip(problem.names)
                .zip(COLOURS)
            {
                let (x, y, rho) = (circle.centre.x, circle.centre.y, circle.radius);
                if !(x.is_finite() && y.is_finite() && rho.is_finite()) {
                    continue;
                }
                let strip: Vec<[f32; 2]> = (0..=CIRCLE_POINTS)
                    .map(|i| {
                        let t = core::f64::consts::TAU * i as f64 / CIRCLE_POINTS as f64;
                        [(x + rho * t.cos()) as f32, (y + rho * t.sin()) as f32]
                    })
                    .collect();
                rec.log(
                    format!("circles/configuration/{}", name.label()),
                    &rerun::LineStrips2D::new([strip])
                        .with_colors([rerun::Color::from_rgb(colour[0], colour[1], colour[2])])
                        .with_labels([name.label()]),
                )?;
            }
            rec.log("circles/root/r_mm", &rerun::Scalars::single(root.r_mm))?;
            rec.log(
                "circles/root/error_mm",
                &rerun::Scalars::single(root.error_mm),
            )?;
            rec.log(
                "circles/log",
                &rerun::TextLog::new(format!(
                    "eq. {} root at R = {:.4} mm (+- {:.2e} mm, {})",
                    root.equation, root.r_mm, root.error_mm, root.kind
                )),
            )?;
        }
        rec.reset_time();
        let [lo, hi] = problem.r_range;
        let values: Vec<(f64, Option<[f64; 3]>)> = (0..=RESIDUAL_SAMPLES)
            .map(|i| {
                let r = lo + (hi - lo) * i as f64 / RESIDUAL_SAMPLES as f64;
                (r, problem.residuals(r).ok())
            })
            .collect();
        for equation in 0..3 {
            let mut magnitudes: Vec<f64> = values
                .iter()
                .filter_map(|(_, v)| v.map(|v| v[equation].abs()))
                .filter(|v| v.is_finite() && *v > 0.0)
                .collect();
            magnitudes.sort_by(f64::total_cmp);
            let typical = magnitudes
                .get(magnitudes.len() / 2)
                .copied()
                .unwrap_or(1.0)
                .max(1e-300);
            for (r, residuals) in &values {
                let Some(value) = residuals.map(|v| v[equation]).filter(|v| v.is_finite()) else {
                    continue;
                };
                rec.set_time_sequence("r_um", (r * 1000.0).round() as i64);
                rec.log(
                    format!("circles/residual/eq{}", equation + 3),
                    &rerun::Scalars::single((value / typical).asinh() / 12.0_f64.asinh()),
                )?;
            }
        }
        Ok(())
    }
}
