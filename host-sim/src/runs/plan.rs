//! `handctl plan PLAN.toml --target inproc|qemu`: the plan file as a
//! `PlanRequest` to a controller in profile mode; its `PlanResult` and the
//! joint commands it streams, checked against the host's own plan.

use crate::files::plan::PlanFile;
use crate::target::Target;
use crate::transport::TransportError;
use handctl_core::planner::{Cylinder, PlannerHand};
use handctl_core::wire::NodeId;
use handctl_core::wire::{Decoder, Encoder, Message, Mode, ModeCommand, PlanOutcome, PlanRequest};
use serde::Serialize;
use std::time::{Duration, Instant};

/// What the controller answered.
#[derive(Clone, Debug, Default, Serialize)]
pub struct PlanRunReport {
    /// Plan name.
    pub name: String,
    /// `inproc` or `qemu`.
    pub target: String,
    /// The outcome's name.
    pub outcome: String,
    /// The controller's CMC x, mm.
    pub x_mm: f64,
    /// The controller's alpha, degrees.
    pub alpha_deg: f64,
    /// Its evaluations.
    pub evaluations: u16,
    /// The host's plan (f64): x, alpha, evaluations.
    pub host_x_mm: f64,
    /// See `host_x_mm`.
    pub host_alpha_deg: f64,
    /// Seconds of the controller's clock from the start of the run to the
    /// step that answered the request (the planner runs in the idle time of
    /// the steps, a share of fingers each).
    pub planning_s: f64,
    /// Seconds of the controller's clock from the step that took the
    /// request to the one that answered it.
    pub result_s: f64,
    /// Seconds of the controller's clock from the step that took the
    /// request to the one that streamed its first joint command.
    pub first_sample_s: f64,
    /// The same on the host's wall clock (not in the JSON, which depends on
    /// the run alone).
    #[serde(skip)]
    pub planning_wall_s: f64,
    /// Joint commands of the plan's stream received (from its first
    /// sample, which may come before the `PlanResult`).
    pub joint_frames: usize,
    /// The largest change of a streamed joint angle from one sample to the
    /// next, degrees (the stream's smoothness, the pre-shape and its
    /// handover to the optimum's closings included).
    pub largest_step_deg: f64,
    /// The same for the pre-shape and the closings from it to the streamed
    /// final posture (the controller's optimum), computed on the host,
    /// degrees.
    pub plan_step_deg: f64,
    /// The deepest any phalanx of a streamed sample (fingers 1-3, from
    /// the first streamed sample on) lies inside its clearance of the
    /// object, mm, checked in 3D at the controller's placement; below zero
    /// when every sample is clear by that much.
    pub deepest_sample_mm: f64,
    /// Which sample and finger that is (0-based sample, wire finger 1-3).
    pub deepest_sample_at: (usize, u8),
    /// The posture after the closing motion (fingers 1-3, 0.1 degree).
    pub final_posture_decidegrees: Vec<[i16; 4]>,
    /// Largest difference of the final posture from the host's plan, degrees.
    pub final_error_deg: f64,
    /// All checks passed.
    pub passed: bool,
    /// What failed.
    pub failures: Vec<String>,
    /// FNV-1a 64 of every frame the controller sent, in order
    /// ([`crate::check::FrameDigest`]): equal on every target in virtual time.
    pub frames_digest: String,
}

impl PlanRunReport {
    /// A few lines for a terminal.
    pub fn summary(&self) -> String {
        let mut out = format!(
            "plan {} on {}: {} in {:.2} s, first sample {:.0} ms after the request\nposture        x = {:.2} mm, alpha = {:.2} deg, {} evaluations (host: {:.2} mm, {:.2} deg)\n\
             streamed       {} joint frames, at most {:.2} deg a tick; final posture within {:.3} deg of the host's plan\n\
             clearance      every streamed sample's phalanges {:.3} mm {} the object's clearance at worst (3D, sample {}, finger {})\nresult         {}\n",
            self.name,
            self.target,
            self.outcome,
            self.planning_s,
            self.first_sample_s * 1e3,
            self.x_mm,
            self.alpha_deg,
            self.evaluations,
            self.host_x_mm,
            self.host_alpha_deg,
            self.joint_frames,
            self.largest_step_deg,
            self.final_error_deg,
            self.deepest_sample_mm.abs(),
            if self.deepest_sample_mm > 0.0 {
                "inside"
            } else {
                "outside"
            },
            self.deepest_sample_at.0,
            self.deepest_sample_at.1,
            if self.passed { "PASS" } else { "FAIL" }
        );
        for f in &self.failures {
            out += &format!("  - {f}\n");
        }
        out
    }
}

/// How far above the host's optimum (mm of eq. 1) the controller's
/// placement may lie and still be the same optimum: `f32` resolves eq. (1)
/// near 500-800 mm to about 1e-4 mm, its placement to 0.01 mm on the wire.
pub const EQUAL_OPTIMUM_MM: f64 = 0.05;

/// How deep a streamed sample may lie inside a phalanx's clearance, mm:
/// what the wire's 0.1 degree does to a finger touching the object (each
/// joint rounded by up to 0.05 degree moves a point of the finger by at
/// most 0.05 degree times its distance from each joint, under 0.15 mm).
pub const SAMPLE_CLEARANCE_MM: f64 = 0.15;

/// The deepest phalanx of finger `finger` (0 index) at joint angles
/// `angles` (MCP, PIP, DIP, radians) with the hand at `placement` (CMC x
/// mm, alpha radians), in 3D: each phalanx is the segment between its
/// joints, the proximal, medial and distal with the thickness `t1..t3`,
/// against the object's axis; mm inside, below zero when clear.
pub fn deepest_phalanx(
    hand: &PlannerHand<f64>,
    object: &Cylinder<f64>,
    (x, alpha): (f64, f64),
    finger: usize,
    angles: [f64; 3],
) -> f64 {
    let (s, c) = alpha.sin_cos();
    let (u, n) = ([c, s, 0.0], [-s, c, 0.0]);
    let Some([dx, y]) = hand.mcp_offsets.get(finger).copied() else {
        return f64::NAN;
    };
    let along = hand.palm + dx;
    let mut joint = [x + along * u[0] + y * n[0], along * u[1] + y * n[1], 0.0];
    let (sb, cb) = object.inclination.sin_cos();
    let axis = [-sb, cb, 0.0];
    let off_axis = |p: [f64; 3]| {
        let v = [p[0] - object.x, p[1], p[2] - object.z];
        let t = v[0] * axis[0] + v[1] * axis[1];
        [v[0] - t * axis[0], v[1] - t * axis[1], v[2]]
    };
    let mut heading = 0.0;
    let mut deepest = f64::NEG_INFINITY;
    for ((link, theta), thickness) in hand.links.iter().zip(angles).zip(&hand.thickness[1..]) {
        heading += theta;
        let next = [
            joint[0] + link * heading.cos() * u[0],
            joint[1] + link * heading.cos() * u[1],
            joint[2] + link * heading.sin(),
        ];
        let (a, b) = (off_axis(joint), off_axis(next));
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        let t = if dd > 0.0 {
            (-(a[0] * d[0] + a[1] * d[1] + a[2] * d[2]) / dd).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let w = [a[0] + t * d[0], a[1] + t * d[1], a[2] + t * d[2]];
        let distance = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        deepest = deepest.max(object.radius + thickness - distance);
        joint = next;
    }
    deepest
}

/// The request for `file` (its object and duration).
pub fn request_of(file: &PlanFile) -> Option<PlanRequest> {
    let o = &file.object;
    let quarter = (file.duration_s * 4.0).round();
    let deci = |v: f64| (v * 10.0).round();
    let fits = |v: f64| (-2048.0..=2047.0).contains(&v);
    let (x, z) = (deci(o.x), deci(o.z));
    let inclination = (o.inclination.to_degrees() * 20.0).round();
    let ok = (1.0..=15.0).contains(&quarter)
        && (1.0..=4095.0).contains(&deci(o.radius))
        && fits(x)
        && fits(z)
        && inclination.abs() <= 1600.0;
    ok.then(|| PlanRequest {
        duration_quarter_s: quarter as u8,
        radius_decimm: deci(o.radius) as u16,
        x_decimm: x as i16,
        z_decimm: z as i16,
        inclination_twentieth_deg: inclination as i16,
    })
}

/// Sends the plan request and follows the stream until the motion is over.
pub fn run(
    file: &PlanFile,
    target: &mut dyn Target,
    mut log: Option<&mut crate::files::candump::FrameLog>,
) -> Result<PlanRunReport, TransportError> {
    let mut digest = crate::check::FrameDigest::new();
    let mut report = PlanRunReport {
        name: file.name.clone(),
        target: target.name().to_string(),
        ..PlanRunReport::default()
    };
    let Some(request) = request_of(file) else {
        report
            .failures
            .push("the plan file does not fit a PlanRequest".into());
        return Ok(report);
    };
    let host = file.plan().ok();
    if let Some(plan) = &host {
        report.host_x_mm = plan.posture.x;
        report.host_alpha_deg = plan.posture.alpha.to_degrees();
    }
    let mut encoder = Encoder::new(NodeId::DEFAULT);
    let mut decoder = Decoder::new(NodeId::DEFAULT, 3);
    let mut at = Duration::ZERO;
    let period = Duration::from_millis(20);
    let mode = encoder.encode(
        &ModeCommand {
            mode: Mode::Profile,
        }
        .into(),
    );
    if let Some(log) = log.as_deref_mut() {
        log.record_at(at, &mode);
    }
    target.send(&mode)?;
    target.advance(at)?;
    let request_frame = encoder.encode(&request.into());
    if let Some(log) = log.as_deref_mut() {
        log.record_at(at, &request_frame);
    }
    target.send(&request_frame)?;
    // The controller takes the request at the next step.
    let requested_at = at + period;
    let asked = Instant::now();
    let duration = f64::from(request.duration_quarter_s) * 0.25;
    let mut result = None;
    let mut streamed_from: Option<Duration> = None;
    let mut last = [[0i16; 4]; 3];
    // Until the result, then the motion and a second of holding.
    let wait = if target.response_timeout().is_zero() {
        Duration::ZERO
    } else {
        Duration::from_millis(5)
    };
    let mut previous: Option<[[i16; 4]; 3]> = None;
    let mut streamed: Vec<[[i16; 4]; 3]> = Vec::new();
    loop {
        at += period;
        target.advance(at)?;
        // The plan's samples: a step whose joint commands are the wire's
        // fingers 1-3 (index, middle, ring); the other profile commands
        // are all four fingers.
        let mut step_joints = Vec::new();
        while let Some(frame) = target.receive(wait)? {
            digest.frame(&frame);
            if let Some(log) = log.as_deref_mut() {
                log.record_at(at, &frame);
            }
            let Ok(decoded) = decoder.decode(&frame) else {
                report
                    .failures
                    .push("a frame the controller sent does not decode".into());
                continue;
            };
            match decoded.message {
                Message::PlanResult(r) => {
                    report.planning_s = at.as_secs_f64();
                    report.result_s = at.saturating_sub(requested_at).as_secs_f64();
                    report.planning_wall_s = asked.elapsed().as_secs_f64();
                    report.outcome = format!("{:?}", r.outcome).to_lowercase();
                    report.x_mm = f64::from(r.x_centimm) / 100.0;
                    report.alpha_deg = f64::from(r.alpha_centideg) / 100.0;
                    report.evaluations = r.evaluations;
                    result = Some(r);
                    streamed_from = Some(at);
                }
                Message::JointCommand(j) => step_joints.push(j),
                _ => {}
            }
        }
        let fingers: Vec<u8> = step_joints.iter().map(|j| j.finger()).collect();
        if fingers == [1, 2, 3] {
            if report.joint_frames == 0 {
                report.first_sample_s = (at - requested_at).as_secs_f64();
            }
            report.joint_frames += step_joints.len();
            for j in &step_joints {
                if let Some(slot) = last.get_mut(usize::from(j.finger()).wrapping_sub(1)) {
                    *slot = j.decidegrees();
                }
            }
            if let Some(before) = previous {
                let step = before
                    .iter()
                    .flatten()
                    .zip(last.iter().flatten())
                    .map(|(a, b)| f64::from((a - b).unsigned_abs()) / 10.0)
                    .fold(0.0, f64::max);
                report.largest_step_deg = report.largest_step_deg.max(step);
            }
            previous = Some(last);
            streamed.push(last);
        }
        if let Some(from) = streamed_from
            && (at - from).as_secs_f64() > duration + 1.0
            && (at - requested_at).as_secs_f64() > duration + 1.0
        {
            break;
        }
        if result.is_none() && at > Duration::from_secs(60) {
            report
                .failures
                .push("no PlanResult within 60 s of the controller's clock".into());
            break;
        }
    }
    report.final_posture_decidegrees = last.to_vec();
    if let Some(r) = &result
        && r.outcome == PlanOutcome::Planned
    {
        let placement = (report.x_mm, report.alpha_deg.to_radians());
        report.deepest_sample_mm = f64::NEG_INFINITY;
        for (k, sample) in streamed.iter().enumerate() {
            for (finger, [mcp, _, pip, dip]) in sample.iter().enumerate() {
                let angles = [*mcp, *pip, *dip].map(|d| (f64::from(d) / 10.0).to_radians());
                let depth = deepest_phalanx(&file.hand, &file.object, placement, finger, angles);
                if depth > report.deepest_sample_mm {
                    report.deepest_sample_mm = depth;
                    report.deepest_sample_at = (k, finger as u8 + 1);
                }
            }
        }
        if report.deepest_sample_mm > SAMPLE_CLEARANCE_MM {
            report.failures.push(format!(
                "streamed sample {} puts finger {} {:.3} mm inside the object's clearance",
                report.deepest_sample_at.0, report.deepest_sample_at.1, report.deepest_sample_mm
            ));
        }
    }
    match (&result, &host) {
        (Some(r), Some(plan)) if r.outcome == PlanOutcome::Planned => {
            // Two basins can tie to within what f32 resolves (a hand shifted
            // either way along an object near the palm): the controller's
            // posture is checked against the host's at the controller's
            // placement when the host's objective there is the optimum's.
            let (x, alpha_deg) = (report.x_mm, report.alpha_deg);
            let moved = (x - plan.posture.x).abs() > 0.5
                || (alpha_deg - plan.posture.alpha.to_degrees()).abs() > 0.5;
            let reference = match handctl_core::planner::posture(
                &file.hand,
                &file.object,
                x,
                alpha_deg.to_radians(),
            ) {
                Ok(there)
                    if moved && there.objective <= plan.posture.objective + EQUAL_OPTIMUM_MM =>
                {
                    there
                }
                _ => plan.posture,
            };
            let worst = reference
                .fingers
                .iter()
                .take(3)
                .zip(&last)
                .flat_map(|(f, wire)| {
                    let want = [f.angles[0], 0.0, f.angles[1], f.angles[2]];
                    want.into_iter()
                        .zip(wire)
                        .map(|(a, w)| (a.to_degrees() - f64::from(*w) / 10.0).abs())
                })
                .fold(0.0, f64::max);
            report.final_error_deg = worst;
            // The wire's 0.1 degree plus what f32 against f64 moves the optimum.
            if worst > 0.3 {
                report
                    .failures
                    .push(format!("final posture {worst:.3} deg from the host's plan"));
            }
            // The pre-shape, and the paths to the streamed final posture
            // (the controller's optimum, to the wire's 0.1 degree, from the
            // pre-shape's full extension: each finger's spiral, and its
            // closing as the reference posture's, whichever the controller
            // follows) move a joint at most `own` a tick; the handover may
            // add as much again.
            let hand = &file.hand;
            let limits = [hand.mcp_extension, hand.mcp_limit, hand.pip_limit];
            let paths: Vec<_> = last
                .iter()
                .zip(&reference.fingers)
                .filter_map(|([mcp, _, pip, dip], finger)| {
                    let end = [*mcp, *pip, *dip].map(|d| (f64::from(d) / 10.0).to_radians());
                    let spiral = handctl_core::planner::FingerPath::new(hand.links, limits, end)?
                        .from_mcp(-hand.mcp_extension);
                    let closing = handctl_core::planner::Approach::Closing(finger.closing);
                    Some([spiral, spiral.with_approach(closing)])
                })
                .flatten()
                .collect();
            // The minimum-jerk law's steepest slope is 15/8.
            let preshape = (1.875 * hand.mcp_extension
                / f64::from(handctl_core::controller::PRESHAPE_SAMPLES))
            .to_degrees();
            let ticks = (duration / 0.02).ceil() as usize;
            let own = paths
                .iter()
                .flat_map(|path| {
                    (0..ticks).filter_map(move |k| {
                        let a = path.at(k as f64 * 0.02, duration).ok()?;
                        let b = path.at((k + 1) as f64 * 0.02, duration).ok()?;
                        Some(
                            a.iter()
                                .zip(&b)
                                .map(|(a, b)| (a - b).abs().to_degrees())
                                .fold(0.0, f64::max),
                        )
                    })
                })
                .fold(0.0, f64::max);
            let own = own.max(preshape);
            report.plan_step_deg = own;
            if report.largest_step_deg > 2.0 * own + 0.5 {
                report.failures.push(format!(
                    "the stream moved a joint {:.2} deg in one tick (the plan's spirals at most {own:.2})",
                    report.largest_step_deg
                ));
            }
            if report.joint_frames < 3 * (duration / 0.02) as usize {
                report.failures.push(format!(
                    "only {} joint frames streamed",
                    report.joint_frames
                ));
            }
        }
        (Some(r), _) => report.failures.push(format!("outcome {:?}", r.outcome)),
        (None, _) => {}
    }
    report.frames_digest = digest.hex();
    report.passed = report.failures.is_empty();
    Ok(report)
}
