//! The `handctl` binary against inputs a hostile or careless user gives it:
//! each ends with a clear error (exit status 2) naming what is wrong, never
//! a panic, a hang, a silent success or an overwritten input; and what a
//! flag adds to a report reaches its JSON and its verdict.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn handctl(args: &[&str]) -> Output {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    Command::new(env!("CARGO_BIN_EXE_handctl"))
        .args(args)
        .current_dir(root)
        .output()
        .expect("handctl runs")
}

fn scratch(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("handctl-cli-{name}-{}", std::process::id()))
}

/// `handctl serve --slcan 127.0.0.1:0` with `extra` flags, and the address
/// its banner names.
fn serve(extra: &[&std::ffi::OsStr]) -> (std::process::Child, String) {
    use std::io::{BufRead, BufReader};
    let mut server = Command::new(env!("CARGO_BIN_EXE_handctl"))
        .args(["serve", "--slcan", "127.0.0.1:0"])
        .args(extra)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut banner = String::new();
    BufReader::new(server.stdout.take().unwrap())
        .read_line(&mut banner)
        .unwrap();
    let address = banner.trim().rsplit(' ').next().unwrap().to_string();
    (server, address)
}

/// The default scenario's candump log, written by `handctl sim --log`.
fn sim_log(name: &str) -> PathBuf {
    let log = scratch(name);
    let written = handctl(&["sim", "--log", log.to_str().unwrap()]);
    assert!(
        written.status.success(),
        "{}",
        String::from_utf8_lossy(&written.stderr)
    );
    log
}

/// The first `lines` entries of `log`, each restamped by `retime(index,
/// seconds)`, written back.
fn retime(log: &Path, lines: usize, retime: impl Fn(usize, f64) -> f64) {
    let text = std::fs::read_to_string(log).unwrap();
    let retimed: String = text
        .lines()
        .take(lines)
        .enumerate()
        .map(|(i, line)| {
            let (stamp, rest) = line.split_once(' ').unwrap();
            let seconds: f64 = stamp.trim_matches(['(', ')']).parse().unwrap();
            format!("({:.6}) {rest}\n", retime(i, seconds))
        })
        .collect();
    std::fs::write(log, retimed).unwrap();
}

/// `handctl replay LOG --json`, which must succeed.
fn replay_report(log: &Path) -> serde_json::Value {
    let output = handctl(&["replay", log.to_str().unwrap(), "--json"]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).unwrap()
}

/// Exit status 2 and `want` in the error output.
fn fails_with(output: &Output, want: &str) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(want), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn flags_that_do_not_apply_are_usage_errors() {
    fails_with(
        &handctl(&["sim", "--loss", "0.1"]),
        "apply to grasp scenarios",
    );
    fails_with(
        &handctl(&[
            "sim",
            "scenarios/grasp/box-translation.toml",
            "--faults",
            "faults/all.toml",
        ]),
        "--faults applies to the joint scenarios",
    );
    fails_with(
        &handctl(&["sim", "--floor"]),
        "--loss, --burst and --floor apply to grasp scenarios",
    );
    fails_with(
        &handctl(&[
            "sim",
            "scenarios/grasp/box-translation.toml",
            "--floor",
            "--loss",
            "0.1",
        ]),
        "cannot be used with",
    );
    fails_with(
        &handctl(&["sim", "--clock", "realtime"]),
        "--clock realtime applies to --target qemu",
    );
    fails_with(
        &handctl(&["plan", "plans/inclined.toml", "--log", "x.log"]),
        "--target",
    );
    fails_with(
        &handctl(&["sim", "scenarios/grasp/box-translation.toml", "--loss", "2"]),
        "not a probability",
    );
    fails_with(
        &handctl(&[
            "sim",
            "scenarios/grasp/box-translation.toml",
            "--burst",
            "4",
        ]),
        "--loss",
    );
    fails_with(
        &handctl(&[
            "sim",
            "scenarios/grasp/box-translation.toml",
            "--loss",
            "0.1",
            "--burst",
            "0.5",
        ]),
        "0.5 is not a mean burst length",
    );
    fails_with(
        &handctl(&[
            "sim",
            "scenarios/grasp/box-translation.toml",
            "--loss",
            "0.7",
            "--burst",
            "2",
        ]),
        "bursts of 2 frames on average lose at most 0.667 of the frames",
    );
    fails_with(
        &handctl(&["bench", "target", "--loss", "0.7", "--burst", "2"]),
        "lose at most 0.667",
    );
    fails_with(
        &handctl(&[
            "plan",
            "plans/inclined.toml",
            "--target",
            "inproc",
            "--rerun",
            "x.rrd",
        ]),
        "not with --target",
    );
}

#[test]
fn a_log_on_a_full_disk_is_an_error_naming_it() {
    if !Path::new("/dev/full").exists() {
        return;
    }
    fails_with(
        &handctl(&["sim", "--log", "/dev/full"]),
        "writing /dev/full",
    );
}

#[test]
fn replay_never_writes_over_its_input() {
    let log = sim_log("input.log");
    let before = std::fs::read(&log).unwrap();
    let path = log.to_str().unwrap();
    fails_with(
        &handctl(&["replay", path, "--log", path]),
        "is an input of this run",
    );
    assert_eq!(std::fs::read(&log).unwrap(), before);
    let _ = std::fs::remove_file(&log);
}

#[test]
fn absurd_and_endless_logs_are_clear_errors() {
    let far = scratch("far.log");
    std::fs::write(&far, "(20000000000000.000000) can0 110#0011223344556677\n").unwrap();
    fails_with(
        &handctl(&["replay", far.to_str().unwrap()]),
        "beyond the year 9999",
    );
    let endless = scratch("endless.log");
    std::fs::write(&endless, vec![b'x'; 100_000]).unwrap();
    fails_with(
        &handctl(&["replay", endless.to_str().unwrap()]),
        "line longer than 1024 bytes",
    );
    let binary = scratch("binary.log");
    std::fs::write(&binary, [0xFF, 0xFE, b'\n']).unwrap();
    fails_with(&handctl(&["replay", binary.to_str().unwrap()]), "not UTF-8");
    for path in [far, endless, binary] {
        let _ = std::fs::remove_file(path);
    }
}

#[test]
fn a_log_that_jumps_by_a_year_replays_in_bounded_time() {
    let log = sim_log("jump.log");
    let year = f64::from(365 * 86_400);
    retime(
        &log,
        80,
        |i, seconds| if i >= 40 { seconds + year } else { seconds },
    );
    let report = replay_report(&log);
    assert_eq!(report["gaps_shortened"], 1, "{report}");
    // Ten seconds of holding at 50 Hz, not a year's.
    assert!(
        report["joint_frames"].as_u64().unwrap() < 4 * 600,
        "{report}"
    );
    assert!(report["duration_s"].as_f64().unwrap() < 20.0, "{report}");
    let _ = std::fs::remove_file(&log);
}

#[test]
fn entries_out_of_order_replay_at_their_predecessors_instant() {
    let log = sim_log("order.log");
    // One entry stamped a second before its predecessor.
    retime(&log, usize::MAX, |i, seconds| {
        if i == 30 { seconds - 1.0 } else { seconds }
    });
    let report = replay_report(&log);
    assert_eq!(report["backwards"], 1, "{report}");
    assert_eq!(report["gaps_shortened"], 0, "{report}");
    let _ = std::fs::remove_file(&log);
}

/// `serve --log` ended by SIGTERM (as a service manager stops it): it exits
/// cleanly (the stop flag is polled every few milliseconds), and its log
/// holds every frame of the session.
#[test]
fn serve_finishes_its_log_on_sigterm() {
    use handctl_core::slcan::Bitrate;
    use handctl_host_sim::transport::slcan_tcp::SlcanClient;
    use std::time::{Duration, Instant};
    let log = scratch("serve.log");
    let (mut server, address) = serve(&["--log".as_ref(), log.as_os_str()]);
    let mut client = SlcanClient::connect(address.as_str()).unwrap();
    client.open(Bitrate::K500, Duration::from_secs(2)).unwrap();
    let mut encoder = handctl_core::wire::Encoder::new(handctl_core::wire::NodeId::DEFAULT);
    let frames = 3;
    for _ in 0..frames {
        let mode = handctl_core::wire::ModeCommand {
            mode: handctl_core::wire::Mode::Idle,
        };
        embedded_can::nb::Can::transmit(&mut client, &encoder.encode(&mode.into())).unwrap();
    }
    client.command("", Duration::from_secs(2)).unwrap();
    let status = Command::new("kill")
        .args(["-TERM", &server.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let asked = Instant::now();
    let exit = loop {
        if let Some(exit) = server.try_wait().unwrap() {
            break exit;
        }
        // A bound on a hung server, not a verdict on its speed.
        assert!(
            asked.elapsed() < Duration::from_secs(30),
            "serve ignored SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(exit.success(), "{exit}");
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(
        text.lines().filter(|l| l.contains(" 011#")).count(),
        frames,
        "{text}"
    );
    let _ = std::fs::remove_file(log);
}

#[test]
fn numbers_that_are_not_finite_or_out_of_range_are_errors_naming_them() {
    fails_with(
        &handctl(&["plan", "plans/inclined.toml", "--eval", "nan,nan"]),
        "--eval wants two finite numbers",
    );
    fails_with(
        &handctl(&[
            "posture",
            "hands/wrap/case-study.toml",
            "--finger",
            "index",
            "--r",
            "inf",
        ]),
        "inf is not a finite number",
    );
    // An absurd but finite R: the wrap model's flat limit, not an overflow;
    // the elliptic model refuses an axis beyond its accuracy.
    let out = handctl(&[
        "posture",
        "hands/wrap/case-study.toml",
        "--finger",
        "index",
        "--r",
        "1e307",
        "--json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let angles: Vec<f64> = report["angles_deg"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_f64().unwrap())
        .collect();
    assert!(
        (angles[0] - 2.525).abs() < 1e-3 && (angles[1] - 6.773).abs() < 1e-3,
        "{angles:?}"
    );
    fails_with(
        &handctl(&[
            "posture",
            "hands/wrap/case-study.toml",
            "--finger",
            "index",
            "--r",
            "1e307",
            "--eccentricity",
            "0.5",
        ]),
        "outside the valid interval",
    );
    fails_with(
        &handctl(&[
            "sim",
            "scenarios/grasp/box-translation.toml",
            "--noise",
            "-1",
        ]),
        "-1 is negative",
    );
    fails_with(
        &handctl(&[
            "sim",
            "scenarios/grasp/box-translation.toml",
            "--loss",
            "nan",
        ]),
        "not a probability",
    );
}

#[test]
fn a_figure_that_cannot_be_written_is_an_error_naming_it() {
    fails_with(
        &handctl(&["validation", "--figures", "/dev/full/figures"]),
        "writing /dev/full/figures/tracking-noise.svg",
    );
    fails_with(
        &handctl(&["plan", "plans/inclined.toml", "--plot", "/dev/full"]),
        "writing /dev/full",
    );
}

/// Errors in words: no `Debug` of an error enum, no OS error twice, no
/// bare "Is a directory" for an empty path.
#[test]
fn file_errors_are_in_words_and_say_each_thing_once() {
    let web = scratch("web.toml");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/grasps/example-1.toml"),
    )
    .unwrap()
    .replacen("normal = [0.0, -1.0, 0.0]", "normal = [0.0, 0.0, 0.0]", 1);
    std::fs::write(&web, text).unwrap();
    fails_with(
        &handctl(&["recognize", web.to_str().unwrap()]),
        "contact 1 (from 0): its point, normal or force is not finite, or its normal is zero",
    );
    let scenario = scratch("empty-hand.toml");
    std::fs::write(
        &scenario,
        "name = \"x\"\nhand = \"\"\nduration_s = 1.0\nrate_hz = 50.0\ntolerance_deg = 1\n[motion]\nkind = \"hold\"\n",
    )
    .unwrap();
    fails_with(
        &handctl(&["sim", scenario.to_str().unwrap()]),
        "hand: an empty path",
    );
    let output = handctl(&["sim", "/nonexistent/scenario.toml"]);
    fails_with(&output, "cannot read it: No such file or directory");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(
        stderr.matches("No such file or directory").count(),
        1,
        "{stderr}"
    );
    let _ = std::fs::remove_file(web);
    let _ = std::fs::remove_file(scenario);
}

/// `sim --target slcan:HOST:PORT`: a controller on a bus behind an SLCAN
/// device (here `handctl serve`, as a board behind an adapter would be),
/// driven on the wall clock. The verdict's figures depend on the host's
/// timing, so this checks only that the run happened over that link: the
/// report names the target, every sample went out, and the controller's
/// answers came back through the device.
#[test]
fn a_controller_behind_an_slcan_device_is_a_target() {
    let (mut server, address) = serve(&["--once".as_ref()]);
    let output = handctl(&["sim", "--target", &format!("slcan:{address}"), "--json"]);
    let _ = server.kill();
    let _ = server.wait();
    assert!(
        matches!(output.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(report["target"], "slcan");
    assert_eq!(report["samples_sent"], report["samples"]);
    assert!(report["joint_frames"].as_u64().unwrap() > 0, "{report}");
}

#[test]
fn a_target_that_is_not_one_is_refused_naming_the_forms() {
    for bad in ["socketcan:", "slcan:nohost", "can0", "qemu:x"] {
        let output = handctl(&["sim", "--target", bad]);
        assert_eq!(output.status.code(), Some(2));
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            stderr.contains("socketcan:IFACE") && stderr.contains("slcan:HOST:PORT"),
            "{bad}: {stderr}"
        );
    }
}

/// `calibrate` against a controller behind an SLCAN device (`handctl
/// serve`), with an exoskeleton on the same bus (a second client streaming
/// samples at the zero pose, then 333 counts further at the jig): the
/// operator's two Enters, sixteen channels back, each with the zero pose's
/// counts as its offset, and the save acknowledged by no fault.
#[test]
fn calibrate_walks_the_two_poses_with_the_operator() {
    use handctl_core::slcan::Bitrate;
    use handctl_host_sim::exoskeleton::Exoskeleton;
    use handctl_host_sim::transport::slcan_tcp::SlcanClient;
    use std::io::{BufRead, BufReader, Write};
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, AtomicU16, Ordering};
    use std::time::Duration;
    let (mut server, address) = serve(&[]);
    // The exoskeleton: every channel at `counts`, a sample every 20 ms.
    let counts = Arc::new(AtomicU16::new(2100));
    let stop = Arc::new(AtomicBool::new(false));
    let feeder = {
        let (counts, stop, address) = (counts.clone(), stop.clone(), address.clone());
        std::thread::spawn(move || {
            let mut client = SlcanClient::connect(address.as_str()).unwrap();
            client.open(Bitrate::K500, Duration::from_secs(2)).unwrap();
            let mut exoskeleton = Exoskeleton::new();
            while !stop.load(Ordering::Relaxed) {
                let sample = [counts.load(Ordering::Relaxed); 16];
                for frame in exoskeleton.frames(&sample) {
                    embedded_can::nb::Can::transmit(&mut client, &frame).unwrap();
                }
                // Drain what the bus sends this node.
                while embedded_can::nb::Can::receive(&mut client).is_ok() {}
                std::thread::sleep(Duration::from_millis(20));
            }
        })
    };
    let mut calibrate = Command::new(env!("CARGO_BIN_EXE_handctl"))
        .args(["calibrate", "--target", &format!("slcan:{address}")])
        .args(["--samples", "5", "--save", "--json"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = calibrate.stdin.take().unwrap();
    let mut stderr = BufReader::new(calibrate.stderr.take().unwrap());
    let mut wait_for = |text: &str| {
        let mut seen = String::new();
        loop {
            let mut line = String::new();
            assert!(stderr.read_line(&mut line).unwrap() > 0, "{seen}");
            seen.push_str(&line);
            if line.contains(text) {
                return;
            }
        }
    };
    wait_for("every joint at zero");
    stdin.write_all(b"\n").unwrap();
    // The prompt names the pose, as the controller's settings hold it.
    wait_for(
        "on the jig: thumb -60 60 60 60, index 60 20 60 60, middle 60 20 60 60, \
         ring 60 20 60 60 degrees",
    );
    counts.store(2433, Ordering::Relaxed);
    // The operator moves the exoskeleton before pressing Enter: the samples
    // at the zero pose already sent reach the controller before the jig
    // command does (they travel on another connection to the device).
    std::thread::sleep(Duration::from_millis(300));
    stdin.write_all(b"\n").unwrap();
    drop(stdin);
    let output = calibrate.wait_with_output().unwrap();
    stop.store(true, Ordering::Relaxed);
    feeder.join().unwrap();
    let _ = server.kill();
    let _ = server.wait();
    assert!(output.status.success(), "{:?}", output.status);
    let channels: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let channels = channels.as_array().unwrap();
    assert_eq!(channels.len(), 16);
    for (c, jig) in channels
        .iter()
        .zip(handctl_core::acquisition::Jig::DEFAULT.pose_b)
    {
        assert_eq!(c["offset_counts"].as_f64(), Some(2100.0), "{c}");
        // Every count rose by 333: the thumb's abduction, at -60 degrees on
        // the jig, reads its counts falling as it abducts.
        let angle = f64::from(jig.millidegrees());
        assert_eq!(c["inverted"], angle < 0.0, "{c}");
        // The jig's 60 degrees of a flexion over 333 counts: 180.18
        // millidegrees a count.
        let gain = c["gain_mdeg_per_count"].as_f64().unwrap();
        assert!((gain - angle.abs() / 333.0).abs() < 0.01, "{c}");
    }
}

#[test]
fn calibrate_needs_a_controller_on_a_bus() {
    let output = handctl(&["calibrate", "--target", "inproc"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("socketcan:IFACE"));
}

/// `config` against a controller behind an SLCAN device (`handctl serve`,
/// one controller for every connection): a write checked and refused with
/// its reason, a read, the whole set as TOML that `load` takes back, a
/// save acknowledged.
#[test]
fn config_reads_writes_loads_and_saves_over_slcan() {
    /// The server, killed however the test ends.
    struct Server(std::process::Child);
    impl Drop for Server {
        fn drop(&mut self) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
    let (server, address) = serve(&[]);
    let _server = Server(server);
    let target = format!("slcan:{address}");
    let config = |args: &[&str]| {
        let mut line = vec!["config", "--target", target.as_str()];
        line.extend_from_slice(args);
        handctl(&line)
    };
    let text = |output: &Output| String::from_utf8_lossy(&output.stdout).to_string();
    let set = config(&["set", "input-timeout=150", "hold-period=5"]);
    assert_eq!(set.status.code(), Some(1), "one write refused");
    assert!(text(&set).contains("input-timeout = 150"), "{}", text(&set));
    let refused = String::from_utf8_lossy(&set.stderr);
    assert!(
        refused.contains("hold-period: refused, out-of-range (still 20)"),
        "{refused}"
    );
    let get = config(&["get", "input-timeout", "joint-min[5]"]);
    assert!(get.status.success());
    assert_eq!(text(&get), "input-timeout = 150\njoint-min[5] = -45000\n");
    let all = config(&["get"]);
    assert!(all.status.success());
    let file = scratch("settings.toml");
    std::fs::write(
        &file,
        text(&all).replace("input-timeout = 150", "input-timeout = 90"),
    )
    .unwrap();
    let load = config(&["load", file.to_str().unwrap(), "--save"]);
    let _ = std::fs::remove_file(&file);
    assert!(
        load.status.success(),
        "{}",
        String::from_utf8_lossy(&load.stderr)
    );
    assert!(text(&load).contains("input-timeout = 90") && text(&load).ends_with("saved\n"));
    let unknown = config(&["get", "no-such-setting"]);
    assert_eq!(unknown.status.code(), Some(2));
}

/// A circle file whose thumb tip moves along x as `x(R) = -26 + k ((R - a)^2 - c)`
/// beside O2 (centre (-40, -50), radius 10; thumb radius 4): tangent, and the
/// configuration genuine, where `(R - a)^2 = c`. So `c = 0` plants a double
/// root at `a`, `c > 0` two simple roots `2 sqrt(c)` apart, `c < 0` a near miss.
fn planted_circles(name: &str, c: f64, range: [f64; 2]) -> PathBuf {
    let (k, a) = (0.0625, 30.5);
    let path = scratch(&format!("{name}.toml"));
    std::fs::write(
        &path,
        format!(
            "configuration = \"TIO1O2\"\nr_range_mm = [{:?}, {:?}]\nvirtual_circle_offset_mm = 15.1\n\
             [fingertips.T]\nradius_mm = 4.0\nx_poly = [{:?}, {:?}, {:?}]\ny_poly = [-50.0]\n\
             [fingertips.I]\nradius_mm = 4.0\nx_poly = [34.0]\ny_poly = [0.0]\n\
             [objects.O1]\nradius_mm = 30.0\nx_mm = 0.0\ny_mm = 0.0\nrelative_to = \"origin\"\n\
             [objects.O2]\nradius_mm = 10.0\nx_mm = -40.0\ny_mm = -50.0\nrelative_to = \"origin\"\n",
            range[0],
            range[1],
            -26.0 + k * (a * a - c),
            -2.0 * k * a,
            k
        ),
    )
    .unwrap();
    path
}

fn circle_roots(path: &Path) -> Vec<serde_json::Value> {
    let out = handctl(&["circles", path.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{out:?}");
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    report["roots"].as_array().unwrap().clone()
}

#[test]
fn circles_json_gives_each_root_its_kind_and_bound_at_any_range() {
    for range in [[1.0, 240.0], [1.0, 1e5]] {
        let tag = range[1] as u64;
        // A double root: tangential in each equation, its bound covering 30.5.
        let roots = circle_roots(&planted_circles(&format!("double-{tag}"), 0.0, range));
        let near: Vec<_> = roots
            .iter()
            .filter(|r| (r["r_mm"].as_f64().unwrap() - 30.5).abs() < 0.01)
            .collect();
        assert_eq!(near.len(), 3, "{roots:?}");
        for root in near {
            let (r, e) = (
                root["r_mm"].as_f64().unwrap(),
                root["error_mm"].as_f64().unwrap(),
            );
            assert_eq!(root["kind"], "tangential", "{root}");
            assert!((r - 30.5).abs() <= e && e < 1e-3, "{root}");
        }
        // A pair 2e-3 mm apart: two simple roots in each equation.
        let roots = circle_roots(&planted_circles(&format!("pair-{tag}"), 1e-6, range));
        for equation in 3..=5 {
            let pair: Vec<f64> = roots
                .iter()
                .filter(|r| {
                    r["equation"] == equation && (r["r_mm"].as_f64().unwrap() - 30.5).abs() < 0.01
                })
                .map(|r| {
                    assert_eq!(r["kind"], "simple", "{r}");
                    assert!(r["error_mm"].as_f64().unwrap() <= 1e-6, "{r}");
                    r["r_mm"].as_f64().unwrap()
                })
                .collect();
            assert_eq!(pair.len(), 2, "eq. {equation}: {roots:?}");
            assert!(
                (pair[0] - 30.499).abs() < 1e-7 && (pair[1] - 30.501).abs() < 1e-7,
                "{pair:?}"
            );
        }
        // A near miss by 6e-8 mm: no root there.
        let roots = circle_roots(&planted_circles(&format!("miss-{tag}"), -1e-6, range));
        assert!(
            roots
                .iter()
                .all(|r| (r["r_mm"].as_f64().unwrap() - 30.5).abs() > 0.01),
            "{roots:?}"
        );
    }
}

/// `handctl sim GRASP --floor --json`: the report and its exit status.
fn floor_report(scenario: &str, seed: &str) -> (Option<i32>, serde_json::Value) {
    let output = handctl(&["sim", scenario, "--seed", seed, "--floor", "--json"]);
    let report = serde_json::from_slice(&output.stdout).unwrap_or_else(|e| {
        panic!("{e}: {}", String::from_utf8_lossy(&output.stderr));
    });
    (output.status.code(), report)
}

#[test]
fn the_offline_floor_is_reported_beside_the_run_and_judges_its_orientation() {
    let figure = |report: &serde_json::Value, path: &[&str]| {
        path.iter()
            .fold(report, |v, key| &v[*key])
            .as_f64()
            .unwrap_or_else(|| panic!("{path:?} in {report}"))
    };
    // The shipped box: within every target, the floor below the run.
    let (status, report) = floor_report("scenarios/grasp/box-translation.toml", "3");
    assert_eq!(status, Some(0), "{report}");
    let (online, floor) = (
        figure(&report, &["worst_orientation_deg"]),
        figure(&report, &["floor", "worst_orientation_deg"]),
    );
    assert!(floor > 0.05 && floor < 0.5, "{report}");
    assert!((figure(&report, &["floor", "ratio"]) - online / floor).abs() < 1e-12);
    assert!(figure(&report, &["floor", "rms_orientation_deg"]) <= floor);
    assert!(figure(&report, &["floor", "worst_position_mm"]) < 0.3);
    // Without the flag the report has no floor.
    let plain = handctl(&["sim", "scenarios/grasp/box-translation.toml", "--json"]);
    let plain: serde_json::Value = serde_json::from_slice(&plain.stdout).unwrap();
    assert!(plain.get("floor").is_none(), "{plain}");
    // The free cylinder's seed 9 misses 0.5 degree while its floor is
    // below it (docs/kinematics.md): it fails, and says by how much.
    let (status, report) = floor_report("scenarios/grasp/free-cylinder.toml", "9");
    assert_eq!(status, Some(1), "{report}");
    let floor = figure(&report, &["floor", "worst_orientation_deg"]);
    assert!(floor < 0.5, "{report}");
    let misses = report["misses"].to_string();
    assert!(misses.contains("the offline floor's"), "{misses}");
    assert!(misses.contains(&format!("{floor:.3} deg")), "{misses}");
}

/// `--burst`: the same long-run loss in runs of frames, said in the report;
/// a burst loses whole samples where independent losses lose single frames.
#[test]
fn losses_in_bursts_lose_whole_samples_and_say_so() {
    let run = |extra: &[&str]| {
        let mut args = vec![
            "sim",
            "scenarios/grasp/box-translation.toml",
            "--loss",
            "0.3",
            "--json",
        ];
        args.extend_from_slice(extra);
        let out = handctl(&args);
        let report: serde_json::Value = serde_json::from_slice(&out.stdout)
            .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stderr)));
        report
    };
    let count = |r: &serde_json::Value, key: &str| {
        r[key].as_u64().unwrap_or_else(|| panic!("{key} in {r}"))
    };
    let single = run(&[]);
    let bursts = run(&["--burst", "8"]);
    assert!(single["frame_loss_burst"].is_null(), "{single}");
    assert_eq!(bursts["frame_loss_burst"].as_f64(), Some(8.0), "{bursts}");
    // About 30 % of the frames either way (over about 700 frames of
    // tracking: a few hundred lost).
    for r in [&single, &bursts] {
        assert!(count(r, "frames_lost") > 100, "{r}");
    }
    // Runs of 8 frames take whole samples: more samples without a step,
    // fewer with one frame lost and filled.
    assert!(
        count(&bursts, "untracked_samples") > 2 * count(&single, "untracked_samples").max(1),
        "{single}\n{bursts}"
    );
    assert!(
        count(&bursts, "filled_samples") < count(&single, "filled_samples"),
        "{single}\n{bursts}"
    );
    assert_eq!(count(&bursts, "untracked_fillable"), 0, "{bursts}");
    let text = handctl(&[
        "sim",
        "scenarios/grasp/box-translation.toml",
        "--loss",
        "0.3",
        "--burst",
        "8",
    ]);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("frame loss     30 %, in bursts of 8 frames on average:"),
        "{text}"
    );
}
