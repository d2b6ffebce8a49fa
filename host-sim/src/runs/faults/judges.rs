//! The judges of a fault-injection run: which fault codes a fault may
//! raise, each joint command against the sample it answers, and whether
//! each fault's own reaction came.

use super::{FaultReport, InFlight, Reaction, Tally};
use crate::check::CommandJudge;
use crate::files::faults::{Fault, FaultKind};
use handctl_core::wire::{FaultCode, JointCommand, MessageKind};

/// The fault codes a fault may raise (near its window).
pub(super) fn allowed_codes(kind: &FaultKind) -> &'static [FaultCode] {
    use FaultCode::{
        BusOff, CommandRejected, CrcError, ErrorReset, InputInvalid, InputTimeout, LengthError,
        ReservedBits, SensorOpenOrShorted, SensorStuck, SequenceError, ValueOutOfRange,
    };
    match kind {
        FaultKind::Loss { .. } | FaultKind::BurstLoss {} | FaultKind::Delay { .. } => {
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
        FaultKind::BusOff {} => &[BusOff, InputTimeout, ErrorReset, SequenceError],
        FaultKind::Open { .. } | FaultKind::Short { .. } => &[SensorOpenOrShorted],
        // A random payload passes the CRC-8 about once in 256 and then
        // meets the content and counter checks; the few that pass them all
        // are valid commands, which the controller refuses where they do
        // not apply (command-rejected: docs/reliability.md gives the rate).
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
                    CommandRejected,
                ]
            } else {
                &[]
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
pub(super) fn check_command(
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
    // A sample's finger whose frame was lost is answered held; on the way
    // back from a hold that answer is held and limited, and the hold's own
    // repeat of the finger may have come first in the step.
    let filled_here = |f: &InFlight| f.filled.is_some_and(|(group, _)| group == finger);
    let target = completed.iter().copied().find(|s| {
        flights.iter().any(|f| {
            f.sample == *s
                && (!f.answered.get(finger).copied().unwrap_or(true)
                    || (command.held() && command.limited() && filled_here(f)))
        })
    });
    let truth = target.and_then(|s| flights.iter().find(|f| f.sample == s).map(|f| f.truth));
    // A sample completed with this finger's last reading: its command is
    // held at that reading.
    let filled = target.and_then(|s| {
        flights
            .iter()
            .find(|f| f.sample == s)
            .and_then(|f| f.filled)
            .filter(|(group, _)| *group == finger)
    });
    if command.held() && !command.limited() {
        report.held_commands += 1;
        // A finger whose frame was lost is held at its last reading (or
        // repeats its last command): that answers its sample.
        let truth = filled.map(|(_, reading)| reading).or(truth);
        if let (Some(s), Some(_)) = (target, filled) {
            if let Some(flight) = flights.iter_mut().find(|f| f.sample == s) {
                flight.answered[finger] = true;
            }
            answered_now.push(s);
        }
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
        // A filled finger on the way back is limited towards the reading
        // that stood in for its frame.
        let truth = filled.map(|(_, reading)| reading).or(truth);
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
pub(super) fn judge(fault: &Fault, tally: &Tally, period_s: f64, rate_hz: f64) -> Reaction {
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
        FaultKind::BurstLoss {} => {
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
        FaultKind::BusOff {} => {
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
