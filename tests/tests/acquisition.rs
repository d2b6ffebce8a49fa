//! The exoskeleton's acquisition path through the controller: two-pose
//! calibration by command, the record surviving a restart, and every
//! plausibility fault reported in the same step and never used.

use handctl_core::acquisition::{
    CalibrationRecord, CalibrationStore, Jig, PlausibilityLimits, RECORD_LEN, RamStore,
};
use handctl_core::calibration::Calibration;
use handctl_core::controller::{Controller, ControllerConfig};
use handctl_core::wire::{
    CalibrationAction, CalibrationCommand, Encoder, FaultCode, FaultFlags, Message, PotSamples,
};

use handctl_tests::Rig;

fn command(rig: &mut Rig, action: CalibrationAction, samples: u8) -> Vec<Message> {
    rig.send(CalibrationCommand { action, samples }.into())
}

fn faults(messages: &[Message]) -> Vec<(FaultCode, u8)> {
    messages
        .iter()
        .filter_map(|m| match m {
            Message::Fault(f) => Some((f.code, f.detail)),
            _ => None,
        })
        .collect()
}

fn status_flags(messages: &[Message]) -> Option<FaultFlags> {
    messages.iter().find_map(|m| match m {
        Message::Status(s) => Some(s.faults),
        _ => None,
    })
}

/// A sensor with offset 1200 + 20 c counts and 90 mdeg/count, channel 7
/// inverted; `noise` alternates +-1 count.
fn counts_for(angle_mdeg: f64, k: u32) -> [u16; 16] {
    counts_at(&[angle_mdeg; 16], k)
}

/// [`counts_for`] with each channel at its own angle.
fn counts_at(angles_mdeg: &[f64; 16], k: u32) -> [u16; 16] {
    core::array::from_fn(|c| {
        let sign = if c == 7 { -1.0 } else { 1.0 };
        let noise = if (k + c as u32).is_multiple_of(2) {
            0.5
        } else {
            -0.5
        };
        (1200.0 + 20.0 * c as f64 + sign * angles_mdeg[c] / 90.0 + noise).round() as u16
    })
}

/// The default jig's second pose, millidegrees per channel.
fn jig_pose() -> [f64; 16] {
    Jig::DEFAULT
        .pose_b
        .map(|angle| f64::from(angle.millidegrees()))
}

#[test]
fn two_pose_calibration_by_command_and_survival_across_a_restart() {
    let mut rig = Rig::new(ControllerConfig::default());
    command(&mut rig, CalibrationAction::CaptureZero, 8);
    for k in 0..8 {
        rig.sample(counts_for(0.0, k));
    }
    // The operator moves to the jig before the command: under the nominal
    // calibration the inverted channel 7 reads its 60 degrees as -60, out
    // of a flexion's range, and no fault is raised for it while the
    // calibration is in progress.
    let mut during = Vec::new();
    for k in 0..3 {
        during.extend(rig.sample(counts_at(&jig_pose(), k)));
    }
    command(&mut rig, CalibrationAction::CaptureJig, 8);
    let mut results = Vec::new();
    for k in 0..8 {
        let out = rig.sample(counts_at(&jig_pose(), k));
        results.extend(out.iter().filter_map(|m| match m {
            Message::CalibrationResult(r) => Some(*r),
            _ => None,
        }));
        during.extend(out);
    }
    assert!(faults(&during).is_empty(), "{:?}", faults(&during));
    assert_eq!(results.len(), 16, "one result per channel");
    assert!(results.iter().all(|r| r.applied));
    // The thumb's abduction, at -60 degrees on the jig, is not inverted:
    // its counts fall with its angle.
    assert!(results[7].inverted && !results[6].inverted && !results[0].inverted);
    // 90 mdeg/count is 5 898 240 in Q16.16; the noise averages out.
    for r in &results {
        assert!(
            (f64::from(r.gain_q16) / 65536.0 - 90.0).abs() < 0.5,
            "{r:?}"
        );
        // The counts alternate between two neighbours: the offset is their
        // mean, half a count, to the sixteenth.
        assert_eq!(
            r.offset_sixteenths,
            (1200 + 20 * u16::from(r.channel)) * 16 + 8,
            "{r:?}"
        );
    }
    // The new calibration reads a pose at 30 degrees as 30 degrees.
    let out = rig.sample(counts_for(30_000.0, 0));
    for m in &out {
        if let Message::JointCommand(j) = m {
            for d in j.decidegrees() {
                assert!((i32::from(d) - 300).abs() <= 1, "{j:?}");
            }
        }
    }
    // Save, restart from the store, same calibration.
    command(&mut rig, CalibrationAction::Save, 1);
    let record = rig
        .controller
        .take_pending_save()
        .expect("a save was asked");
    let mut store = RamStore::new();
    store.save(&record.emit()).unwrap();
    let mut bytes = [0u8; RECORD_LEN];
    assert!(store.load(&mut bytes).unwrap());
    let loaded = CalibrationRecord::parse(&bytes).unwrap();
    let restarted = Controller::new(ControllerConfig {
        calibration: loaded.calibration,
        ..ControllerConfig::default()
    });
    assert_eq!(restarted.calibration(), rig.controller.calibration());
    // A corrupt store is refused, and the controller would boot nominal.
    store.bytes_mut()[40] ^= 1;
    store.load(&mut bytes).unwrap();
    assert!(CalibrationRecord::parse(&bytes).is_err());
    // Restore nominal reports sixteen results too.
    let out = command(&mut rig, CalibrationAction::RestoreNominal, 1);
    assert_eq!(
        out.iter()
            .filter(|m| matches!(m, Message::CalibrationResult(_)))
            .count(),
        16
    );
    assert_eq!(*rig.controller.calibration(), Calibration::NOMINAL);
    // Outside a calibration the range test is back: under the nominal
    // calibration channel 7 at 60 degrees is out of range.
    let out = rig.sample(counts_at(&jig_pose(), 0));
    assert!(
        faults(&out).contains(&(FaultCode::SensorOutOfRange, 7)),
        "{out:?}"
    );
}

#[test]
fn a_channel_that_does_not_move_fails_the_calibration() {
    let mut rig = Rig::new(ControllerConfig::default());
    command(&mut rig, CalibrationAction::CaptureZero, 1);
    rig.sample(counts_for(0.0, 0));
    command(&mut rig, CalibrationAction::CaptureJig, 1);
    let mut pose = counts_for(30_000.0, 0);
    pose[9] = counts_for(0.0, 0)[9];
    let out = rig.sample(pose);
    assert!(
        faults(&out).contains(&(FaultCode::CalibrationFailed, 9)),
        "{out:?}"
    );
    assert_eq!(
        *rig.controller.calibration(),
        Calibration::NOMINAL,
        "nothing applied"
    );
}

#[test]
fn every_plausibility_fault_is_reported_at_once_and_never_used() {
    let limits = PlausibilityLimits {
        stuck_samples: 5,
        ..PlausibilityLimits::DEFAULT
    };
    let mut rig = Rig::new(ControllerConfig {
        limits,
        ..ControllerConfig::default()
    });
    let moving = |k: u16| -> [u16; 16] { core::array::from_fn(|c| 2048 + (k + c as u16) % 3) };
    for k in 0..3 {
        let out = rig.sample(moving(k));
        assert!(faults(&out).is_empty(), "{out:?}");
    }
    let good = rig.controller.measured_posture().unwrap().channels();

    // Open wiper on channel 2, far out of range on channel 5: both in this step.
    let mut bad = moving(3);
    bad[2] = 2;
    bad[5] = 4000; // +142 degrees at the nominal calibration, above 135
    let out = rig.sample(bad);
    let reported = faults(&out);
    assert!(
        reported.contains(&(FaultCode::SensorOpenOrShorted, 2)),
        "{reported:?}"
    );
    assert!(
        reported.contains(&(FaultCode::SensorOutOfRange, 5)),
        "{reported:?}"
    );
    assert!(
        status_flags(&out).unwrap().contains(FaultFlags::CHANNEL),
        "status in the same step"
    );
    for m in &out {
        if let Message::JointCommand(j) = m {
            match j.finger() {
                0 => {
                    assert!(j.held());
                    assert_eq!(
                        j.decidegrees()[2],
                        good[2].to_wire_decidegrees(),
                        "last good angle"
                    );
                }
                1 => {
                    assert!(j.held());
                    assert_eq!(j.decidegrees()[1], good[5].to_wire_decidegrees());
                }
                _ => assert!(!j.held()),
            }
        }
    }

    // Channel 11 stuck: same code for 5 samples while the others move.
    let mut stuck_seen = false;
    for k in 4..12 {
        let mut counts = moving(k);
        counts[11] = 2100;
        stuck_seen |= faults(&rig.sample(counts)).contains(&(FaultCode::SensorStuck, 11));
    }
    assert!(stuck_seen);
    // All good again: the condition clears.
    let out = rig.sample(moving(13));
    let out2 = rig.sample(moving(14));
    assert!(rig.controller.channel_faults().iter().all(Option::is_none));
    assert!(faults(&out).is_empty() && faults(&out2).is_empty());
}

/// The firmware keeps a saved calibration across a guest reset: the record
/// lives in RAM that the start-up code does not touch (`.uninit`), and the
/// firmware boots from it when its CRC holds.
#[test]
fn the_firmware_keeps_its_calibration_across_a_reset() {
    use handctl_host_sim::target::Target;
    use handctl_host_sim::target::qemu::{Qemu, QemuOptions, build_firmware};
    use std::time::Duration;
    if !handctl_tests::qemu_available() {
        return;
    }
    let elf = build_firmware().unwrap();
    let options = QemuOptions {
        log: std::env::temp_dir().join(format!("handctl-qemu-reset-{}.log", std::process::id())),
        ..QemuOptions::default()
    };
    let mut qemu = Qemu::launch(&elf, &options).unwrap();
    let mut host = Encoder::new(handctl_core::wire::NodeId::DEFAULT);
    let mut exoskeleton = Encoder::new(handctl_core::wire::NodeId::DEFAULT);
    // Sensors 10 % steeper than nominal and offset by 100 counts.
    let count = |millideg: f64| (2148.0 + millideg / 73.242_187_5 * 1.1).round() as u16;
    let counts = |millideg: f64| [count(millideg); 16];
    let jig = Jig::DEFAULT
        .pose_b
        .map(|angle| count(f64::from(angle.millidegrees())));
    // One step of virtual time, 20 ms after the last: what it answered.
    let step = |qemu: &mut Qemu| -> Vec<Message> {
        qemu.advance(qemu.last_step() + Duration::from_millis(20))
            .unwrap();
        let mut out = Vec::new();
        while let Some(frame) = qemu.receive(Duration::ZERO).unwrap() {
            out.push(
                Message::parse(&frame, handctl_core::wire::NodeId::DEFAULT)
                    .unwrap()
                    .0,
            );
        }
        out
    };
    let sample = |qemu: &mut Qemu, values: [u16; 16], exo: &mut Encoder| -> Vec<Message> {
        for g in 0..4u8 {
            let v = core::array::from_fn(|i| values[4 * usize::from(g) + i]);
            qemu.send(&exo.encode(&PotSamples::new(g, v).unwrap().into()))
                .unwrap();
        }
        step(qemu)
    };
    for (action, pose) in [
        (CalibrationAction::CaptureZero, counts(0.0)),
        (CalibrationAction::CaptureJig, jig),
    ] {
        qemu.send(&host.encode(&CalibrationCommand { action, samples: 2 }.into()))
            .unwrap();
        for _ in 0..2 {
            sample(&mut qemu, pose, &mut exoskeleton);
        }
    }
    qemu.send(
        &host.encode(
            &CalibrationCommand {
                action: CalibrationAction::Save,
                samples: 1,
            }
            .into(),
        ),
    )
    .unwrap();
    step(&mut qemu);
    qemu.reset().unwrap();
    // A fresh firmware: new alive counters on both sides.
    let mut exoskeleton = Encoder::new(handctl_core::wire::NodeId::DEFAULT);
    let after = sample(&mut qemu, counts(15_000.0), &mut exoskeleton);
    // The firmware did restart: its counters begin again (a heartbeat's
    // status within its period of 1 s).
    let mut statuses = Vec::new();
    for message in after
        .iter()
        .cloned()
        .chain((0..60).flat_map(|_| step(&mut qemu)))
    {
        if let Message::Status(status) = message {
            statuses.push(status.samples_accepted);
        }
    }
    assert!(
        !statuses.is_empty() && statuses.iter().all(|&n| n == 1),
        "{statuses:?}"
    );
    let joints: Vec<[i16; 4]> = after
        .into_iter()
        .filter_map(|m| match m {
            Message::JointCommand(j) => Some(j.decidegrees()),
            _ => None,
        })
        .collect();
    drop(qemu);
    let _ = std::fs::remove_file(&options.log);
    // The saved calibration reads 15 degrees; the nominal one would read
    // 100 counts more and 10 % more: about 23.8 degrees.
    assert_eq!(joints.len(), 4, "{joints:?}");
    for j in joints {
        for d in j {
            assert!((i32::from(d) - 150).abs() <= 1, "{d}");
        }
    }
}

/// A jig of other angles is a setting (`jig-angle`, `0x50 + c`): written
/// over the bus before the second capture, the calibration's gain is that
/// angle over the counts travelled.
#[test]
fn the_jig_angle_written_over_the_bus_is_the_one_calibrated_against() {
    use handctl_core::wire::{SettingOp, SettingRequest, SettingStatus};
    let mut rig = Rig::new(ControllerConfig::default());
    let index_mcp = 4u8;
    let answers = rig.send(
        SettingRequest {
            op: SettingOp::Write,
            key: 0x50 + index_mcp,
            value: 90_000,
        }
        .into(),
    );
    assert!(
        answers.iter().any(|m| matches!(
            m,
            Message::SettingResponse(r) if r.status == SettingStatus::Ok && r.value == 90_000
        )),
        "{answers:?}"
    );
    let mut pose = jig_pose();
    pose[usize::from(index_mcp)] = 90_000.0;
    command(&mut rig, CalibrationAction::CaptureZero, 2);
    for k in 0..2 {
        rig.sample(counts_for(0.0, k));
    }
    command(&mut rig, CalibrationAction::CaptureJig, 2);
    rig.sample(counts_at(&pose, 0));
    let out = rig.sample(counts_at(&pose, 1));
    assert!(faults(&out).is_empty(), "{out:?}");
    // Every channel's sensor is 90 mdeg a count: each gain is, whatever
    // its jig angle (the index MCP's would be 60 against the default's 60
    // degrees).
    let calibration = rig.controller.calibration();
    for (c, channel) in calibration.channels.iter().enumerate() {
        let gain = f64::from(channel.gain_q16()) / 65536.0;
        assert!((gain - 90.0).abs() < 0.5, "channel {c}: {gain}");
    }
}

/// A calibration left between its poses ends when the host moves on (a
/// grasp command, a mode change): the range test is back, so a channel
/// out of its range is reported again.
#[test]
fn a_calibration_left_between_its_poses_ends_with_the_next_command() {
    use handctl_core::wire::{
        GraspAction, GraspCommand, GraspShape, Mode, ModeCommand, UnknownSet,
    };
    let grasp: Message = GraspCommand {
        action: GraspAction::Grasp,
        shape: GraspShape::Cylinder,
        unknown: UnknownSet::Case1,
        nominal_centimm: 2400,
        samples: 10,
    }
    .into();
    let idle: Message = ModeCommand { mode: Mode::Idle }.into();
    let exoskeleton: Message = ModeCommand {
        mode: Mode::Exoskeleton,
    }
    .into();
    for moves_on in [vec![grasp], vec![idle, exoskeleton]] {
        let mut rig = Rig::new(ControllerConfig::default());
        command(&mut rig, CalibrationAction::CaptureZero, 1);
        rig.sample(counts_for(0.0, 0));
        // On the jig, between the poses: no range fault for channel 7.
        let out = rig.sample(counts_at(&jig_pose(), 1));
        assert!(faults(&out).is_empty(), "{out:?}");
        for message in moves_on.clone() {
            rig.send(message);
        }
        let out = rig.sample(counts_at(&jig_pose(), 2));
        assert!(
            faults(&out).contains(&(FaultCode::SensorOutOfRange, 7)),
            "{moves_on:?}: {out:?}"
        );
    }
}

/// A calibration left between its poses with no command after it is
/// abandoned after `TwoPoseCalibrator::ABANDONED_AFTER` samples (a minute
/// at 50 Hz): `calibration-failed` with detail 0xFE, and the range test is
/// back on.
#[test]
fn a_calibration_left_between_its_poses_without_a_command_is_abandoned() {
    use handctl_core::acquisition::TwoPoseCalibrator;
    use handctl_core::controller::CALIBRATION_ABANDONED;
    let mut rig = Rig::new(ControllerConfig::default());
    command(&mut rig, CalibrationAction::CaptureZero, 1);
    rig.sample(counts_for(0.0, 0));
    // On the jig, the operator gone: one sample short of the limit, no
    // fault; the stuck test is kept quiet by a count that alternates.
    let mut pose = counts_at(&jig_pose(), 1);
    for k in 1..TwoPoseCalibrator::ABANDONED_AFTER {
        for c in pose.iter_mut() {
            *c ^= 1;
        }
        let out = rig.sample(pose);
        assert!(faults(&out).is_empty(), "sample {k}: {out:?}");
    }
    for c in pose.iter_mut() {
        *c ^= 1;
    }
    let out = rig.sample(pose);
    let faults = faults(&out);
    assert!(
        faults.contains(&(FaultCode::CalibrationFailed, CALIBRATION_ABANDONED)),
        "{out:?}"
    );
    assert!(
        faults.contains(&(FaultCode::SensorOutOfRange, 7)),
        "{out:?}"
    );
}
