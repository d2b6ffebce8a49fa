//! Property tests of the CAN protocol: round trips of every message, no
//! panic on any input, one test per decoder error, and CRC detection.

use handctl_core::CanFrame;
use handctl_core::cost::{STAGES, Stage};
use handctl_core::e2e::AliveCounter;
use handctl_core::joint_model::ProfileShape;
use handctl_core::wire::{
    CalibrationAction, CalibrationCommand, CalibrationResult, Decoder, Encoder, Error, Fault,
    FaultCode, FaultFlags, Field, GraspAction, GraspBox, GraspClassReport, GraspCommand,
    GraspHeights, GraspOutcome, GraspResult, GraspShape, JointCommand, Message, MessageKind, Mode,
    ModeCommand, ObjectOrientation, ObjectPosition, PlanOutcome, PlanRequest, PlanResult,
    PotSamples, ProfileCommand, SolvedJoints, Status, UnknownSet,
};
use handctl_core::wire::{CostAction, CostRequest, Footprint, StageCostReport, StageTotalReport};
use handctl_core::wire::{
    SettingEffect, SettingOp, SettingRequest, SettingResponse, SettingStatus,
};
use handctl_tests::sealed;
use proptest::prelude::*;

fn any_message() -> impl Strategy<Value = Message> {
    prop_oneof![
        (0u8..4, proptest::array::uniform4(0u16..4096))
            .prop_map(|(g, c)| Message::PotSamples(PotSamples::new(g, c).unwrap())),
        (
            0u8..4,
            any::<bool>(),
            any::<bool>(),
            proptest::array::uniform4(-1800i16..=1800)
        )
            .prop_map(|(f, h, l, a)| Message::JointCommand(
                JointCommand::new(f, h, a).unwrap().with_limited(l)
            )),
        (0u8..4, 1u8..=255).prop_map(|(action, samples)| {
            Message::CalibrationCommand(CalibrationCommand {
                action: [
                    CalibrationAction::CaptureZero,
                    CalibrationAction::CaptureJig,
                    CalibrationAction::Save,
                    CalibrationAction::RestoreNominal,
                ][usize::from(action)],
                samples,
            })
        }),
        (
            0u8..16,
            any::<bool>(),
            any::<bool>(),
            any::<bool>(),
            any::<u16>(),
            0u32..0x0100_0000
        )
            .prop_map(
                |(channel, applied, inverted, saturated, offset_sixteenths, gain_q16)| {
                    Message::CalibrationResult(CalibrationResult {
                        channel,
                        applied,
                        inverted,
                        saturated,
                        offset_sixteenths,
                        gain_q16,
                    })
                }
            ),
        prop_oneof![
            Just(Mode::Idle),
            Just(Mode::Exoskeleton),
            Just(Mode::Profile)
        ]
        .prop_map(|mode| Message::ModeCommand(ModeCommand { mode })),
        (0u8..4, 0u8..3, 1u16.., 1u16.., any::<u8>()).prop_map(
            |(finger, shape, r_start_decimm, r_end_decimm, duration_20ms)| {
                Message::ProfileCommand(ProfileCommand {
                    finger,
                    shape: ProfileShape::from_code(shape).unwrap(),
                    r_start_decimm,
                    r_end_decimm,
                    duration_20ms,
                })
            }
        ),
        (
            prop_oneof![
                Just(Mode::Idle),
                Just(Mode::Exoskeleton),
                Just(Mode::Profile)
            ],
            0u16..=FaultFlags::ALL.bits(),
            any::<u16>(),
            any::<u16>()
        )
            .prop_map(
                |(mode, faults, samples_accepted, frames_rejected)| Message::Status(Status {
                    mode,
                    faults: FaultFlags::from_bits(faults).unwrap(),
                    samples_accepted,
                    frames_rejected,
                })
            ),
        (
            0usize..FaultCode::ALL.len(),
            any::<u8>(),
            any::<u8>(),
            any::<u16>()
        )
            .prop_map(|(c, register, detail, source_id)| {
                Message::Fault(Fault {
                    code: FaultCode::ALL[c],
                    register,
                    detail,
                    source_id,
                })
            }),
        any::<[i16; 3]>().prop_map(|h| Message::GraspHeights(GraspHeights { heights_centimm: h })),
        (1i16..i16::MAX, 1i16..i16::MAX, any::<i16>()).prop_map(|(l, h, e)| Message::GraspBox(
            GraspBox {
                length_centimm: l,
                height_centimm: h,
                thumb_offset_centimm: e
            }
        )),
        (0u8..3, 0u8..2, 1u16..u16::MAX, 1u8..=255).prop_map(|(shape, unknown, n, samples)| {
            Message::GraspCommand(GraspCommand {
                action: GraspAction::Grasp,
                shape: [
                    GraspShape::Cylinder,
                    GraspShape::Sphere,
                    GraspShape::Parallelepiped,
                ][usize::from(shape)],
                unknown: [UnknownSet::Case1, UnknownSet::Case2][usize::from(unknown)],
                nominal_centimm: n,
                samples,
            })
        }),
        Just(Message::GraspCommand(GraspCommand::RELEASE)),
        (0usize..5, any::<u8>(), any::<u16>(), any::<u16>()).prop_map(|(o, i, d, r)| {
            Message::GraspResult(GraspResult {
                outcome: [
                    GraspOutcome::Grasped,
                    GraspOutcome::NotConverged,
                    GraspOutcome::Refused,
                    GraspOutcome::Released,
                    GraspOutcome::Solving,
                ][o],
                iterations: i,
                dimension_centimm: d,
                residual_um: r,
            })
        }),
        (any::<bool>(), 0u8..=7, any::<[i16; 3]>()).prop_map(|(held, filled_age, p)| {
            Message::ObjectPosition(ObjectPosition {
                held,
                filled_age,
                position_centimm: p,
            })
        }),
        (any::<bool>(), 0u8..=7, any::<[i16; 3]>()).prop_map(|(held, lag, a)| {
            Message::ObjectOrientation(ObjectOrientation {
                held,
                lag,
                angles_centideg: a,
            })
        }),
        (any::<bool>(), any::<bool>(), 0u8..2, any::<[i16; 3]>()).prop_map(
            |(held, case2, half, a)| Message::SolvedJoints(SolvedJoints {
                held,
                unknown: if case2 {
                    UnknownSet::Case2
                } else {
                    UnknownSet::Case1
                },
                half,
                angles_centideg: a,
            })
        ),
        (
            1u8..16,
            1u16..4096,
            -2048i16..2048,
            -2048i16..2048,
            -1600i16..=1600
        )
            .prop_map(|(d, r, x, z, i)| Message::PlanRequest(PlanRequest {
                duration_quarter_s: d,
                radius_decimm: r,
                x_decimm: x,
                z_decimm: z,
                inclination_twentieth_deg: i,
            })),
        (
            0u8..=8,
            any::<u16>(),
            0u16..0x1000,
            any::<bool>(),
            any::<bool>()
        )
            .prop_map(|(class, c_eff_e4, virtual_fingers, planar, volar)| {
                Message::GraspClass(GraspClassReport {
                    class,
                    c_eff_e4,
                    virtual_fingers,
                    planar,
                    volar,
                })
            }),
        (0u8..5, any::<u8>(), any::<i32>()).prop_map(|(op, key, value)| {
            Message::SettingRequest(SettingRequest {
                op: SettingOp::from_code(op).unwrap(),
                key,
                value,
            })
        }),
        (0u8..5, 0u8..5, 0u8..3, any::<u8>(), any::<i32>()).prop_map(
            |(status, op, effect, key, value)| {
                Message::SettingResponse(SettingResponse {
                    status: SettingStatus::from_code(status).unwrap(),
                    op: SettingOp::from_code(op).unwrap(),
                    effect: SettingEffect::from_code(effect).unwrap(),
                    key,
                    value,
                })
            }
        ),
        (0usize..4, any::<i16>(), any::<i16>(), any::<u16>()).prop_map(|(o, x, a, e)| {
            Message::PlanResult(PlanResult {
                outcome: [
                    PlanOutcome::Planned,
                    PlanOutcome::NoPosture,
                    PlanOutcome::Refused,
                    PlanOutcome::Unreachable,
                ][o],
                x_centimm: x,
                alpha_centideg: a,
                evaluations: e,
            })
        }),
        (0usize..3, 0usize..STAGES, 1u16..).prop_map(|(a, s, repetitions)| {
            let stage = Stage::ALL[s];
            Message::CostRequest(CostRequest {
                action: [
                    CostAction::Report,
                    CostAction::Reset,
                    CostAction::Probe { stage, repetitions },
                ][a],
            })
        }),
        (0usize..STAGES, any::<u16>(), 0u32..0x0100_0000).prop_map(|(s, calls, max_ticks)| {
            Message::StageCostReport(StageCostReport {
                stage: Stage::ALL[s],
                calls,
                max_ticks,
            })
        }),
        (0usize..STAGES, 0u64..(1 << 40)).prop_map(|(s, total_ticks)| {
            Message::StageTotalReport(StageTotalReport {
                stage: Stage::ALL[s],
                total_ticks,
            })
        }),
        (any::<u16>(), any::<u16>(), any::<u16>()).prop_map(|(a, b, c)| {
            Message::Footprint(Footprint {
                stack_peak: a,
                stack_size: b,
                static_ram: c,
            })
        }),
    ]
}

/// The strategy reaches every message kind (each group member too), every
/// fault flag, every mode in a heartbeat and both joint-command flags, so
/// that the round trip below covers the whole catalogue.
#[test]
fn the_message_strategy_covers_the_catalogue() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    use std::collections::BTreeSet;
    let mut runner = TestRunner::deterministic();
    let strategy = any_message();
    let (mut kinds, mut flags, mut modes) = (BTreeSet::new(), 0u16, BTreeSet::new());
    let (mut held, mut limited) = (false, false);
    for _ in 0..20_000 {
        let message = strategy.new_tree(&mut runner).unwrap().current();
        kinds.insert(message.kind().index());
        match message {
            Message::Status(status) => {
                flags |= status.faults.bits();
                modes.insert(status.mode as u8);
            }
            Message::JointCommand(command) => {
                held |= command.held();
                limited |= command.limited();
            }
            _ => {}
        }
    }
    let missing: Vec<MessageKind> = MessageKind::ALL
        .into_iter()
        .filter(|kind| !kinds.contains(&kind.index()))
        .collect();
    assert!(missing.is_empty(), "never generated: {missing:?}");
    assert_eq!(
        flags,
        FaultFlags::ALL.bits(),
        "fault flags generated: {flags:#x}"
    );
    assert_eq!(modes.len(), 3, "modes in a heartbeat: {modes:?}");
    assert!(held && limited);
}

fn any_frame() -> impl Strategy<Value = CanFrame> {
    prop_oneof![
        (0u16..0x800, proptest::collection::vec(any::<u8>(), 0..=8))
            .prop_map(|(id, data)| CanFrame::standard(id, &data).unwrap()),
        // Identifiers of the catalogue, to get past the ID check often.
        (
            proptest::sample::select(MessageKind::ALL.to_vec()),
            proptest::collection::vec(any::<u8>(), 0..=8)
        )
            .prop_map(|(kind, data)| CanFrame::standard(
                kind.can_id(handctl_core::wire::NodeId::DEFAULT),
                &data
            )
            .unwrap()),
        (
            0u32..0x2000_0000,
            proptest::collection::vec(any::<u8>(), 0..=8)
        )
            .prop_map(|(id, data)| CanFrame::extended(id, &data).unwrap()),
    ]
}

proptest! {
    #[test]
    fn every_message_round_trips(message in any_message(), counter in 0u8..16) {
        let frame = message.emit(handctl_core::wire::NodeId::DEFAULT, AliveCounter::new(counter).unwrap());
        prop_assert_eq!(frame.dlc(), 8);
        prop_assert_eq!(frame.raw_id(), u32::from(message.kind().can_id(handctl_core::wire::NodeId::DEFAULT)));
        let (parsed, parsed_counter) = Message::parse(&frame, handctl_core::wire::NodeId::DEFAULT).unwrap();
        prop_assert_eq!(parsed, message);
        prop_assert_eq!(parsed_counter.value(), counter);
    }

    #[test]
    fn arbitrary_frames_never_panic_the_decoders(frames in proptest::collection::vec(any_frame(), 1..20)) {
        let mut decoder = Decoder::new(handctl_core::wire::NodeId::DEFAULT, 3);
        for frame in &frames {
            let _ = Message::parse(frame, handctl_core::wire::NodeId::DEFAULT);
            let _ = decoder.decode(frame);
        }
    }

    /// Every single-bit error in any byte of any message is detected.
    #[test]
    fn every_single_bit_flip_is_detected(message in any_message(), bit in 0usize..64) {
        let frame = message.emit(handctl_core::wire::NodeId::DEFAULT, AliveCounter::default());
        let mut bytes = [0u8; 8];
        bytes.copy_from_slice(frame.data());
        bytes[bit / 8] ^= 1 << (bit % 8);
        let corrupted = CanFrame::standard(frame.raw_id() as u16, &bytes).unwrap();
        let detected = matches!(Message::parse(&corrupted, handctl_core::wire::NodeId::DEFAULT), Err(Error::BadCrc { .. }));
        prop_assert!(detected);
    }

    /// A payload sent on another message's identifier fails the CRC: data IDs
    /// differ in one byte only, which a CRC always detects.
    #[test]
    fn a_payload_on_the_wrong_identifier_is_rejected(message in any_message(), other in proptest::sample::select(MessageKind::ALL.to_vec())) {
        prop_assume!(other != message.kind());
        let frame = message.emit(handctl_core::wire::NodeId::DEFAULT, AliveCounter::default());
        let moved = CanFrame::standard(other.can_id(handctl_core::wire::NodeId::DEFAULT), frame.data()).unwrap();
        let rejected = matches!(Message::parse(&moved, handctl_core::wire::NodeId::DEFAULT), Err(Error::BadCrc { .. }));
        prop_assert!(rejected);
    }
}

#[test]
fn each_error_kind_has_its_cause() {
    let pot = Message::from(PotSamples::new(0, [1, 2, 3, 4]).unwrap())
        .emit(handctl_core::wire::NodeId::DEFAULT, AliveCounter::default());

    let extended = CanFrame::extended(0x021, pot.data()).unwrap();
    assert_eq!(
        Message::parse(&extended, handctl_core::wire::NodeId::DEFAULT),
        Err(Error::ExtendedId { raw: 0x021 })
    );

    let remote = CanFrame::remote(pot.id(), 8).unwrap();
    assert_eq!(
        Message::parse(&remote, handctl_core::wire::NodeId::DEFAULT),
        Err(Error::RemoteFrame { id: 0x021 })
    );

    let unknown = CanFrame::standard(0x555, pot.data()).unwrap();
    assert_eq!(
        Message::parse(&unknown, handctl_core::wire::NodeId::DEFAULT),
        Err(Error::UnknownId { id: 0x555 })
    );

    // Node 2's frame at node 1: refused before any other check.
    let other = CanFrame::standard(0x022, &[0; 3]).unwrap();
    assert_eq!(
        Message::parse(&other, handctl_core::wire::NodeId::DEFAULT),
        Err(Error::OtherNode { id: 0x022, node: 2 })
    );

    let short = CanFrame::standard(0x021, &pot.data()[..7]).unwrap();
    assert_eq!(
        Message::parse(&short, handctl_core::wire::NodeId::DEFAULT),
        Err(Error::WrongLength {
            id: 0x021,
            expected: 8,
            found: 7
        })
    );

    let mut bytes = [0u8; 8];
    bytes.copy_from_slice(pot.data());
    bytes[0] ^= 0xFF;
    let bad_crc = CanFrame::standard(0x021, &bytes).unwrap();
    assert!(matches!(
        Message::parse(&bad_crc, handctl_core::wire::NodeId::DEFAULT),
        Err(Error::BadCrc { id: 0x021, .. })
    ));

    let reserved = sealed(MessageKind::PotSamples(0), 0, [0, 0x40, 0, 0, 0, 0, 0, 0]);
    assert_eq!(
        Message::parse(&reserved, handctl_core::wire::NodeId::DEFAULT),
        Err(Error::ReservedBits { id: 0x021, byte: 1 })
    );
    let mode_reserved = sealed(MessageKind::ModeCommand, 0, [0, 0, 1, 0, 0, 0, 7, 0]);
    assert_eq!(
        Message::parse(&mode_reserved, handctl_core::wire::NodeId::DEFAULT),
        Err(Error::ReservedBits { id: 0x011, byte: 6 })
    );

    let bad_mode = sealed(MessageKind::ModeCommand, 0, [0, 0, 9, 0, 0, 0, 0, 0]);
    assert_eq!(
        Message::parse(&bad_mode, handctl_core::wire::NodeId::DEFAULT),
        Err(Error::OutOfRange {
            id: 0x011,
            field: Field::Mode,
            raw: 9
        })
    );
    // 1801 = 0x709 in joint 1 (bits 12..24): 180.1 degrees.
    let too_far = sealed(
        MessageKind::JointCommand(2),
        0,
        [0, 0, 0x00, 0x90, 0x70, 0, 0, 0],
    );
    assert_eq!(
        Message::parse(&too_far, handctl_core::wire::NodeId::DEFAULT),
        Err(Error::OutOfRange {
            id: 0x051,
            field: Field::JointAngle { joint: 1 },
            raw: 1801
        })
    );
    let bad_code = sealed(MessageKind::Fault, 0, [0, 0, 0x34, 0x12, 0, 0, 0, 0]);
    assert!(matches!(
        Message::parse(&bad_code, handctl_core::wire::NodeId::DEFAULT),
        Err(Error::OutOfRange {
            field: Field::FaultCode,
            ..
        })
    ));

    let mut decoder = Decoder::new(handctl_core::wire::NodeId::DEFAULT, 3);
    let mut encoder = Encoder::new(handctl_core::wire::NodeId::DEFAULT);
    let message: Message = PotSamples::new(1, [0; 4]).unwrap().into();
    let first = encoder.encode(&message);
    assert!(decoder.decode(&first).is_ok());
    assert_eq!(
        decoder.decode(&first),
        Err(Error::CounterRepeated {
            id: 0x029,
            counter: 0
        })
    );
    for _ in 0..4 {
        encoder.encode(&message);
    }
    let jumped = encoder.encode(&message);
    assert_eq!(
        decoder.decode(&jumped),
        Err(Error::CounterJump {
            id: 0x029,
            delta: 5
        })
    );
    assert!(
        decoder.decode(&encoder.encode(&message)).is_ok(),
        "resynchronised"
    );
    for error in [
        Error::CounterJump { id: 1, delta: 5 },
        Error::UnknownId { id: 2 },
    ] {
        assert!(!error.to_string().is_empty());
    }
}
