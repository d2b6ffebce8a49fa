//! Golden candump logs, in the manner of defmt's and RTIC's QEMU snapshot
//! tests: the default scenario, the default profile and one grasp run in
//! process, every frame both ways with its simulated time, compared byte
//! for byte with `tests/golden/*.log`; and the firmware in QEMU (lockstep)
//! sending, for the grasp, the very frames of the golden log.
//!
//! A change that moves a frame fails here. When the change is meant,
//! `HANDCTL_BLESS=1 cargo test -p handctl-tests --test golden` rewrites the
//! logs; the diff of the logs is then part of the change.

use handctl_core::controller::ControllerConfig;
use handctl_core::wire::{Direction, MessageKind};
use handctl_host_sim::files::candump::{self, FrameLog};
use handctl_host_sim::files::grasp::GraspScenario;
use handctl_host_sim::files::profile::ProfileScenario;
use handctl_host_sim::files::scenario::Scenario;
use handctl_host_sim::runs::{grasp, profile, sim};
use handctl_host_sim::target::Target;
use handctl_host_sim::target::inproc::InProcess;
use handctl_host_sim::target::logged::Logged;
use handctl_host_sim::target::qemu::{Qemu, QemuOptions, build_firmware};
use handctl_tests::{qemu_available, repository_root};
use std::path::{Path, PathBuf};

fn golden_path(name: &str) -> PathBuf {
    repository_root()
        .join("tests/golden")
        .join(format!("{name}.log"))
}

fn scratch(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("handctl-golden-{name}-{}.log", std::process::id()))
}

/// Runs `run` with a log whose times start at zero and compares the log
/// with the golden one (or, blessing, writes it).
fn check_golden(name: &str, run: impl FnOnce(&mut FrameLog)) {
    let path = scratch(name);
    {
        let mut log = FrameLog::create_at(&path, "can0", 0).unwrap();
        run(&mut log);
        log.flush().unwrap();
    }
    let produced = std::fs::read_to_string(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    let golden = golden_path(name);
    if std::env::var("HANDCTL_BLESS").as_deref() == Ok("1") {
        std::fs::write(&golden, &produced).unwrap();
        return;
    }
    let expected = std::fs::read_to_string(&golden)
        .unwrap_or_else(|e| panic!("{}: {e} (HANDCTL_BLESS=1 writes it)", golden.display()));
    if let Some((line, (a, b))) = produced
        .lines()
        .zip(expected.lines())
        .enumerate()
        .find(|(_, (a, b))| a != b)
    {
        panic!("{name}: line {}: produced {a:?}, golden {b:?}", line + 1);
    }
    assert_eq!(
        produced.lines().count(),
        expected.lines().count(),
        "{name}: the logs differ in length"
    );
}

#[test]
fn the_default_scenario_sends_the_golden_frames() {
    check_golden("sim-open-close", |log| {
        let scenario = Scenario::builtin().unwrap();
        let mut target = InProcess::new(ControllerConfig {
            calibration: scenario.hand.calibration(),
            ..ControllerConfig::default()
        });
        let report = sim::run(&scenario, &mut target, Some(log), &mut |_, _| true).unwrap();
        assert!(report.passed, "{}", report.summary());
    });
}

#[test]
fn the_default_profile_sends_the_golden_frames() {
    check_golden("profile-grasp", |log| {
        let scenario = ProfileScenario::builtin().unwrap();
        let mut target = InProcess::new(ControllerConfig::default());
        let report = profile::run(&scenario, &mut Logged::new(&mut target, log)).unwrap();
        assert!(report.passed, "{}", report.summary());
    });
}

fn box_scenario() -> GraspScenario {
    GraspScenario::load(&repository_root().join("scenarios/grasp/box-translation.toml")).unwrap()
}

#[test]
fn the_box_grasp_sends_the_golden_frames() {
    check_golden("grasp-box-translation", |log| {
        let mut target = InProcess::new(ControllerConfig::default());
        let report = grasp::run::run_scenario(&box_scenario(), &mut target, Some(log)).unwrap();
        assert!(report.faults.is_empty(), "{}", report.summary());
    });
}

/// The controller's frames of a log (but the heartbeat, on each
/// controller's own clock), identifier and bytes.
fn controller_frames(path: &Path) -> Vec<(u32, Vec<u8>)> {
    candump::read_log(path)
        .unwrap()
        .into_iter()
        .filter_map(|entry| {
            let id = embedded_can::Frame::id(&entry.frame);
            let raw = match id {
                embedded_can::Id::Standard(id) => id.as_raw(),
                embedded_can::Id::Extended(_) => return None,
            };
            let (kind, _) = MessageKind::from_id(raw)?;
            (kind.direction() == Direction::FromController && kind != MessageKind::Status).then(
                || {
                    (
                        u32::from(raw),
                        embedded_can::Frame::data(&entry.frame).to_vec(),
                    )
                },
            )
        })
        .collect()
}

#[test]
fn the_firmware_sends_the_golden_grasp_frames() {
    if !qemu_available() {
        return;
    }
    let elf = build_firmware().unwrap();
    let options = QemuOptions {
        log: scratch("qemu-console"),
        ..QemuOptions::default()
    };
    let mut qemu = Qemu::launch(&elf, &options).unwrap();
    let path = scratch("grasp-qemu");
    {
        let mut log = FrameLog::create_at(&path, "can0", 0).unwrap();
        let target: &mut dyn Target = &mut qemu;
        grasp::run::run_scenario(&box_scenario(), target, Some(&mut log)).unwrap();
    }
    drop(qemu);
    let on_target = controller_frames(&path);
    let golden = controller_frames(&golden_path("grasp-box-translation"));
    let _ = std::fs::remove_file(&path);
    let _ = std::fs::remove_file(&options.log);
    assert!(golden.len() > 500, "{} frames", golden.len());
    assert_eq!(on_target.len(), golden.len());
    if let Some(i) = (0..golden.len()).find(|&i| on_target[i] != golden[i]) {
        panic!(
            "frame {i}: firmware {:x?}, golden {:x?}",
            on_target[i], golden[i]
        );
    }
}
