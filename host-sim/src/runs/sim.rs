//! The simulation: the virtual exoskeleton streams potentiometer frames to a
//! [`Target`], and every frame the controller answers is checked.
//!
//! Checks, per sample the exoskeleton sent:
//! * exactly four joint commands arrive, one per finger, not `held`;
//! * each angle is within the scenario's tolerance of the true angle.
//!
//! While the input is silent, `held` commands must repeat the last commanded
//! posture bit for bit (the controller never extrapolates); after it, the
//! `limited` commands of the way back must close on the true angle, by at
//! most the return's velocity a sample. Every fault frame
//! must be one the scenario expects.

use crate::check::{CommandJudge, FrameDigest};
use crate::exoskeleton::{Exoskeleton, Sample, read_samples};
use crate::files::candump::FrameLog;
use crate::files::scenario::Scenario;
use crate::target::Target;
use crate::transport::TransportError;
use handctl_core::CanFrame;
use handctl_core::wire::NodeId;
use handctl_core::wire::{Encoder, Error, FINGERS, JointCommand, Message, Mode, ModeCommand};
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
    /// The controller's node ID.
    pub node: u8,
    /// Frames from the controller that did not decode.
    pub undecodable_frames: usize,
    /// Frames of other nodes on a shared bus (another handctl node's, a
    /// CANopen node's, any extended identifier's): seen and left alone,
    /// neither checked nor digested.
    pub foreign_frames: usize,
    /// FNV-1a 64 of every fresh (not held) joint command, finger and four
    /// angles, in order: equal digests mean equal answers to the same
    /// samples. Held frames depend on timing (and advance the alive counter,
    /// so the bytes of later frames too); they are checked against the last
    /// command instead.
    pub joint_frames_digest: String,
    /// FNV-1a 64 of every frame the controller sent (identifier, length,
    /// data), in order: fresh, held and limited commands, faults,
    /// heartbeats. Equal on every target in virtual time.
    pub frames_digest: String,
    /// Longest wait for a sample's four joint commands on the host's wall
    /// clock, milliseconds (0 where answers are synchronous). Not in the
    /// JSON, which depends on the run alone.
    #[serde(skip)]
    pub max_response_ms: f64,
    /// Wall time of the run, seconds (not in the JSON either).
    #[serde(skip)]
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
             frames         {} sent, {} received ({} heartbeats), {} of other nodes\n\
             joint frames   {} received, {} checked, {} failed, {} held, {} samples unanswered\n\
             angle error    max {:.3} deg, rms {:.3} deg\n\
             faults         {}\n\
             digest         {} (every frame {})\n\
             response       {:.1} ms at most\n\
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
            self.foreign_frames,
            self.joint_frames,
            self.joint_frames_checked,
            self.joint_frames_failed,
            self.held_frames,
            self.missing_responses,
            self.max_error_deg,
            self.rms_error_deg,
            faults,
            self.joint_frames_digest,
            self.frames_digest,
            self.max_response_ms,
            self.wall_time_s,
            if self.passed { "PASS" } else { "FAIL" },
        );
        for failure in &self.failures {
            text.push_str(&format!("  - {failure}\n"));
        }
        text
    }
}

/// Progress hook: called with (samples done, samples total) after every
/// sample; returning `false` interrupts the run.
pub type Progress<'a> = &'a mut dyn FnMut(usize, usize) -> bool;

const MAX_LISTED_FAILURES: usize = 10;

/// A sample the controller must answer, waiting for its joint commands.
struct Outstanding {
    sample: usize,
    truth: [f64; 16],
    answered: [bool; FINGERS],
}

struct Checker<'s> {
    scenario: &'s Scenario,
    node: NodeId,
    report: Report,
    squared_error_sum: f64,
    errors_counted: usize,
    judge: CommandJudge,
    digest: FrameDigest,
    frames_digest: FrameDigest,
    /// Samples sent and not yet fully answered, oldest first. Answers come
    /// in order, so the oldest is the one the next fresh commands are for.
    outstanding: std::collections::VecDeque<Outstanding>,
}

impl Checker<'_> {
    fn fail(&mut self, what: String) {
        if self.report.failures.len() < MAX_LISTED_FAILURES {
            self.report.failures.push(what);
        }
    }

    /// A sample that went out and must be answered.
    fn expect(&mut self, sample: usize, truth: [f64; 16]) {
        self.outstanding.push_back(Outstanding {
            sample,
            truth,
            answered: [false; FINGERS],
        });
    }

    /// Checks one frame from the controller, whenever it arrives.
    fn check_frame(&mut self, frame: &CanFrame) {
        let message = match Message::parse(frame, self.node) {
            Ok((message, _)) => message,
            // Another node's identifier, one no handctl node uses, or an
            // extended one (handctl uses none: a J1939 or CANopen device, a
            // bus tool's traffic) is foreign.
            Err(
                error @ (Error::OtherNode { .. }
                | Error::UnknownId { .. }
                | Error::ExtendedId { .. }),
            ) => {
                let _ = error;
                self.report.foreign_frames += 1;
                return;
            }
            Err(error) => {
                self.frames_digest.frame(frame);
                self.report.undecodable_frames += 1;
                self.fail(format!("undecodable frame: {error}"));
                return;
            }
        };
        self.frames_digest.frame(frame);
        match message {
            Message::JointCommand(command) => {
                if !command.held() && !command.limited() {
                    // The content, not the bytes: held and limited frames,
                    // which depend on timing, also advance the alive
                    // counter.
                    self.digest.update(&[command.finger()]);
                    for angle in command.decidegrees() {
                        self.digest.update(&angle.to_le_bytes());
                    }
                }
                self.check_joint(&command);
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
                    let at = self.outstanding.front().map_or(usize::MAX, |o| o.sample);
                    self.fail(format!(
                        "near sample {at}: unexpected fault {} (source {:#05x}, detail {})",
                        fault.code.name(),
                        fault.source_id,
                        fault.detail
                    ));
                }
            }
            // Answers to calibration and grasp steps, which this simulation
            // does not send.
            Message::CalibrationResult(_)
            | Message::GraspResult(_)
            | Message::ObjectPosition(_)
            | Message::ObjectOrientation(_)
            | Message::SolvedJoints(_)
            | Message::PlanResult(_)
            | Message::GraspClass(_)
            | Message::StageCostReport(_)
            | Message::StageTotalReport(_)
            | Message::SettingResponse(_)
            | Message::Footprint(_) => {}
            Message::PotSamples(_)
            | Message::SettingRequest(_)
            | Message::ModeCommand(_)
            | Message::ProfileCommand(_)
            | Message::CalibrationCommand(_)
            | Message::GraspHeights(_)
            | Message::GraspBox(_)
            | Message::CostRequest(_)
            | Message::GraspCommand(_)
            | Message::PlanRequest(_) => self.fail("the controller sent an input message".into()),
        }
    }

    fn check_joint(&mut self, command: &JointCommand) {
        self.report.joint_frames += 1;
        let finger = usize::from(command.finger());
        let mut ok = true;
        if command.held() && !command.limited() {
            self.report.held_frames += 1;
            if !self
                .judge
                .held(finger, command.decidegrees(), None)
                .is_empty()
            {
                ok = false;
                self.fail(format!(
                    "finger {finger} held {:?}, last commanded {:?}",
                    command.decidegrees(),
                    self.judge.last_commanded(finger)
                ));
            }
        } else {
            // A finger answered twice: the oldest sample lost the rest of its
            // answer.
            if self
                .outstanding
                .front()
                .is_some_and(|o| o.answered.get(finger).copied().unwrap_or(false))
            {
                self.close_oldest();
            }
            match self.outstanding.front_mut() {
                None => {
                    ok = false;
                    self.fail(format!(
                        "finger {finger} commanded without an input sample and not held"
                    ));
                }
                Some(head) => {
                    if let Some(slot) = head.answered.get_mut(finger) {
                        *slot = true;
                    }
                    let (sample, truth) = (head.sample, head.truth);
                    for (joint, &decidegrees) in command.decidegrees().iter().enumerate() {
                        let expected = truth.get(finger * 4 + joint).copied().unwrap_or(f64::NAN);
                        let commanded = f64::from(decidegrees) / 10.0;
                        if command.limited() {
                            if let Err(miss) =
                                self.judge.limited(finger, joint, commanded, expected)
                            {
                                ok = false;
                                self.fail(format!(
                                    "sample {sample}: finger {finger} joint {joint}: limited {commanded:.1} deg, {:.2} from the truth after {:.2}",
                                    miss.offset_deg, miss.before_deg
                                ));
                            }
                            continue;
                        }
                        let error = self.judge.fresh(finger, joint, commanded, expected);
                        self.squared_error_sum += error * error;
                        self.errors_counted += 1;
                        self.report.max_error_deg = self.report.max_error_deg.max(error);
                        if !self.judge.within_tolerance(error) {
                            ok = false;
                            self.fail(format!(
                                "sample {sample}: finger {finger} joint {joint}: {commanded:.1} deg commanded, {expected:.3} true"
                            ));
                        }
                    }
                    self.judge.commanded(finger, command.decidegrees());
                    if self
                        .outstanding
                        .front()
                        .is_some_and(|o| o.answered.iter().all(|&a| a))
                    {
                        self.outstanding.pop_front();
                    }
                }
            }
        }
        if ok {
            self.report.joint_frames_checked += 1;
        } else {
            self.report.joint_frames_failed += 1;
        }
    }

    /// Gives up on the oldest outstanding sample.
    fn close_oldest(&mut self) {
        if let Some(head) = self.outstanding.pop_front() {
            self.report.missing_responses += 1;
            self.fail(format!(
                "sample {}: joint commands missing for fingers {:?}",
                head.sample, head.answered
            ));
        }
    }
}

/// Runs `scenario` against `target`. Frames in both directions go to `log`
/// (timestamped with simulated time) when given.
///
/// The exoskeleton sends on its own schedule, as a real one does: a sample
/// every period whatever the controller answers, and every frame the
/// controller sends is checked as it arrives. Answers are matched to samples
/// in order; a sample the controller must refuse (its alive counters jumped
/// past the tolerated loss after a pause) expects no answer. The
/// controller is node 1's; [`run_at`] runs against another node.
pub fn run(
    scenario: &Scenario,
    target: &mut dyn Target,
    log: Option<&mut FrameLog>,
    progress: Progress<'_>,
) -> Result<Report, TransportError> {
    run_at(NodeId::DEFAULT, scenario, target, log, progress)
}

/// [`run`] against the controller at `node`, on a bus that other nodes may
/// share: the exoskeleton and the host send to `node`, only `node`'s frames
/// are checked, every other node's is counted as foreign and left alone.
pub fn run_at(
    node: NodeId,
    scenario: &Scenario,
    target: &mut dyn Target,
    mut log: Option<&mut FrameLog>,
    progress: Progress<'_>,
) -> Result<Report, TransportError> {
    let wall = Instant::now();
    let mut checker = Checker {
        scenario,
        node,
        report: Report {
            scenario: scenario.name.clone(),
            target: target.name().to_string(),
            seed: scenario.seed,
            samples: scenario.samples(),
            node: node.get(),
            ..Report::default()
        },
        squared_error_sum: 0.0,
        errors_counted: 0,
        judge: CommandJudge::new(scenario.tolerance_deg),
        digest: FrameDigest::new(),
        frames_digest: FrameDigest::new(),
        outstanding: std::collections::VecDeque::new(),
    };
    let mut exoskeleton = Exoskeleton::for_node(node);
    let mut host = Encoder::new(node);
    let period = Duration::from_secs_f64(1.0 / scenario.rate_hz);
    // A sample's latency on the wall clock (a real-time target's figure;
    // nothing is judged by it).
    let mut sent_at: std::collections::VecDeque<Instant> = std::collections::VecDeque::new();
    let drain = |target: &mut dyn Target,
                 checker: &mut Checker<'_>,
                 log: &mut Option<&mut FrameLog>,
                 sent_at: &mut std::collections::VecDeque<Instant>,
                 at: Duration,
                 wait: Duration|
     -> Result<(), TransportError> {
        let deadline = Instant::now() + wait;
        loop {
            let remaining = deadline.saturating_duration_since(Instant::now());
            let Some(frame) = target.receive(remaining)? else {
                return Ok(());
            };
            if let Some(log) = log.as_deref_mut() {
                log.record_at(at, &frame);
            }
            checker.report.frames_received += 1;
            let before = checker.outstanding.len();
            checker.check_frame(&frame);
            for _ in checker.outstanding.len()..before {
                if let Some(sent) = sent_at.pop_front() {
                    let ms = sent.elapsed().as_secs_f64() * 1e3;
                    checker.report.max_response_ms = checker.report.max_response_ms.max(ms);
                }
            }
        }
    };
    let select = host.encode(
        &ModeCommand {
            mode: Mode::Exoskeleton,
        }
        .into(),
    );
    if let Some(log) = log.as_deref_mut() {
        log.record_at(Duration::ZERO, &select);
    }
    target.send(&select)?;
    checker.report.frames_sent += 1;

    let samples = scenario.samples();
    for Sample {
        index: sample,
        at,
        t_s,
        truth,
        counts,
    } in read_samples(scenario)
    {
        // The exoskeleton always encodes (its alive counters advance); in a
        // pause the frames are lost on the way.
        let frames = exoskeleton.frames(&counts);
        let paused = scenario.paused(t_s);
        // The first sample after a pause arrives with its counters as far
        // ahead as samples were lost, on time: the controller uses it, the
        // jump confirmed by the clock, and reports the `sequence-error`.
        target.advance(at)?;
        if !paused {
            for frame in &frames {
                if let Some(log) = log.as_deref_mut() {
                    log.record_at(at, frame);
                }
                target.send(frame)?;
                checker.report.frames_sent += 1;
            }
            checker.report.samples_sent += 1;
            checker.expect(sample, truth);
            sent_at.push_back(Instant::now());
        }
        target.advance(at)?;
        drain(
            target,
            &mut checker,
            &mut log,
            &mut sent_at,
            at,
            Duration::ZERO,
        )?;
        if !progress(sample + 1, samples) {
            return Err(TransportError::Interrupted);
        }
    }
    // The last answers, then the last heartbeat. Not longer than the input
    // timeout after the last sample: the controller would rightly report
    // the end of the stream as a fault.
    let end = period * samples as u32;
    target.advance(end)?;
    let timeout = target.response_timeout();
    let started = Instant::now();
    while !checker.outstanding.is_empty() && started.elapsed() < timeout {
        drain(
            target,
            &mut checker,
            &mut log,
            &mut sent_at,
            end,
            Duration::from_millis(5),
        )?;
    }
    drain(
        target,
        &mut checker,
        &mut log,
        &mut sent_at,
        end,
        timeout.min(Duration::from_millis(30)),
    )?;
    while !checker.outstanding.is_empty() {
        checker.close_oldest();
    }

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
    report.joint_frames_digest = checker.digest.hex();
    report.frames_digest = checker.frames_digest.hex();
    report.wall_time_s = wall.elapsed().as_secs_f64();
    report.passed = report.failures.is_empty()
        && report.joint_frames_failed == 0
        && report.missing_responses == 0
        && report.unexpected_faults.is_empty()
        && report.undecodable_frames == 0
        && report.joint_frames_checked > 0;
    Ok(report)
}
