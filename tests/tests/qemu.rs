//! The release firmware ELF in QEMU answers the default scenario with the
//! same joint frames, byte for byte, as the in-process core.
//!
//! Needs `qemu-system-arm`. Where it is missing the test says so and passes,
//! unless `HANDCTL_REQUIRE_QEMU=1` (set by `.ci/run`), which makes it fail.

use handctl_core::controller::ControllerConfig;
use handctl_host_sim::files::scenario::Scenario;
use handctl_host_sim::runs::sim;
use handctl_host_sim::target::inproc::InProcess;
use handctl_host_sim::target::qemu::{Qemu, QemuOptions, build_firmware};
use handctl_tests::qemu_available;

#[test]
fn firmware_in_qemu_matches_the_in_process_core() {
    if !qemu_available() {
        return;
    }
    let scenario = Scenario::builtin().unwrap();
    let elf = build_firmware().unwrap();
    let options = QemuOptions {
        log: std::env::temp_dir().join(format!("handctl-qemu-test-{}.log", std::process::id())),
        ..QemuOptions::default()
    };
    let mut qemu = Qemu::launch(&elf, &options).unwrap();
    let on_target = sim::run(&scenario, &mut qemu, None, &mut |_, _| true).unwrap();
    assert_eq!(qemu.link_counters().errors, 0);
    drop(qemu);
    let mut inproc = InProcess::new(ControllerConfig::default());
    let in_process = sim::run(&scenario, &mut inproc, None, &mut |_, _| true).unwrap();
    assert!(on_target.passed, "{}", on_target.summary());
    // 800 fresh commands, plus any held ones a stall caused (checked too).
    assert_eq!(on_target.joint_frames_checked - on_target.held_frames, 800);
    // Only faults that a measured stall of the link explains (the
    // controller's right reaction to input that came too late).
    assert_eq!(
        on_target.faults.values().sum::<usize>(),
        on_target.stall_faults,
        "{:?}",
        on_target.faults
    );
    assert!(on_target.heartbeats > 0);
    assert_eq!(
        on_target.joint_frames_digest,
        in_process.joint_frames_digest
    );
    let _ = std::fs::remove_file(&options.log);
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
