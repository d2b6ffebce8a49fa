//! The simulator against a controller on the kernel's CAN stack: `vcan0`
//! in the CAN lab's guest (scripts/can-lab.sh, docs/architecture.md). Where
//! there is no `vcan0` every test here reports that it was skipped, unless
//! `HANDCTL_REQUIRE_SOCKETCAN` is set (the lab sets it), which makes that a
//! failure.
//!
//! The handctl under test is `HANDCTL_BIN` (the lab's build with the
//! `socketcan` feature).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

/// True when the lab's interfaces are here; false (after saying so) when
/// they are not and nothing requires them.
fn lab() -> bool {
    let here = Path::new("/sys/class/net/vcan0").exists();
    if !here {
        assert!(
            std::env::var_os("HANDCTL_REQUIRE_SOCKETCAN").is_none(),
            "HANDCTL_REQUIRE_SOCKETCAN is set and there is no vcan0"
        );
        eprintln!("skipped: no vcan0 (the CAN lab runs these: scripts/can-lab.sh)");
    }
    here
}

fn handctl_bin() -> PathBuf {
    std::env::var_os("HANDCTL_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| handctl_tests::repository_root().join("target/debug/handctl"))
}

fn handctl(args: &[&str]) -> Output {
    Command::new(handctl_bin())
        .args(args)
        .current_dir(handctl_tests::repository_root())
        .output()
        .unwrap()
}

/// A child process killed and reaped when dropped, whatever the test does.
struct Running(Child);

impl Drop for Running {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `handctl serve --socketcan vcan0` with `extra`, once its banner says it
/// is on the bus.
fn serve(extra: &[&str]) -> Running {
    use std::io::{BufRead, BufReader};
    let mut child = Command::new(handctl_bin())
        .args(["serve", "--socketcan", "vcan0"])
        .args(extra)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut banner = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut banner)
        .unwrap();
    assert!(banner.contains("on SocketCAN vcan0"), "{banner}");
    Running(child)
}

/// A can-utils program on the bus beside the run.
fn beside(program: &str, args: &[&str]) -> Running {
    let child = Command::new(program)
        .args(args)
        .stdout(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("{program}: {e} (apt-get install -y can-utils)"));
    std::thread::sleep(Duration::from_millis(100));
    Running(child)
}

fn report(output: &Output) -> serde_json::Value {
    assert!(
        matches!(output.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).unwrap()
}

fn in_process() -> serde_json::Value {
    let out = handctl(&["sim", "--json"]);
    report(&out)
}

/// Where the lab keeps its logs for the host (`HANDCTL_LAB_LOGS`), or a
/// scratch folder.
fn log_path(name: &str) -> PathBuf {
    let folder = std::env::var_os("HANDCTL_LAB_LOGS")
        .map(PathBuf::from)
        .unwrap_or_else(std::env::temp_dir);
    std::fs::create_dir_all(&folder).unwrap();
    folder.join(name)
}

/// On the bus's clock, over the kernel's vcan0, the default scenario is
/// frame for frame the in-process run: the same digests, checks passed;
/// and the same again with can-utils' cangen flooding the bus with frames
/// that are not the controller's (random extended identifiers, node 2's,
/// identifiers no node uses).
#[test]
fn over_vcan0_on_the_bus_clock_the_run_is_the_in_process_one_flooded_or_not() {
    if !lab() {
        return;
    }
    let expected = in_process();
    assert_eq!(expected["passed"], true);
    let _server = serve(&["--clock", "virtual"]);
    for flood in [false, true] {
        let _floods = flood.then(|| {
            [
                beside(
                    "cangen",
                    &["vcan0", "-e", "-g", "0.2", "-I", "r", "-L", "r", "-D", "r"],
                ),
                beside(
                    "cangen",
                    &["vcan0", "-g", "0.5", "-I", "10A", "-L", "8", "-D", "r"],
                ),
                beside(
                    "cangen",
                    &["vcan0", "-g", "0.5", "-I", "7E5", "-L", "r", "-D", "r"],
                ),
            ]
        });
        let _dump = beside(
            "sh",
            &[
                "-c",
                &format!(
                    "exec candump -L -r 8388608 vcan0 > {}",
                    log_path(&format!("virtual-flood-{flood}.log")).display()
                ),
            ],
        );
        let got = report(&handctl(&[
            "sim",
            "--target",
            "socketcan:vcan0",
            "--clock",
            "virtual",
            "--json",
        ]));
        assert_eq!(got["target"], "socketcan");
        assert_eq!(got["passed"], true, "flood {flood}: {got}");
        assert_eq!(
            got["frames_digest"], expected["frames_digest"],
            "flood {flood}"
        );
        assert_eq!(
            got["joint_frames_digest"], expected["joint_frames_digest"],
            "flood {flood}"
        );
        assert_eq!(got["undecodable_frames"], 0);
        if flood {
            assert!(got["foreign_frames"].as_u64().unwrap() > 0, "{got}");
        }
    }
}

/// On the wall clock, a run over vcan0 against the served controller: every
/// sample goes out and is answered. (Its verdict depends on the host's
/// timing, so only that is asserted; candump records it for the Python
/// tests, which decode it and replay it.)
#[test]
fn over_vcan0_on_the_wall_clock_every_sample_is_answered() {
    if !lab() {
        return;
    }
    let _server = serve(&[]);
    let _dump = beside(
        "sh",
        &[
            "-c",
            &format!(
                "exec candump -L -r 8388608 vcan0 > {}",
                log_path("wall.log").display()
            ),
        ],
    );
    let got = report(&handctl(&["sim", "--target", "socketcan:vcan0", "--json"]));
    assert_eq!(got["target"], "socketcan");
    assert_eq!(got["samples_sent"], got["samples"]);
    assert!(
        got["joint_frames"].as_u64().unwrap() >= 4 * got["samples"].as_u64().unwrap() * 9 / 10,
        "{got}"
    );
}

/// The transport's error paths on the kernel's stack: an interface that
/// does not exist, one that is down, a controller that keeps the wall
/// clock when the simulator wants the bus's. (vcan has no error frames nor
/// bus-off to show: a real adapter's are the SocketCAN driver's.)
#[test]
fn missing_and_down_interfaces_and_a_clock_mismatch_are_errors_naming_them() {
    if !lab() {
        return;
    }
    let fails = |out: Output, words: &[&str]| {
        assert!(!out.status.success(), "{out:?}");
        let stderr = String::from_utf8_lossy(&out.stderr).to_lowercase();
        for word in words {
            assert!(
                stderr.contains(&word.to_lowercase()),
                "{word:?} not in {stderr}"
            );
        }
    };
    fails(
        handctl(&["sim", "--target", "socketcan:nope0"]),
        &["nope0", "no such device"],
    );
    fails(
        handctl(&["serve", "--socketcan", "nope0"]),
        &["nope0", "no such device"],
    );
    // vcan1 exists and is down (scripts/can-lab/guest.sh).
    fails(
        handctl(&["sim", "--target", "socketcan:vcan1"]),
        &["network is down"],
    );
    // Nothing on vcan0 answers steps: a wall-clock server is there.
    let _server = serve(&[]);
    let out = Command::new(handctl_bin())
        .args(["sim", "--target", "socketcan:vcan0", "--clock", "virtual"])
        .output()
        .unwrap();
    fails(out, &["--clock virtual"]);
}
