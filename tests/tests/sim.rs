//! The simulator end to end, in process: the default scenario, a dropout,
//! logs and their replay, and file errors.

use handctl_core::controller::ControllerConfig;
use handctl_host_sim::files::candump::{FrameLog, read_log};
use handctl_host_sim::files::scenario::Scenario;
use handctl_host_sim::runs::replay::replay;
use handctl_host_sim::runs::sim::{self, Report};
use handctl_host_sim::target::inproc::InProcess;
use handctl_tests::repository_root;

fn run_inproc(scenario: &Scenario, log: Option<&mut FrameLog>) -> Report {
    let mut target = InProcess::new(ControllerConfig {
        calibration: scenario.hand.calibration(),
        ..ControllerConfig::default()
    });
    sim::run(scenario, &mut target, log, &mut |_, _| true).unwrap()
}

#[test]
fn default_scenario_checks_every_joint_frame() {
    let scenario = Scenario::builtin().unwrap();
    let report = run_inproc(&scenario, None);
    assert!(report.passed, "{}", report.summary());
    assert_eq!(report.samples, 200);
    assert_eq!(report.joint_frames, 800);
    assert_eq!(report.joint_frames_checked, 800);
    assert!(report.faults.is_empty());
    assert!(report.max_error_deg < scenario.tolerance_deg);
    assert!(report.heartbeats >= 40);
}

#[test]
fn the_shipped_scenario_file_is_the_builtin_one() {
    let file = Scenario::load(&repository_root().join("scenarios/open-close.toml")).unwrap();
    let report_file = run_inproc(&file, None);
    let report_builtin = run_inproc(&Scenario::builtin().unwrap(), None);
    assert_eq!(
        report_file.joint_frames_digest,
        report_builtin.joint_frames_digest
    );
}

#[test]
fn same_seed_same_frames_other_seed_other_frames() {
    let mut scenario = Scenario::builtin().unwrap();
    let a = run_inproc(&scenario, None);
    let b = run_inproc(&scenario, None);
    scenario.seed += 1;
    let c = run_inproc(&scenario, None);
    assert_eq!(a.joint_frames_digest, b.joint_frames_digest);
    assert_ne!(a.joint_frames_digest, c.joint_frames_digest);
}

#[test]
fn a_dropout_holds_the_last_posture_and_recovers() {
    let scenario = Scenario::load(&repository_root().join("scenarios/dropout.toml")).unwrap();
    let report = run_inproc(&scenario, None);
    assert!(report.passed, "{}", report.summary());
    assert!(report.held_frames >= 4 * 8, "held {}", report.held_frames);
    for code in ["input-timeout", "sequence-error", "error-reset"] {
        assert_eq!(
            report.faults.get(code),
            Some(&1),
            "{code}: {:?}",
            report.faults
        );
    }
}

#[test]
fn an_unexpected_fault_fails_the_run() {
    let mut scenario = Scenario::load(&repository_root().join("scenarios/dropout.toml")).unwrap();
    scenario.expect_faults.clear();
    let report = run_inproc(&scenario, None);
    assert!(!report.passed);
    assert!(
        report
            .unexpected_faults
            .contains(&"input-timeout".to_string())
    );
}

#[test]
fn a_log_replays_to_the_same_joint_frames() {
    let dir = std::env::temp_dir().join(format!("handctl-sim-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.log");
    let scenario = Scenario::builtin().unwrap();
    let mut log = FrameLog::create(&path, "can0").unwrap();
    let report = run_inproc(&scenario, Some(&mut log));
    drop(log);
    let entries = read_log(&path).unwrap();
    assert_eq!(entries.len(), report.frames_sent + report.frames_received);
    let replayed = replay(&entries, ControllerConfig::default(), None);
    assert_eq!(replayed.frames_fed, report.frames_sent);
    assert_eq!(replayed.samples_accepted as usize, report.samples_sent);
    assert_eq!(replayed.joint_frames, report.joint_frames);
    assert_eq!(replayed.frames_rejected, 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_files_name_the_file_and_the_field() {
    let dir = std::env::temp_dir().join(format!("handctl-files-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(
        &path,
        "name = \"x\"\nduration_s = 1.0\nrate_hz = 50.0\ntolerance_deg = nan\n[motion]\nkind = \"hold\"\n",
    )
    .unwrap();
    let error = Scenario::load(&path).unwrap_err().to_string();
    assert!(error.contains("bad.toml: tolerance_deg: NaN"), "{error}");
    std::fs::write(&path, "name = \"x\"\nduration_s = 1.0\nrate_hz = 50.0\ntolerance_deg = 1\n[motion]\nkind = \"wave\"\n").unwrap();
    let error = Scenario::load(&path).unwrap_err().to_string();
    assert!(
        error.contains("bad.toml") && error.contains("wave"),
        "{error}"
    );
    std::fs::write(&path, "name = \"x\"\nhand = \"missing.toml\"\nduration_s = 1.0\nrate_hz = 50.0\ntolerance_deg = 1\n[motion]\nkind = \"hold\"\n").unwrap();
    let error = Scenario::load(&path).unwrap_err().to_string();
    assert!(error.contains("missing.toml"), "{error}");
    // What a file may ask for is bounded: an hour at 1 kHz, 2 000 pauses,
    // 4 MiB of text.
    std::fs::write(&path, "name = \"x\"\nduration_s = 3600.0\nrate_hz = 1000.0\ntolerance_deg = 1\n[motion]\nkind = \"hold\"\n").unwrap();
    let error = Scenario::load(&path).unwrap_err().to_string();
    assert!(
        error.contains("duration_s") && error.contains("3600000 samples"),
        "{error}"
    );
    let pauses: String = (0..2_000)
        .map(|k| {
            format!(
                "[[pauses]]\nstart_s = {}\nduration_s = 0.01\n",
                k as f64 * 0.02
            )
        })
        .collect();
    std::fs::write(&path, format!("name = \"x\"\nduration_s = 10.0\nrate_hz = 50.0\ntolerance_deg = 1\n{pauses}[motion]\nkind = \"hold\"\n")).unwrap();
    let error = Scenario::load(&path).unwrap_err().to_string();
    assert!(error.contains("2000 pauses"), "{error}");
    std::fs::write(&path, format!("name = \"x\"\n{}", "#\n".repeat(3 << 20))).unwrap();
    let error = Scenario::load(&path).unwrap_err().to_string();
    assert!(
        error.contains("bad.toml: larger than 4194304 bytes"),
        "{error}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
