//! Fault injection: `handctl sim SCENARIO --faults FAULTS.toml`.
//!
//! The scenario's exoskeleton streams as usual; between it and the
//! controller the faults of the file act on the potentiometers (a stuck,
//! open or shorted channel) and on the frames (random and burst loss,
//! duplication, reordering within a stream, delay, bit corruption, a
//! babbling sender). Every answer is checked, and every fault's expected
//! reaction is checked and reported:
//!
//! * **always**: a fresh (not `held`) joint command answers a sample whose
//!   four frames all arrived intact and in order, in the step they
//!   completed it, within the scenario's tolerance of that sample's truth;
//!   a `held` command repeats, joint by joint, the last commanded angle (or,
//!   for a finger with a faulty channel, the current sample's measured
//!   angle of a good joint); a `limited` one (the way back from a hold)
//!   answers a verified sample too, its difference to the truth shrinking
//!   by at most the return's velocity a sample; every fault frame is one an
//!   active fault explains;
//! * **per fault**: the fault frame its kind must raise (`crc-error`,
//!   `sequence-error`, `input-timeout` within three periods of a silence,
//!   `input-invalid` when the corruption is dense, `sensor-stuck`,
//!   `sensor-open-or-shorted` naming the channel), the held posture during a
//!   silence and `error-reset` after it, nothing at all for a foreign
//!   babbling sender, and every intact sample answered where the fault
//!   leaves the stream valid.
//!
//! The run is in process: each answer is matched to the step that caused
//! it, which the emulator's wall-clock link does not allow.

use crate::check::CommandJudge;
use crate::exoskeleton::Exoskeleton;
use crate::exoskeleton::operator::{SplitMix64, read_counts, true_angles};
use crate::files::candump::FrameLog;
use crate::files::faults::{Fault, FaultKind, FaultPlan};
use crate::files::scenario::Scenario;
use crate::target::Target;
use crate::transport::TransportError;
use handctl_core::CanFrame;
use handctl_core::controller::TransportEvent;
use handctl_core::wire::{
    Encoder, FINGERS, FaultCode, JointCommand, Message, MessageKind, Mode, ModeCommand, POT_FRAMES,
};
use serde::Serialize;
use std::time::Duration;

/// How one fault went.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Reaction {
    /// The fault.
    pub fault: String,
    /// What it did (frames lost, corrupted, ...).
    pub injected: String,
    /// What the controller must do.
    pub expected: String,
    /// What it did.
    pub observed: String,
    /// As expected.
    pub ok: bool,
}

/// The outcome of a run with faults.
#[derive(Clone, Debug, Default, Serialize)]
pub struct FaultReport {
    /// The scenario.
    pub scenario: String,
    /// The faults file.
    pub faults_file: String,
    /// Samples the exoskeleton produced.
    pub samples: usize,
    /// Samples whose four frames arrived intact and in order.
    pub verified_samples: usize,
    /// Of those, answered with fresh commands.
    pub answered_samples: usize,
    /// Fresh commands, each checked against its sample's truth.
    pub fresh_commands: usize,
    /// Held commands, each checked against the last commanded angles.
    pub held_commands: usize,
    /// Limited commands (on the way back from a hold), each checked to close
    /// on the truth within the return's velocity.
    pub limited_commands: usize,
    /// Largest |commanded - true| of a fresh command, degrees.
    pub max_error_deg: f64,
    /// Every fault's reaction.
    pub reactions: Vec<Reaction>,
    /// What went wrong (the first few).
    pub failures: Vec<String>,
    /// Every check held.
    pub passed: bool,
}

impl FaultReport {
    /// A human-readable summary.
    pub fn summary(&self) -> String {
        let mut out = format!(
            "scenario       {} with {}\n\
             samples        {} produced, {} arrived intact, {} answered\n\
             commands       {} fresh (each its own verified sample's, worst error {:.3} deg), {} held, {} limited on the way back\n",
            self.scenario,
            self.faults_file,
            self.samples,
            self.verified_samples,
            self.answered_samples,
            self.fresh_commands,
            self.max_error_deg,
            self.held_commands,
            self.limited_commands
        );
        for r in &self.reactions {
            out.push_str(&format!(
                "{} {}\n    injected: {}\n    expected: {}\n    observed: {}\n",
                if r.ok { "ok  " } else { "FAIL" },
                r.fault,
                r.injected,
                r.expected,
                r.observed
            ));
        }
        for failure in &self.failures {
            out.push_str(&format!("  - {failure}\n"));
        }
        out.push_str(&format!(
            "result         {}\n",
            if self.passed { "PASS" } else { "FAIL" }
        ));
        out
    }
}

/// Per fault: what was done and what the controller answered.
#[derive(Default)]
struct Tally {
    injected: usize,
    /// Steps at which fault frames of each code arrived (with detail).
    codes: Vec<(usize, FaultCode, u8)>,
    /// Held commands during the fault.
    held: usize,
    /// Verified samples during the fault, and those answered.
    verified: usize,
    answered: usize,
    /// Densest corruption: most corrupted frames among 16 consecutive.
    densest: usize,
    /// Frames from the controller while its transport was bus-off.
    sent_while_off: usize,
    /// Answers to verified samples within a second after the fault.
    resumed: usize,
}

/// A sample on its way: which of its frames arrived intact.
struct InFlight {
    sample: usize,
    truth: [f64; 16],
    arrived: [bool; POT_FRAMES],
    spoiled: bool,
    answered: [bool; FINGERS],
}

/// Runs `scenario` with `plan`'s faults against `target` (in process).
pub fn run(
    scenario: &Scenario,
    plan: &FaultPlan,
    target: &mut dyn Target,
    mut log: Option<&mut FrameLog>,
) -> Result<FaultReport, TransportError> {
    let period = Duration::from_secs_f64(1.0 / scenario.rate_hz);
    let period_s = period.as_secs_f64();
    let mut report = FaultReport {
        scenario: scenario.name.clone(),
        faults_file: plan.source.display().to_string(),
        samples: scenario.samples(),
        ..FaultReport::default()
    };
    let mut fail = |report: &mut FaultReport, what: String| {
        if report.failures.len() < 12 {
            report.failures.push(what);
        }
    };
    let mut noise = SplitMix64::new(scenario.seed);
    let mut draws = SplitMix64::new(plan.seed);
    let mut exoskeleton = Exoskeleton::new();
    let mut babbler = SplitMix64::new(plan.seed ^ 0xBABB1E);
    let mut tallies: Vec<Tally> = plan.faults.iter().map(|_| Tally::default()).collect();
    let mut frozen: Vec<Option<u16>> = plan.faults.iter().map(|_| None).collect();
    let mut bus_off: Vec<bool> = plan.faults.iter().map(|_| false).collect();
    // Frames held back: (step to deliver at, sample, group, frame,
    // overtaken by its stream's next frame rather than delayed with its
    // sample).
    let mut late: Vec<(usize, usize, usize, CanFrame, bool)> = Vec::new();
    let mut flights: Vec<InFlight> = Vec::new();
    // The newest sample delivered per group stream, to see reordering.
    let mut newest: [Option<usize>; POT_FRAMES] = [None; POT_FRAMES];
    let mut commands = CommandJudge::new(scenario.tolerance_deg);
    // Recent potentiometer frames: corrupted or not (for the density).
    let mut recent: Vec<Vec<bool>> = plan.faults.iter().map(|_| Vec::new()).collect();

    let select = Encoder::new().encode(
        &ModeCommand {
            mode: Mode::Exoskeleton,
        }
        .into(),
    );
    target.send(&select)?;
    let samples = scenario.samples();
    for step in 0..samples {
        let at = period * step as u32;
        let t_s = at.as_secs_f64();
        let truth = true_angles(scenario, t_s);
        let mut counts = read_counts(
            &scenario.hand,
            &truth,
            scenario.noise_counts_rms,
            &mut noise,
        );
        for (f, fault) in plan.faults.iter().enumerate() {
            let channel = match fault.kind {
                FaultKind::Stuck { channel }
                | FaultKind::Open { channel }
                | FaultKind::Short { channel } => usize::from(channel),
                _ => continue,
            };
            let Some(count) = counts.get_mut(channel) else {
                continue;
            };
            if !fault.active(t_s) {
                continue;
            }
            tallies[f].injected += 1;
            *count = match fault.kind {
                FaultKind::Stuck { .. } => *frozen[f].get_or_insert(*count),
                FaultKind::Open { .. } => 0,
                _ => 4095,
            };
        }
        let frames = exoskeleton.frames(&counts);
        for (f, fault) in plan.faults.iter().enumerate() {
            if fault.kind != FaultKind::BusOff {
                continue;
            }
            if fault.active(t_s) != bus_off[f] {
                bus_off[f] = fault.active(t_s);
                let event = if bus_off[f] {
                    TransportEvent::BusOff
                } else {
                    TransportEvent::Recovered
                };
                target.transport(at, event)?;
            }
        }
        let off = bus_off.iter().any(|&b| b);
        flights.push(InFlight {
            sample: step,
            truth,
            arrived: [false; POT_FRAMES],
            spoiled: false,
            answered: [false; FINGERS],
        });
        // This step's deliveries: the late frames due now, then this
        // sample's, each through the frame faults.
        let mut deliveries: Vec<(usize, usize, CanFrame, bool)> = Vec::new();
        let (mut due, kept): (Vec<_>, Vec<_>) = late.drain(..).partition(|(s, ..)| *s <= step);
        late = kept;
        due.sort_by_key(|&(_, sample, group, _, _)| (sample, group));
        let mut overtaken_now = Vec::new();
        for (_, sample, group, frame, overtaken) in due {
            if overtaken {
                overtaken_now.push((sample, group, frame, false));
            } else {
                deliveries.push((sample, group, frame, false));
            }
        }
        let delay = plan
            .faults
            .iter()
            .enumerate()
            .find_map(|(f, fault)| match fault.kind {
                FaultKind::Delay { periods } if fault.active(t_s) => {
                    Some((f, usize::from(periods)))
                }
                _ => None,
            });
        for (group, frame) in frames.iter().enumerate() {
            let mut frame = *frame;
            let mut corrupted = false;
            let mut lost = false;
            let mut copies = 1;
            let mut overtaken = false;
            for (f, fault) in plan.faults.iter().enumerate() {
                if !fault.active(t_s) {
                    continue;
                }
                match fault.kind {
                    FaultKind::Loss { probability } if draws.next_unit() < probability => {
                        lost = true;
                        tallies[f].injected += 1;
                    }
                    FaultKind::BurstLoss => {
                        lost = true;
                        tallies[f].injected += 1;
                    }
                    FaultKind::Duplicate { probability } if draws.next_unit() < probability => {
                        copies = 2;
                        tallies[f].injected += 1;
                    }
                    FaultKind::Reorder { probability } if draws.next_unit() < probability => {
                        overtaken = true;
                        tallies[f].injected += 1;
                    }
                    FaultKind::Corrupt { probability, bits } => {
                        let hit = draws.next_unit() < probability;
                        if hit {
                            let mut bytes = [0u8; 8];
                            bytes.copy_from_slice(frame.data());
                            let mut flipped = 0u64;
                            while flipped.count_ones() < u32::from(bits) {
                                flipped |= 1 << (draws.next_u64() % 64);
                            }
                            let word = u64::from_le_bytes(bytes) ^ flipped;
                            if let Some(f2) = CanFrame::standard(
                                MessageKind::PotSamples(group as u8).can_id(),
                                &word.to_le_bytes(),
                            ) {
                                frame = f2;
                            }
                            corrupted = true;
                            tallies[f].injected += 1;
                        }
                        recent[f].push(hit);
                        let window = recent[f].len().saturating_sub(16);
                        let dense = recent[f][window..].iter().filter(|&&h| h).count();
                        tallies[f].densest = tallies[f].densest.max(dense);
                    }
                    _ => {}
                }
            }
            if lost || off {
                if off {
                    for (f, spec) in plan.faults.iter().enumerate() {
                        if spec.kind == FaultKind::BusOff && bus_off[f] {
                            tallies[f].injected += 1;
                        }
                    }
                }
                continue;
            }
            if let Some((f, periods)) = delay {
                tallies[f].injected += 1;
                late.push((step + periods, step, group, frame, false));
                continue;
            }
            if overtaken {
                // After the next sample's frame of its stream.
                late.push((step + 1, step, group, frame, true));
                continue;
            }
            for _ in 0..copies {
                deliveries.push((step, group, frame, corrupted));
            }
        }
        // Overtaken frames go after this sample's: its stream's next frame
        // passed them.
        deliveries.extend(overtaken_now);
        let mut babble = Vec::new();
        for (f, fault) in plan.faults.iter().enumerate().filter(|_| !off) {
            if let FaultKind::Babble { id, per_period } = fault.kind
                && fault.active(t_s)
            {
                for _ in 0..per_period {
                    let payload = babbler.next_u64().to_le_bytes();
                    if let Some(frame) = CanFrame::standard(id, &payload) {
                        babble.push(frame);
                        tallies[f].injected += 1;
                    }
                }
            }
        }
        // Which samples this step completes, intact and in order.
        let mut completed: Vec<usize> = Vec::new();
        target.advance(at)?;
        let mut babble = babble.into_iter();
        for (sample, group, frame, corrupted) in &deliveries {
            for frame in babble.by_ref().take(4) {
                target.send(&frame)?;
            }
            if let Some(log) = log.as_deref_mut() {
                log.record_at(at, frame);
            }
            target.send(frame)?;
            let Some(flight) = flights.iter_mut().find(|f| f.sample == *sample) else {
                continue;
            };
            let in_order = newest[*group].is_none_or(|n| n < *sample);
            if *corrupted {
                flight.spoiled = true;
            } else if flight.arrived[*group] {
                // A duplicate: the stream sees the same counter again.
            } else if !in_order {
                flight.spoiled = true;
            } else {
                flight.arrived[*group] = true;
                if !flight.spoiled && flight.arrived.iter().all(|&a| a) {
                    completed.push(*sample);
                }
            }
            if !*corrupted {
                newest[*group] = Some(newest[*group].map_or(*sample, |n| n.max(*sample)));
            }
        }
        for frame in babble {
            target.send(&frame)?;
        }
        target.advance(at)?;
        report.verified_samples += completed.len();
        for (f, fault) in plan.faults.iter().enumerate() {
            if fault.active(t_s) {
                tallies[f].verified += completed.len();
            }
        }
        // The answers of this step.
        let mut answered_now: Vec<usize> = Vec::new();
        while let Some(frame) = target.receive(Duration::ZERO)? {
            for (f, spec) in plan.faults.iter().enumerate() {
                if spec.kind == FaultKind::BusOff && bus_off[f] {
                    tallies[f].sent_while_off += 1;
                }
            }
            if let Some(log) = log.as_deref_mut() {
                log.record_at(at, &frame);
            }
            let Ok((message, _)) = Message::parse(&frame) else {
                fail(&mut report, format!("step {step}: an undecodable frame"));
                continue;
            };
            match message {
                Message::JointCommand(command) => check_command(
                    &command,
                    step,
                    &completed,
                    &mut flights,
                    &mut commands,
                    &mut answered_now,
                    &mut report,
                    &mut fail,
                    &plan.faults,
                    &mut tallies,
                    t_s,
                ),
                Message::Fault(fault) => {
                    // Every fault near it that may raise it gets it.
                    let mut explained = false;
                    for (spec, tally) in plan.faults.iter().zip(tallies.iter_mut()) {
                        let near = t_s >= spec.from_s - period_s && t_s < spec.to_s + 0.5;
                        if near && allowed_codes(&spec.kind).contains(&fault.code) {
                            tally.codes.push((step, fault.code, fault.detail));
                            explained = true;
                        }
                    }
                    if !explained {
                        fail(
                            &mut report,
                            format!(
                                "step {step} ({t_s:.2} s): {} (detail {}) not explained by any fault",
                                fault.code.name(),
                                fault.detail
                            ),
                        );
                    }
                }
                _ => {}
            }
        }
        answered_now.sort_unstable();
        answered_now.dedup();
        for (spec, tally) in plan.faults.iter().zip(tallies.iter_mut()) {
            if t_s >= spec.to_s && t_s < spec.to_s + 1.0 {
                tally.resumed += answered_now.len();
            }
        }
        report.answered_samples += answered_now.len();
        for (f, fault) in plan.faults.iter().enumerate() {
            if fault.active(t_s) {
                tallies[f].answered += answered_now.len();
            }
        }
        flights.retain(|f| f.sample + 4 > step);
    }
    for (fault, tally) in plan.faults.iter().zip(&tallies) {
        report
            .reactions
            .push(judge(fault, tally, period_s, scenario.rate_hz));
    }
    report.passed = report.failures.is_empty()
        && report.reactions.iter().all(|r| r.ok)
        && report.fresh_commands > 0;
    Ok(report)
}

/// The fault codes a fault may raise (near its window).
fn allowed_codes(kind: &FaultKind) -> &'static [FaultCode] {
    use FaultCode::{
        BusOff, CrcError, ErrorReset, InputInvalid, InputTimeout, LengthError, ReservedBits,
        SensorOpenOrShorted, SensorStuck, SequenceError, ValueOutOfRange,
    };
    match kind {
        FaultKind::Loss { .. } | FaultKind::BurstLoss | FaultKind::Delay { .. } => {
            &[InputTimeout, ErrorReset, SequenceError]
        }
        FaultKind::Duplicate { .. } | FaultKind::Reorder { .. } => {
            &[SequenceError, InputTimeout, ErrorReset]
        }
        FaultKind::Corrupt { .. } => &[
            CrcError,
            InputInvalid,
            InputTimeout,
            ErrorReset,
            SequenceError,
        ],
        FaultKind::Stuck { .. } => &[SensorStuck],
        FaultKind::BusOff => &[BusOff, InputTimeout, ErrorReset, SequenceError],
        FaultKind::Open { .. } | FaultKind::Short { .. } => &[SensorOpenOrShorted],
        FaultKind::Babble { id, .. } => {
            if MessageKind::from_id(*id).is_some() {
                &[
                    CrcError,
                    LengthError,
                    ReservedBits,
                    ValueOutOfRange,
                    SequenceError,
                    InputInvalid,
                    InputTimeout,
                    ErrorReset,
                ]
            } else {
                &[]
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn check_command(
    command: &JointCommand,
    step: usize,
    completed: &[usize],
    flights: &mut [InFlight],
    judge: &mut CommandJudge,
    answered_now: &mut Vec<usize>,
    report: &mut FaultReport,
    fail: &mut impl FnMut(&mut FaultReport, String),
    faults: &[Fault],
    tallies: &mut [Tally],
    t_s: f64,
) {
    let finger = usize::from(command.finger());
    let angles = command.decidegrees();
    // The sample this command answers: the oldest completed in this step
    // whose finger is not answered yet.
    let target = completed.iter().copied().find(|s| {
        flights
            .iter()
            .any(|f| f.sample == *s && !f.answered.get(finger).copied().unwrap_or(true))
    });
    let truth = target.and_then(|s| flights.iter().find(|f| f.sample == s).map(|f| f.truth));
    if command.held() && !command.limited() {
        report.held_commands += 1;
        for (f, fault) in faults.iter().enumerate() {
            if fault.active(t_s) {
                tallies[f].held += 1;
            }
        }
        let last = judge.last_commanded(finger);
        for joint in judge.held(finger, angles, truth.as_ref()) {
            fail(
                report,
                format!(
                    "step {step}: finger {finger} joint {joint} held at {:.1} deg: neither the last commanded {:?} nor measured",
                    f64::from(angles[joint]) / 10.0,
                    last.map(|l| l[joint])
                ),
            );
        }
    } else {
        // Fresh, or limited (a finger held for a faulty channel may be on
        // the way back too): the answer to a verified sample.
        if command.limited() {
            report.limited_commands += 1;
        } else {
            report.fresh_commands += 1;
        }
        let (Some(sample), Some(truth)) = (target, truth) else {
            fail(
                report,
                format!("step {step}: finger {finger} commanded fresh without a verified sample"),
            );
            judge.commanded(finger, angles);
            return;
        };
        for (joint, &decidegrees) in angles.iter().enumerate() {
            let commanded = f64::from(decidegrees) / 10.0;
            let expected = truth.get(finger * 4 + joint).copied().unwrap_or(f64::NAN);
            if command.limited() {
                if let Err(miss) = judge.limited(finger, joint, commanded, expected) {
                    fail(
                        report,
                        format!(
                            "sample {sample}: finger {finger} joint {joint} limited at {commanded:.1} deg, {:.2} from the truth after {:.2}",
                            miss.offset_deg, miss.before_deg
                        ),
                    );
                }
                continue;
            }
            let error = judge.fresh(finger, joint, commanded, expected);
            // A stuck channel's reading is commanded until the plausibility
            // check has seen it unchanged long enough: the sensor lies, the
            // frames do not.
            let channel = (finger * 4 + joint) as u8;
            let lying = faults.iter().any(|fault| {
                matches!(fault.kind, FaultKind::Stuck { channel: c } | FaultKind::Open { channel: c } | FaultKind::Short { channel: c } if c == channel)
                    && fault.active(t_s)
            });
            if lying {
                continue;
            }
            report.max_error_deg = report.max_error_deg.max(error);
            if !judge.within_tolerance(error) {
                fail(
                    report,
                    format!("sample {sample}: finger {finger} joint {joint} off by {error:.2} deg"),
                );
            }
        }
        if let Some(flight) = flights.iter_mut().find(|f| f.sample == sample) {
            flight.answered[finger] = true;
        }
        answered_now.push(sample);
    }
    judge.commanded(finger, angles);
}

/// Whether a fault's own reaction came.
fn judge(fault: &Fault, tally: &Tally, period_s: f64, rate_hz: f64) -> Reaction {
    let step_of = |t: f64| (t * rate_hz).ceil() as usize;
    let from = step_of(fault.from_s);
    let codes = |code: FaultCode| tally.codes.iter().filter(|(_, c, _)| *c == code).count();
    let first = |code: FaultCode| {
        tally
            .codes
            .iter()
            .find(|(s, c, _)| *c == code && *s >= from)
            .map(|(s, _, d)| (*s, *d))
    };
    let observed_codes = {
        let mut names: Vec<String> = Vec::new();
        for (_, code, _) in &tally.codes {
            let name = code.name().to_string();
            if !names.contains(&name) {
                names.push(name);
            }
        }
        if names.is_empty() {
            "no fault frame".to_string()
        } else {
            names.join(", ")
        }
    };
    let all_answered = tally.answered >= tally.verified;
    let (injected, expected, ok, observed) = match fault.kind {
        FaultKind::Loss { .. } => (
            format!("{} frames lost", tally.injected),
            "no command from an incomplete sample (always checked)".to_string(),
            true,
            format!(
                "{} of {} intact samples answered, {} held commands; {observed_codes}",
                tally.answered, tally.verified, tally.held
            ),
        ),
        FaultKind::BurstLoss => {
            let silent = fault.to_s - fault.from_s;
            let timeout = first(FaultCode::InputTimeout);
            let within = timeout.is_some_and(|(s, _)| s <= from + 3);
            let reset = first(FaultCode::ErrorReset).is_some();
            let needs = silent > 0.06 + period_s;
            (
                format!("{} frames lost ({silent:.2} s of silence)", tally.injected),
                if needs {
                    "input-timeout within 3 periods, the last measured posture held, error-reset after".into()
                } else {
                    "shorter than the input timeout: no fault needed".into()
                },
                !needs || (within && tally.held > 0 && reset),
                format!(
                    "input-timeout {}, {} held commands, error-reset {}",
                    timeout.map_or("never".into(), |(s, _)| format!(
                        "{:.0} ms after the onset",
                        (s as f64 - fault.from_s * rate_hz) * period_s * 1e3
                    )),
                    tally.held,
                    if reset { "sent" } else { "not sent" }
                ),
            )
        }
        FaultKind::Duplicate { .. } | FaultKind::Reorder { .. } => (
            format!("{} frames", tally.injected),
            "sequence-error; the repeated or overtaken frame not used".into(),
            tally.injected == 0 || codes(FaultCode::SequenceError) > 0,
            format!(
                "{observed_codes}; {} of {} intact samples answered",
                tally.answered, tally.verified
            ),
        ),
        FaultKind::Delay { .. } => (
            format!("{} frames delayed", tally.injected),
            "every intact sample answered with its own values".into(),
            all_answered,
            format!(
                "{} of {} intact samples answered; {observed_codes}",
                tally.answered, tally.verified
            ),
        ),
        FaultKind::Corrupt { .. } => {
            let dense = tally.densest >= 3;
            let invalid = codes(FaultCode::InputInvalid) > 0;
            (
                format!(
                    "{} frames corrupted (at most {} among 16 consecutive)",
                    tally.injected, tally.densest
                ),
                if dense {
                    "crc-error; input-invalid (3 or more in a window of 16); no command from a corrupted frame".into()
                } else {
                    "crc-error; no command from a corrupted frame".into()
                },
                (tally.injected == 0 || codes(FaultCode::CrcError) > 0) && (!dense || invalid),
                observed_codes,
            )
        }
        FaultKind::Stuck { channel } => {
            let samples = (fault.to_s - fault.from_s) * rate_hz;
            let reported = first(FaultCode::SensorStuck);
            let needs = samples > 52.0;
            (
                format!("channel {channel} frozen for {samples:.0} samples"),
                if needs {
                    format!(
                        "sensor-stuck naming channel {channel} after 50 unchanged samples, its finger held"
                    )
                } else {
                    "shorter than the stuck detection (50 samples): nothing needed".into()
                },
                !needs || (reported.is_some_and(|(_, d)| d == channel) && tally.held > 0),
                format!(
                    "{}, {} held commands",
                    reported.map_or("no sensor-stuck".into(), |(s, d)| format!(
                        "sensor-stuck (channel {d}) {} samples after the onset",
                        s.saturating_sub(from)
                    )),
                    tally.held
                ),
            )
        }
        FaultKind::Open { channel } | FaultKind::Short { channel } => {
            let reported = first(FaultCode::SensorOpenOrShorted);
            (
                format!(
                    "channel {channel} at the rail for {} samples",
                    tally.injected
                ),
                format!("sensor-open-or-shorted naming channel {channel} at once, its finger held"),
                reported.is_some_and(|(s, d)| d == channel && s <= from + 1) && tally.held > 0,
                format!(
                    "{}, {} held commands",
                    reported.map_or("no sensor-open-or-shorted".into(), |(s, d)| format!(
                        "sensor-open-or-shorted (channel {d}) {} samples after the onset",
                        s.saturating_sub(from)
                    )),
                    tally.held
                ),
            )
        }
        FaultKind::BusOff => {
            let reports = codes(FaultCode::BusOff);
            (
                format!("{} frames not received while off", tally.injected),
                "nothing sent while off (what was queued dropped), one bus-off fault on recovery, answers again after".into(),
                tally.sent_while_off == 0 && reports == 1 && tally.resumed > 0,
                format!(
                    "{} frames sent while off, {reports} bus-off fault(s), {} samples answered in the second after; {observed_codes}",
                    tally.sent_while_off, tally.resumed
                ),
            )
        }
        FaultKind::Babble { id, .. } => {
            let ours = MessageKind::from_id(id).is_some();
            (
                format!("{} frames", tally.injected),
                if ours {
                    "its frames rejected (crc-error), the stream invalid while it lasts; no command from them".into()
                } else {
                    "ignored as foreign traffic: no fault, every intact sample answered".into()
                },
                if ours {
                    codes(FaultCode::CrcError) > 0
                } else {
                    tally.codes.is_empty() && all_answered
                },
                format!(
                    "{observed_codes}; {} of {} intact samples answered",
                    tally.answered, tally.verified
                ),
            )
        }
    };
    Reaction {
        fault: fault.name(),
        injected,
        expected,
        observed,
        ok,
    }
}
