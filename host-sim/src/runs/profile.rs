//! `handctl profile`: radius profiles sent to the controller in profile
//! mode, and every joint command it streams back checked against the wrap
//! model (seed 000, section 3).
//!
//! Checks, per finger and wire joint:
//! * every commanded angle lies between the model's angles at the
//!   profile's start and end radii (within the tolerance);
//! * successive commands move one way only (the model is monotone in R);
//! * the last command equals the model at the end radius;
//! * on an in-process target, whose clock is the simulation's, every
//!   command equals the model at its exact time, delays included.

use crate::files::profile::{FINGER_NAMES, FingerProfile, ProfileScenario};
use crate::target::Target;
use crate::transport::TransportError;
use handctl_core::Duration as CoreDuration;
use handctl_core::joint_model::{RProfile, WrapHandModel};
use handctl_core::wire::NodeId;
use handctl_core::wire::{
    Encoder, FINGERS, JOINTS_PER_FINGER, JointCommand, Message, Mode, ModeCommand,
};
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// The outcome of a profile run.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ProfileReport {
    /// Scenario name.
    pub scenario: String,
    /// `inproc` or `qemu`.
    pub target: String,
    /// Joint command frames received.
    pub joint_frames: usize,
    /// Of those, checked and within tolerance.
    pub joint_frames_checked: usize,
    /// Of those, failed.
    pub joint_frames_failed: usize,
    /// Largest deviation from the model found by the checks, degrees.
    pub max_error_deg: f64,
    /// The last command of each finger, 0.1 degree, wire joint order.
    pub final_posture_decidegrees: Vec<[i16; JOINTS_PER_FINGER]>,
    /// Fault frames by code.
    pub faults: BTreeMap<String, usize>,
    /// Heartbeats received.
    pub heartbeats: usize,
    /// Wall time, seconds (not in the JSON, which depends on the run alone).
    #[serde(skip)]
    pub wall_time_s: f64,
    /// Every check passed.
    pub passed: bool,
    /// The first failures.
    pub failures: Vec<String>,
    /// FNV-1a 64 of every frame the controller sent, in order
    /// ([`crate::check::FrameDigest`]): equal on every target in virtual time.
    pub frames_digest: String,
}

impl ProfileReport {
    /// A human-readable summary.
    pub fn summary(&self) -> String {
        let mut text = format!(
            "profile {} on {}\njoint frames   {} received, {} checked, {} failed\nmax error      {:.3} deg\nfinal posture  {:?} (0.1 deg)\nfaults         {:?}\nheartbeats     {}\nwall time      {:.2} s\nresult         {}\n",
            self.scenario,
            self.target,
            self.joint_frames,
            self.joint_frames_checked,
            self.joint_frames_failed,
            self.max_error_deg,
            self.final_posture_decidegrees,
            self.faults,
            self.heartbeats,
            self.wall_time_s,
            if self.passed { "PASS" } else { "FAIL" }
        );
        for f in &self.failures {
            text.push_str(&format!("  - {f}\n"));
        }
        text
    }
}

fn model_wire(
    hand: &WrapHandModel<f64>,
    finger: usize,
    radii: [f64; 3],
) -> Option<[f64; JOINTS_PER_FINGER]> {
    let angles = hand.wire_angles(finger, radii).ok()?;
    Some(angles.map(|a| a.degrees()))
}

/// Runs `scenario` against `target`.
pub fn run(
    scenario: &ProfileScenario,
    target: &mut dyn Target,
) -> Result<ProfileReport, TransportError> {
    let wall = Instant::now();
    let hand = WrapHandModel::<f64>::case_study().map_err(|_| TransportError::Closed)?;
    let mut digest = crate::check::FrameDigest::new();
    let mut report = ProfileReport {
        scenario: scenario.name.clone(),
        target: target.name().into(),
        ..ProfileReport::default()
    };
    let synchronous = target.response_timeout().is_zero();
    let mut host = Encoder::new(NodeId::DEFAULT);
    target.send(
        &host.encode(
            &ModeCommand {
                mode: Mode::Profile,
            }
            .into(),
        ),
    )?;
    for finger in &scenario.fingers {
        target.send(&host.encode(&finger.command.into()))?;
    }
    let profiles: [Option<RProfile<f64>>; FINGERS] = core::array::from_fn(|f| {
        scenario
            .fingers
            .iter()
            .rev()
            .find(|p| usize::from(p.command.finger) == f)
            .map(FingerProfile::profile)
    });
    let period = Duration::from_millis(20);
    let steps = (scenario.duration_s / 0.02).round() as u32;
    let mut history: [Vec<[f64; JOINTS_PER_FINGER]>; FINGERS] = Default::default();
    let mut last: [Option<[i16; JOINTS_PER_FINGER]>; FINGERS] = [None; FINGERS];
    let mut fail = |report: &mut ProfileReport, what: String| {
        if report.failures.len() < 10 {
            report.failures.push(what);
        }
    };
    for step in 0..=steps {
        let at = period * step;
        target.advance(at)?;
        let wait = if synchronous {
            Duration::ZERO
        } else {
            period / 2
        };
        let deadline = Instant::now() + wait;
        loop {
            let remaining = deadline.saturating_duration_since(Instant::now());
            let Some(frame) = target.receive(remaining)? else {
                break;
            };
            digest.frame(&frame);
            let message = match Message::parse(&frame, NodeId::DEFAULT) {
                Ok((message, _)) => message,
                Err(e) => {
                    fail(&mut report, format!("undecodable frame {frame:?}: {e}"));
                    continue;
                }
            };
            match message {
                Message::JointCommand(command) => check(
                    &hand,
                    &profiles,
                    scenario,
                    synchronous.then_some(at),
                    &command,
                    &mut history,
                    &mut report,
                    &mut fail,
                ),
                Message::Status(_) => report.heartbeats += 1,
                Message::Fault(fault) => {
                    *report.faults.entry(fault.code.name().into()).or_default() += 1
                }
                _ => {}
            }
            if let Ok((Message::JointCommand(c), _)) = Message::parse(&frame, NodeId::DEFAULT) {
                last[usize::from(c.finger())] = Some(c.decidegrees());
            }
        }
    }
    // The end of the motion: the last command of each finger is the model at
    // the end radius (or the rest radius).
    for (finger, (profile, last)) in profiles.iter().zip(last).enumerate() {
        let end_radius = profile.map_or(hand.r_rest, |p| {
            p.radius_at(CoreDuration::from_micros(u64::MAX))
        });
        let Some(expected) = model_wire(&hand, finger, [end_radius; 3]) else {
            continue;
        };
        match last {
            Some(last) => {
                for (j, (e, got)) in expected.iter().zip(last).enumerate() {
                    let error = (f64::from(got) / 10.0 - e).abs();
                    report.max_error_deg = report.max_error_deg.max(error);
                    if error > scenario.tolerance_deg {
                        fail(
                            &mut report,
                            format!(
                                "{} joint {j}: ends at {:.1} deg, model {e:.3}",
                                FINGER_NAMES[finger],
                                f64::from(got) / 10.0
                            ),
                        );
                    }
                }
                report.final_posture_decidegrees.push(last);
            }
            None => fail(
                &mut report,
                format!("{}: no joint command", FINGER_NAMES[finger]),
            ),
        }
    }
    if !report.faults.is_empty() {
        let faults = format!("faults: {:?}", report.faults);
        fail(&mut report, faults);
    }
    report.wall_time_s = wall.elapsed().as_secs_f64();
    report.frames_digest = digest.hex();
    report.passed =
        report.failures.is_empty() && report.joint_frames_failed == 0 && report.joint_frames > 0;
    Ok(report)
}

#[allow(clippy::too_many_arguments)]
fn check(
    hand: &WrapHandModel<f64>,
    profiles: &[Option<RProfile<f64>>; FINGERS],
    scenario: &ProfileScenario,
    at: Option<Duration>,
    command: &JointCommand,
    history: &mut [Vec<[f64; JOINTS_PER_FINGER]>; FINGERS],
    report: &mut ProfileReport,
    fail: &mut dyn FnMut(&mut ProfileReport, String),
) {
    report.joint_frames += 1;
    let finger = usize::from(command.finger());
    let got = command.decidegrees().map(|d| f64::from(d) / 10.0);
    let tolerance = scenario.tolerance_deg;
    let profile = profiles.get(finger).copied().flatten();
    let (r_a, r_b) = profile.map_or((hand.r_rest, hand.r_rest), |p| p.bounds());
    let (Some(at_a), Some(at_b)) = (
        model_wire(hand, finger, [r_a; 3]),
        model_wire(hand, finger, [r_b; 3]),
    ) else {
        fail(
            report,
            format!("finger {finger}: profile outside the model"),
        );
        report.joint_frames_failed += 1;
        return;
    };
    let mut ok = true;
    let mut worst = 0.0f64;
    for j in 0..JOINTS_PER_FINGER {
        let (lo, hi) = (at_a[j].min(at_b[j]), at_a[j].max(at_b[j]));
        let outside = (lo - got[j]).max(got[j] - hi).max(0.0);
        worst = worst.max(outside);
        if outside > tolerance {
            ok = false;
            fail(
                report,
                format!(
                    "{} joint {j}: {:.1} deg outside the profile's range [{lo:.2}, {hi:.2}]",
                    FINGER_NAMES[finger], got[j]
                ),
            );
        }
    }
    // Monotone: once a joint has moved one way by more than the wire's
    // 0.1 degree, it never comes back by more than that.
    let seen = &history[finger];
    for j in 0..JOINTS_PER_FINGER {
        let Some(first) = seen.first() else { break };
        let travelled = got[j] - first[j];
        let peak = seen
            .iter()
            .map(|p| p[j] - first[j])
            .fold(0.0f64, |m, d| if d.abs() > m.abs() { d } else { m });
        if peak.abs() > 0.1 && (travelled - peak) * peak.signum() < -0.1 - 1e-9 {
            ok = false;
            fail(
                report,
                format!(
                    "{} joint {j}: turns back ({:+.1} deg after {peak:+.1})",
                    FINGER_NAMES[finger],
                    travelled - peak
                ),
            );
        }
    }
    if let (Some(at), Some(profile)) = (at, profile) {
        let radii = hand.radii_at(&profile, CoreDuration::from_micros(at.as_micros() as u64));
        if let Some(expected) = model_wire(hand, finger, radii) {
            for j in 0..JOINTS_PER_FINGER {
                let error = (got[j] - expected[j]).abs();
                worst = worst.max(error);
                if error > tolerance {
                    ok = false;
                    fail(
                        report,
                        format!(
                            "{} joint {j} at {:?}: {:.1} deg, model {:.3}",
                            FINGER_NAMES[finger], at, got[j], expected[j]
                        ),
                    );
                }
            }
        }
    }
    history[finger].push(got);
    report.max_error_deg = report.max_error_deg.max(worst);
    if ok {
        report.joint_frames_checked += 1;
    } else {
        report.joint_frames_failed += 1;
    }
}
