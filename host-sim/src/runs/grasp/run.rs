//! A grasp scenario run against a controller: the exoskeleton's
//! potentiometers (their own offsets and gains, 12-bit quantisation,
//! Gaussian noise) are calibrated by the two-pose procedure, the hand holds
//! the object while the controller solves the initial grasp, then the
//! object moves and every pose frame is compared with the truth.
//!
//! The run is in lockstep: after each sample the simulator waits for the
//! controller's answer to it (the joint commands, and the pose frames once
//! tracking), so a slow emulated target is measured, not raced.

use super::loss::{FrameLoss, LossError};
pub use super::report::{FloorFigures, GraspReport, StepError, TrajectorySample};
use super::truth::{Truth, TruthError, ground_truth};
use crate::exoskeleton::Exoskeleton;
use crate::exoskeleton::operator::SplitMix64;
use crate::files::candump::FrameLog;
use crate::files::grasp::GraspScenario;
use crate::target::Target;
use crate::transport::TransportError;
use handctl_core::CanFrame;
use handctl_core::acquisition::Jig;
use handctl_core::grasp::pitch_yaw_roll;
use handctl_core::wire::NodeId;
use handctl_core::wire::{
    CHANNELS, COUNTS_MAX, CalibrationAction, CalibrationCommand, Decoder, Encoder, FaultCode,
    GraspAction, GraspBox, GraspCommand, GraspHeights, GraspOutcome, GraspShape, Message, Mode,
    ModeCommand, UnknownSet,
};
use nalgebra::{Matrix3, Vector3};
use std::time::Duration;

/// Samples averaged for each calibration pose: the operator follows the
/// recommended procedure ([`handctl_core::acquisition::RECOMMENDED_SAMPLES`],
/// five seconds a pose, as `handctl calibrate` does by default).
pub const CALIBRATION_SAMPLES: u8 = handctl_core::acquisition::RECOMMENDED_SAMPLES;

/// The noise of the calibration poses is drawn from its own stream, the
/// scenario's seed with these bits flipped, so that the run's own noise
/// (the hold and the motion, from the seed itself) does not depend on how
/// many samples the calibration took.
pub const CALIBRATION_NOISE_STREAM: u64 = 0xCA1B_0000_0000_0000;

/// Why a run could not be carried out (as opposed to a run whose errors
/// miss the targets, which is a [`GraspReport`] with `passed == false`).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The truth could not be built.
    #[error(transparent)]
    Truth(#[from] TruthError),
    /// The link failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The controller did not answer as the protocol says.
    #[error("{0}")]
    Protocol(String),
    /// The scenario's frame loss is not one a stream can have.
    #[error(transparent)]
    Loss(#[from] LossError),
}

/// The exoskeleton's potentiometers: each channel's own offset (counts),
/// slope (degrees per count) and sign.
#[derive(Clone, Copy, Debug)]
pub struct Sensors {
    offsets: [f64; CHANNELS],
    degrees_per_count: [f64; CHANNELS],
    inverted: [bool; CHANNELS],
}

impl Sensors {
    /// Drawn from the scenario's seed within its spread.
    pub fn of(scenario: &GraspScenario) -> Self {
        let mut rng = SplitMix64::new(scenario.seed ^ 0x5EED_5E25);
        let nominal = 300.0 / 4096.0;
        let mut sensors = Sensors {
            offsets: [2048.0; CHANNELS],
            degrees_per_count: [nominal; CHANNELS],
            inverted: [false; CHANNELS],
        };
        for c in 0..CHANNELS {
            sensors.offsets[c] =
                2048.0 + scenario.sensor_offset_spread * (2.0 * rng.next_unit() - 1.0);
            sensors.degrees_per_count[c] =
                nominal * (1.0 + scenario.sensor_gain_spread * (2.0 * rng.next_unit() - 1.0));
            sensors.inverted[c] = scenario.inverted_channels.contains(&c);
        }
        sensors
    }

    /// The counts of `angles_deg` with noise, rounded and clamped.
    pub fn read(
        &self,
        angles_deg: &[f64; CHANNELS],
        noise: f64,
        rng: &mut SplitMix64,
    ) -> [u16; CHANNELS] {
        core::array::from_fn(|c| {
            let sign = if self.inverted[c] { -1.0 } else { 1.0 };
            let ideal = self.offsets[c] + sign * angles_deg[c] / self.degrees_per_count[c];
            (ideal + noise * rng.next_gaussian())
                .round()
                .clamp(0.0, f64::from(COUNTS_MAX)) as u16
        })
    }
}

/// Joint angles of all 16 channels (degrees) with thumb, index and middle
/// from the truth and the ring finger resting.
pub(crate) fn channel_angles(q: &[[f64; 4]; 3]) -> [f64; CHANNELS] {
    let ring = [30.0, 0.0, 30.0, 20.0];
    core::array::from_fn(|c| {
        let (f, j) = (c / 4, c % 4);
        if f < 3 { q[f][j].to_degrees() } else { ring[j] }
    })
}

/// The second pose of `jig`, degrees per channel: where the simulated
/// operator holds the exoskeleton for the calibration's second capture.
pub(crate) fn jig_angles_deg(jig: &Jig) -> [f64; CHANNELS] {
    jig.pose_b
        .map(|angle| f64::from(angle.millidegrees()) / 1000.0)
}

/// The rotation angle between two orientations, degrees.
pub fn rotation_error_deg(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let r = a.transpose() * b;
    ((r.trace() - 1.0) / 2.0)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

struct Session<'a> {
    target: &'a mut dyn Target,
    log: Option<&'a mut FrameLog>,
    host: Encoder,
    exoskeleton: Exoskeleton,
    decoder: Decoder,
    at: Duration,
    period: Duration,
    frames_received: usize,
    digest: crate::check::FrameDigest,
    samples: usize,
    faults: Vec<String>,
    /// Frame loss once tracking runs.
    loss: Option<FrameLoss>,
    frames_lost: usize,
}

/// The pose frames of one tracked sample.
#[derive(Clone, Copy, Default)]
struct PoseSet {
    position: Option<handctl_core::wire::ObjectPosition>,
    orientation: Option<handctl_core::wire::ObjectOrientation>,
    solved: [Option<handctl_core::wire::SolvedJoints>; 2],
    class: Option<handctl_core::wire::GraspClassReport>,
}

/// What arrived in answer to one sample.
#[derive(Default)]
struct Answer {
    grasp: Option<handctl_core::wire::GraspResult>,
    /// Complete pose sets, in the order they came: a sample that lost one
    /// frame is completed (its lost group filled from its last reading) by
    /// the next sample's first frame, so its pose comes before the next
    /// sample's own.
    poses: Vec<PoseSet>,
    /// The pose set being received.
    building: PoseSet,
    calibrated: usize,
    joint_commands: usize,
    /// Groups whose frame of this sample was lost, one bit each.
    lost_groups: u8,
}
impl Session<'_> {
    fn send(&mut self, message: &Message) -> Result<(), RunError> {
        let frame = self.host.encode(message);
        self.put(&frame)
    }

    fn put(&mut self, frame: &CanFrame) -> Result<(), RunError> {
        if let Some(log) = self.log.as_deref_mut() {
            log.record_at(self.at, frame);
        }
        self.target.sending_at(self.at);
        self.target.send(frame)?;
        Ok(())
    }

    /// Sends one sample and collects the answer: every frame up to the
    /// last one the sample must produce (`want_pose`: the pose frames too).
    fn sample(&mut self, counts: &[u16; CHANNELS], want_pose: bool) -> Result<Answer, RunError> {
        let mut lost_groups = 0u8;
        for (group, frame) in self.exoskeleton.frames(counts).into_iter().enumerate() {
            if self.loss.as_mut().is_some_and(FrameLoss::lose) {
                self.frames_lost += 1;
                lost_groups |= 1 << group;
                continue;
            }
            self.put(&frame)?;
        }
        self.target.advance(self.at)?;
        self.samples += 1;
        let mut answer = Answer {
            lost_groups,
            ..Answer::default()
        };
        let drain = self.loss.is_some() && self.target.response_timeout().is_zero();
        let wait = self.target.response_timeout().max(Duration::from_millis(1));
        let deadline = std::time::Instant::now() + wait * 5;
        loop {
            let pose_done = !answer.poses.is_empty();
            let done =
                answer.joint_commands >= 4 && (!want_pose || pose_done || answer.grasp.is_some());
            // Under loss a target that answers at once (in process) is
            // drained: after a lost frame the answer may hold two samples'
            // frames.
            if done && !drain {
                break;
            }
            let remaining = deadline.saturating_duration_since(std::time::Instant::now());
            let Some(frame) = self.target.receive(remaining)? else {
                if self.target.response_timeout().is_zero() {
                    break;
                }
                return Err(RunError::Protocol(format!(
                    "no complete answer to sample {} within {:?}",
                    self.samples,
                    wait * 5
                )));
            };
            self.frames_received += 1;
            self.digest.frame(&frame);
            if let Some(log) = self.log.as_deref_mut() {
                log.record_at(self.at, &frame);
            }
            let decoded = self
                .decoder
                .decode(&frame)
                .map_err(|e| RunError::Protocol(format!("controller frame rejected: {e}")))?;
            match decoded.message {
                Message::JointCommand(_) => answer.joint_commands += 1,
                Message::GraspResult(r) => answer.grasp = Some(r),
                // A fresh pose ends with its GraspClass frame, a held one with
                // its second SolvedJoints frame.
                Message::ObjectPosition(p) => {
                    answer.building = PoseSet {
                        position: Some(p),
                        ..PoseSet::default()
                    }
                }
                Message::ObjectOrientation(o) => answer.building.orientation = Some(o),
                Message::SolvedJoints(j) => {
                    if let Some(slot) = answer.building.solved.get_mut(usize::from(j.half)) {
                        *slot = Some(j);
                    }
                    if j.half == 1 && j.held {
                        answer.poses.push(core::mem::take(&mut answer.building));
                    }
                }
                Message::CalibrationResult(_) => answer.calibrated += 1,
                Message::GraspClass(c) => {
                    answer.building.class = Some(c);
                    answer.poses.push(core::mem::take(&mut answer.building));
                }
                Message::Fault(f) => {
                    let name = f.code.name().to_string();
                    if !self.faults.contains(&name) {
                        self.faults.push(name);
                    }
                }
                _ => {}
            }
        }
        self.at += self.period;
        Ok(answer)
    }
}

/// Runs `scenario` on `target` (its noise and unknown set overridden when
/// given) and compares what the controller reports with the truth.
pub fn run(
    scenario: &GraspScenario,
    truth: &Truth,
    target: &mut dyn Target,
    log: Option<&mut FrameLog>,
) -> Result<GraspReport, RunError> {
    let wall = std::time::Instant::now();
    // Checked before the run, applied once tracking begins.
    let lossy = if scenario.frame_loss > 0.0 {
        Some(FrameLoss::new(
            scenario.frame_loss,
            scenario.frame_loss_burst,
            scenario.seed ^ 0x1055,
        )?)
    } else {
        None
    };
    let sensors = Sensors::of(scenario);
    let mut calibration_rng = SplitMix64::new(scenario.seed ^ CALIBRATION_NOISE_STREAM);
    let mut rng = SplitMix64::new(scenario.seed);
    let noise = scenario.noise_counts_rms;
    let period = Duration::from_secs_f64(1.0 / scenario.rate_hz);
    let mut s = Session {
        target,
        log,
        host: Encoder::new(NodeId::DEFAULT),
        exoskeleton: Exoskeleton::new(),
        decoder: Decoder::new(NodeId::DEFAULT, 3),
        at: Duration::ZERO,
        period,
        frames_received: 0,
        digest: crate::check::FrameDigest::new(),
        samples: 0,
        faults: Vec::new(),
        loss: None,
        frames_lost: 0,
    };
    s.send(
        &ModeCommand {
            mode: Mode::Exoskeleton,
        }
        .into(),
    )?;
    // Two-pose calibration: all joints at zero, then the controller's jig.
    for (action, angles) in [
        (CalibrationAction::CaptureZero, [0.0; CHANNELS]),
        (CalibrationAction::CaptureJig, jig_angles_deg(&Jig::DEFAULT)),
    ] {
        s.send(
            &CalibrationCommand {
                action,
                samples: CALIBRATION_SAMPLES,
            }
            .into(),
        )?;
        let mut reported = 0;
        for _ in 0..CALIBRATION_SAMPLES {
            let counts = sensors.read(&angles, noise, &mut calibration_rng);
            reported += s.sample(&counts, false)?.calibrated;
        }
        if action == CalibrationAction::CaptureJig && reported != CHANNELS {
            return Err(RunError::Protocol(format!(
                "{reported} calibration results, {CHANNELS} expected"
            )));
        }
    }
    // The grasp: partial knowledge, then the command, while the hand holds.
    let centimm = |v: f64| (v * 100.0).round() as i16;
    let (shape, heights) = match truth.shape {
        handctl_core::grasp::ObjectShape::Cylinder { a, b, c } => (GraspShape::Cylinder, [a, b, c]),
        handctl_core::grasp::ObjectShape::Sphere { a, b, c } => (GraspShape::Sphere, [a, b, c]),
        handctl_core::grasp::ObjectShape::Parallelepiped {
            length,
            height,
            e,
            a,
            b,
            c,
        } => {
            s.send(
                &GraspBox {
                    length_centimm: centimm(length),
                    height_centimm: centimm(height),
                    thumb_offset_centimm: centimm(e),
                }
                .into(),
            )?;
            (GraspShape::Parallelepiped, [a, b, c])
        }
    };
    s.send(
        &GraspHeights {
            heights_centimm: heights.map(centimm),
        }
        .into(),
    )?;
    let unknown = if scenario.unknown_name == "case-2" {
        UnknownSet::Case2
    } else {
        UnknownSet::Case1
    };
    s.send(
        &GraspCommand {
            action: GraspAction::Grasp,
            shape,
            unknown,
            nominal_centimm: (scenario.nominal_dimension * 100.0).round() as u16,
            samples: scenario.grasp_samples,
        }
        .into(),
    )?;
    let mut report = GraspReport {
        scenario: scenario.name.clone(),
        target: s.target.name().to_string(),
        unknown: scenario.unknown_name.clone(),
        noise_counts_rms: noise,
        true_dimension_mm: scenario.object.dimension(),
        ..GraspReport::default()
    };
    let start = truth.steps.first().map(|t| t.state);
    let mut grasped = false;
    let mut waiting = true;
    // The last sample that lost a frame but not all four, its number and
    // whether it lost only one: the controller may complete it when the
    // next frame arrives.
    let mut incomplete: Option<(usize, usize, bool)> = None;
    // Per group, the truth step of its last delivered frame: the age the
    // pose of a filled sample must carry.
    let mut last_delivered: [Option<usize>; 4] = [None; 4];
    let mut expected_age = 0u8;
    // The samples since the last pose that came with frames and were not
    // answered: the step across a gap to the newest sample is answered by
    // the next sample, at a lag below the full one (`late`).
    let mut unanswered = LateAnswers::default();
    // After the last step, one more sample of the last posture, not lost
    // and not scored, when the last one lost a frame: its first frame
    // completes that one, as the stream's next sample would; or when the
    // last one's step crossed a gap: its answer is the next sample's.
    for k in 0..=truth.steps.len() {
        let flush = k == truth.steps.len();
        if flush && ((incomplete.is_none() && !unanswered.due()) || !grasped) {
            break;
        }
        let Some(step) = truth.steps.get(k.min(truth.steps.len().saturating_sub(1))) else {
            break;
        };
        let counts = sensors.read(&channel_angles(&step.state.q), noise, &mut rng);
        // The answer to the grasp comes with the last averaged sample.
        let result_due = waiting && k + 1 >= usize::from(scenario.grasp_samples);
        if flush && let Some(loss) = s.loss.as_mut() {
            loss.stop();
        }
        let answer = s.sample(&counts, grasped || result_due)?;
        for (group, slot) in last_delivered.iter_mut().enumerate() {
            if answer.lost_groups & (1 << group) == 0 {
                *slot = Some(k);
            }
        }
        if let Some(result) = answer.grasp {
            if result.outcome == GraspOutcome::Solving {
                // One iteration per sample: the outcome comes later.
                continue;
            }
            waiting = false;
            match result.outcome {
                GraspOutcome::Grasped => {
                    grasped = true;
                    s.loss = lossy.clone();
                    report.dimension_mm = f64::from(result.dimension_centimm) / 100.0;
                    report.grasp_iterations = result.iterations;
                    report.dimension_error_mm =
                        (report.dimension_mm - report.true_dimension_mm).abs();
                }
                other => {
                    return Err(RunError::Protocol(format!(
                        "the initial grasp failed: {other:?} after {} iterations, residual {} um",
                        result.iterations, result.residual_um
                    )));
                }
            }
            continue;
        }
        if !grasped {
            continue;
        }
        let delivered = answer.lost_groups != 0b1111;
        let whole = answer.lost_groups == 0;
        let mut poses = answer.poses.into_iter();
        // The sample before, if it lost a frame, was completed by this
        // one's first frame or closed at this instant (half a period after
        // its own first frame, without waiting for a frame), or never will
        // be.
        if let Some((j, sample, single)) = incomplete.take() {
            // One pose after a whole sample is that sample's, unless it
            // carries the stand-in's age of the one before: then it is
            // that one's, and this one's step crossed a gap and is
            // answered by the next sample (`LateAnswers`).
            let theirs = whole
                && poses.len() == 1
                && expected_age > 0
                && poses
                    .as_slice()
                    .first()
                    .and_then(|pose| pose.position)
                    .is_some_and(|p| p.filled_age == expected_age);
            let extra = poses.len().saturating_sub(usize::from(whole && !theirs));
            let first = if extra > 0 { poses.next() } else { None };
            match (extra, first) {
                (1, Some(pose)) => {
                    let age = pose.position.map_or(0, |p| p.filled_age);
                    if age != expected_age {
                        return Err(RunError::Protocol(format!(
                            "sample {sample}: filled with a reading {age} samples old, {expected_age} expected"
                        )));
                    }
                    unanswered.answered(&mut report, j, &pose);
                    record(&mut report, scenario, &truth.steps, j, &pose, sample);
                    report.filled_samples += 1;
                }
                (0, _) => {
                    report.untracked_samples += 1;
                    report.untracked_fillable += usize::from(single);
                    unanswered.push(j, single, single);
                }
                _ => {
                    return Err(RunError::Protocol(format!(
                        "sample {}: {} pose sets for one incomplete sample",
                        s.samples, extra
                    )));
                }
            }
        }
        if flush {
            if let Some(pose) = poses.next()
                && unanswered.answered(&mut report, k, &pose)
            {
                record(&mut report, scenario, &truth.steps, k, &pose, s.samples);
            }
            break;
        }
        if delivered {
            if !whole {
                // One frame lost, and its group's last reading recent
                // enough to stand in (`MAX_FILL_AGE`): the sample is due a
                // step.
                let fillable = answer.lost_groups.count_ones() == 1
                    && (0..4)
                        .filter(|g| answer.lost_groups & (1 << g) != 0)
                        .all(|g| {
                            last_delivered.get(g).copied().flatten().is_some_and(|at| {
                                k - at <= usize::from(handctl_core::controller::MAX_FILL_AGE)
                            })
                        });
                incomplete = Some((k, s.samples, fillable));
                // The lost fingers of the three tracked ones are reported
                // with the age of the oldest of their last readings.
                expected_age = (0..3)
                    .filter(|g| answer.lost_groups & (1 << g) != 0)
                    .filter_map(|g| last_delivered.get(g).copied().flatten())
                    .map(|at| {
                        u8::try_from(k - at)
                            .unwrap_or(u8::MAX)
                            .min(handctl_core::wire::FILLED_AGE_MAX)
                    })
                    .max()
                    .unwrap_or(0);
            }
        } else {
            // No frame of this sample came: no step, now or later.
            report.untracked_samples += 1;
        }
        if !whole {
            continue;
        }
        let Some(pose) = poses.next() else {
            if s.loss.is_some() {
                // Every frame came, but one was refused (its counter jumped
                // further than the controller uses after many losses on its
                // stream, or the stream's supervision was not valid), or
                // its step crossed a gap and is answered by the next.
                report.untracked_samples += 1;
                report.untracked_fillable += 1;
                unanswered.push(k, true, false);
                continue;
            }
            return Err(RunError::Protocol(format!(
                "sample {}: pose frames missing",
                s.samples
            )));
        };
        unanswered.answered(&mut report, k, &pose);
        record(&mut report, scenario, &truth.steps, k, &pose, s.samples);
    }
    if let Some((_, _, single)) = incomplete {
        report.untracked_samples += 1;
        report.untracked_fillable += usize::from(single);
    }
    if !grasped {
        return Err(RunError::Protocol(
            "no answer to the grasp command".to_string(),
        ));
    }
    report.steps = report.per_step.len();
    let n = report.steps.max(1) as f64;
    let mean_square =
        |f: fn(&StepError) -> f64| report.per_step.iter().map(|e| f(e).powi(2)).sum::<f64>() / n;
    report.rms_position_mm = mean_square(|e| e.position_mm).sqrt();
    report.rms_orientation_deg = mean_square(|e| e.orientation_deg).sqrt();
    if let (Some(first), Some(last)) = (start, truth.steps.last()) {
        report.rotation_deg = rotation_error_deg(&first.orientation, &last.state.orientation);
        report.translation_mm = (last.state.position - first.position).norm();
    }
    report.samples = s.samples;
    report.frames_received = s.frames_received;
    report.frames_digest = s.digest.hex();
    report.frame_loss = scenario.frame_loss;
    report.frame_loss_burst = scenario.frame_loss_burst;
    report.frames_lost = s.frames_lost;
    report.faults = s.faults;
    report.targets = scenario.targets.under_loss(scenario.frame_loss);
    judge(&mut report, scenario.noise_counts_rms);
    report.wall_s = wall.elapsed().as_secs_f64();
    Ok(report)
}

/// Sets `report.passed` and `report.misses` from its figures, its targets
/// and, where it has one, its offline floor ([`GraspReport::floor`]: the
/// orientation then passes within its target or, where the target is below
/// the floor, within 10 % of the floor, [`within_target_or_floor`]).
/// `noise_counts_rms` only words a `sensor-stuck` fault's miss.
pub fn judge(report: &mut GraspReport, noise_counts_rms: f64) {
    let t = &report.targets;
    let mut misses = Vec::new();
    for (name, value, limit, unit) in [
        ("dimension", report.dimension_error_mm, t.dimension_mm, "mm"),
        ("position", report.worst_position_mm, t.position_mm, "mm"),
        (
            "re-solved joints",
            report.worst_joints_deg,
            t.joints_deg,
            "deg",
        ),
    ] {
        if value.is_nan() || value > limit {
            misses.push(format!("{name} {value:.3} {unit} > {limit} {unit}"));
        }
    }
    let (orientation, limit) = (report.worst_orientation_deg, t.orientation_deg);
    match &report.floor {
        None if orientation.is_nan() || orientation > limit => {
            misses.push(format!("orientation {orientation:.3} deg > {limit} deg"));
        }
        Some(floor) if !within_target_or_floor(orientation, floor.worst_orientation_deg, limit) => {
            let floor_deg = floor.worst_orientation_deg;
            misses.push(if floor_deg > limit {
                format!(
                    "orientation {orientation:.3} deg > {limit} deg and above 1.1 times the \
                     offline floor's {floor_deg:.3} deg"
                )
            } else {
                format!(
                    "orientation {orientation:.3} deg > {limit} deg (the offline floor's \
                     {floor_deg:.3} deg is below the target: {:.2} times it)",
                    orientation / floor_deg
                )
            });
        }
        _ => {}
    }
    let lossy = report.frame_loss > 0.0;
    if report.held_steps > 0 && !lossy {
        misses.push(format!("{} steps held", report.held_steps));
    }
    if report.untracked_fillable > 0 {
        misses.push(format!(
            "{} samples with three or four frames not tracked",
            report.untracked_fillable
        ));
    }
    let unexpected: Vec<&str> = report
        .faults
        .iter()
        .map(String::as_str)
        .filter(|&f| !expected_fault(f, lossy))
        .collect();
    if !unexpected.is_empty() {
        let mut miss = format!("faults: {}", unexpected.join(", "));
        if unexpected.contains(&"sensor-stuck") && noise_counts_rms < 0.5 {
            miss.push_str(&format!(
                " (noise {noise_counts_rms} counts rms: a joint held still reads one code, and the \
                 controller's stuck test, setting 0x21 stuck-samples, expects at least \
                 half a count of noise)"
            ));
        }
        misses.push(miss);
    }
    report.passed = misses.is_empty();
    report.misses = misses;
}

/// The tracking targets' rule for the orientation against the offline
/// floor (docs/validation.md, "The offline floor"): the online worst
/// within `target_deg`, or, where the target is below the floor's worst,
/// within 10 % of the floor. NaN meets nothing.
pub fn within_target_or_floor(online_deg: f64, floor_deg: f64, target_deg: f64) -> bool {
    online_deg <= target_deg || (floor_deg > target_deg && online_deg <= 1.1 * floor_deg)
}

/// Whether fault `name` is what the run's conditions cause rather than a
/// defect: the reset that clears the faults of the startup, and under frame
/// loss what a lost frame is reported as (docs/reliability.md): the alive
/// counter's jump (`sequence-error`), a group silent for longer than the
/// input timeout (`input-timeout`) and a step across a gap that did not
/// converge or would stand on a stale reading (`tracking-held`, whose
/// repeated pose is inside the worst figures).
fn expected_fault(name: &str, lossy: bool) -> bool {
    name == FaultCode::ErrorReset.name()
        || (lossy
            && [
                FaultCode::SequenceError,
                FaultCode::InputTimeout,
                FaultCode::TrackingHeld,
            ]
            .iter()
            .any(|f| f.name() == name))
}

/// The samples since the last pose that came with frames and got no pose
/// of their own, counted untracked until a pose shows that their step was
/// made: the controller does not answer the step across a gap to the
/// newest sample (one Newton iteration from that far, docs/reliability.md)
/// and describes that sample in the next answer instead, at a lag below
/// the session's full lag. A sample described later at the full lag is
/// not one of them: that is the window's estimate of a sample whose frames
/// were not used, and it stays untracked.
#[derive(Default)]
struct LateAnswers {
    /// Each sample's truth index, whether it was due a step (four frames,
    /// or three and a recent stand-in) and whether it lost one frame.
    samples: Vec<(usize, bool, bool)>,
}

impl LateAnswers {
    fn push(&mut self, sample: usize, due: bool, filled: bool) {
        self.samples.push((sample, due, filled));
    }

    /// Whether one of them was due a step.
    fn due(&self) -> bool {
        self.samples.iter().any(|&(_, due, _)| due)
    }

    /// The pose that answers sample `answered`: the unanswered sample it
    /// describes, if any, was tracked after all (true).
    fn answered(&mut self, report: &mut GraspReport, answered: usize, pose: &PoseSet) -> bool {
        let late = pose.orientation.and_then(|o| {
            (o.lag < handctl_core::controller::grasp::TRACKING_LAG)
                .then(|| answered.checked_sub(usize::from(o.lag)))
                .flatten()
        });
        if let Some(&(_, due, filled)) = self.samples.iter().find(|(k, _, _)| Some(*k) == late) {
            report.untracked_samples -= 1;
            report.untracked_fillable -= usize::from(due);
            report.filled_samples += usize::from(filled);
            self.samples.clear();
            return true;
        }
        self.samples.clear();
        false
    }
}

/// Compares the pose frames that answer sample `answered` with the truth of
/// the sample they describe (their lag before it) and adds them to the
/// report.
fn record(
    report: &mut GraspReport,
    scenario: &GraspScenario,
    truth: &[super::truth::TruthStep],
    answered: usize,
    pose: &PoseSet,
    sample: usize,
) {
    let (Some(p), Some(o), [Some(j0), Some(j1)]) = (pose.position, pose.orientation, pose.solved)
    else {
        return;
    };
    // The pose describes the sample its lag before the one it answers.
    let Some(step) = answered
        .checked_sub(usize::from(o.lag))
        .and_then(|k| truth.get(k))
    else {
        return;
    };
    let position = Vector3::from(p.position_centimm.map(|v| f64::from(v) / 100.0));
    let angles = o
        .angles_centideg
        .map(|v| (f64::from(v) / 100.0).to_radians());
    let orientation = pitch_yaw_roll(angles);
    let solved: Vec<f64> = j0
        .angles_centideg
        .iter()
        .chain(&j1.angles_centideg)
        .map(|v| f64::from(*v) / 100.0)
        .collect();
    let truth_solved: Vec<f64> = scenario
        .unknown
        .iter()
        .map(|&(f, j)| step.state.q[f][j].to_degrees())
        .collect();
    let error = StepError {
        t_s: step.t_s,
        position_mm: (position - step.state.position).norm(),
        orientation_deg: rotation_error_deg(&orientation, &step.state.orientation),
        joints_deg: solved
            .iter()
            .zip(&truth_solved)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max),
        held: p.held,
    };
    report.held_steps += usize::from(p.held);
    if let Some(c) = pose.class {
        *report
            .recognised
            .entry(class_name(c.class).to_string())
            .or_default() += 1;
    }
    report.worst_position_mm = report.worst_position_mm.max(error.position_mm);
    report.worst_orientation_deg = report.worst_orientation_deg.max(error.orientation_deg);
    report.worst_joints_deg = report.worst_joints_deg.max(error.joints_deg);
    report.per_step.push(error);
    let true_angles = handctl_core::grasp::tracking::pitch_yaw_roll_of(&step.state.orientation);
    report.trajectory.push(TrajectorySample {
        t_s: step.t_s,
        sample,
        position: [position.x, position.y, position.z],
        true_position: [
            step.state.position.x,
            step.state.position.y,
            step.state.position.z,
        ],
        angles_deg: angles.map(f64::to_degrees),
        true_angles_deg: true_angles.map(f64::to_degrees),
        solved_deg: core::array::from_fn(|k| solved[k]),
        true_solved_deg: core::array::from_fn(|k| truth_solved[k]),
        joints_deg: step.state.q.map(|f| f.map(f64::to_degrees)),
        true_contacts: step.state.contacts.map(|c| [c.eta, c.zeta]),
    });
}

/// The name of a `GraspClass` frame's class code.
pub fn class_name(code: u8) -> &'static str {
    match code {
        1 => "cylindrical-power",
        2 => "coal-hammer-type-1",
        3 => "coal-hammer-type-2",
        4 => "spherical-power",
        5 => "fingertip-circular",
        6 => "fingertip-prismatic",
        7 => "lateral-pinch",
        8 => "pinch",
        _ => "none",
    }
}

/// Builds the truth and runs.
pub fn run_scenario(
    scenario: &GraspScenario,
    target: &mut dyn Target,
    log: Option<&mut FrameLog>,
) -> Result<GraspReport, RunError> {
    let truth = ground_truth(scenario)?;
    run(scenario, &truth, target, log)
}

#[cfg(test)]
mod tests {
    use super::{FloorFigures, GraspReport, judge, within_target_or_floor};

    /// A run within every target of [`crate::files::grasp::Targets::default`]
    /// but the orientation's, which is `orientation_deg`.
    fn report(orientation_deg: f64, floor_deg: Option<f64>) -> GraspReport {
        GraspReport {
            dimension_error_mm: 0.02,
            worst_position_mm: 0.1,
            worst_joints_deg: 0.07,
            worst_orientation_deg: orientation_deg,
            floor: floor_deg.map(|floor| FloorFigures {
                worst_orientation_deg: floor,
                rms_orientation_deg: floor / 2.0,
                worst_position_mm: 0.1,
                ratio: orientation_deg / floor,
            }),
            ..GraspReport::default()
        }
    }

    fn misses(orientation_deg: f64, floor_deg: Option<f64>) -> Vec<String> {
        let mut report = report(orientation_deg, floor_deg);
        report.targets = Default::default();
        judge(&mut report, 1.0);
        assert_eq!(report.passed, report.misses.is_empty());
        report.misses
    }

    #[test]
    fn the_floor_loosens_the_orientation_only_where_the_target_is_below_it() {
        assert!(misses(0.45, None).is_empty());
        assert_eq!(misses(0.55, None), ["orientation 0.550 deg > 0.5 deg"]);
        // The floor above the target: within 10 % of it passes.
        assert!(misses(0.55, Some(0.52)).is_empty());
        assert_eq!(
            misses(0.58, Some(0.52)),
            ["orientation 0.580 deg > 0.5 deg and above 1.1 times the offline floor's 0.520 deg"]
        );
        // The floor below the target: the target stands, the ratio is said.
        assert_eq!(
            misses(0.586, Some(0.387)),
            [
                "orientation 0.586 deg > 0.5 deg (the offline floor's 0.387 deg is below the \
                 target: 1.51 times it)"
            ]
        );
        assert!(misses(0.4, Some(0.387)).is_empty());
        assert_eq!(misses(f64::NAN, None).len(), 1);
        assert_eq!(misses(f64::NAN, Some(0.6)).len(), 1);
        assert!(!within_target_or_floor(0.6, f64::NAN, 0.5));
    }

    #[test]
    fn the_other_targets_are_judged_with_or_without_a_floor() {
        for floor in [None, Some(0.6)] {
            let mut report = report(0.3, floor);
            report.targets = Default::default();
            report.worst_position_mm = 0.4;
            report.held_steps = 2;
            report.faults = vec!["sensor-stuck".into()];
            judge(&mut report, 0.2);
            assert!(!report.passed);
            assert_eq!(report.misses.len(), 3, "{:?}", report.misses);
            assert!(report.misses[0].starts_with("position 0.400 mm > 0.3 mm"));
            assert!(report.misses[2].contains("expects at least half a count of noise"));
        }
    }
}
