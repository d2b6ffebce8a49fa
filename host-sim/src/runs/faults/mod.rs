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
//! Each answer is matched to the step that caused it: in process, or on
//! the firmware in QEMU in virtual time, where a step is answered before
//! the next begins (the bus-off windows reach the firmware as the link's
//! bus events).

mod judges;

use crate::check::{CommandJudge, FrameDigest};
use crate::exoskeleton::{Exoskeleton, Sample, read_samples};
use crate::files::candump::FrameLog;
use crate::files::faults::{FaultKind, FaultPlan};
use crate::files::scenario::Scenario;
use crate::target::Target;
use crate::target::faulty::Faulty;
use crate::transport::TransportError;
use handctl_core::controller::MAX_FILL_AGE;
use handctl_core::wire::NodeId;
use handctl_core::wire::{Encoder, FINGERS, FaultCode, Message, Mode, ModeCommand, POT_FRAMES};
use judges::{allowed_codes, check_command, judge};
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
    /// FNV-1a 64 of every frame the controller sent, in order
    /// ([`crate::check::FrameDigest`]): equal on every target in virtual time.
    pub frames_digest: String,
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
pub(super) struct Tally {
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
pub(super) struct InFlight {
    sample: usize,
    truth: [f64; 16],
    arrived: [bool; POT_FRAMES],
    spoiled: bool,
    answered: [bool; FINGERS],
    /// Completed with one group's last reading: the group (its finger's
    /// command is held) and the truth of the sample that reading was.
    filled: Option<(usize, [f64; 16])>,
}

/// The sensor faults active at `t_s` on the counts: a stuck channel frozen
/// at its count when the fault began, an open one at 0, a shorted one at
/// 4095.
fn apply_sensor_faults(
    plan: &FaultPlan,
    t_s: f64,
    counts: &mut [u16; 16],
    frozen: &mut [Option<u16>],
    tallies: &mut [Tally],
) {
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
}

/// Runs `scenario` with `plan`'s faults against `target` (in process): the
/// exoskeleton's samples, the sensor faults on their counts, the frames
/// through the faulty bus ([`Faulty`]), every answer judged.
pub fn run(
    scenario: &Scenario,
    plan: &FaultPlan,
    target: &mut dyn Target,
    mut log: Option<&mut FrameLog>,
) -> Result<FaultReport, TransportError> {
    let period = Duration::from_secs_f64(1.0 / scenario.rate_hz);
    let period_s = period.as_secs_f64();
    let mut digest = FrameDigest::new();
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
    let mut exoskeleton = Exoskeleton::new();
    let mut tallies: Vec<Tally> = plan.faults.iter().map(|_| Tally::default()).collect();
    let mut frozen: Vec<Option<u16>> = plan.faults.iter().map(|_| None).collect();
    let mut flights: Vec<InFlight> = Vec::new();
    // The newest sample delivered per group stream, to see reordering.
    let mut newest: [Option<usize>; POT_FRAMES] = [None; POT_FRAMES];
    // The sample the controller is joining and its groups so far.
    let mut assembling: Option<(usize, [bool; POT_FRAMES])> = None;
    // Per group, the sample of its last intact reading, and its truth.
    let mut last_intact: [Option<(usize, [f64; 16])>; POT_FRAMES] = [None; POT_FRAMES];
    let mut commands = CommandJudge::new(scenario.tolerance_deg);
    let mut bus = Faulty::new(target, plan, period);

    let select = Encoder::new(NodeId::DEFAULT).encode(
        &ModeCommand {
            mode: Mode::Exoskeleton,
        }
        .into(),
    );
    bus.send(&select)?;
    for Sample {
        index: step,
        at,
        t_s,
        truth,
        mut counts,
    } in read_samples(scenario)
    {
        apply_sensor_faults(plan, t_s, &mut counts, &mut frozen, &mut tallies);
        let frames = exoskeleton.frames(&counts);
        flights.push(InFlight {
            sample: step,
            truth,
            arrived: [false; POT_FRAMES],
            spoiled: false,
            answered: [false; FINGERS],
            filled: None,
        });
        bus.advance(at)?;
        for frame in &frames {
            bus.send(frame)?;
        }
        bus.advance(at)?;
        // Which samples this step completes: four frames intact and in
        // order, or three and, when the next sample's first frame comes or
        // half a period after the sample's own first frame, whichever is
        // first, the fourth group's last reading (at most `MAX_FILL_AGE`
        // old), as the controller's assembler joins them.
        let mut completed: Vec<usize> = Vec::new();
        // The sample being joined since the last step is closed at this
        // step's instant, before its frames (`SampleAssembler::close`).
        if let Some((joining, present)) = assembling.take()
            && let Some(fill) = filling(joining, &present, &last_intact)
            && let Some(flight) = flights.iter_mut().find(|f| f.sample == joining)
        {
            flight.filled = Some(fill);
            completed.push(joining);
        }
        for delivery in bus.deliveries() {
            let (sample, group) = (delivery.sample, delivery.group);
            if let Some(log) = log.as_deref_mut() {
                log.record_at(at, &delivery.frame);
            }
            let Some(index) = flights.iter().position(|f| f.sample == sample) else {
                continue;
            };
            let in_order = newest[group].is_none_or(|n| n < sample);
            let first = !flights[index].arrived[group];
            if delivery.corrupted {
                // Refused by the controller: as if lost.
                flights[index].spoiled = true;
            } else if !first {
                // A duplicate: the stream sees the same counter again.
            } else if !in_order {
                // Refused too (its counter is behind the stream's).
                flights[index].spoiled = true;
            } else {
                // A frame the controller takes: a sample other than the one
                // being joined completes that one if it lacks a single
                // group whose last reading is recent enough.
                if let Some((joining, present)) = assembling
                    && joining != sample
                    && let Some(fill) = filling(joining, &present, &last_intact)
                    && let Some(flight) = flights.iter_mut().find(|f| f.sample == joining)
                {
                    flight.filled = Some(fill);
                    completed.push(joining);
                }
                let flight = &mut flights[index];
                flight.arrived[group] = true;
                last_intact[group] = Some((sample, flight.truth));
                let mut present = match assembling {
                    Some((joining, present)) if joining == sample => present,
                    _ => [false; POT_FRAMES],
                };
                present[group] = true;
                if present.iter().all(|&p| p) {
                    assembling = None;
                    if !flight.spoiled {
                        completed.push(sample);
                    }
                } else {
                    assembling = Some((sample, present));
                }
            }
            if !delivery.corrupted {
                newest[group] = Some(newest[group].map_or(sample, |n| n.max(sample)));
            }
        }
        report.verified_samples += completed.len();
        for (f, fault) in plan.faults.iter().enumerate() {
            if fault.active(t_s) {
                tallies[f].verified += completed.len();
            }
        }
        // The answers of this step.
        let mut answered_now: Vec<usize> = Vec::new();
        while let Some(frame) = bus.receive(Duration::ZERO)? {
            digest.frame(&frame);
            for (f, spec) in plan.faults.iter().enumerate() {
                if matches!(spec.kind, FaultKind::BusOff {}) && bus.bus_off(f) {
                    tallies[f].sent_while_off += 1;
                }
            }
            if let Some(log) = log.as_deref_mut() {
                log.record_at(at, &frame);
            }
            let Ok((message, _)) = Message::parse(&frame, NodeId::DEFAULT) else {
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
    for (f, (fault, tally)) in plan.faults.iter().zip(&mut tallies).enumerate() {
        // The frame faults' share, counted on the bus.
        tally.injected += bus.injected(f);
        tally.densest = tally.densest.max(bus.densest(f));
        report
            .reactions
            .push(judge(fault, tally, period_s, scenario.rate_hz));
    }
    report.frames_digest = digest.hex();
    report.passed = report.failures.is_empty()
        && report.reactions.iter().all(|r| r.ok)
        && report.fresh_commands > 0;
    Ok(report)
}

/// The group the sample `joining` lacks and the truth of the reading that
/// fills it, when `present` lacks exactly one group whose last intact frame
/// (`last_intact`: per group, its sample and truth) is of an earlier sample
/// at most `MAX_FILL_AGE` before, as the controller's assembler fills it.
fn filling(
    joining: usize,
    present: &[bool; POT_FRAMES],
    last_intact: &[Option<(usize, [f64; 16])>; POT_FRAMES],
) -> Option<(usize, [f64; 16])> {
    if present.iter().filter(|&&p| p).count() != POT_FRAMES - 1 {
        return None;
    }
    let missing = present.iter().position(|&p| !p)?;
    let (from, truth) = (*last_intact.get(missing)?)?;
    let age = joining.checked_sub(from)?;
    (1..=usize::from(MAX_FILL_AGE))
        .contains(&age)
        .then_some((missing, truth))
}
