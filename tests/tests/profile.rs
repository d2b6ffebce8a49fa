//! Profile mode: radius profiles in, wrap-model joint commands out, in
//! process and from the firmware in QEMU.

use handctl_core::controller::{Controller, ControllerConfig, Outbox, RECOMMENDED_OUTBOX};
use handctl_core::joint_model::ProfileShape;
use handctl_core::wire::{Encoder, FaultCode, Message, Mode, ModeCommand, ProfileCommand};
use handctl_core::{CanFrame, Instant};
use handctl_host_sim::files::profile::ProfileScenario;
use handctl_host_sim::runs::profile as profile_run;
use handctl_host_sim::target::inproc::InProcess;
use handctl_host_sim::target::qemu::{Qemu, QemuOptions, build_firmware};

#[test]
fn the_default_profiles_are_streamed_as_the_model_says() {
    let scenario = ProfileScenario::builtin().unwrap();
    let mut target = InProcess::new(ControllerConfig::default());
    let report = profile_run::run(&scenario, &mut target).unwrap();
    assert!(report.passed, "{}", report.summary());
    // 2 s at 50 Hz, four fingers.
    assert_eq!(report.joint_frames, 4 * 101);
    assert!(report.max_error_deg <= 0.06, "{}", report.max_error_deg);
}

#[test]
fn a_profile_outside_the_valid_interval_is_rejected_with_a_fault() {
    let mut controller = Controller::new(ControllerConfig::default());
    let mut host = Encoder::new(handctl_core::wire::NodeId::DEFAULT);
    let frames: [CanFrame; 2] = [
        host.encode(
            &ModeCommand {
                mode: Mode::Profile,
            }
            .into(),
        ),
        // The case-study index finger is valid from R = 8.6 mm up.
        host.encode(
            &ProfileCommand {
                finger: 1,
                shape: ProfileShape::Linear,
                r_start_decimm: 2000,
                r_end_decimm: 50,
                duration_20ms: 50,
            }
            .into(),
        ),
    ];
    let mut outbox = Outbox::<RECOMMENDED_OUTBOX>::new();
    controller.step(Instant::ZERO, &frames, &mut outbox);
    let faults: Vec<_> = outbox
        .as_slice()
        .iter()
        .filter_map(
            |f| match Message::parse(f, handctl_core::wire::NodeId::DEFAULT) {
                Ok((Message::Fault(fault), _)) => Some(fault),
                _ => None,
            },
        )
        .collect();
    assert_eq!(faults.len(), 1);
    assert_eq!(faults[0].code, FaultCode::CommandRejected);
    assert_eq!(faults[0].detail, 1);
    // The hand still streams (the index at its rest radius).
    let joints = outbox
        .as_slice()
        .iter()
        .filter(|f| (0x041..0x060).contains(&f.raw_id()))
        .count();
    assert_eq!(joints, 4);
}

#[test]
fn the_firmware_streams_the_same_final_posture() {
    if !handctl_tests::qemu_available() {
        return;
    }
    let scenario = ProfileScenario::builtin().unwrap();
    let options = QemuOptions {
        log: std::env::temp_dir().join(format!("handctl-qemu-profile-{}.log", std::process::id())),
        ..QemuOptions::default()
    };
    let mut qemu = Qemu::launch(&build_firmware().unwrap(), &options).unwrap();
    let on_target = profile_run::run(&scenario, &mut qemu).unwrap();
    drop(qemu);
    let in_process =
        profile_run::run(&scenario, &mut InProcess::new(ControllerConfig::default())).unwrap();
    assert!(on_target.passed, "{}", on_target.summary());
    assert!(
        on_target.joint_frames >= 4 * 95,
        "{}",
        on_target.joint_frames
    );
    assert_eq!(
        on_target.final_posture_decidegrees,
        in_process.final_posture_decidegrees
    );
    let _ = std::fs::remove_file(&options.log);
}
