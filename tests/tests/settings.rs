//! Settings over the bus, against the controller: every request answered
//! once, every write checked against its range, applied at once, after the
//! plan in progress or at the next boot, saved with the calibration and
//! read back from the record.

use handctl_core::acquisition::{CalibrationRecord, RECORD_LEN};
use handctl_core::controller::{ControllerConfig, Outbox, RECOMMENDED_OUTBOX};
use handctl_core::settings::{self, Settings, TABLE};
use handctl_core::time::Duration;
use handctl_core::wire::{
    Message, Mode, ModeCommand, NodeId, PlanRequest, SettingEffect, SettingOp, SettingRequest,
    SettingResponse, SettingStatus,
};
use handctl_tests::Rig;
use proptest::prelude::*;

fn request(op: SettingOp, key: u8, value: i32) -> Message {
    SettingRequest { op, key, value }.into()
}

/// The setting responses among `messages`.
fn responses(messages: &[Message]) -> Vec<SettingResponse> {
    messages
        .iter()
        .filter_map(|m| match m {
            Message::SettingResponse(r) => Some(*r),
            _ => None,
        })
        .collect()
}

fn ask(rig: &mut Rig, op: SettingOp, key: u8, value: i32) -> SettingResponse {
    let answers = responses(&rig.send(request(op, key, value)));
    assert_eq!(answers.len(), 1, "{op:?} {key:#04x}: {answers:?}");
    answers[0]
}

#[test]
fn listing_walks_every_setting_with_its_default() {
    let mut rig = Rig::new(ControllerConfig::default());
    let defaults = Settings::defaults();
    let mut key = 0;
    let mut listed = Vec::new();
    loop {
        let answer = ask(&mut rig, SettingOp::Next, key, 0);
        if answer.status == SettingStatus::UnknownKey {
            break;
        }
        assert_eq!(answer.status, SettingStatus::Ok);
        assert_eq!(Some(answer.value), defaults.get(answer.key));
        assert_eq!(answer.effect, SettingEffect::Now);
        listed.push(answer.key);
        key = answer.key;
    }
    let mut keys: Vec<u8> = TABLE.iter().map(|info| info.key).collect();
    keys.sort_unstable();
    assert_eq!(listed, keys);
}

#[test]
fn a_write_is_checked_and_applied_at_once() {
    let mut rig = Rig::new(ControllerConfig::default());
    let refused = [
        (0x10, 5, SettingStatus::OutOfRange),
        (0x02, 300, SettingStatus::OutOfRange),
        (0x05, 1, SettingStatus::UnknownKey),
        (0x31, 140_000, SettingStatus::Inconsistent),
    ];
    for (key, value, status) in refused {
        let answer = ask(&mut rig, SettingOp::Write, key, value);
        assert_eq!(answer.status, status, "{key:#04x} = {value}");
        assert_eq!(answer.value, Settings::defaults().get(key).unwrap_or(0));
    }
    assert_eq!(*rig.controller.config(), ControllerConfig::default());

    let answer = ask(&mut rig, SettingOp::Write, 0x10, 200);
    assert_eq!(
        (answer.status, answer.effect, answer.value),
        (SettingStatus::Ok, SettingEffect::Now, 200)
    );
    assert_eq!(
        rig.controller.config().input_timeout,
        Duration::from_millis(200)
    );
    assert_eq!(ask(&mut rig, SettingOp::Read, 0x10, 0).value, 200);

    // The planner's hand (Table I's a1, 45 mm) between plans: at once.
    let answer = ask(&mut rig, SettingOp::Write, 0xA1, 50_000);
    assert_eq!(
        (answer.status, answer.effect),
        (SettingStatus::Ok, SettingEffect::Now)
    );
    let hand = rig.controller.config().planner.unwrap().hand;
    assert!((hand.links[0] - 50.0).abs() <= 1e-6 * 50.0_f32.abs());
    let answer = ask(&mut rig, SettingOp::Write, 0xB0, 200_000);
    assert_eq!(answer.status, SettingStatus::OutOfRange);

    // The node ID waits for the next boot: the controller answers on node 1.
    let answer = ask(&mut rig, SettingOp::Write, 0x01, 2);
    assert_eq!(answer.effect, SettingEffect::NextBoot);
    assert_eq!(rig.controller.config().node, NodeId::DEFAULT);

    let answer = ask(&mut rig, SettingOp::Defaults, 0, 0);
    assert_eq!(answer.status, SettingStatus::Ok);
    assert_eq!(*rig.controller.config(), ControllerConfig::default());
    assert_eq!(*rig.controller.settings(), Settings::defaults());
}

#[test]
fn a_write_during_a_plan_waits_for_its_end() {
    let mut rig = Rig::new(ControllerConfig::default());
    rig.send(
        ModeCommand {
            mode: Mode::Profile,
        }
        .into(),
    );
    let plan = PlanRequest {
        duration_quarter_s: 4,
        radius_decimm: 255,
        x_decimm: 950,
        z_decimm: 1000,
        inclination_twentieth_deg: 0,
    };
    rig.send(plan.into());
    let answer = ask(&mut rig, SettingOp::Write, 0x12, 250);
    assert_eq!(answer.effect, SettingEffect::AfterGrasp);
    assert_eq!(
        rig.controller.config().heartbeat_period,
        Duration::from_millis(100)
    );
    let mut steps = 0;
    while rig.controller.config().heartbeat_period != Duration::from_millis(250) {
        rig.step(&[]);
        steps += 1;
        assert!(steps < 1000, "never applied");
    }
    // Planned (about 60 ticks), then streamed for a second.
    assert!(steps > 50, "{steps} steps");
    assert_eq!(
        ask(&mut rig, SettingOp::Read, 0x12, 0).effect,
        SettingEffect::Now
    );
}

#[test]
fn a_save_is_answered_by_the_store_s_outcome_and_reads_back() {
    let mut rig = Rig::new(ControllerConfig::default());
    ask(&mut rig, SettingOp::Write, 0x11, 40);
    ask(&mut rig, SettingOp::Write, 0x01, 3);
    ask(&mut rig, SettingOp::Write, 0x84, 41_000);
    assert!(responses(&rig.send(request(SettingOp::Save, 0, 0))).is_empty());
    let record = rig
        .controller
        .take_pending_save()
        .expect("a record to store");
    let bytes: [u8; RECORD_LEN] = record.emit();
    let back = CalibrationRecord::parse(&bytes).unwrap();
    assert_eq!(back, record);
    assert_eq!(back.settings.get(0x11), Some(40));
    assert_eq!(back.settings.node(), NodeId::new(3).unwrap());

    for (stored, status) in [
        (true, SettingStatus::Ok),
        (false, SettingStatus::StoreFailed),
    ] {
        rig.send(request(SettingOp::Save, 0, 0));
        rig.controller.take_pending_save().unwrap();
        let mut outbox = Outbox::<RECOMMENDED_OUTBOX>::new();
        rig.controller.save_done(stored, &mut outbox);
        let answers: Vec<_> = outbox
            .as_slice()
            .iter()
            .filter_map(|f| match Message::parse(f, NodeId::DEFAULT) {
                Ok((Message::SettingResponse(r), _)) => Some(r),
                _ => None,
            })
            .collect();
        assert_eq!(answers.len(), 1);
        assert_eq!(
            (answers[0].op, answers[0].status),
            (SettingOp::Save, status)
        );
    }
    // A save not asked by a setting request is not answered.
    let mut outbox = Outbox::<RECOMMENDED_OUTBOX>::new();
    rig.controller.save_done(true, &mut outbox);
    assert!(outbox.as_slice().is_empty());

    // The next boot: the stored settings applied in full.
    let mut config = ControllerConfig::default();
    back.settings.apply(
        &mut config,
        &[
            SettingEffect::Now,
            SettingEffect::AfterGrasp,
            SettingEffect::NextBoot,
        ],
    );
    assert_eq!(config.node, NodeId::new(3).unwrap());
    assert_eq!(config.hold_period, Duration::from_millis(40));
    let finger = config.grasp.unwrap().fingers[0];
    assert!((finger.lengths[0] - 41.0).abs() <= 1e-4 * 41.0_f32.abs());
    assert_eq!(Settings::of(&config), back.settings);
}

#[test]
fn a_controller_at_node_2_answers_on_node_2_only() {
    let config = ControllerConfig {
        node: NodeId::new(2).unwrap(),
        ..ControllerConfig::default()
    };
    let mut rig = Rig::new(config);
    let answer = ask(&mut rig, SettingOp::Read, 0x01, 0);
    assert_eq!(answer.value, 2);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// Any request: exactly one answer (a save's when the store reports),
    /// naming the key; a setting after it is in its range, and the
    /// controller's configuration is what its settings say.
    #[test]
    fn every_request_is_answered_once_and_no_setting_leaves_its_range(
        requests in prop::collection::vec((0u8..5, any::<u8>(), any::<i32>()), 1..20)
    ) {
        let mut rig = Rig::new(ControllerConfig::default());
        for (op, key, value) in requests {
            let op = SettingOp::from_code(op).unwrap();
            let answers = responses(&rig.send(request(op, key, value)));
            if op == SettingOp::Save {
                prop_assert!(answers.is_empty());
                let mut outbox = Outbox::<RECOMMENDED_OUTBOX>::new();
                prop_assert!(rig.controller.take_pending_save().is_some());
                rig.controller.save_done(true, &mut outbox);
                prop_assert_eq!(outbox.as_slice().len(), 1);
                continue;
            }
            prop_assert_eq!(answers.len(), 1);
            let answer = answers[0];
            prop_assert_eq!(answer.op, op);
            if op != SettingOp::Next && op != SettingOp::Defaults {
                prop_assert_eq!(answer.key, key);
            }
            let known = settings::setting_info(key).is_some();
            if op == SettingOp::Write && !known {
                prop_assert_eq!(answer.status, SettingStatus::UnknownKey);
            }
        }
        let settings = *rig.controller.settings();
        for info in TABLE {
            let value = settings.get(info.key).unwrap();
            prop_assert!((info.min..=info.max).contains(&value));
        }
        let mut expected = *rig.controller.config();
        settings.apply(&mut expected, &[SettingEffect::Now, SettingEffect::AfterGrasp]);
        prop_assert_eq!(expected, *rig.controller.config());
    }
}

/// Settings written over the bus to the firmware in QEMU and saved survive
/// a guest reset; the node ID among them moves the firmware to its new
/// node, where it answers, while the old node is silent.
#[test]
fn the_firmware_keeps_its_settings_across_a_reset_and_moves_to_its_new_node() {
    use handctl_host_sim::runs::config::{ConfigError, SettingsClient};
    use handctl_host_sim::target::qemu::{Qemu, QemuOptions, build_firmware};
    if !handctl_tests::qemu_available() {
        return;
    }
    let elf = build_firmware().unwrap();
    let mut qemu = Qemu::launch(&elf, &QemuOptions::default()).unwrap();
    let node_2 = NodeId::new(2).unwrap();
    {
        let mut client = SettingsClient::new(&mut qemu, NodeId::DEFAULT, std::time::Duration::ZERO);
        let hold = client.request(SettingOp::Write, 0x11, 40).unwrap();
        assert_eq!(
            (hold.status, hold.effect),
            (SettingStatus::Ok, SettingEffect::Now)
        );
        let refused = client.request(SettingOp::Write, 0x11, 5).unwrap();
        assert_eq!(
            (refused.status, refused.value),
            (SettingStatus::OutOfRange, 40)
        );
        let node = client.request(SettingOp::Write, 0x01, 2).unwrap();
        assert_eq!(node.effect, SettingEffect::NextBoot);
        let saved = client.request(SettingOp::Save, 0, 0).unwrap();
        assert_eq!(saved.status, SettingStatus::Ok);
    }
    qemu.reset().unwrap();
    let at = qemu.last_step();
    let mut client = SettingsClient::new(&mut qemu, node_2, at);
    let hold = client.request(SettingOp::Read, 0x11, 0).unwrap();
    assert_eq!((hold.value, hold.effect), (40, SettingEffect::Now));
    let node = client.request(SettingOp::Read, 0x01, 0).unwrap();
    assert_eq!((node.value, node.effect), (2, SettingEffect::Now));
    let at = client.at();
    let mut old = SettingsClient::new(&mut qemu, NodeId::DEFAULT, at);
    assert!(matches!(
        old.request(SettingOp::Read, 0x01, 0),
        Err(ConfigError::NoAnswer { .. })
    ));
}

/// A restart in place is a new controller: whatever the old one held.
#[test]
fn a_restart_in_place_is_a_new_controller() {
    let mut rig = Rig::new(ControllerConfig::default());
    ask(&mut rig, SettingOp::Write, 0x10, 300);
    rig.sample([2048; 16]);
    rig.sample([2100; 16]);
    let config = ControllerConfig {
        node: NodeId::new(6).unwrap(),
        ..ControllerConfig::default()
    };
    rig.controller.restart(config);
    let fresh = handctl_core::controller::Controller::new(config);
    assert_eq!(format!("{:?}", rig.controller), format!("{fresh:?}"));
}

/// The wrap-model hand (profile mode): a finger written one field at a
/// time, each write taken exactly when eq. 8 still has a valid interval of
/// radii for the finger it makes (the model's own check, `WrapFinger::new`),
/// applied whole at the next boot.
#[test]
fn the_wrap_model_hand_is_checked_finger_by_finger() {
    use handctl_core::joint_model::{Bend, Phalanges, WrapFinger};
    let mut rig = Rig::new(ControllerConfig::default());
    // The index finger's proximal phalanx, 45.4 mm in the case study.
    let answer = ask(&mut rig, SettingOp::Write, 0xCC, 50_000);
    assert_eq!(
        (answer.status, answer.effect),
        (SettingStatus::Ok, SettingEffect::NextBoot)
    );
    let (mut taken, mut refused) = (0, 0);
    for key in [0xC8u8, 0xC9, 0xCA, 0xCB, 0xCC, 0xCD, 0xCE] {
        for value in [0, 1_000, 3_000, 9_000, 20_000, 50_000, 150_000] {
            let before = *rig.controller.settings();
            let mut trial = before;
            let in_range = trial.set_in_range(key, value).is_ok();
            let um = |k: u8| trial.get(k).unwrap() as f32 / 1000.0;
            let model = WrapFinger::new(
                Phalanges {
                    thickness: [um(0xC8), um(0xC9), um(0xCA), um(0xCB)],
                    length: [um(0xCC), um(0xCD), um(0xCE)],
                },
                Bend::Flexion,
            );
            let answer = ask(&mut rig, SettingOp::Write, key, value);
            let expected = if !in_range {
                SettingStatus::OutOfRange
            } else if model.is_ok() {
                SettingStatus::Ok
            } else {
                SettingStatus::Inconsistent
            };
            assert_eq!(answer.status, expected, "{key:#04x} = {value}");
            if expected == SettingStatus::Ok {
                taken += 1;
            } else {
                refused += 1;
                assert_eq!(*rig.controller.settings(), before);
            }
        }
    }
    assert!(
        taken > 10 && refused > 5,
        "{taken} taken, {refused} refused"
    );
    let settings = *rig.controller.settings();
    let mut config = ControllerConfig::default();
    settings.apply(&mut config, &[SettingEffect::NextBoot]);
    assert_eq!(Settings::of(&config), settings);
}
