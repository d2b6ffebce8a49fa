//! The simulation: the virtual exoskeleton streams potentiometer frames to a
//! [`Target`], and every frame the controller answers is checked.
//!
//! Checks, per sample the exoskeleton sent:
//! * exactly four joint commands arrive, one per finger, not `held`;
//! * each angle is within the scenario's tolerance of the true angle.
//!
//! While the input is silent, `held` commands must repeat the last commanded
//! posture bit for bit (the controller never extrapolates). Every fault frame
//! must be one the scenario expects.

use crate::candump::FrameLog;
use crate::operator::{SplitMix64, read_counts, true_angles};
use crate::scenario::Scenario;
use crate::target::Target;
use crate::transport::TransportError;
use handctl_core::CanFrame;
use handctl_core::wire::{
    CHANNELS_PER_POT_FRAME, Encoder, FINGERS, JointCommand, Message, Mode, ModeCommand, POT_FRAMES,
    PotSamples,
};
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// The outcome of a run, printed as a summary or as JSON.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Report {
    /// The scenario's name.
    pub scenario: String,
    /// `inproc` or `qemu`.
    pub target: String,
    /// The noise seed.
    pub seed: u64,
    /// Sample instants in the scenario.
    pub samples: usize,
    /// Samples the exoskeleton sent (not paused).
    pub samples_sent: usize,
    /// Frames sent to the controller.
    pub frames_sent: usize,
    /// Frames received from the controller.
    pub frames_received: usize,
    /// Joint command frames received.
    pub joint_frames: usize,
    /// Joint command frames that passed their check.
    pub joint_frames_checked: usize,
    /// Joint command frames that failed.
    pub joint_frames_failed: usize,
    /// Of the joint frames, those flagged `held`.
    pub held_frames: usize,
    /// Samples whose four joint commands did not all arrive.
    pub missing_responses: usize,
    /// Largest |commanded - true| over all checked joint angles, degrees.
    pub max_error_deg: f64,
    /// Root mean square of the same, degrees.
    pub rms_error_deg: f64,
    /// Status (heartbeat) frames received.
    pub heartbeats: usize,
    /// Fault frames by code name.
    pub faults: BTreeMap<String, usize>,
    /// Fault codes that the scenario did not expect.
    pub unexpected_faults: Vec<String>,
    /// Frames from the controller that did not decode.
    pub undecodable_frames: usize,
    /// FNV-1a 64 of every joint command frame (identifier and bytes), in
    /// order: equal digests mean equal joint frames.
    pub joint_frames_digest: String,
    /// Wall time of the run, seconds.
    pub wall_time_s: f64,
    /// Every check passed.
    pub passed: bool,
    /// The first few failures, described.
    pub failures: Vec<String>,
}

impl Report {
    /// A human-readable summary.
    pub fn summary(&self) -> String {
        let faults = if self.faults.is_empty() {
            "none".to_string()
        } else {
            self.faults
                .iter()
                .map(|(k, v)| format!("{k} x{v}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut text = format!(
            "scenario {} on {} (seed {})\n\
             samples        {} ({} sent)\n\
             frames         {} sent, {} received ({} heartbeats)\n\
             joint frames   {} received, {} checked, {} failed, {} held, {} samples unanswered\n\
             angle error    max {:.3} deg, rms {:.3} deg\n\
             faults         {}\n\
             digest         {}\n\
             wall time      {:.2} s\n\
             result         {}\n",
            self.scenario,
            self.target,
            self.seed,
            self.samples,
            self.samples_sent,
            self.frames_sent,
            self.frames_received,
            self.heartbeats,
            self.joint_frames,
            self.joint_frames_checked,
            self.joint_frames_failed,
            self.held_frames,
            self.missing_responses,
            self.max_error_deg,
            self.rms_error_deg,
            faults,
            self.joint_frames_digest,
            self.wall_time_s,
            if self.passed { "PASS" } else { "FAIL" },
        );
        for failure in &self.failures {
            text.push_str(&format!("  - {failure}\n"));
        }
        text
    }
}

/// FNV-1a, 64 bits.
#[derive(Clone, Copy, Debug)]
struct Fnv1a(u64);

impl Fnv1a {
    fn new() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }
    fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01B3);
        }
    }
}

/// Progress hook: called with (samples done, samples total) after every
/// sample; returning `false` interrupts the run.
pub type Progress<'a> = &'a mut dyn FnMut(usize, usize) -> bool;

const MAX_LISTED_FAILURES: usize = 10;

struct Checker<'s> {
    scenario: &'s Scenario,
    report: Report,
    squared_error_sum: f64,
    errors_counted: usize,
    last_commanded: [Option<[i16; 4]>; FINGERS],
    digest: Fnv1a,
}

impl Checker<'_> {
    fn fail(&mut self, what: String) {
        if self.report.failures.len() < MAX_LISTED_FAILURES {
            self.report.failures.push(what);
        }
    }

    /// Checks every frame of one sample period; `truth` is the true posture
    /// when the exoskeleton sent this sample.
    /// Checks every frame of one sample period. `truth` is the true posture
    /// when the exoskeleton sent this sample; `refused` says the controller
    /// must drop it (its counters jumped past the tolerated loss).
    fn check_period(
        &mut self,
        sample: usize,
        truth: Option<&[f64; 16]>,
        refused: bool,
        frames: &[CanFrame],
    ) {
        let mut answered = [false; FINGERS];
        for frame in frames {
            let message = match Message::parse(frame) {
                Ok((message, _)) => message,
                Err(error) => {
                    self.report.undecodable_frames += 1;
                    self.fail(format!("sample {sample}: undecodable frame: {error}"));
                    continue;
                }
            };
            match message {
                Message::JointCommand(command) => {
                    self.digest.update(&frame.raw_id().to_le_bytes());
                    self.digest.update(frame.data());
                    self.check_joint(sample, truth, &command, &mut answered);
                }
                Message::Status(_) => self.report.heartbeats += 1,
                Message::Fault(fault) => {
                    *self
                        .report
                        .faults
                        .entry(fault.code.name().to_string())
                        .or_default() += 1;
                    if !self.scenario.expect_faults.contains(&fault.code) {
                        let name = fault.code.name().to_string();
                        if !self.report.unexpected_faults.contains(&name) {
                            self.report.unexpected_faults.push(name);
                        }
                        self.fail(format!(
                            "sample {sample}: unexpected fault {} (source {:#05x}, detail {})",
                            fault.code.name(),
                            fault.source_id,
                            fault.detail
                        ));
                    }
                }
                // Answers to calibration steps, which this simulation does not send.
                Message::CalibrationResult(_) => {}
                Message::PotSamples(_)
                | Message::ModeCommand(_)
                | Message::ProfileCommand(_)
                | Message::CalibrationCommand(_) => {
                    self.fail(format!(
                        "sample {sample}: the controller sent an input message"
                    ));
                }
            }
        }
        if refused && answered.iter().any(|&a| a) {
            self.fail(format!(
                "sample {sample}: answered, but its alive counters jumped and it must be refused"
            ));
        } else if truth.is_some() && !refused && !answered.iter().all(|&a| a) {
            self.report.missing_responses += 1;
            self.fail(format!(
                "sample {sample}: joint commands missing for fingers {answered:?}"
            ));
        }
    }

    fn check_joint(
        &mut self,
        sample: usize,
        truth: Option<&[f64; 16]>,
        command: &JointCommand,
        answered: &mut [bool; FINGERS],
    ) {
        self.report.joint_frames += 1;
        let finger = usize::from(command.finger());
        let mut ok = true;
        if command.held() {
            self.report.held_frames += 1;
            let last = self.last_commanded.get(finger).copied().flatten();
            if last != Some(command.decidegrees()) {
                ok = false;
                self.fail(format!(
                    "sample {sample}: finger {finger} held {:?}, last commanded {last:?}",
                    command.decidegrees()
                ));
            }
        } else if let Some(truth) = truth {
            if let Some(slot) = answered.get_mut(finger) {
                *slot = true;
            }
            for (joint, &decidegrees) in command.decidegrees().iter().enumerate() {
                let expected = truth.get(finger * 4 + joint).copied().unwrap_or(f64::NAN);
                let error = (f64::from(decidegrees) / 10.0 - expected).abs();
                self.squared_error_sum += error * error;
                self.errors_counted += 1;
                self.report.max_error_deg = self.report.max_error_deg.max(error);
                if error.is_nan() || error > self.scenario.tolerance_deg {
                    ok = false;
                    self.fail(format!(
                        "sample {sample}: finger {finger} joint {joint}: {:.1} deg commanded, {expected:.3} true",
                        f64::from(decidegrees) / 10.0
                    ));
                }
            }
            if let Some(slot) = self.last_commanded.get_mut(finger) {
                *slot = Some(command.decidegrees());
            }
        } else {
            ok = false;
            self.fail(format!(
                "sample {sample}: finger {finger} commanded without input and not held"
            ));
        }
        if ok {
            self.report.joint_frames_checked += 1;
        } else {
            self.report.joint_frames_failed += 1;
        }
    }
}

/// Runs `scenario` against `target`. Frames in both directions go to `log`
/// (timestamped with simulated time) when given.
pub fn run(
    scenario: &Scenario,
    target: &mut dyn Target,
    mut log: Option<&mut FrameLog>,
    progress: Progress<'_>,
) -> Result<Report, TransportError> {
    let wall = Instant::now();
    let mut checker = Checker {
        scenario,
        report: Report {
            scenario: scenario.name.clone(),
            target: target.name().to_string(),
            seed: scenario.seed,
            samples: scenario.samples(),
            ..Report::default()
        },
        squared_error_sum: 0.0,
        errors_counted: 0,
        last_commanded: [None; FINGERS],
        digest: Fnv1a::new(),
    };
    let mut rng = SplitMix64::new(scenario.seed);
    let mut exoskeleton = Encoder::new();
    let mut host = Encoder::new();
    let period = Duration::from_secs_f64(1.0 / scenario.rate_hz);
    let send = |target: &mut dyn Target,
                log: &mut Option<&mut FrameLog>,
                at: Duration,
                frame: &CanFrame| {
        if let Some(log) = log.as_deref_mut() {
            log.record_at(at, frame);
        }
        target.send(frame)
    };
    let select = host.encode(
        &ModeCommand {
            mode: Mode::Exoskeleton,
        }
        .into(),
    );
    send(target, &mut log, Duration::ZERO, &select)?;
    checker.report.frames_sent += 1;

    let samples = scenario.samples();
    let max_counter_delta = handctl_core::controller::ControllerConfig::default().max_counter_delta;
    let mut lost = 0usize;
    let mut received = Vec::new();
    for sample in 0..samples {
        let at = period * sample as u32;
        let t_s = at.as_secs_f64();
        let truth = true_angles(scenario, t_s);
        let counts = read_counts(&scenario.hand, &truth, scenario.noise_counts_rms, &mut rng);
        // The exoskeleton always encodes (its alive counters advance); in a
        // pause the frames are lost on the way.
        let frames: [CanFrame; POT_FRAMES] = core::array::from_fn(|group| {
            let start = group * CHANNELS_PER_POT_FRAME;
            let channels = core::array::from_fn(|i| counts.get(start + i).copied().unwrap_or(0));
            exoskeleton.encode(&PotSamples::saturating(group as u8, channels).into())
        });
        let paused = scenario.paused(t_s);
        // The first sample after `lost` lost ones arrives with its counters
        // `lost + 1` ahead: beyond the tolerated delta the controller drops it.
        let refused = !paused && lost > 0 && lost + 1 > usize::from(max_counter_delta);
        lost = if paused { lost + 1 } else { 0 };
        if !paused {
            target.advance(at)?;
            for frame in &frames {
                send(target, &mut log, at, frame)?;
                checker.report.frames_sent += 1;
            }
            checker.report.samples_sent += 1;
        }
        target.advance(at)?;
        received.clear();
        collect(
            target,
            !paused && !refused,
            Duration::ZERO,
            at,
            &mut received,
            &mut log,
        )?;
        checker.report.frames_received += received.len();
        checker.check_period(sample, (!paused).then_some(&truth), refused, &received);
        if !progress(sample + 1, samples) {
            return Err(TransportError::Interrupted);
        }
    }
    // Let the last heartbeat and any late frame arrive.
    let end = period * samples as u32;
    target.advance(end)?;
    received.clear();
    // Long enough for the last heartbeat, shorter than the input timeout:
    // the controller would rightly report the end of the stream as a fault.
    let linger = target.response_timeout().min(Duration::from_millis(30));
    collect(target, false, linger, end, &mut received, &mut log)?;
    checker.report.frames_received += received.len();
    checker.check_period(samples, None, false, &received);

    let mut report = checker.report;
    if checker.errors_counted > 0 {
        report.rms_error_deg = (checker.squared_error_sum / checker.errors_counted as f64).sqrt();
    }
    for expected in &scenario.expect_faults {
        if !report.faults.contains_key(expected.name()) {
            report
                .failures
                .push(format!("expected fault {} did not occur", expected.name()));
        }
    }
    report.joint_frames_digest = format!("{:016x}", checker.digest.0);
    report.wall_time_s = wall.elapsed().as_secs_f64();
    report.passed = report.failures.is_empty()
        && report.joint_frames_failed == 0
        && report.missing_responses == 0
        && report.unexpected_faults.is_empty()
        && report.undecodable_frames == 0
        && report.joint_frames_checked > 0;
    Ok(report)
}

/// Collects what the controller sends after one sample: when an answer is
/// expected, until its four fresh (not `held`) joint commands are in or the
/// target's response timeout passes; then whatever else has arrived, waiting
/// `linger` more for stragglers.
fn collect(
    target: &mut dyn Target,
    expect_answer: bool,
    linger: Duration,
    at: Duration,
    received: &mut Vec<CanFrame>,
    log: &mut Option<&mut FrameLog>,
) -> Result<(), TransportError> {
    let timeout = target.response_timeout();
    let started = Instant::now();
    let mut fresh = 0;
    loop {
        let elapsed = started.elapsed();
        let wait = if expect_answer && fresh < FINGERS {
            timeout.saturating_sub(elapsed)
        } else {
            linger.saturating_sub(elapsed)
        };
        match target.receive(wait)? {
            Some(frame) => {
                if let Some(log) = log.as_deref_mut() {
                    log.record_at(at, &frame);
                }
                if matches!(Message::parse(&frame), Ok((Message::JointCommand(c), _)) if !c.held())
                {
                    fresh += 1;
                }
                received.push(frame);
            }
            None => return Ok(()),
        }
    }
}
