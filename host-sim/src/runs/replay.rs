//! Feeds a candump log to an in-process controller, as if the logged frames
//! arrived at their logged times.

use crate::files::candump::{FrameLog, LogEntry};
use handctl_core::controller::{Controller, ControllerConfig, Outbox, RECOMMENDED_OUTBOX};
use handctl_core::wire::{Direction, Message, MessageKind};
use handctl_core::{Duration as CoreDuration, Instant};
use serde::Serialize;
use std::collections::BTreeMap;

/// What a replay produced.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ReplayReport {
    /// Entries in the log.
    pub entries: usize,
    /// Entries fed to the controller (frames addressed to it).
    pub frames_fed: usize,
    /// Entries skipped: frames the controller itself sends, or not ours.
    pub frames_skipped: usize,
    /// Samples the controller accepted.
    pub samples_accepted: u32,
    /// Frames the controller rejected.
    pub frames_rejected: u32,
    /// Joint command frames produced.
    pub joint_frames: usize,
    /// Heartbeats produced.
    pub heartbeats: usize,
    /// Fault frames produced, by code name.
    pub faults: BTreeMap<String, usize>,
    /// Span of the replay, seconds (the log's, with long silences
    /// shortened).
    pub duration_s: f64,
    /// Silences longer than [`LONGEST_GAP`], each replayed as that long.
    pub gaps_shortened: usize,
    /// Entries stamped earlier than the one before, replayed at its
    /// instant.
    pub backwards: usize,
}

impl ReplayReport {
    /// A few lines for a terminal.
    pub fn summary(&self) -> String {
        format!(
            "replayed {} entries ({} fed, {} skipped) over {:.2} s\n\
             samples accepted {}, frames rejected {}\n\
             produced {} joint frames, {} heartbeats, faults {:?}\n\
             {} silences shortened to {} s, {} entries out of order\n",
            self.entries,
            self.frames_fed,
            self.frames_skipped,
            self.duration_s,
            self.samples_accepted,
            self.frames_rejected,
            self.joint_frames,
            self.heartbeats,
            self.faults,
            self.gaps_shortened,
            LONGEST_GAP.total_micros() / 1_000_000,
            self.backwards
        )
    }
}

/// The controller's timers run at least this often between log entries.
const POLL_INTERVAL: CoreDuration = CoreDuration::from_millis(5);

/// The longest silence replayed: a longer gap between two entries (a log
/// stitched from sessions, a clock that jumped) is replayed as this long,
/// time enough for the input timeout and the held posture, and the rest of
/// the log follows it. The cost of a replay is then bounded by its entries,
/// whatever its timestamps say.
pub const LONGEST_GAP: CoreDuration = CoreDuration::from_millis(10_000);

/// Replays `entries`. Frames the controller sends itself (joint commands,
/// status, faults) are skipped, so a log the simulator wrote, which holds
/// both directions, replays as its input half. Output frames go to `out`.
/// Time follows the log's, but for silences longer than [`LONGEST_GAP`]
/// (shortened to it) and entries stamped before their predecessor
/// (replayed at its instant); the report counts both.
pub fn replay(
    entries: &[LogEntry],
    config: ControllerConfig,
    mut out: Option<&mut FrameLog>,
) -> ReplayReport {
    let mut report = ReplayReport {
        entries: entries.len(),
        ..ReplayReport::default()
    };
    let Some(first) = entries.first() else {
        return report;
    };
    let mut previous_stamp = first.timestamp_micros;
    let mut at = Instant::ZERO;
    let node = config.node;
    let mut controller = Controller::new(config);
    let mut outbox: Outbox<RECOMMENDED_OUTBOX> = Outbox::new();
    let mut clock = Instant::ZERO;
    let mut tally =
        |outbox: &mut Outbox<RECOMMENDED_OUTBOX>, at: Instant, report: &mut ReplayReport| {
            for frame in outbox.as_slice() {
                if let Some(out) = out.as_deref_mut() {
                    out.record_at(std::time::Duration::from_micros(at.total_micros()), frame);
                }
                match Message::parse(frame, node) {
                    Ok((Message::JointCommand(_), _)) => report.joint_frames += 1,
                    Ok((Message::Status(_), _)) => report.heartbeats += 1,
                    Ok((Message::Fault(fault), _)) => {
                        *report.faults.entry(fault.code.name().into()).or_default() += 1
                    }
                    _ => {}
                }
            }
            outbox.clear();
        };
    for entry in entries {
        let gap = match entry.timestamp_micros.checked_sub(previous_stamp) {
            Some(gap) => gap,
            None => {
                report.backwards += 1;
                0
            }
        };
        previous_stamp = previous_stamp.max(entry.timestamp_micros);
        let gap = if gap > LONGEST_GAP.total_micros() {
            report.gaps_shortened += 1;
            LONGEST_GAP.total_micros()
        } else {
            gap
        };
        at = at + CoreDuration::from_micros(gap);
        while clock + POLL_INTERVAL < at {
            clock = clock + POLL_INTERVAL;
            controller.poll(clock, &mut outbox);
            while controller.work(&mut outbox) {}
            tally(&mut outbox, clock, &mut report);
        }
        clock = at;
        let addressed = entry
            .frame
            .standard_id()
            .and_then(MessageKind::from_id)
            .is_none_or(|(kind, _)| kind.direction() == Direction::ToController);
        if addressed {
            report.frames_fed += 1;
            controller.step(at, &[entry.frame], &mut outbox);
        } else {
            report.frames_skipped += 1;
            controller.poll(at, &mut outbox);
            while controller.work(&mut outbox) {}
        }
        tally(&mut outbox, at, &mut report);
    }
    report.samples_accepted = controller.statistics().samples_accepted;
    report.frames_rejected = controller.statistics().frames_rejected;
    report.duration_s = clock.total_micros() as f64 / 1e6;
    report
}
