use super::*;
use crate::wire::{
    Fault, FaultCode, JointCommand, Message, MessageKind, ModeCommand, PotSamples, Status,
};

const MS: u64 = 1000;

struct Bench {
    controller: Controller,
    host: Encoder,
    outbox: Outbox<RECOMMENDED_OUTBOX>,
}

impl Bench {
    fn new() -> Self {
        Bench {
            controller: Controller::new(ControllerConfig::default()),
            host: Encoder::new(crate::wire::NodeId::DEFAULT),
            outbox: Outbox::new(),
        }
    }

    fn sample_frames(&mut self, counts: [u16; 16]) -> [CanFrame; 4] {
        core::array::from_fn(|g| {
            let group: [u16; 4] = core::array::from_fn(|i| counts[4 * g + i]);
            self.host
                .encode(&PotSamples::new(g as u8, group).unwrap().into())
        })
    }

    fn step(&mut self, millis: u64, frames: &[CanFrame]) -> [Option<Message>; RECOMMENDED_OUTBOX] {
        self.outbox.clear();
        self.controller
            .step(Instant::from_micros(millis * MS), frames, &mut self.outbox);
        let mut out = [None; RECOMMENDED_OUTBOX];
        for (slot, frame) in out.iter_mut().zip(self.outbox.as_slice()) {
            *slot = Some(
                Message::parse(frame, crate::wire::NodeId::DEFAULT)
                    .unwrap()
                    .0,
            );
        }
        out
    }
}

fn joints(out: &[Option<Message>]) -> impl Iterator<Item = JointCommand> + '_ {
    out.iter().filter_map(|m| match m {
        Some(Message::JointCommand(j)) => Some(*j),
        _ => None,
    })
}

fn faults(out: &[Option<Message>]) -> impl Iterator<Item = Fault> + '_ {
    out.iter().filter_map(|m| match m {
        Some(Message::Fault(f)) => Some(*f),
        _ => None,
    })
}

fn status(out: &[Option<Message>]) -> Option<Status> {
    out.iter().find_map(|m| match m {
        Some(Message::Status(s)) => Some(*s),
        _ => None,
    })
}

#[test]
fn a_complete_sample_becomes_four_joint_commands() {
    let mut bench = Bench::new();
    let mut counts = [2048u16; 16];
    counts[6] = 2048 + 1024; // finger 1, joint 2: +75 degrees
    counts[15] = 2048 - 512; // finger 3, joint 3: -37.5 degrees
    let frames = bench.sample_frames(counts);
    let out = bench.step(0, &frames);
    let commands: [JointCommand; 4] = {
        let mut it = joints(&out);
        core::array::from_fn(|_| it.next().unwrap())
    };
    assert_eq!(commands.map(|c| c.finger()), [0, 1, 2, 3]);
    assert_eq!(commands[1].decidegrees(), [0, 0, 750, 0]);
    assert_eq!(commands[3].decidegrees(), [0, 0, 0, -375]);
    assert!(commands.iter().all(|c| !c.held()));
    assert_eq!(faults(&out).count(), 0);
    let heartbeat = status(&out).unwrap();
    assert_eq!(heartbeat.samples_accepted, 1);
    assert_eq!(heartbeat.faults, FaultFlags::NONE);
}

#[test]
fn an_incomplete_sample_commands_nothing() {
    let mut bench = Bench::new();
    let frames = bench.sample_frames([2048; 16]);
    let out = bench.step(0, &frames[..3]);
    assert_eq!(joints(&out).count(), 0);
}

#[test]
fn a_sample_that_lost_one_frame_is_commanded_when_the_next_one_starts() {
    let mut bench = Bench::new();
    let first = bench.sample_frames([2100; 16]);
    assert_eq!(joints(&bench.step(0, &first)).count(), 4);
    // The second sample loses group 1 (the index finger's frame).
    let second = bench.sample_frames([2200; 16]);
    let out = bench.step(20, &[second[0], second[2], second[3]]);
    assert_eq!(joints(&out).count(), 0, "not before the next sample");
    // The third sample's first frame completes it: the index held at its
    // last reading, the others fresh from their own frames.
    let third = bench.sample_frames([2300; 16]);
    let out = bench.step(40, &third[..1]);
    let commands: [Option<JointCommand>; 4] =
        core::array::from_fn(|f| joints(&out).find(|j| usize::from(j.finger()) == f));
    let calibration = ControllerConfig::default().calibration;
    for (finger, command) in commands.iter().enumerate() {
        let command = command.expect("every finger commanded");
        let counts = if finger == 1 { 2100 } else { 2200 };
        let expected = JointCommand::from_angles(
            finger as u8,
            finger == 1,
            core::array::from_fn(|j| calibration.channels[4 * finger + j].angle(counts)),
        )
        .unwrap();
        assert_eq!(command, expected, "finger {finger}");
    }
    assert_eq!(bench.controller.statistics().samples_filled, 1);
    // The rest of the third sample is whole.
    let out = bench.step(40, &third[1..]);
    assert!(joints(&out).all(|j| !j.held()));
    assert_eq!(joints(&out).count(), 4);
    // Two frames lost: nothing is commanded, and the sample is counted
    // partial (the grasp tracker's reading window would take its two
    // groups).
    let fourth = bench.sample_frames([2400; 16]);
    bench.step(60, &fourth[..2]);
    let fifth = bench.sample_frames([2500; 16]);
    assert_eq!(joints(&bench.step(80, &fifth[..1])).count(), 0);
    let statistics = bench.controller.statistics();
    assert_eq!(statistics.samples_filled, 1);
    assert_eq!(statistics.samples_partial, 1);
    assert_eq!(
        statistics.samples_accepted, 3,
        "a partial sample is not accepted"
    );
}

#[test]
fn a_sample_that_lost_a_frame_is_answered_without_waiting_for_the_next() {
    let mut bench = Bench::new();
    for k in 0..3u64 {
        let frames = bench.sample_frames([2100; 16]);
        assert_eq!(joints(&bench.step(20 * k, &frames)).count(), 4);
    }
    // Sample 3 loses finger 1's frame, and the samples after it are lost
    // whole: half a period after its first frame it is answered, that
    // finger held at its last reading.
    let frames = bench.sample_frames([2200; 16]);
    assert_eq!(
        joints(&bench.step(60, &[frames[0], frames[2], frames[3]])).count(),
        0
    );
    assert_eq!(
        joints(&bench.step(69, &[])).count(),
        0,
        "before its deadline"
    );
    let out = bench.step(70, &[]);
    let mut commands = joints(&out);
    let answer: [Option<(u8, bool)>; 5] =
        core::array::from_fn(|_| commands.next().map(|c| (c.finger(), c.held())));
    assert_eq!(
        answer,
        [
            Some((0, false)),
            Some((1, true)),
            Some((2, false)),
            Some((3, false)),
            None
        ]
    );
    assert_eq!(bench.controller.statistics().samples_filled, 1);
}

#[test]
fn a_repeated_counter_sixteen_periods_later_is_used() {
    let mut bench = Bench::new();
    for k in 0..3u64 {
        let frames = bench.sample_frames([2100; 16]);
        assert_eq!(joints(&bench.step(20 * k, &frames)).count(), 4);
    }
    // Fifteen samples lost whole: the next one's counter is the last
    // one's again, sixteen periods later by the clock.
    for _ in 0..15 {
        bench.sample_frames([2100; 16]);
    }
    let frames = bench.sample_frames([2300; 16]);
    let rejected = bench.controller.statistics().frames_rejected;
    let out = bench.step(360, &frames);
    assert!(faults(&out).any(|f| f.code == FaultCode::SequenceError));
    assert_eq!(joints(&out).filter(|j| !j.held()).count(), 4, "used");
    assert_eq!(bench.controller.statistics().frames_rejected, rejected);
    // The same frames again a few milliseconds later are duplicates.
    let out = bench.step(365, &frames);
    assert_eq!(joints(&out).count(), 0, "not used");
    assert_eq!(bench.controller.statistics().frames_rejected, rejected + 4);
}

#[test]
fn a_jump_after_lost_frames_is_used_while_the_stream_is_valid() {
    let mut bench = Bench::new();
    let oldest = bench.sample_frames([2100; 16]);
    assert_eq!(joints(&bench.step(0, &oldest)).count(), 4);
    for k in 1..3u64 {
        let frames = bench.sample_frames([2100; 16]);
        assert_eq!(joints(&bench.step(20 * k, &frames)).count(), 4);
    }
    // Four samples lost whole: the next counters jump by 5, beyond the
    // decoder's window of 3 but within `MAX_USED_JUMP`.
    for _ in 0..4 {
        bench.sample_frames([2100; 16]);
    }
    let frames = bench.sample_frames([2200; 16]);
    let out = bench.step(140, &frames);
    assert!(faults(&out).any(|f| f.code == FaultCode::SequenceError));
    assert_eq!(joints(&out).filter(|j| !j.held()).count(), 4, "used");
    // Beyond it, eight samples lost: a jump of 9, which the clock confirms
    // (nine periods since the last frames).
    for _ in 0..8 {
        bench.sample_frames([2100; 16]);
    }
    let frames = bench.sample_frames([2300; 16]);
    let out = bench.step(320, &frames);
    assert_eq!(joints(&out).filter(|j| !j.held()).count(), 4, "used");
    let frames = bench.sample_frames([2300; 16]);
    assert_eq!(joints(&bench.step(340, &frames)).count(), 4);
    // The first sample's frames again, 17 periods old: a jump of 15 by the
    // counter, which the clock does not confirm (a few milliseconds since
    // the last frames): dropped.
    let rejected = bench.controller.statistics().frames_rejected;
    let out = bench.step(345, &oldest);
    assert_eq!(joints(&out).count(), 0, "not used");
    assert_eq!(bench.controller.statistics().frames_rejected, rejected + 4);
}

#[test]
fn stale_input_holds_the_last_measured_posture_and_recovers() {
    let mut bench = Bench::new();
    let mut counts = [2048u16; 16];
    counts[1] = 3000;
    let frames = bench.sample_frames(counts);
    bench.step(0, &frames);
    let measured: [i16; 4] = joints(&bench.step(0, &[]))
        .next()
        .map_or([0; 4], |c| c.decidegrees());
    assert_eq!(measured, [0; 4], "no new sample, no new command");
    // 60 ms is still within the timeout; 61 ms is not.
    assert_eq!(faults(&bench.step(60, &[])).count(), 0);
    let out = bench.step(61, &[]);
    let fault = faults(&out).next().unwrap();
    assert_eq!(fault.code, FaultCode::InputTimeout);
    let held: [JointCommand; 4] = {
        let mut it = joints(&out);
        core::array::from_fn(|_| it.next().unwrap())
    };
    assert!(held.iter().all(|c| c.held()));
    assert_eq!(
        held[0].decidegrees()[1],
        JointCommand::from_angles(
            0,
            true,
            [ControllerConfig::default().calibration.channels[1].angle(3000); 4]
        )
        .unwrap()
        .decidegrees()[1]
    );
    // Re-sent every hold period, never extrapolated.
    assert_eq!(joints(&bench.step(70, &[])).count(), 0);
    let again: [JointCommand; 4] = {
        let out = bench.step(81, &[]);
        let mut it = joints(&out);
        core::array::from_fn(|_| it.next().unwrap())
    };
    assert_eq!(again, held);
    assert!(
        status(&bench.step(100, &[]))
            .unwrap()
            .faults
            .contains(FaultFlags::INPUT_STALE)
    );
    // Fresh input clears the condition.
    let frames = bench.sample_frames(counts);
    let out = bench.step(120, &frames);
    assert!(faults(&out).any(|f| f.code == FaultCode::ErrorReset));
    assert!(joints(&out).all(|c| !c.held()));
    assert_eq!(joints(&out).count(), 4);
}

#[test]
fn a_bad_crc_is_reported_once_per_heartbeat_and_dropped() {
    let mut bench = Bench::new();
    bench.step(0, &[]);
    let mut frames = bench.sample_frames([2048; 16]);
    let mut bytes = [0u8; 8];
    bytes.copy_from_slice(frames[2].data());
    bytes[4] ^= 0x10;
    frames[2] = CanFrame::standard(
        MessageKind::PotSamples(2).can_id(crate::wire::NodeId::DEFAULT),
        &bytes,
    )
    .unwrap();
    let out = bench.step(10, &frames);
    assert_eq!(
        joints(&out).count(),
        0,
        "a corrupted frame never drives joints"
    );
    let fault = faults(&out).next().unwrap();
    assert_eq!(fault.code, FaultCode::CrcError);
    assert_eq!(
        fault.source_id,
        MessageKind::PotSamples(2).can_id(crate::wire::NodeId::DEFAULT)
    );
    assert_eq!(u16::from(fault.register), FaultFlags::CRC.bits());
    let out = bench.step(20, &[frames[2]]);
    assert_eq!(faults(&out).count(), 0, "already reported this period");
    let heartbeat = status(&bench.step(100, &[])).unwrap();
    assert!(heartbeat.faults.contains(FaultFlags::CRC));
    assert_eq!(heartbeat.frames_rejected, 2);
    assert!(
        status(&bench.step(200, &[])).unwrap().faults.is_empty(),
        "cleared after it was reported"
    );
}

#[test]
fn each_decoder_error_maps_to_its_fault_code() {
    let mut bench = Bench::new();
    let good = bench.sample_frames([2048; 16]);
    let short = CanFrame::standard(
        MessageKind::PotSamples(0).can_id(crate::wire::NodeId::DEFAULT),
        &[0; 7],
    )
    .unwrap();
    let mut reserved = [0u8; 8];
    reserved.copy_from_slice(good[1].data());
    reserved[1] |= 0x80;
    crate::e2e::protect(
        MessageKind::PotSamples(1).data_id(crate::wire::NodeId::DEFAULT),
        crate::e2e::AliveCounter::from_low_nibble(reserved[1]),
        &mut reserved,
    );
    let reserved = CanFrame::standard(
        MessageKind::PotSamples(1).can_id(crate::wire::NodeId::DEFAULT),
        &reserved,
    )
    .unwrap();
    let mut mode = Encoder::new(crate::wire::NodeId::DEFAULT);
    let bad_mode = {
        let frame = mode.encode(&ModeCommand { mode: Mode::Idle }.into());
        let mut bytes = [0u8; 8];
        bytes.copy_from_slice(frame.data());
        bytes[2] = 9;
        crate::e2e::protect(
            MessageKind::ModeCommand.data_id(crate::wire::NodeId::DEFAULT),
            crate::e2e::AliveCounter::from_low_nibble(bytes[1]),
            &mut bytes,
        );
        CanFrame::standard(
            MessageKind::ModeCommand.can_id(crate::wire::NodeId::DEFAULT),
            &bytes,
        )
        .unwrap()
    };
    let out = bench.step(0, &[good[0], good[0], short, reserved, bad_mode]);
    let codes: [FaultCode; 4] = {
        let mut it = faults(&out).map(|f| f.code);
        core::array::from_fn(|_| it.next().unwrap())
    };
    assert_eq!(
        codes,
        [
            FaultCode::SequenceError,
            FaultCode::LengthError,
            FaultCode::ReservedBits,
            FaultCode::ValueOutOfRange
        ]
    );
    assert_eq!(bench.controller.statistics().frames_rejected, 4);
}

#[test]
fn mode_command_selects_idle_and_back() {
    let mut bench = Bench::new();
    let mut host = Encoder::new(crate::wire::NodeId::DEFAULT);
    let idle = host.encode(&ModeCommand { mode: Mode::Idle }.into());
    let frames = bench.sample_frames([2048; 16]);
    let mut input = [idle; 5];
    input[1..].copy_from_slice(&frames);
    let out = bench.step(0, &input);
    assert_eq!(joints(&out).count(), 0);
    assert_eq!(status(&out).unwrap().mode, Mode::Idle);
    let active = host.encode(
        &ModeCommand {
            mode: Mode::Exoskeleton,
        }
        .into(),
    );
    let frames = bench.sample_frames([2048; 16]);
    let mut input = [active; 5];
    input[1..].copy_from_slice(&frames);
    assert_eq!(joints(&bench.step(20, &input)).count(), 4);
}

#[test]
fn a_full_outbox_is_counted_and_reported() {
    let mut controller = Controller::new(ControllerConfig::default());
    let mut host = Encoder::new(crate::wire::NodeId::DEFAULT);
    let frames: [CanFrame; 4] =
        core::array::from_fn(|g| host.encode(&PotSamples::new(g as u8, [2048; 4]).unwrap().into()));
    let mut small = Outbox::<2>::new();
    controller.step(Instant::ZERO, &frames, &mut small);
    assert_eq!(small.len(), 2);
    assert_eq!(controller.statistics().frames_dropped, 3);
    assert!(controller.faults().contains(FaultFlags::TX_OVERFLOW));
    // Once the caller has flushed, the loss is on the bus: one fault frame
    // saying how many, then nothing more about it.
    small.clear();
    controller.poll(Instant::from_micros(MS), &mut small);
    let overflow = || {
        small.as_slice().iter().filter_map(|f| {
            match Message::parse(f, crate::wire::NodeId::DEFAULT) {
                Ok((Message::Fault(fault), _)) if fault.code == FaultCode::TxOverflow => {
                    Some(fault)
                }
                _ => None,
            }
        })
    };
    assert_eq!(overflow().count(), 1, "{:?}", small.as_slice());
    assert_eq!(overflow().next().map(|f| f.detail), Some(3));
    small.clear();
    controller.poll(Instant::from_micros(2 * MS), &mut small);
    assert!(small.as_slice().iter().all(|f| !matches!(
        Message::parse(f, crate::wire::NodeId::DEFAULT),
        Ok((Message::Fault(fault), _)) if fault.code == FaultCode::TxOverflow
    )));
}

static TICKS: core::sync::atomic::AtomicU32 = core::sync::atomic::AtomicU32::new(0);

/// A counter that advances by 7 on every read.
fn advancing() -> u32 {
    TICKS.fetch_add(7, core::sync::atomic::Ordering::Relaxed)
}

#[test]
fn the_cost_table_is_reported_reset_and_probed_on_request() {
    use crate::cost::{CycleCounter, Stage};
    use crate::wire::{CostAction, CostRequest};
    let mut bench = Bench::new();
    // Without a counter, a report is only the footprint request.
    let report = CostRequest {
        action: CostAction::Report,
    };
    let frame = bench.host.encode(&report.into());
    let out = bench.step(0, &[frame]);
    assert!(
        !out.iter()
            .flatten()
            .any(|m| matches!(m, Message::StageCostReport(_)))
    );
    assert!(bench.controller.take_footprint_request());
    assert!(!bench.controller.take_footprint_request());
    bench.controller.set_cycle_counter(CycleCounter {
        read: advancing,
        mask: u32::MAX,
    });
    let frames = bench.sample_frames([2048; 16]);
    bench.step(20, &frames);
    let frame = bench.host.encode(&report.into());
    let out = bench.step(40, &[frame]);
    let reported = |stage: Stage| {
        out.iter().flatten().find_map(|m| match m {
            Message::StageCostReport(r) if r.stage == stage => Some(*r),
            _ => None,
        })
    };
    // The sample: four decodes, one calibration, one exoskeleton period.
    assert_eq!(reported(Stage::Decode).map(|r| r.calls), Some(5));
    assert_eq!(reported(Stage::Calibration).map(|r| r.calls), Some(1));
    assert!(reported(Stage::StepExoskeleton).is_some_and(|r| r.calls == 1 && r.max_ticks > 0));
    assert!(
        out.iter()
            .flatten()
            .any(|m| matches!(m, Message::StageTotalReport(t)
        if t.stage == Stage::Decode && t.total_ticks > 0))
    );
    // Reset, then a probe of 50 decodes: only those.
    let reset = bench.host.encode(
        &CostRequest {
            action: CostAction::Reset,
        }
        .into(),
    );
    bench.step(60, &[reset]);
    let probe = CostRequest {
        action: CostAction::Probe {
            stage: Stage::JointModel,
            repetitions: 50,
        },
    };
    // Not while commands are due: refused with a fault, nothing run.
    let frame = bench.host.encode(&probe.into());
    let out = bench.step(80, &[frame]);
    assert!(faults(&out).any(|f| f.code == FaultCode::CommandRejected
        && f.source_id == MessageKind::CostRequest.can_id(crate::wire::NodeId::DEFAULT)
        && f.detail == Stage::JointModel.code()));
    assert_eq!(bench.controller.meter().cost(Stage::JointModel).calls, 0);
    // In idle mode: 50 calls of the joint model, only those.
    let idle = bench.host.encode(&ModeCommand { mode: Mode::Idle }.into());
    let frame = bench.host.encode(&probe.into());
    bench.step(100, &[idle, frame]);
    let cost = bench.controller.meter().cost(Stage::JointModel);
    assert_eq!(cost.calls, 50);
    assert!(cost.max > 0 && cost.total >= u64::from(cost.max));
}

/// A probe request among the samples of exoskeleton mode never costs a
/// joint command: the sample beside it is answered in its own step, and
/// the probe is refused.
#[test]
fn a_probe_never_delays_a_joint_command() {
    use crate::cost::Stage;
    use crate::wire::{CostAction, CostRequest};
    let mut bench = Bench::new();
    for (k, repetitions) in [1u16, 1000, u16::MAX].into_iter().enumerate() {
        let probe = bench.host.encode(
            &CostRequest {
                action: CostAction::Probe {
                    stage: Stage::Kinematics,
                    repetitions,
                },
            }
            .into(),
        );
        let mut input = [probe; 5];
        input[1..].copy_from_slice(&bench.sample_frames([2048; 16]));
        let out = bench.step(20 * k as u64, &input);
        assert_eq!(joints(&out).count(), 4, "{repetitions} repetitions");
        assert_eq!(bench.controller.meter().cost(Stage::Kinematics).calls, 0);
    }
}

/// The E2E supervision of the potentiometer stream: three corrupted frames
/// among the last sixteen make it invalid (one `input-invalid` fault naming
/// the frame), good samples are then not used, so the input goes stale and
/// the last measured posture is held three periods after the onset; four
/// clean samples make it valid again and fresh commands resume.
#[test]
fn corruption_makes_the_stream_invalid_and_the_posture_held_within_three_periods() {
    let mut bench = Bench::new();
    let counts = [2100u16; 16];
    for k in 0..5 {
        let frames = bench.sample_frames(counts);
        assert_eq!(joints(&bench.step(20 * k, &frames)).count(), 4);
    }
    // Onset at 100 ms: three of the sample's four frames corrupted.
    let mut frames = bench.sample_frames(counts);
    for frame in frames.iter_mut().take(3) {
        let mut bytes = [0u8; 8];
        bytes.copy_from_slice(frame.data());
        bytes[5] ^= 0x01;
        *frame = CanFrame::standard(frame.raw_id() as u16, &bytes).unwrap();
    }
    let out = bench.step(100, &frames);
    let invalid = || faults(&out).filter(|f| f.code == FaultCode::InputInvalid);
    assert_eq!(invalid().count(), 1, "reported once");
    assert_eq!(
        invalid().next().unwrap().source_id,
        frames[2].raw_id() as u16
    );
    assert!(
        status(&out)
            .unwrap()
            .faults
            .contains(FaultFlags::INPUT_INVALID)
    );
    assert_eq!(joints(&out).count(), 0);
    // Good samples while invalid: not used; at 160 ms (three periods after
    // the onset, 80 ms after the last good sample) the held posture.
    let mut held_at = None;
    let mut invalid_reports = 0;
    for t in [120u64, 140, 160] {
        let frames = bench.sample_frames(counts);
        let out = bench.step(t, &frames);
        invalid_reports += faults(&out)
            .filter(|f| f.code == FaultCode::InputInvalid)
            .count();
        assert!(joints(&out).all(|c| c.held()), "{t}: no fresh command");
        if joints(&out).count() > 0 && held_at.is_none() {
            held_at = Some(t);
        }
    }
    assert_eq!(invalid_reports, 0, "one report per episode");
    let onset_to_hold = held_at.expect("the posture is held") - 100;
    assert!(onset_to_hold <= 60, "{onset_to_hold} ms");
    // Clean samples: valid again once the window has no error.
    let mut fresh_at = None;
    for t in (180u64..400).step_by(20) {
        let frames = bench.sample_frames(counts);
        let out = bench.step(t, &frames);
        if joints(&out).count() == 4 && joints(&out).all(|c| !c.held()) {
            assert!(faults(&out).any(|f| f.code == FaultCode::ErrorReset));
            fresh_at = Some(t);
            break;
        }
    }
    let fresh_at = fresh_at.expect("fresh commands resume");
    assert!(fresh_at <= 200, "valid again at {fresh_at} ms");
    let heartbeat = status(&bench.step(300, &[])).unwrap();
    assert!(!heartbeat.faults.contains(FaultFlags::INPUT_INVALID));
    assert!(bench.controller.statistics().frames_untrusted > 0);
}

/// After a hold, the commanded posture returns to the measured one with
/// bounded steps, flagged `limited`, and then commands the measured one
/// again: the operator's hand moved 20 degrees during the silence.
#[test]
fn the_way_back_from_a_hold_is_limited_and_ends_on_the_measured_posture() {
    let mut bench = Bench::new();
    let at = |degrees: f64| [(2048.0 + degrees / (300.0 / 4096.0)).round() as u16; 16];
    for k in 0..5 {
        let frames = bench.sample_frames(at(10.0));
        bench.step(20 * k, &frames);
    }
    // Silence: held at 10 degrees.
    for t in [100u64, 120, 140, 160] {
        bench.step(t, &[]);
    }
    let held = joints(&bench.step(180, &[])).next().unwrap();
    assert!(held.held() && !held.limited());
    let start = held.decidegrees()[0];
    // The hand is at 30 degrees now.
    let mut previous = start;
    let mut limited = 0;
    for k in 0..60u64 {
        let frames = bench.sample_frames(at(30.0));
        let out = bench.step(200 + 20 * k, &frames);
        let command = joints(&out).next().unwrap();
        assert!(!command.held());
        let angle = command.decidegrees()[0];
        // 360 deg/s at 50 Hz: at most 7.2 degrees a sample, never past.
        assert!(
            (angle - previous).abs() <= 72 + 1,
            "{k}: {previous} -> {angle}"
        );
        assert!(angle >= previous && angle <= 300);
        previous = angle;
        if !command.limited() {
            assert_eq!(angle, 300, "the measured posture once the way back ends");
            break;
        }
        limited += 1;
    }
    assert!(limited >= 3, "{limited} limited samples");
    assert_eq!(previous, 300);
}

/// A bus-off of the transport: what was queued is dropped, nothing is
/// queued while it lasts, and the recovery sends one `bus-off` fault and a
/// heartbeat with `BUS_OFF`; the input's supervision goes on meanwhile.
#[test]
fn a_bus_off_is_survived_and_reported_once() {
    let mut bench = Bench::new();
    let frames = bench.sample_frames([2100; 16]);
    bench.outbox.clear();
    bench
        .controller
        .step(Instant::from_micros(0), &frames, &mut bench.outbox);
    assert!(bench.outbox.as_slice().len() >= 4, "four commands queued");
    bench.controller.transport(
        Instant::from_micros(5 * MS),
        TransportEvent::BusOff,
        &mut bench.outbox,
    );
    assert!(
        bench.outbox.as_slice().is_empty(),
        "the stale queue dropped"
    );
    for t in [20u64, 40, 60, 80, 100, 120] {
        let frames = bench.sample_frames([2100; 16]);
        assert_eq!(
            bench.step(t, &frames).iter().flatten().count(),
            0,
            "{t}: nothing sent"
        );
    }
    bench.outbox.clear();
    bench.controller.transport(
        Instant::from_micros(130 * MS),
        TransportEvent::Recovered,
        &mut bench.outbox,
    );
    let reports: usize = bench
        .outbox
        .as_slice()
        .iter()
        .filter(|f| matches!(Message::parse(f, crate::wire::NodeId::DEFAULT), Ok((Message::Fault(x), _)) if x.code == FaultCode::BusOff))
        .count();
    assert_eq!(reports, 1);
    // A second recovery without a bus-off reports nothing.
    bench.outbox.clear();
    bench.controller.transport(
        Instant::from_micros(135 * MS),
        TransportEvent::Recovered,
        &mut bench.outbox,
    );
    assert!(bench.outbox.as_slice().is_empty());
    let frames = bench.sample_frames([2100; 16]);
    let out = bench.step(140, &frames);
    assert!(status(&out).unwrap().faults.contains(FaultFlags::BUS_OFF));
    assert_eq!(joints(&out).count(), 4);
}

/// One input event of the poll-at property: after `gap` tens of
/// milliseconds, a complete sample (`kind` 0-2: the counts `value` on
/// every channel), a mode command (`kind` 3: mode `value % 3`), or nothing.
fn event_frames(host: &mut Encoder, kind: u8, value: u16) -> ([CanFrame; 4], usize) {
    let mode = [Mode::Idle, Mode::Exoskeleton, Mode::Profile][usize::from(value % 3)];
    let filler = host.encode(&ModeCommand { mode }.into());
    match kind {
        0..=2 => (
            core::array::from_fn(|g| {
                host.encode(&PotSamples::new(g as u8, [value; 4]).unwrap().into())
            }),
            4,
        ),
        3 => ([filler; 4], 1),
        _ => ([filler; 4], 0),
    }
}

proptest::proptest! {
    /// A loop that polls only at `poll_at` (and at each frame) sends the
    /// same frames, in the same order, as one that polls every millisecond,
    /// with far fewer calls. Frames arrive on a 10 ms grid, so that every
    /// timer of the millisecond loop fires before the next frame, as it
    /// does in the deadline loop.
    #[test]
    fn polling_at_poll_at_sends_what_polling_every_millisecond_sends(
        events in proptest::collection::vec((1u64..=20, 0u8..5, 0u16..4096), 1..30)
    ) {
        extern crate std;
        use std::vec::Vec;
        let mut host = Encoder::new(crate::wire::NodeId::DEFAULT);
        let mut every_ms = Controller::new(ControllerConfig::default());
        let mut on_deadline = Controller::new(ControllerConfig::default());
        let mut outbox = Outbox::<RECOMMENDED_OUTBOX>::new();
        let (mut sent_every_ms, mut sent_on_deadline) = (Vec::new(), Vec::new());
        let (mut polls_every_ms, mut polls_on_deadline) = (0u32, 0u32);
        let drain = |outbox: &mut Outbox<RECOMMENDED_OUTBOX>, log: &mut Vec<CanFrame>| {
            log.extend_from_slice(outbox.as_slice());
            outbox.clear();
        };
        // Both start with a poll at zero, which starts the heartbeat.
        every_ms.poll(Instant::ZERO, &mut outbox);
        drain(&mut outbox, &mut sent_every_ms);
        on_deadline.poll(Instant::ZERO, &mut outbox);
        drain(&mut outbox, &mut sent_on_deadline);
        let mut now_ms = 0u64;
        let mut last_poll = Instant::ZERO;
        let end_event = (200u64 / 10, 4u8, 0u16);
        for &(gap, kind, value) in events.iter().chain([end_event].iter()) {
            let next_ms = now_ms + 10 * gap;
            for t in now_ms + 1..next_ms {
                every_ms.poll(Instant::from_micros(t * MS), &mut outbox);
                polls_every_ms += 1;
                drain(&mut outbox, &mut sent_every_ms);
            }
            let next = Instant::from_micros(next_ms * MS);
            loop {
                let at = on_deadline.poll_at(last_poll);
                if at >= next {
                    break;
                }
                let at = at.max(last_poll);
                on_deadline.poll(at, &mut outbox);
                polls_on_deadline += 1;
                drain(&mut outbox, &mut sent_on_deadline);
                proptest::prop_assert!(on_deadline.poll_at(at) > at, "no progress at {:?}", at);
                last_poll = at;
            }
            let (frames, count) = event_frames(&mut host, kind, value);
            let frames = frames.get(..count).unwrap();
            every_ms.step(next, frames, &mut outbox);
            drain(&mut outbox, &mut sent_every_ms);
            on_deadline.step(next, frames, &mut outbox);
            drain(&mut outbox, &mut sent_on_deadline);
            polls_every_ms += 1;
            polls_on_deadline += 1;
            last_poll = next;
            now_ms = next_ms;
        }
        proptest::prop_assert_eq!(&sent_every_ms, &sent_on_deadline);
        proptest::prop_assert!(polls_on_deadline < polls_every_ms / 2);
    }
}

#[test]
fn an_uncalibrated_boot_is_said_until_a_calibration_is_applied() {
    use crate::wire::{CalibrationAction, CalibrationCommand};
    let mut bench = Bench::new();
    bench.controller = Controller::new(ControllerConfig {
        boot: Boot {
            uncalibrated: true,
            watchdog_reset: false,
        },
        ..ControllerConfig::default()
    });
    let zero = bench.sample_frames([2100; 16]);
    let out = bench.step(0, &zero);
    let first = status(&out).unwrap();
    assert!(first.faults.contains(FaultFlags::UNCALIBRATED));
    assert!(!first.faults.contains(FaultFlags::WATCHDOG_RESET));
    // The two poses, two samples each, 20 ms apart.
    let mut t = 20;
    for (action, counts) in [
        (CalibrationAction::CaptureZero, 2100),
        (CalibrationAction::CaptureJig, 2433),
    ] {
        let command = bench
            .host
            .encode(&CalibrationCommand { action, samples: 2 }.into());
        bench.step(t, &[command]);
        for _ in 0..2 {
            t += 20;
            let frames = bench.sample_frames([counts; 16]);
            bench.step(t, &frames);
        }
    }
    // Every heartbeat from the next one on: calibrated.
    let mut heartbeats = 0;
    for _ in 0..20 {
        t += 20;
        let frames = bench.sample_frames([2433; 16]);
        if let Some(s) = status(&bench.step(t, &frames)) {
            assert!(!s.faults.contains(FaultFlags::UNCALIBRATED), "{s:?}");
            heartbeats += 1;
        }
    }
    assert!(heartbeats >= 2);
}

#[test]
fn a_watchdog_reset_is_said_in_the_first_second_of_heartbeats() {
    let mut bench = Bench::new();
    bench.controller = Controller::new(ControllerConfig {
        boot: Boot {
            uncalibrated: false,
            watchdog_reset: true,
        },
        ..ControllerConfig::default()
    });
    let mut flagged = 0;
    let mut after = 0;
    for k in 0..100 {
        let frames = bench.sample_frames([2048; 16]);
        if let Some(s) = status(&bench.step(k * 20, &frames)) {
            if s.faults.contains(FaultFlags::WATCHDOG_RESET) {
                assert_eq!(after, 0, "flagged again after it stopped");
                flagged += 1;
            } else {
                after += 1;
            }
        }
    }
    assert_eq!(flagged, 10);
    assert!(after >= 9);
    // A plain start says neither.
    let mut plain = Bench::new();
    let frames = plain.sample_frames([2048; 16]);
    let s = status(&plain.step(0, &frames)).unwrap();
    assert!(!s.faults.contains(FaultFlags::WATCHDOG_RESET));
    assert!(!s.faults.contains(FaultFlags::UNCALIBRATED));
}
