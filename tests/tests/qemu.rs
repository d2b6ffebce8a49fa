//! The release firmware ELF in QEMU, in virtual time, answers every run in
//! the repository (the built-in and every scenario file, the grasp
//! scenarios, the fault plan, the profile, every plan) with the same
//! frames, byte for byte and at the same instants, as the in-process core:
//! their candump logs are identical files and their reports equal but for
//! the target's name. Nothing here depends on the host's load.
//!
//! Needs `qemu-system-arm`. Where it is missing the test says so and passes,
//! unless `HANDCTL_REQUIRE_QEMU=1` (set by `.ci/run`), which makes it fail.

use handctl_core::calibration::Calibration;
use handctl_core::controller::ControllerConfig;
use handctl_host_sim::files::candump::FrameLog;
use handctl_host_sim::files::faults::FaultPlan;
use handctl_host_sim::files::grasp::GraspScenario;
use handctl_host_sim::files::plan::PlanFile;
use handctl_host_sim::files::profile::ProfileScenario;
use handctl_host_sim::files::scenario::Scenario;
use handctl_host_sim::runs::{faults, grasp, plan, profile, sim};
use handctl_host_sim::target::Target;
use handctl_host_sim::target::inproc::InProcess;
use handctl_host_sim::target::qemu::{Qemu, QemuOptions, build_firmware};
use handctl_tests::{qemu_available, repository_root, toml_files};
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("handctl-hil-{name}-{}", std::process::id()))
}

/// A run: on a target, with a log (when the run keeps one), its report.
type Run<'a> = dyn FnMut(&mut dyn Target, Option<&mut FrameLog>) -> serde_json::Value + 'a;

/// Runs `run` in process (with `calibration`) and on the firmware; returns
/// the firmware's report after checking both agree.
fn both(name: &str, elf: &Path, calibration: Calibration, run: &mut Run<'_>) -> serde_json::Value {
    let logs = [
        scratch(&format!("{name}-inproc.log")),
        scratch(&format!("{name}-qemu.log")),
    ];
    let in_process = {
        let mut target = InProcess::new(ControllerConfig {
            calibration,
            ..ControllerConfig::default()
        });
        let mut log = FrameLog::create_at(&logs[0], "can0", 0).unwrap();
        let report = run(&mut target, Some(&mut log));
        log.finish().unwrap();
        report
    };
    let on_target = {
        let options = QemuOptions {
            log: scratch(&format!("{name}-console.log")),
            ..QemuOptions::default()
        };
        let mut qemu = Qemu::launch(elf, &options).unwrap();
        let mut log = FrameLog::create_at(&logs[1], "can0", 0).unwrap();
        let report = run(&mut qemu, Some(&mut log));
        log.finish().unwrap();
        assert_eq!(qemu.link_counters().errors, 0, "{name}: refused lines");
        drop(qemu);
        let _ = std::fs::remove_file(&options.log);
        report
    };
    let [a, b] = logs.map(|p| {
        let text = std::fs::read_to_string(&p).unwrap();
        let _ = std::fs::remove_file(&p);
        text
    });
    assert!(!a.is_empty() || name == "profile", "{name}: empty log");
    if a != b {
        let line = a
            .lines()
            .zip(b.lines())
            .position(|(x, y)| x != y)
            .unwrap_or(a.lines().count().min(b.lines().count()));
        panic!(
            "{name}: the firmware's log departs from the core's at line {}: {:?} against {:?}",
            line + 1,
            b.lines().nth(line),
            a.lines().nth(line)
        );
    }
    let strip = |mut v: serde_json::Value| {
        v.as_object_mut().unwrap().remove("target");
        v
    };
    let on_target_stripped = strip(on_target.clone());
    assert_eq!(
        on_target_stripped,
        strip(in_process),
        "{name}: reports differ"
    );
    record_digest(name, &on_target);
    on_target
}

/// With `HANDCTL_DIGESTS=FILE`, appends `NAME DIGEST` of every run (CI
/// compares the files of repeated runs under load).
fn record_digest(name: &str, report: &serde_json::Value) {
    use std::io::Write;
    if let Ok(path) = std::env::var("HANDCTL_DIGESTS") {
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .unwrap();
        writeln!(file, "{name} {}", report["frames_digest"].as_str().unwrap()).unwrap();
    }
}

#[test]
fn every_run_in_the_repository_is_answered_alike_by_the_firmware_in_virtual_time() {
    if !qemu_available() {
        return;
    }
    let elf = build_firmware().unwrap();
    let mut scenarios = vec![("builtin".to_string(), Scenario::builtin().unwrap())];
    for path in toml_files("scenarios") {
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        scenarios.push((name, Scenario::load(&path).unwrap()));
    }
    for (name, scenario) in &scenarios {
        let report = both(name, &elf, scenario.hand.calibration(), &mut |t, log| {
            serde_json::to_value(sim::run(scenario, t, log, &mut |_, _| true).unwrap()).unwrap()
        });
        assert_eq!(report["passed"], true, "{name}: {report}");
        if name == "builtin" {
            // The regression anchor since the first firmware.
            assert_eq!(report["joint_frames_digest"], "c4673e042060dbba");
            assert_eq!(report["joint_frames_checked"], 800);
        }
    }
    let faulted = Scenario::load(&repository_root().join("scenarios/faults.toml")).unwrap();
    for path in toml_files("faults") {
        let plan = FaultPlan::load(&path).unwrap();
        let name = format!("faults-{}", path.file_stem().unwrap().to_string_lossy());
        let report = both(&name, &elf, faulted.hand.calibration(), &mut |t, log| {
            serde_json::to_value(faults::run(&faulted, &plan, t, log).unwrap()).unwrap()
        });
        assert_eq!(report["passed"], true, "{name}: {report}");
    }
    for path in toml_files("scenarios/grasp") {
        let scenario = GraspScenario::load(&path).unwrap();
        let name = format!("grasp-{}", path.file_stem().unwrap().to_string_lossy());
        let report = both(&name, &elf, Calibration::NOMINAL, &mut |t, log| {
            serde_json::to_value(grasp::run::run_scenario(&scenario, t, log).unwrap()).unwrap()
        });
        assert_eq!(report["held_steps"], 0, "{name}");
    }
    // Under frame loss: samples completed late with a lost group's last
    // reading, gaps bridged, frames after a counter jump used.
    let mut lossy =
        GraspScenario::load(&repository_root().join("scenarios/grasp/box-translation.toml"))
            .unwrap();
    lossy.frame_loss = 0.3;
    let report = both(
        "grasp-box-translation-loss-30",
        &elf,
        Calibration::NOMINAL,
        &mut |t, log| {
            serde_json::to_value(grasp::run::run_scenario(&lossy, t, log).unwrap()).unwrap()
        },
    );
    assert!(report["filled_samples"].as_u64().unwrap() > 0, "{report}");
    for path in toml_files("plans") {
        let file = PlanFile::load(&path).unwrap();
        let name = format!("plan-{}", path.file_stem().unwrap().to_string_lossy());
        let report = both(&name, &elf, Calibration::NOMINAL, &mut |t, log| {
            serde_json::to_value(plan::run(&file, t, log).unwrap()).unwrap()
        });
        assert_eq!(report["passed"], true, "{name}: {report}");
    }
    let scenario = ProfileScenario::builtin().unwrap();
    let report = both("profile", &elf, Calibration::NOMINAL, &mut |t, _| {
        serde_json::to_value(profile::run(&scenario, t).unwrap()).unwrap()
    });
    assert_eq!(report["passed"], true, "profile: {report}");
}

/// The bench's reading of the ELF: the sections add up, the flash holds
/// the vector table first, and the retained calibration record is static.
#[test]
fn the_bench_reads_the_firmware_sections() {
    let Ok(elf) = build_firmware() else {
        // Without the target toolchain there is no ELF to read.
        assert!(
            std::env::var("HANDCTL_REQUIRE_QEMU").is_err(),
            "no firmware"
        );
        return;
    };
    let size = handctl_host_sim::runs::bench::elf_sizes(&elf).unwrap();
    assert_eq!(size.vector_table, 1024);
    assert!(size.text > 10_000);
    assert_eq!(
        size.flash,
        size.vector_table + size.text + size.rodata + size.data
    );
    assert_eq!(size.static_ram, size.data + size.bss + size.uninit);
    assert!(size.uninit >= handctl_core::acquisition::RECORD_LEN as u64);
    // No software f64 arithmetic; the symbol table is read (the f32 <-> f64
    // conversions of the solvers' options and error reports are there).
    use handctl_host_sim::runs::bench::{SOFT_DOUBLE_ROUTINES, linked_routines};
    assert_eq!(
        linked_routines(&elf, &SOFT_DOUBLE_ROUTINES).unwrap(),
        Vec::<String>::new()
    );
    assert_eq!(size.soft_double_routines, 0);
    assert_eq!(
        linked_routines(
            &elf,
            &["__aeabi_f2d", "__aeabi_d2f", "__aeabi_not_a_routine"]
        )
        .unwrap(),
        ["__aeabi_d2f", "__aeabi_f2d"]
    );
    // Where binutils' `size` is installed, it reads the same sections.
    if let Ok(out) = std::process::Command::new("size")
        .arg("-A")
        .arg(&elf)
        .output()
        && out.status.success()
    {
        let text = String::from_utf8_lossy(&out.stdout);
        let of = |name: &str| -> u64 {
            text.lines()
                .find_map(|l| {
                    l.strip_prefix(name)?
                        .split_whitespace()
                        .next()?
                        .parse()
                        .ok()
                })
                .unwrap_or(0)
        };
        assert_eq!(
            [
                size.vector_table,
                size.text,
                size.rodata,
                size.bss,
                size.uninit
            ],
            [
                of(".vector_table "),
                of(".text "),
                of(".rodata "),
                of(".bss "),
                of(".uninit ")
            ],
            "{text}"
        );
    }
    let not_an_elf = std::env::temp_dir().join(format!("handctl-not-elf-{}", std::process::id()));
    std::fs::write(&not_an_elf, b"not an ELF").unwrap();
    assert!(handctl_host_sim::runs::bench::elf_sizes(&not_an_elf).is_err());
    let _ = std::fs::remove_file(not_an_elf);
}
