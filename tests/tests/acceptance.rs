//! The acceptance checks of the firmware against the host core, as `.ci/run`
//! once held them in shell: every grasp scenario and every plan file run in
//! process and on the release firmware in QEMU, and the two must answer
//! alike, frame for frame where the run is in lockstep.
//!
//! The outside clients (python-can and cantools reading the same runs'
//! candump logs, scipy against the planner) stay in `tests/python/` and
//! `scripts/`; these are the typed checks, run with `cargo test`.

use handctl_core::controller::ControllerConfig;
use handctl_host_sim::files::grasp::GraspScenario;
use handctl_host_sim::files::plan::PlanFile;
use handctl_host_sim::report::plan as plan_report;
use handctl_host_sim::runs::grasp::run::{GraspReport, run_scenario};
use handctl_host_sim::runs::plan::{self as plan_run, PlanRunReport};
use handctl_host_sim::target::Target;
use handctl_host_sim::target::inproc::InProcess;
use handctl_host_sim::target::qemu::{Qemu, QemuOptions, build_firmware};
use handctl_tests::{qemu_available, toml_files};

fn qemu(name: &str) -> Qemu {
    let elf = build_firmware().unwrap();
    let options = QemuOptions {
        log: std::env::temp_dir().join(format!(
            "handctl-acceptance-{name}-{}.log",
            std::process::id()
        )),
        ..QemuOptions::default()
    };
    Qemu::launch(&elf, &options).unwrap()
}

/// The figures every grasp run must reach (the orientation's 0.5 degree is
/// not reached: docs/kinematics.md says why), and no held step, no fault.
fn check_grasp(name: &str, report: &GraspReport) {
    assert_eq!(report.held_steps, 0, "{name}: {}", report.summary());
    assert!(report.faults.is_empty(), "{name}: {}", report.summary());
    assert!(
        report.dimension_error_mm <= 0.1,
        "{name}: dimension {}",
        report.dimension_error_mm
    );
    assert!(
        report.worst_position_mm <= 0.5,
        "{name}: position {}",
        report.worst_position_mm
    );
    assert!(
        report.worst_joints_deg <= 0.5,
        "{name}: joints {}",
        report.worst_joints_deg
    );
}

#[test]
fn every_grasp_scenario_is_tracked_bit_for_bit_on_the_firmware() {
    let scenarios = toml_files("scenarios/grasp");
    assert_eq!(scenarios.len(), 3, "{scenarios:?}");
    for path in scenarios {
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let scenario = GraspScenario::load(&path).unwrap();
        let in_process = run_scenario(
            &scenario,
            &mut InProcess::new(ControllerConfig::default()),
            None,
        )
        .unwrap();
        check_grasp(&name, &in_process);
        if !qemu_available() {
            continue;
        }
        let mut target = qemu(&name);
        let on_target = run_scenario(&scenario, &mut target, None).unwrap();
        drop(target);
        check_grasp(&name, &on_target);
        // Both on the libm crate and the same f32 kernels: the same pose
        // frames, so every step's errors are equal.
        assert_eq!(on_target.steps, in_process.steps, "{name}");
        assert_eq!(on_target.dimension_mm, in_process.dimension_mm, "{name}");
        let steps = |r: &GraspReport| serde_json::to_value(&r.per_step).unwrap();
        assert_eq!(
            steps(&on_target),
            steps(&in_process),
            "{name}: firmware and core disagree"
        );
    }
}

fn check_plan(name: &str, report: &PlanRunReport) {
    assert!(report.passed, "{name}: {}", report.summary());
}

#[test]
fn every_plan_file_is_planned_and_streamed_alike_on_the_firmware() {
    let plans = toml_files("plans");
    let names: Vec<String> = plans
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().to_string())
        .collect();
    assert_eq!(names, ["inclined", "parallel"]);
    for (path, name) in plans.iter().zip(&names) {
        let file = PlanFile::load(path).unwrap();
        // On the host, in f64: converged, the hand aligned with the axis.
        let plan = file.plan().unwrap();
        let host = plan_report::report(&file, &plan).unwrap();
        assert_eq!(host.stop, "converged", "{name}");
        let expected_alpha = if name == "inclined" { 20.0 } else { 0.0 };
        assert!(
            (host.alpha_deg - expected_alpha).abs() < 0.01,
            "{name}: alpha {}",
            host.alpha_deg
        );
        let in_process = plan_run::run(
            &file,
            &mut InProcess::new(ControllerConfig::default()),
            None,
        )
        .unwrap();
        check_plan(name, &in_process);
        if !qemu_available() {
            continue;
        }
        let mut target = qemu(name);
        let on_target = plan_run::run(&file, &mut target as &mut dyn Target, None).unwrap();
        drop(target);
        check_plan(name, &on_target);
        assert_eq!(on_target.x_mm, in_process.x_mm, "{name}");
        assert_eq!(on_target.alpha_deg, in_process.alpha_deg, "{name}");
        assert_eq!(on_target.evaluations, in_process.evaluations, "{name}");
        assert_eq!(
            on_target.final_posture_decidegrees, in_process.final_posture_decidegrees,
            "{name}: firmware and core disagree"
        );
    }
}
