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

use crate::candump::FrameLog;
use crate::config::{self, ConfigError};
use crate::operator::{SplitMix64, read_counts, true_angles};
use crate::scenario::Scenario;
use crate::target::Target;
use crate::transport::TransportError;
use handctl_core::CanFrame;
use handctl_core::controller::TransportEvent;
use handctl_core::wire::{
    CHANNELS_PER_POT_FRAME, Encoder, FINGERS, FaultCode, JointCommand, Message, MessageKind, Mode,
    ModeCommand, POT_FRAMES, PotSamples,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// What a fault does.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum FaultKind {
    /// Each potentiometer frame lost with `probability`.
    Loss {
        /// 0 to 1.
        probability: f64,
    },
    /// Every potentiometer frame lost.
    BurstLoss,
    /// Each frame sent twice with `probability`.
    Duplicate {
        /// 0 to 1.
        probability: f64,
    },
    /// Each frame overtaken by the next frame of its stream with
    /// `probability` (it arrives one sample late, after it).
    Reorder {
        /// 0 to 1.
        probability: f64,
    },
    /// Each sample's frames arrive `periods` sample periods late, in order.
    Delay {
        /// 1 or 2.
        periods: u8,
    },
    /// Each frame's payload with `bits` bits flipped, with `probability`.
    Corrupt {
        /// 0 to 1.
        probability: f64,
        /// 1 to 8 distinct bits.
        bits: u8,
    },
    /// The channel's count frozen at its value when the fault starts.
    Stuck {
        /// 0 to 15.
        channel: u8,
    },
    /// The channel's wiper open: its count at 0.
    Open {
        /// 0 to 15.
        channel: u8,
    },
    /// The channel's wiper shorted to the supply: its count at 4095.
    Short {
        /// 0 to 15.
        channel: u8,
    },
    /// The controller's transport bus-off for the window: it receives
    /// nothing, what it had queued is lost, and it is told when it is back.
    BusOff,
    /// Another node flooding the bus: `per_period` frames every sample
    /// period on identifier `id` with random payloads.
    Babble {
        /// 11-bit identifier.
        id: u16,
        /// Frames per sample period, 1 to 1000.
        per_period: u32,
    },
}

/// One fault and when it acts. (Unknown fields are refused by the
/// flattened [`FaultKind`], which receives every field but these two.)
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
pub struct Fault {
    /// Start, seconds after the scenario's start.
    pub from_s: f64,
    /// End (exclusive).
    pub to_s: f64,
    /// What it does.
    #[serde(flatten)]
    pub kind: FaultKind,
}

impl Fault {
    fn active(&self, t_s: f64) -> bool {
        t_s >= self.from_s && t_s < self.to_s
    }

    /// A short name for reports.
    pub fn name(&self) -> String {
        let what = match self.kind {
            FaultKind::Loss { probability } => format!("loss {:.0} %", probability * 100.0),
            FaultKind::BurstLoss => "burst loss".into(),
            FaultKind::BusOff => "bus-off of the controller's transport".into(),
            FaultKind::Duplicate { probability } => {
                format!("duplication {:.0} %", probability * 100.0)
            }
            FaultKind::Reorder { probability } => {
                format!("reordering {:.0} %", probability * 100.0)
            }
            FaultKind::Delay { periods } => format!("delay {periods} periods"),
            FaultKind::Corrupt { probability, bits } => {
                format!("{bits}-bit corruption {:.0} %", probability * 100.0)
            }
            FaultKind::Stuck { channel } => format!("channel {channel} stuck"),
            FaultKind::Open { channel } => format!("channel {channel} open"),
            FaultKind::Short { channel } => format!("channel {channel} shorted"),
            FaultKind::Babble { id, per_period } => {
                format!("babbling sender on {id:#05x}, {per_period} frames a period")
            }
        };
        format!("{what}, {:.2}-{:.2} s", self.from_s, self.to_s)
    }
}

/// A faults file.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct FaultsFile {
    /// The random draws' seed.
    #[serde(default)]
    seed: u64,
    /// The faults.
    #[serde(rename = "fault")]
    faults: Vec<Fault>,
}

/// The faults of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultPlan {
    /// Where it came from.
    pub source: PathBuf,
    /// The seed of the random draws (loss, duplication, corruption, ...).
    pub seed: u64,
    /// The faults.
    pub faults: Vec<Fault>,
}

impl FaultPlan {
    /// Loads and checks a faults file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let file: FaultsFile = config::load_toml(path)?;
        Self::from_file(path, file)
    }

    /// Parses and checks `text`, the contents of `path`.
    pub fn parse(path: &Path, text: &str) -> Result<Self, ConfigError> {
        Self::from_file(path, config::parse_toml(path, text)?)
    }

    fn from_file(path: &Path, file: FaultsFile) -> Result<Self, ConfigError> {
        if file.faults.is_empty() {
            return Err(ConfigError::invalid(path, "fault", "no [[fault]] given"));
        }
        for (i, fault) in file.faults.iter().enumerate() {
            let field = |name: &str| format!("fault[{i}].{name}");
            config::check_range(path, &field("from_s"), fault.from_s, 0.0, 3600.0, "s")?;
            config::check_range(path, &field("to_s"), fault.to_s, 0.0, 3600.0, "s")?;
            if fault.to_s <= fault.from_s {
                return Err(ConfigError::invalid(
                    path,
                    field("to_s"),
                    format!("must be after from_s ({})", fault.from_s),
                ));
            }
            match fault.kind {
                FaultKind::Loss { probability }
                | FaultKind::Duplicate { probability }
                | FaultKind::Reorder { probability } => {
                    config::check_range(path, &field("probability"), probability, 0.0, 1.0, "")?;
                }
                FaultKind::Corrupt { probability, bits } => {
                    config::check_range(path, &field("probability"), probability, 0.0, 1.0, "")?;
                    config::check_range(path, &field("bits"), f64::from(bits), 1.0, 8.0, "bits")?;
                }
                FaultKind::Delay { periods } => {
                    config::check_range(
                        path,
                        &field("periods"),
                        f64::from(periods),
                        1.0,
                        2.0,
                        "periods",
                    )?;
                }
                FaultKind::Stuck { channel }
                | FaultKind::Open { channel }
                | FaultKind::Short { channel } => {
                    config::check_range(
                        path,
                        &field("channel"),
                        f64::from(channel),
                        0.0,
                        15.0,
                        "",
                    )?;
                }
                FaultKind::Babble { id, per_period } => {
                    config::check_range(path, &field("id"), f64::from(id), 0.0, 2047.0, "")?;
                    config::check_range(
                        path,
                        &field("per_period"),
                        f64::from(per_period),
                        1.0,
                        1000.0,
                        "frames",
                    )?;
                }
                FaultKind::BurstLoss | FaultKind::BusOff => {}
            }
        }
        Ok(FaultPlan {
            source: path.to_path_buf(),
            seed: file.seed,
            faults: file.faults,
        })
    }
}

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
    let mut exoskeleton = Encoder::new();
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
    let mut last_commanded: [Option<[i16; 4]>; FINGERS] = [None; FINGERS];
    let mut last_step = [[None::<f64>; 4]; FINGERS];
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
        let frames: [CanFrame; POT_FRAMES] = core::array::from_fn(|group| {
            let start = group * CHANNELS_PER_POT_FRAME;
            let channels = core::array::from_fn(|i| counts.get(start + i).copied().unwrap_or(0));
            exoskeleton.encode(&PotSamples::saturating(group as u8, channels).into())
        });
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
                    &mut last_commanded,
                    &mut last_step,
                    &mut answered_now,
                    scenario.tolerance_deg,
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
    last_commanded: &mut [Option<[i16; 4]>; FINGERS],
    last_step: &mut [[Option<f64>; 4]; FINGERS],
    answered_now: &mut Vec<usize>,
    tolerance_deg: f64,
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
    let near = |joint: usize, truth: &[f64; 16]| {
        let expected = truth.get(finger * 4 + joint).copied().unwrap_or(f64::NAN);
        (f64::from(angles[joint]) / 10.0 - expected).abs()
    };
    if command.held() && !command.limited() {
        // A hold is at rest: the way back from it starts from zero speed.
        if let Some(offsets) = last_step.get_mut(finger) {
            *offsets = [None; 4];
        }
    }
    if command.held() && !command.limited() {
        report.held_commands += 1;
        for (f, fault) in faults.iter().enumerate() {
            if fault.active(t_s) {
                tallies[f].held += 1;
            }
        }
        let last = last_commanded.get(finger).copied().flatten();
        for joint in 0..4 {
            let repeats = last.is_some_and(|l| l[joint] == angles[joint]);
            let measured = truth.is_some_and(|t| near(joint, &t) <= tolerance_deg);
            if !repeats && !measured {
                fail(
                    report,
                    format!(
                        "step {step}: finger {finger} joint {joint} held at {:.1} deg: neither the last commanded {:?} nor measured",
                        f64::from(angles[joint]) / 10.0,
                        last.map(|l| l[joint])
                    ),
                );
            }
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
            if let Some(slot) = last_commanded.get_mut(finger) {
                *slot = Some(angles);
            }
            return;
        };
        for joint in 0..4 {
            if command.limited() {
                // On the way back from a hold: the difference to the truth
                // closes, by at most the return's velocity (360 deg/s at
                // 50 Hz) a sample, to the tolerance.
                let commanded = f64::from(angles[joint]) / 10.0;
                let expected = truth.get(finger * 4 + joint).copied().unwrap_or(f64::NAN);
                let offset = commanded - expected;
                let tolerance = 2.0 * tolerance_deg;
                if let Some(before) = last_step[finger][joint]
                    && (offset.abs() > before.abs() + tolerance
                        || (offset - before).abs() > 7.2 + tolerance)
                {
                    fail(
                        report,
                        format!(
                            "sample {sample}: finger {finger} joint {joint} limited at {commanded:.1} deg, {offset:.2} from the truth after {before:.2}"
                        ),
                    );
                }
                last_step[finger][joint] = Some(offset);
                continue;
            }
            last_step[finger][joint] = None;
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
            let error = near(joint, &truth);
            report.max_error_deg = report.max_error_deg.max(error);
            if error.is_nan() || error > tolerance_deg {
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
    if let Some(slot) = last_commanded.get_mut(finger) {
        *slot = Some(angles);
    }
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
