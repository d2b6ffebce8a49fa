//! The reliability figures of docs/reliability.md, each computed
//! exhaustively and printed (`cargo test -p handctl-tests --release --test
//! reliability -- --nocapture`):
//!
//! * every 1-, 2- and 3-bit corruption of every frame type is detected by
//!   its CRC (all bit positions of the 8-byte payload, three payloads per
//!   type);
//! * a payload on another message's identifier (a wrong data ID) is
//!   rejected, for every ordered pair of types;
//! * every (previous, received) alive-counter pair is classified as the
//!   E2E counter rules say;
//! * under random frame loss (10 %, 30 %, 50 %) every fresh joint command
//!   is the calibration of one complete sample whose four frames all
//!   arrived verified.

use handctl_core::CanFrame;
use handctl_core::controller::ControllerConfig;
use handctl_core::e2e::counter::classify;
use handctl_core::e2e::{AliveCounter, CounterStatus, payload_crc, protect};
use handctl_core::wire::{Error, Message, MessageKind};
use handctl_tests::Rig;

/// Three payloads per type: zeros, ones, and a pattern; byte 0 (CRC) and
/// the counter nibble set by [`protect`].
fn protected_payloads(kind: MessageKind) -> [[u8; 8]; 3] {
    let mut payloads = [
        [0u8; 8],
        [0xFF; 8],
        [0, 0x50, 0x12, 0x34, 0x56, 0x78, 0x9A, 0xBC],
    ];
    for (k, p) in payloads.iter_mut().enumerate() {
        protect(
            kind.data_id(handctl_core::wire::NodeId::DEFAULT),
            AliveCounter::new(k as u8 * 5).unwrap(),
            p,
        );
    }
    payloads
}

/// Every pattern of `bits` (1 to 3) distinct bit positions among 64.
fn masks(bits: u32) -> Vec<u64> {
    let mut out = Vec::new();
    for a in 0..64 {
        if bits == 1 {
            out.push(1u64 << a);
            continue;
        }
        for b in a + 1..64 {
            if bits == 2 {
                out.push((1u64 << a) | (1 << b));
                continue;
            }
            for c in b + 1..64 {
                out.push((1u64 << a) | (1 << b) | (1 << c));
            }
        }
    }
    out
}

#[test]
fn the_mask_enumeration_is_complete() {
    assert_eq!(masks(1).len(), 64);
    assert_eq!(masks(2).len(), 64 * 63 / 2);
    assert!(masks(2).iter().all(|m| m.count_ones() == 2));
    assert!(masks(3).iter().all(|m| m.count_ones() == 3));
    let mut sorted = masks(3);
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), 41_664);
}

#[test]
fn every_corruption_of_up_to_three_bits_is_detected() {
    for bits in 1..=3u32 {
        let (mut tried, mut detected) = (0u64, 0u64);
        for kind in MessageKind::ALL {
            for payload in protected_payloads(kind) {
                let word = u64::from_le_bytes(payload);
                for &mask in &masks(bits) {
                    let corrupted = (word ^ mask).to_le_bytes();
                    tried += 1;
                    let frame = CanFrame::standard(
                        kind.can_id(handctl_core::wire::NodeId::DEFAULT),
                        &corrupted,
                    )
                    .unwrap();
                    let by_crc = payload_crc(
                        kind.data_id(handctl_core::wire::NodeId::DEFAULT),
                        &corrupted,
                    ) != corrupted[0];
                    let rejected = matches!(
                        Message::parse(&frame, handctl_core::wire::NodeId::DEFAULT),
                        Err(Error::BadCrc { .. })
                    );
                    assert_eq!(by_crc, rejected, "{kind:?} {mask:#x}");
                    detected += u64::from(rejected);
                }
            }
        }
        println!(
            "{bits}-bit corruptions: {detected} of {tried} detected ({} frame types x 3 payloads x every position)",
            MessageKind::ALL.len()
        );
        assert_eq!(detected, tried);
    }
}

#[test]
fn every_payload_on_a_wrong_identifier_is_rejected() {
    let (mut tried, mut rejected) = (0u32, 0u32);
    for sent in MessageKind::ALL {
        for payload in protected_payloads(sent) {
            let own =
                CanFrame::standard(sent.can_id(handctl_core::wire::NodeId::DEFAULT), &payload)
                    .unwrap();
            assert!(
                !matches!(
                    Message::parse(&own, handctl_core::wire::NodeId::DEFAULT),
                    Err(Error::BadCrc { .. })
                ),
                "{sent:?}: its own identifier passes the CRC"
            );
            for received in MessageKind::ALL.into_iter().filter(|&k| k != sent) {
                let moved = CanFrame::standard(
                    received.can_id(handctl_core::wire::NodeId::DEFAULT),
                    &payload,
                )
                .unwrap();
                tried += 1;
                rejected += u32::from(matches!(
                    Message::parse(&moved, handctl_core::wire::NodeId::DEFAULT),
                    Err(Error::BadCrc { .. })
                ));
            }
        }
    }
    println!("wrong data ID: {rejected} of {tried} frames rejected (every ordered pair of types)");
    assert_eq!(rejected, tried);
}

#[test]
fn every_counter_pair_is_classified() {
    let mut counts = [0u32; 4];
    for previous in 0..16u8 {
        for received in 0..16u8 {
            let delta = (received + 16 - previous) % 16;
            let status = classify(
                AliveCounter::new(previous).unwrap(),
                AliveCounter::new(received).unwrap(),
                3,
            );
            let expected = match delta {
                0 => CounterStatus::Repeated,
                1 => CounterStatus::Ok,
                2 | 3 => CounterStatus::OkSomeLost { lost: delta - 1 },
                _ => CounterStatus::WrongSequence { delta },
            };
            assert_eq!(status, expected, "{previous} -> {received}");
            counts[match status {
                CounterStatus::Ok => 0,
                CounterStatus::OkSomeLost { .. } => 1,
                CounterStatus::Repeated => 2,
                _ => 3,
            }] += 1;
        }
    }
    println!(
        "counter pairs: 256 of 256 classified (ok {}, ok with loss {}, repeated {}, wrong sequence {})",
        counts[0], counts[1], counts[2], counts[3]
    );
}

/// A small deterministic generator (xorshift), so the figures repeat.
struct Random(u64);

impl Random {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn chance(&mut self, p: f64) -> bool {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 <= p
    }
}

#[test]
fn under_random_loss_every_fresh_command_is_its_finger_s_verified_frame() {
    use handctl_core::controller::MAX_FILL_AGE;
    for loss in [0.1, 0.3, 0.5] {
        let mut rig = Rig::new(ControllerConfig::default());
        let mut random = Random(0x9E37_79B9_7F4A_7C15);
        let (mut samples, mut complete, mut fresh, mut held, mut commanded) = (0, 0, 0, 0, 0);
        let (mut limited, mut fillable, mut refused) = (0, 0, 0);
        // The samples the controller may still complete from a lost
        // group's last reading: those since the last step it answered with
        // at least three of their frames delivered (a whole one among them
        // when the controller refused one of its frames), their counts and
        // which frames came.
        let mut pending: Vec<([u16; 16], [bool; 4])> = Vec::new();
        // Per group, the sample of its last delivered frame.
        let mut last_delivered: [Option<u16>; 4] = [None; 4];
        for k in 0..1000u16 {
            // A smooth motion of every channel: each sample's counts differ.
            let counts: [u16; 16] = core::array::from_fn(|c| {
                (2048.0 + 600.0 * (f64::from(k) * 0.05 + c as f64).sin()).round() as u16
            });
            let delivered: [bool; 4] = core::array::from_fn(|_| !random.chance(loss));
            samples += 1;
            let dropped_before = dropped_frames(&rig);
            let out = rig.sample_partial(counts, delivered);
            let dropped = dropped_frames(&rig) > dropped_before;
            refused += usize::from(dropped);
            let whole = delivered.iter().all(|&d| d);
            complete += usize::from(whole);
            let missing: Vec<usize> = (0..4).filter(|&g| !delivered[g]).collect();
            if let [group] = missing[..]
                && last_delivered[group]
                    .is_some_and(|j| (1..=u16::from(MAX_FILL_AGE)).contains(&(k - j)))
            {
                fillable += 1;
            }
            // The samples this step may answer: one still pending, completed
            // by this step's first frame or closed at this step's instant
            // (half a period after its own first frame), then this one
            // whole.
            let mut candidates = pending.clone();
            if whole {
                candidates.push((counts, delivered));
            }
            let fresh_before = fresh;
            for command in out.iter().filter_map(|m| match m {
                Message::JointCommand(j) => Some(*j),
                _ => None,
            }) {
                if command.held() {
                    held += 1;
                    continue;
                }
                let finger = usize::from(command.finger());
                // The calibration of the finger's counts in a sample of this
                // step whose frame of that finger came.
                let of = |c: &[u16; 16]| {
                    handctl_core::wire::JointCommand::from_angles(
                        command.finger(),
                        false,
                        core::array::from_fn(|j| {
                            ControllerConfig::default().calibration.channels[4 * finger + j]
                                .angle(c[4 * finger + j])
                        }),
                    )
                    .unwrap()
                };
                let verified = candidates
                    .iter()
                    .filter(|(_, d)| d[finger])
                    .any(|(c, _)| of(c) == command.with_limited(false));
                if command.limited() {
                    // On the way back from a hold: from a verified sample
                    // too, its values on their limited way to the
                    // calibration.
                    assert!(
                        candidates.iter().any(|(_, d)| d[finger]),
                        "sample {k}: a limited command without a verified frame"
                    );
                    limited += 1;
                    continue;
                }
                fresh += 1;
                assert!(
                    verified,
                    "sample {k}, finger {finger}: a fresh command that is no verified frame's calibration"
                );
            }
            commanded += usize::from(fresh > fresh_before);
            for (slot, &d) in last_delivered.iter_mut().zip(&delivered) {
                if d {
                    *slot = Some(k);
                }
            }
            // The sample pending was completed or discarded at this step,
            // by a frame or by its closing; this sample is pending when the
            // controller may hold it with three of its groups.
            pending.clear();
            let three = delivered.iter().filter(|&&d| d).count() >= 3;
            if three && (!whole || dropped) {
                pending.push((counts, delivered));
            }
        }
        println!(
            "loss {:>2.0} %: {samples} samples, {complete} arrived whole, {fillable} lost one frame (its group's reading at most {MAX_FILL_AGE} old), {commanded} steps commanded ({fresh} fresh commands, each the calibration of its finger's frame of a verified sample; {limited} limited on the way back from a hold), {held} held commands, {refused} steps with a frame the controller refused",
            loss * 100.0,
        );
        assert!(commanded > complete.min(1) && commanded <= complete + fillable);
    }
}

/// Frames the controller has dropped so far: rejected (a frame that failed
/// to decode and was not used) or untrusted (its stream's supervision was
/// not valid).
fn dropped_frames(rig: &Rig) -> u32 {
    let statistics = rig.controller.statistics();
    statistics.frames_rejected + statistics.frames_untrusted
}

/// Samples of a still hand, every 20 ms, until `onset`; then `fault` for
/// each sample after it; returns the milliseconds from the onset to the
/// first held command, and whether any fresh command came in between.
fn onset_to_hold(fault: impl Fn(&mut Rig, [u16; 16]) -> Vec<Message>) -> (u64, bool) {
    let mut rig = Rig::new(ControllerConfig::default());
    let counts = [2100u16; 16];
    for _ in 0..10 {
        rig.sample(counts);
    }
    let onset = rig.now_ms;
    let mut fresh = false;
    for _ in 0..20 {
        let at = rig.now_ms;
        let out = fault(&mut rig, counts);
        let commands: Vec<_> = out
            .iter()
            .filter_map(|m| match m {
                Message::JointCommand(j) => Some(*j),
                _ => None,
            })
            .collect();
        fresh |= commands.iter().any(|c| !c.held());
        if commands.iter().any(|c| c.held()) {
            return (at - onset, fresh);
        }
    }
    panic!("never held");
}

#[test]
fn the_safe_state_comes_within_three_frame_periods() {
    // Silence: no frame at all.
    let (silent, fresh) = onset_to_hold(|rig, _| rig.step(&[]));
    assert!(!fresh);
    // Corruption: every frame's payload with one bit flipped.
    let (corrupt, fresh_corrupt) = onset_to_hold(|rig, counts| {
        let frames: Vec<CanFrame> = rig
            .exoskeleton
            .frames(&counts)
            .into_iter()
            .map(|frame| {
                let mut bytes = [0u8; 8];
                bytes.copy_from_slice(frame.data());
                bytes[3] ^= 0x04;
                CanFrame::standard(frame.raw_id() as u16, &bytes).unwrap()
            })
            .collect();
        rig.step(&frames)
    });
    assert!(!fresh_corrupt);
    println!(
        "onset to safe state (the last measured posture held): silence {silent} ms, corrupted frames {corrupt} ms (3 periods = 60 ms)"
    );
    assert!(silent <= 60 && corrupt <= 60);
}

/// The grasp tracker under random loss of potentiometer frames once it
/// tracks: a sample that lost one frame is tracked from the three that
/// came (none of them is left untracked), one that lost more gets no step
/// and the reading window bridges the gap. The errors against the truth
/// are printed, and each row must be the one docs/reliability.md shows
/// (the loss is seeded: the run is repeatable).
#[test]
fn tracking_errors_under_random_frame_loss() {
    let doc = std::fs::read_to_string(handctl_tests::repository_root().join("docs/reliability.md"))
        .unwrap();
    use handctl_host_sim::files::grasp::GraspScenario;
    use handctl_host_sim::runs::grasp::run::run_scenario;
    use handctl_host_sim::target::inproc::InProcess;
    let mut missing = Vec::new();
    for name in ["cylinder-rotation", "free-cylinder", "box-translation"] {
        let path = handctl_tests::repository_root().join(format!("scenarios/grasp/{name}.toml"));
        let mut samples = None;
        for loss in [0.0, 0.1, 0.3, 0.5] {
            let mut scenario = GraspScenario::load(&path).unwrap();
            scenario.frame_loss = loss;
            let mut target = InProcess::new(ControllerConfig::default());
            let report = run_scenario(&scenario, &mut target, None).unwrap();
            println!(
                "{name} at {:>2.0} % loss: {} steps tracked ({} of them filled from a last reading), {} samples without a step ({} of them with three or four frames delivered; {} frames lost), {} held; \
                 position worst {:.3} rms {:.3} mm, orientation worst {:.3} rms {:.3} deg, re-solved joints worst {:.3} deg",
                loss * 100.0,
                report.steps,
                report.filled_samples,
                report.untracked_samples,
                report.untracked_fillable,
                report.frames_lost,
                report.held_steps,
                report.worst_position_mm,
                report.rms_position_mm,
                report.worst_orientation_deg,
                report.rms_orientation_deg,
                report.worst_joints_deg
            );
            assert!(report.steps > 0 && report.rms_orientation_deg.is_finite());
            let row = format!(
                "| {:.0} % | {} | {} | {} ({}) | {:.3} / {:.3} | {:.3} / {:.3} | {:.3} |",
                loss * 100.0,
                report.steps,
                report.filled_samples,
                report.untracked_samples,
                report.untracked_fillable,
                report.worst_position_mm,
                report.rms_position_mm,
                report.worst_orientation_deg,
                report.rms_orientation_deg,
                report.worst_joints_deg
            );
            if !doc.contains(&row) {
                missing.push(format!("{name}: {row}"));
            }
            // Every sample of the motion made a step (whole, or one frame
            // filled) or none.
            let total = *samples.get_or_insert(report.steps);
            assert_eq!(report.steps + report.untracked_samples, total);
            if loss > 0.0 {
                assert!(report.frames_lost > 0 && report.filled_samples > 0);
            }
            assert_eq!(
                report.untracked_fillable, 0,
                "{name} at {loss}: samples with three of their four frames left untracked"
            );
            // The run's own verdict (`handctl sim --loss`) agrees: the loss
            // targets over every pose frame, the faults a lost frame is
            // reported as allowed.
            assert!(report.passed, "{}", report.summary());
            // The loss targets: position within 0.5, 1 and 2 mm at 10, 30
            // and 50 %, orientation within 1, 2 and 5 degrees, over every
            // fresh pose. A held pose (a step that did not converge, after
            // a long gap) repeats the last good one while the object moves
            // on, and its lag, three bits, cannot say how old it is: held
            // steps are counted, at most two a run.
            let (position, orientation) = match (loss * 10.0).round() as u32 {
                1 => (0.5, 1.0),
                3 => (1.0, 2.0),
                5 => (2.0, 5.0),
                _ => (f64::INFINITY, f64::INFINITY),
            };
            let fresh = |f: fn(&handctl_host_sim::runs::grasp::run::StepError) -> f64| {
                (report.per_step.iter())
                    .filter(|e| !e.held)
                    .map(f)
                    .fold(0.0, f64::max)
            };
            let (fresh_position, fresh_orientation) =
                (fresh(|e| e.position_mm), fresh(|e| e.orientation_deg));
            assert!(
                fresh_position <= position
                    && fresh_orientation <= orientation
                    && report.held_steps <= 2,
                "{name} at {loss}: position {fresh_position:.3} mm, orientation \
                 {fresh_orientation:.3} deg over the fresh steps, {} held",
                report.held_steps
            );
        }
    }
    assert!(
        missing.is_empty(),
        "docs/reliability.md lacks the rows:\n{}",
        missing.join("\n")
    );
}

/// Loads a file, answering its error's message.
type Loader = fn(&std::path::Path) -> Option<String>;

/// Bad input in the command-line files gets an error naming the file, the
/// field and what is wrong: a negative length, NaN, an unknown field, for
/// the plan, wrap-hand and LMS-hand files (the scenario files:
/// `tests/tests/sim.rs`; fault plans: `tests/tests/faults.rs`).
#[test]
fn bad_values_in_the_files_name_the_file_and_the_field() {
    use handctl_host_sim::files::grasp::GraspScenario;
    use handctl_host_sim::files::lms_hand::LmsHandFile;
    use handctl_host_sim::files::plan::PlanFile;
    use handctl_host_sim::files::wrap_hand::WrapHand;
    let root = handctl_tests::repository_root();
    let dir = std::env::temp_dir().join(format!("handctl-bad-values-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let plan = std::fs::read_to_string(root.join("plans/inclined.toml")).unwrap();
    let wrap = std::fs::read_to_string(root.join("hands/wrap/case-study.toml")).unwrap();
    let lms = std::fs::read_to_string(root.join("hands/lms/average-adult.toml")).unwrap();
    let grasp = std::fs::read_to_string(root.join("scenarios/grasp/box-translation.toml"))
        .unwrap()
        .replacen(
            "hand = \"../../hands/lms/average-adult.toml\"",
            &format!(
                "hand = {:?}",
                root.join("hands/lms/average-adult.toml")
                    .display()
                    .to_string()
            ),
            1,
        );
    let cases: Vec<(std::path::PathBuf, &str, Loader)> = vec![
        (
            write(
                "plan-nan.toml",
                plan.replacen("rate_hz = 50.0", "rate_hz = nan", 1),
            ),
            "rate_hz: NaN is outside",
            |p| PlanFile::load(p).err().map(|e| e.to_string()),
        ),
        (
            write(
                "plan-negative.toml",
                plan.replacen("radius_mm = ", "radius_mm = -", 1),
            ),
            "object.radius_mm: -",
            |p| PlanFile::load(p).err().map(|e| e.to_string()),
        ),
        (
            write("plan-unknown.toml", format!("{plan}\nbogus = 1\n")),
            "unknown field `bogus`",
            |p| PlanFile::load(p).err().map(|e| e.to_string()),
        ),
        (
            write(
                "wrap-negative.toml",
                wrap.replacen("length_mm = [45.4", "length_mm = [-45.4", 1),
            ),
            "fingers[0].length_mm[0]: -45.4 is outside",
            |p| WrapHand::load(p).err().map(|e| e.to_string()),
        ),
        (
            write(
                "wrap-nan.toml",
                wrap.replacen("length_mm = [45.4", "length_mm = [nan", 1),
            ),
            "fingers[0].length_mm[0]: NaN is outside",
            |p| WrapHand::load(p).err().map(|e| e.to_string()),
        ),
        (
            write(
                "lms-negative.toml",
                lms.replacen("fingertip_radius_mm = 9.0", "fingertip_radius_mm = -9.0", 1),
            ),
            "fingertip_radius_mm: -9 is outside",
            |p| LmsHandFile::load(p).err().map(|e| e.to_string()),
        ),
        (
            write(
                "lms-unknown.toml",
                lms.replacen("gamma_deg = 45.0", "gamma_deg = 45.0\ncolour = \"red\"", 1),
            ),
            "unknown field `colour`",
            |p| LmsHandFile::load(p).err().map(|e| e.to_string()),
        ),
        (
            write(
                "grasp-nan.toml",
                grasp.replacen("size_mm = [80.0", "size_mm = [nan", 1),
            ),
            "object.size_mm[0]: NaN is outside",
            |p| GraspScenario::load(p).err().map(|e| e.to_string()),
        ),
        (
            write(
                "grasp-q-nan.toml",
                grasp.replacen("nominal_q_deg = [[-20.0", "nominal_q_deg = [[nan", 1),
            ),
            "placement.nominal_q_deg[0][0]: NaN is outside",
            |p| GraspScenario::load(p).err().map(|e| e.to_string()),
        ),
        (
            write(
                "grasp-gain-nan.toml",
                grasp.replacen("gain_fraction = 0.04", "gain_fraction = nan", 1),
            ),
            "sensors.gain_fraction: NaN is outside",
            |p| GraspScenario::load(p).err().map(|e| e.to_string()),
        ),
        (
            write(
                "plan-extra.toml",
                plan.replacen("start = [0.0, 5.0]", "start = [0.0, 5.0, 7.0]", 1),
            ),
            "expected an array of 2 elements",
            |p| PlanFile::load(p).err().map(|e| e.to_string()),
        ),
        (
            write(
                "lms-extra.toml",
                lms.replacen("length_mm = [", "length_mm = [\"x\", ", 1),
            ),
            "invalid type: string",
            |p| LmsHandFile::load(p).err().map(|e| e.to_string()),
        ),
    ];
    for (path, wanted, load) in cases {
        let message = load(&path).unwrap_or_else(|| panic!("{}: accepted", path.display()));
        let file = path.file_name().unwrap().to_string_lossy().to_string();
        assert!(
            message.contains(wanted) && message.contains(&file),
            "{file}: {message}"
        );
        println!("{message}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A babbling sender on one of the identifiers the controller accepts:
/// random 8-byte payloads pass the CRC-8 about once in 256 (the data ID is
/// in the CRC, so only the identifier's own type can match); of those, the
/// content checks (reserved bits, ranges, the mode's and the actions'
/// codes) and the alive counter (a repeat or a jump beyond the tolerated
/// delta is refused) reject most of the rest. The residual rate is what
/// reaches the controller as a valid message.
#[test]
fn a_babbling_sender_is_accepted_at_the_residual_rate_of_the_e2e_checks() {
    use handctl_core::wire::Decoder;
    use handctl_host_sim::exoskeleton::operator::SplitMix64;
    let per_kind = 200_000u32;
    let mut random = SplitMix64::new(0xBABB1E);
    println!(
        "| identifier | message | random frames | pass the CRC | valid content | accepted (counter too) |"
    );
    println!("|---|---|---:|---:|---:|---:|");
    let (mut all_crc, mut all_accepted) = (0u32, 0u32);
    for kind in MessageKind::TO_CONTROLLER {
        let mut decoder = Decoder::new(
            handctl_core::wire::NodeId::DEFAULT,
            ControllerConfig::default().max_counter_delta,
        );
        let (mut crc, mut valid, mut accepted) = (0u32, 0u32, 0u32);
        for _ in 0..per_kind {
            let payload = random.next_u64().to_le_bytes();
            let frame =
                CanFrame::standard(kind.can_id(handctl_core::wire::NodeId::DEFAULT), &payload)
                    .unwrap();
            let parsed = Message::parse(&frame, handctl_core::wire::NodeId::DEFAULT);
            crc += u32::from(!matches!(parsed, Err(Error::BadCrc { .. })));
            valid += u32::from(parsed.is_ok());
            accepted += u32::from(decoder.decode(&frame).is_ok());
        }
        println!(
            "| `{:#05x}` | {:?} | {per_kind} | {crc} ({:.2} %) | {valid} | {accepted} ({:.4} %) |",
            kind.can_id(handctl_core::wire::NodeId::DEFAULT),
            kind,
            100.0 * f64::from(crc) / f64::from(per_kind),
            100.0 * f64::from(accepted) / f64::from(per_kind)
        );
        // 1/256 of 200 000 is 781; five standard deviations either side.
        assert!((640..=920).contains(&crc), "{kind:?}: {crc}");
        assert!(valid <= crc && accepted <= valid, "{kind:?}");
        all_crc += crc;
        all_accepted += accepted;
    }
    println!(
        "babble: {all_accepted} of {all_crc} frames that passed the CRC accepted as valid messages"
    );
}
