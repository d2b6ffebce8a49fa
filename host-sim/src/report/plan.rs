//! `handctl plan PLAN.toml`: the plan's JSON report, the CSV trajectory and
//! the SVG drawing (like the seed's Fig. 6-9).

use crate::files::plan::PlanFile;
use crate::report::svg::{Series, line_chart};
use handctl_core::planner::GraspPlan;
use handctl_core::solver::StopReason;
use serde::Serialize;
use std::fmt::Write as _;

/// One finger in the report.
#[derive(Clone, Debug, Serialize)]
pub struct FingerReport {
    /// Name.
    pub name: &'static str,
    /// MCP, PIP, DIP, degrees.
    pub angles_deg: [f64; 3],
    /// Distances of MCP, PIP, DIP and fingertip from the axis, mm.
    pub distances_mm: [f64; 4],
    /// The path streamed from the pre-shaped hand: `spiral` (the seed's,
    /// where every sample of it is clear of the object) or the certified
    /// closing, `proximal-first` or `curl-first` (docs/planner.md).
    pub approach: &'static str,
    /// The seed's spiral to the same posture: `a` (mm), `b` (per radian),
    /// start and end radius (mm) and angle (degrees).
    pub spiral: SpiralReport,
    /// How deep the seed's spiral would take a phalanx inside its
    /// clearance of the object on the way, mm, at 400 instants of the
    /// motion (below zero: clear by that much).
    pub spiral_depth_mm: f64,
}

/// A spiral's parameters.
#[derive(Clone, Debug, Serialize)]
pub struct SpiralReport {
    /// `a`, mm.
    pub a: f64,
    /// `b`, per radian.
    pub b: f64,
    /// `r_start`, mm.
    pub r_start_mm: f64,
    /// `r_end`, mm.
    pub r_end_mm: f64,
    /// `theta_start`, degrees.
    pub theta_start_deg: f64,
    /// `theta_end`, degrees.
    pub theta_end_deg: f64,
}

/// What `handctl plan --json` prints.
#[derive(Clone, Debug, Serialize)]
pub struct PlanReport {
    /// Plan name.
    pub name: String,
    /// CMC x, mm.
    pub x_mm: f64,
    /// Inclination, degrees.
    pub alpha_deg: f64,
    /// Eq. (1), mm.
    pub objective_mm: f64,
    /// Objective evaluations.
    pub evaluations: u32,
    /// Simplex iterations.
    pub iterations: u32,
    /// `converged`, `max-evaluations` or `max-iterations`.
    pub stop: &'static str,
    /// Per finger.
    pub fingers: Vec<FingerReport>,
    /// Trajectory samples (controller rate, both ends).
    pub samples: usize,
    /// Seconds.
    pub duration_s: f64,
    /// Largest |DIP - 2/3 PIP| over the trajectory, degrees.
    pub worst_coupling_deg: f64,
}

const FINGERS: [&str; 4] = ["index", "middle", "ring", "little"];

/// One trajectory sample: seconds, and each finger's MCP, PIP, DIP in
/// degrees.
pub type Sample = (f64, [[f64; 3]; 4]);

/// Every sample's joint angles.
pub fn trajectory(
    file: &PlanFile,
    plan: &GraspPlan<f64>,
) -> Result<Vec<Sample>, handctl_core::planner::IkError> {
    (0..file.samples())
        .map(|k| {
            let t = k as f64 / file.rate_hz;
            plan.angles_at(t)
                .map(|a| (t, a.map(|f| f.map(f64::to_degrees))))
        })
        .collect()
}

/// How deep the phalanges of `finger` at `angles` lie inside their
/// clearances of the plan's object (mm; below zero when clear), in the
/// section perpendicular to the axis at the plan's placement.
fn deepest_phalanx_in_section(
    file: &PlanFile,
    plan: &GraspPlan<f64>,
    finger: &handctl_core::planner::FingerPosture<f64>,
    angles: [f64; 3],
) -> f64 {
    use handctl_core::planner::posture::{SectionMap, chain, segment_distance_squared};
    let Some(map) = SectionMap::new(&file.object, plan.posture.alpha) else {
        return f64::NAN;
    };
    let section = map.finger(&file.object, finger.mcp);
    let points = chain(file.hand.links, angles[0], angles[1]).map(|[s, h]| section.point(s, h));
    points
        .windows(2)
        .zip(&file.hand.thickness[1..])
        .map(|(ends, t)| file.object.radius + t - segment_distance_squared(ends[0], ends[1]).sqrt())
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The report of a plan.
pub fn report(
    file: &PlanFile,
    plan: &GraspPlan<f64>,
) -> Result<PlanReport, handctl_core::planner::IkError> {
    let samples = trajectory(file, plan)?;
    let worst_coupling_deg = samples
        .iter()
        .flat_map(|(_, f)| f.iter().map(|a| (a[2] - a[1] * 2.0 / 3.0).abs()))
        .fold(0.0, f64::max);
    let fingers = plan
        .posture
        .fingers
        .iter()
        .zip(&plan.paths)
        .zip(FINGERS)
        .map(|((p, path), name)| {
            let s = path.spiral;
            let seed = path.with_approach(handctl_core::planner::Approach::Spiral);
            let spiral_depth_mm = (0..=400)
                .filter_map(|k| seed.at(f64::from(k) / 400.0, 1.0).ok())
                .map(|angles| deepest_phalanx_in_section(file, plan, p, angles))
                .fold(f64::NEG_INFINITY, f64::max);
            FingerReport {
                name,
                angles_deg: p.angles.map(f64::to_degrees),
                distances_mm: p.distances,
                approach: path.approach.name(),
                spiral_depth_mm,
                spiral: SpiralReport {
                    a: s.a,
                    b: s.b,
                    r_start_mm: s.radius(s.theta_start),
                    r_end_mm: s.radius(s.theta_end),
                    theta_start_deg: s.theta_start.to_degrees(),
                    theta_end_deg: s.theta_end.to_degrees(),
                },
            }
        })
        .collect();
    Ok(PlanReport {
        name: file.name.clone(),
        x_mm: plan.posture.x,
        alpha_deg: plan.posture.alpha.to_degrees(),
        objective_mm: plan.posture.objective,
        evaluations: plan.search.evaluations,
        iterations: plan.search.iterations,
        stop: match plan.search.stop {
            StopReason::Converged => "converged",
            StopReason::MaxEvaluations => "max-evaluations",
            StopReason::MaxIterations => "max-iterations",
        },
        fingers,
        samples: samples.len(),
        duration_s: file.duration_s,
        worst_coupling_deg,
    })
}

impl PlanReport {
    /// A few lines for a terminal.
    pub fn summary(&self) -> String {
        let mut out = format!(
            "plan {}\nposture        x = {:.3} mm, alpha = {:.3} deg, objective {:.3} mm ({} evaluations, {} iterations, {})\n",
            self.name,
            self.x_mm,
            self.alpha_deg,
            self.objective_mm,
            self.evaluations,
            self.iterations,
            self.stop
        );
        for f in &self.fingers {
            let _ = writeln!(
                out,
                "{:7}        MCP {:6.2}  PIP {:6.2}  DIP {:6.2} deg; follows {}; the seed's spiral r {:.1} -> {:.1} mm, theta {:.1} -> {:.1} deg, {:.1} mm {} the clearance at worst",
                f.name,
                f.angles_deg[0],
                f.angles_deg[1],
                f.angles_deg[2],
                f.approach,
                f.spiral.r_start_mm,
                f.spiral.r_end_mm,
                f.spiral.theta_start_deg,
                f.spiral.theta_end_deg,
                f.spiral_depth_mm.abs(),
                if f.spiral_depth_mm > 0.0 {
                    "inside"
                } else {
                    "outside"
                }
            );
        }
        let _ = writeln!(
            out,
            "trajectory     {} samples over {} s, DIP = 2/3 PIP within {:.2e} deg",
            self.samples, self.duration_s, self.worst_coupling_deg
        );
        out
    }
}

/// The trajectory as CSV: `t_s` then each finger's MCP, PIP, DIP in degrees.
pub fn csv(samples: &[Sample]) -> String {
    let mut out = String::from("t_s");
    for name in FINGERS {
        for joint in ["mcp", "pip", "dip"] {
            let _ = write!(out, ",{name}_{joint}_deg");
        }
    }
    out.push('\n');
    for (t, fingers) in samples {
        let _ = write!(out, "{t:.4}");
        for angles in fingers {
            for a in angles {
                let _ = write!(out, ",{a:.4}");
            }
        }
        out.push('\n');
    }
    out
}

/// Side view in the plane perpendicular to the object's axis (the seed's
/// Fig. 6-9): the object's section and clearance circles, the palm, each
/// finger at its final posture, its fingertip's path along its closing
/// (red) and the seed's spiral to the same posture (grey, dashed), and the
/// joint angles over time.
pub fn svg(file: &PlanFile, plan: &GraspPlan<f64>) -> String {
    let hand = &file.hand;
    let object = &file.object;
    let posture = &plan.posture;
    let Some(section_map) = handctl_core::planner::posture::SectionMap::new(object, posture.alpha)
    else {
        return String::new();
    };
    // Section coordinates relative to the object's centre, drawn with the
    // object at (x_o, z_o) and z down the page reversed (palm at the top).
    let to_view = |p: [f64; 2]| (object.x + p[0], object.z + p[1]);
    let mut body = String::new();
    let (cx, cz) = (object.x, object.z);
    let scale = |v: f64| v;
    let _ = writeln!(
        body,
        r##"<circle cx="{cx:.2}" cy="{cz:.2}" r="{:.2}" fill="#ddd" stroke="#444" stroke-width="0.5"/>"##,
        object.radius
    );
    let colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"];
    for (i, (finger, path)) in posture.fingers.iter().zip(&plan.paths).enumerate() {
        let colour = colours[i % 4];
        let section = section_map.finger(object, finger.mcp);
        let map = |s: f64, h: f64| to_view(section.point(s, h));
        let joints =
            handctl_core::planner::posture::chain(hand.links, finger.angles[0], finger.angles[1]);
        let points: Vec<String> = joints
            .iter()
            .map(|[s, h]| {
                let (x, z) = map(*s, *h);
                format!("{:.2},{:.2}", scale(x), scale(z))
            })
            .collect();
        let _ = writeln!(
            body,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="1.2"/>"#,
            points.join(" ")
        );
        for [s, h] in &joints {
            let (x, z) = map(*s, *h);
            let _ = writeln!(
                body,
                r#"<circle cx="{x:.2}" cy="{z:.2}" r="1.2" fill="{colour}"/>"#
            );
        }
        let spiral: Vec<String> = (0..=60)
            .map(|k| {
                let [s, h] = path.spiral.point(f64::from(k) / 60.0);
                let (x, z) = map(s, h);
                format!("{x:.2},{z:.2}")
            })
            .collect();
        let _ = writeln!(
            body,
            r##"<polyline points="{}" fill="none" stroke="#999" stroke-width="0.5" stroke-dasharray="2 1.5"/>"##,
            spiral.join(" ")
        );
        // The fingertip along the closing streamed.
        let closing: Vec<String> = (0..=120)
            .filter_map(|k| path.at(f64::from(k) / 120.0, 1.0).ok())
            .map(|a| {
                let [s, h] = handctl_core::planner::forward_kinematics(hand.links, a[0], a[1]);
                let (x, z) = map(s, h);
                format!("{x:.2},{z:.2}")
            })
            .collect();
        let _ = writeln!(
            body,
            r#"<polyline points="{}" fill="none" stroke="red" stroke-width="0.6"/>"#,
            closing.join(" ")
        );
        if i == 0 {
            // The palm: CMC to MCP.
            let (x0, z0) = map(-hand.palm, 0.0);
            let (x1, z1) = map(0.0, 0.0);
            let _ = writeln!(
                body,
                r##"<line x1="{x0:.2}" y1="{z0:.2}" x2="{x1:.2}" y2="{z1:.2}" stroke="#000" stroke-width="2"/><circle cx="{x0:.2}" cy="{z0:.2}" r="2" fill="red"/>"##
            );
        }
    }
    for t in hand.thickness.iter().skip(1) {
        let _ = writeln!(
            body,
            r##"<circle cx="{cx:.2}" cy="{cz:.2}" r="{:.2}" fill="none" stroke="#aaa" stroke-width="0.3" stroke-dasharray="1 1"/>"##,
            object.radius + t
        );
    }
    let reach: f64 = hand.links.iter().sum();
    let mcp_x = posture
        .fingers
        .iter()
        .map(|f| f.mcp[0])
        .fold(f64::NEG_INFINITY, f64::max);
    let (min_x, max_x) = (
        posture.x - 20.0,
        (object.x + object.radius + 40.0).max(mcp_x + reach + 10.0),
    );
    // Above the palm: the pre-shaped fingers, extended by `mcp_extension`.
    let raised = reach * hand.mcp_extension.max(0.0).sin();
    let (min_z, max_z) = (-30.0 - raised, object.z + object.radius + 20.0);
    let side = format!(
        r##"<svg xmlns="http://www.w3.org/2000/svg" viewBox="{min_x:.1} {min_z:.1} {:.1} {:.1}" width="480" height="{:.0}" font-family="sans-serif" font-size="5">
<rect x="{min_x:.1}" y="{min_z:.1}" width="{:.1}" height="{:.1}" fill="white"/>
<text x="{:.1}" y="{:.1}">{} — x = {:.2} mm, alpha = {:.2} deg (section perpendicular to the axis; palm at z = 0, z downwards)</text>
{body}</svg>
"##,
        max_x - min_x,
        max_z - min_z,
        480.0 * (max_z - min_z) / (max_x - min_x),
        max_x - min_x,
        max_z - min_z,
        min_x + 2.0,
        min_z + 6.0,
        file.name,
        posture.x,
        posture.alpha.to_degrees()
    );
    let _ = to_view;
    side
}

/// Joint angles over time as a chart.
pub fn angles_svg(samples: &[Sample]) -> String {
    let names = [
        "index MCP",
        "index PIP",
        "index DIP",
        "middle MCP",
        "middle PIP",
        "middle DIP",
        "ring MCP",
        "ring PIP",
        "ring DIP",
        "little MCP",
        "little PIP",
        "little DIP",
    ];
    let series: Vec<Series<'_>> = (0..12)
        .map(|k| Series {
            name: names[k],
            points: samples.iter().map(|(t, f)| (*t, f[k / 3][k % 3])).collect(),
            dashed: k % 3 == 2,
            colour: k / 3,
        })
        .collect();
    line_chart(
        "Joint angles along the closings",
        "t (s)",
        "degrees",
        &series,
    )
}
