//! A planned power grasp (seed 001) in the viewer: `handctl plan FILE
//! --rerun out.rrd`.
//!
//! The planner works finger by finger in each finger's plane, `(s, h)`
//! with the MCP at the origin, `s` along the finger and `h` towards the
//! object (docs/planner.md). In the CMC frame (the palm in `z = 0`, the
//! object's centre at `z = z_o`) that plane's point `(s, h)` is
//! `mcp + s (cos alpha, sin alpha, 0) + h (0, 0, 1)`, with `alpha` the
//! hand's inclination about `z`; the object's axis runs through
//! `(x_o, 0, z_o)` along `(-sin beta, cos beta, 0)`. Entities, under
//! `plan/` (mm, z down so that the palm is on top):
//!
//! * `plan/object`: the cylinder (static);
//! * `plan/palm`: the CMC joined to each MCP (static);
//! * `plan/spirals/{finger}`: the fingertip's logarithmic spiral (static);
//! * `plan/fingers/{finger}`: the finger's links at each trajectory sample,
//!   on the `sample` and `time` timelines, and its joints;
//! * `plan/joints/{finger}/{mcp,pip,dip}`: the joint angles, degrees.

use super::View;
use crate::files::plan::PlanFile;
use crate::report::plan::Sample;
use anyhow::Result;
use handctl_core::planner::GraspPlan;
use handctl_core::planner::posture::chain;

/// The planner's fingers, in its order.
pub const PLAN_FINGERS: [&str; 4] = ["index", "middle", "ring", "little"];

/// Points of a spiral drawn as a strip.
const SPIRAL_POINTS: usize = 60;

/// The finger plane of the finger whose MCP is at `mcp`, in the CMC frame.
struct FingerPlane {
    mcp: [f64; 3],
    along: [f64; 2],
}

impl FingerPlane {
    fn new(mcp: [f64; 3], alpha: f64) -> Self {
        FingerPlane {
            mcp,
            along: [alpha.cos(), alpha.sin()],
        }
    }

    /// `(s, h)` of the plane in the CMC frame.
    fn point(&self, [s, h]: [f64; 2]) -> [f32; 3] {
        [
            (self.mcp[0] + s * self.along[0]) as f32,
            (self.mcp[1] + s * self.along[1]) as f32,
            (self.mcp[2] + h) as f32,
        ]
    }
}

impl View {
    /// The plan `plan` of `file` and its trajectory `samples`.
    pub fn plan(
        &mut self,
        file: &PlanFile,
        plan: &GraspPlan<f64>,
        samples: &[Sample],
    ) -> Result<()> {
        let rec = &self.rec;
        rec.log_static("plan", &rerun::ViewCoordinates::RIGHT_HAND_Z_DOWN())?;
        let object = &file.object;
        let beta = object.inclination;
        // The cylinder's own z along the axis, x across it in the palm's
        // plane, y = z cross x (down the page).
        let axes = [
            [beta.cos() as f32, beta.sin() as f32, 0.0],
            [0.0, 0.0, -1.0],
            [-beta.sin() as f32, beta.cos() as f32, 0.0],
        ];
        let length = plan
            .posture
            .fingers
            .iter()
            .map(|f| f.mcp[1].abs())
            .fold(0.0, f64::max)
            * 2.0
            + 4.0 * object.radius;
        rec.log_static(
            "plan/object",
            &rerun::Transform3D::from_translation_mat3x3(
                [object.x as f32, 0.0, object.z as f32],
                rerun::datatypes::Mat3x3::from(axes),
            ),
        )?;
        rec.log_static(
            "plan/object/shape",
            &rerun::Cylinders3D::from_lengths_and_radii([length as f32], [object.radius as f32])
                .with_colors([rerun::Color::from_unmultiplied_rgba(200, 200, 200, 120)]),
        )?;
        let posture = &plan.posture;
        let cmc = [posture.x as f32, 0.0, 0.0];
        rec.log_static(
            "plan/palm",
            &rerun::LineStrips3D::new(posture.fingers.iter().map(|finger| {
                [
                    cmc,
                    [
                        finger.mcp[0] as f32,
                        finger.mcp[1] as f32,
                        finger.mcp[2] as f32,
                    ],
                ]
            })),
        )?;
        let planes = posture
            .fingers
            .map(|finger| FingerPlane::new(finger.mcp, posture.alpha));
        for ((name, plane), path) in PLAN_FINGERS.iter().zip(&planes).zip(&plan.paths) {
            let spiral: Vec<[f32; 3]> = (0..=SPIRAL_POINTS)
                .map(|k| plane.point(path.spiral.point(k as f64 / SPIRAL_POINTS as f64)))
                .collect();
            rec.log_static(
                format!("plan/spirals/{name}"),
                &rerun::LineStrips3D::new([spiral])
                    .with_colors([rerun::Color::from_rgb(220, 40, 40)]),
            )?;
        }
        let links = file.hand.links;
        for (k, (t, angles)) in samples.iter().enumerate() {
            rec.set_time_sequence("sample", k as i64);
            rec.set_duration_secs("time", *t);
            for ((name, plane), q) in PLAN_FINGERS.iter().zip(&planes).zip(angles) {
                let [mcp, pip, dip] = *q;
                for (joint, angle) in ["mcp", "pip", "dip"].iter().zip([mcp, pip, dip]) {
                    rec.log(
                        format!("plan/joints/{name}/{joint}"),
                        &rerun::Scalars::single(angle),
                    )?;
                }
                let points =
                    chain(links, mcp.to_radians(), pip.to_radians()).map(|p| plane.point(p));
                rec.log(
                    format!("plan/fingers/{name}"),
                    &rerun::LineStrips3D::new([points]),
                )?;
                rec.log(
                    format!("plan/fingers/{name}/joints"),
                    &rerun::Points3D::new(points).with_radii([1.5]),
                )?;
            }
        }
        Ok(())
    }
}
