//! A shared bus: handctl nodes beside each other and beside CANopen.
//!
//! Every identifier of every handctl node (1-7) against every predefined
//! object of every CANopen node (CiA 301's predefined connection set, nodes
//! 1-127), and against the ranges CiA 301 restricts; every node's
//! identifiers against every other's.

use handctl_core::wire::{MessageKind, NodeId};
use std::collections::BTreeMap;

/// The predefined objects of CANopen node `m`, and the broadcast ones, by
/// identifier.
fn canopen_objects() -> BTreeMap<u16, String> {
    let mut objects = BTreeMap::new();
    objects.insert(0x000, "NMT".to_string());
    objects.insert(0x080, "SYNC".to_string());
    objects.insert(0x100, "TIME".to_string());
    objects.insert(0x7E4, "LSS response".to_string());
    objects.insert(0x7E5, "LSS request".to_string());
    let per_node = [
        (0x080, "EMCY"),
        (0x180, "TPDO1"),
        (0x200, "RPDO1"),
        (0x280, "TPDO2"),
        (0x300, "RPDO2"),
        (0x380, "TPDO3"),
        (0x400, "RPDO3"),
        (0x480, "TPDO4"),
        (0x500, "RPDO4"),
        (0x580, "SDO response"),
        (0x600, "SDO request"),
        (0x700, "heartbeat"),
    ];
    for m in 1..=127u16 {
        for (base, name) in per_node {
            objects.insert(base + m, format!("{name} of CANopen node {m}"));
        }
    }
    objects
}

#[test]
fn no_handctl_identifier_is_a_canopen_object_of_any_node() {
    let canopen = canopen_objects();
    assert_eq!(canopen.len(), 5 + 12 * 127);
    let mut checked = 0;
    for node in NodeId::ALL {
        for kind in MessageKind::ALL {
            let id = kind.can_id(node);
            assert!(
                !canopen.contains_key(&id),
                "{kind:?} of node {node} at {id:#05x} is the {}",
                canopen[&id]
            );
            // Inside CiA 301's restricted CAN-IDs 0x001-0x07F and
            // 0x101-0x17F, where no CANopen object may be configured.
            assert!((0x001..=0x07F).contains(&id) || (0x101..=0x17F).contains(&id));
            checked += 1;
        }
    }
    assert_eq!(checked, 7 * MessageKind::COUNT);
}

#[test]
fn two_nodes_never_share_an_identifier_or_a_data_id() {
    let mut owner = BTreeMap::new();
    let mut data_ids = BTreeMap::new();
    for node in NodeId::ALL {
        for kind in MessageKind::ALL {
            if let Some(previous) = owner.insert(kind.can_id(node), (node, kind)) {
                panic!("{kind:?} of node {node} and {previous:?} share an identifier");
            }
            if let Some(previous) = data_ids.insert(kind.data_id(node), (node, kind)) {
                panic!("{kind:?} of node {node} and {previous:?} share a data ID");
            }
            assert_eq!(MessageKind::from_id(kind.can_id(node)), Some((kind, node)));
        }
    }
}

mod two_controllers {
    //! Two controllers (nodes 1 and 2), a CANopen node (5) and the
    //! simulator on one virtual bus: the simulator runs the built-in
    //! scenario against one node, then against the other. The node it
    //! drives answers exactly as it does alone (same frames digest); the
    //! other node accepts nothing and sends nothing but its heartbeats; the
    //! CANopen node takes no frame of theirs as its own, and its frames move
    //! neither controller.

    use handctl_core::CanFrame;
    use handctl_core::controller::ControllerConfig;
    use handctl_core::wire::{Message, MessageKind, NodeId};
    use handctl_host_sim::files::scenario::Scenario;
    use handctl_host_sim::runs::sim;
    use handctl_host_sim::target::Target;
    use handctl_host_sim::target::canopen::CanOpenNode;
    use handctl_host_sim::target::inproc::InProcess;
    use handctl_host_sim::target::qemu::{Qemu, QemuOptions, build_firmware};
    use handctl_host_sim::target::shared::{Sender, SharedBus};
    use handctl_tests::qemu_available;

    fn node(n: u8) -> NodeId {
        NodeId::new(n).unwrap()
    }

    fn controller(n: u8) -> InProcess {
        InProcess::new(ControllerConfig {
            node: node(n),
            ..ControllerConfig::default()
        })
    }

    /// The built-in scenario at `node` with the bus's nodes; its report.
    fn run_at(n: u8, nodes: Vec<&mut dyn Target>) -> (sim::Report, Vec<(Sender, CanFrame)>) {
        let scenario = Scenario::builtin().unwrap();
        let mut bus = SharedBus::new(nodes);
        let report = sim::run_at(node(n), &scenario, &mut bus, None, &mut |_, _| true).unwrap();
        (report, bus.traffic().to_vec())
    }

    /// The frames digest of the built-in scenario against node `n` alone.
    fn alone(n: u8) -> String {
        let scenario = Scenario::builtin().unwrap();
        let mut target = controller(n);
        let report = sim::run_at(node(n), &scenario, &mut target, None, &mut |_, _| true).unwrap();
        assert!(report.passed, "{}", report.summary());
        assert_eq!(report.foreign_frames, 0);
        report.frames_digest
    }

    /// What a bystander at `index` sent: only heartbeats of its own node.
    fn only_heartbeats(traffic: &[(Sender, CanFrame)], index: usize, n: u8) -> usize {
        let sent: Vec<_> = traffic
            .iter()
            .filter(|(sender, _)| *sender == Sender::Node(index))
            .collect();
        for (_, frame) in &sent {
            let (message, _) = Message::parse(frame, node(n)).unwrap();
            assert_eq!(
                message.kind(),
                MessageKind::Status,
                "node {n} sent {message:?}"
            );
        }
        sent.len()
    }

    fn check_canopen(canopen: &CanOpenNode) {
        assert!(canopen.seen() > 1000, "{} frames seen", canopen.seen());
        assert!(
            canopen.taken().is_empty(),
            "CANopen took {:?}",
            canopen.taken()
        );
    }

    #[test]
    fn in_process() {
        for (driven, bystander) in [(1u8, 2u8), (2, 1)] {
            let mut driven_node = controller(driven);
            let mut other = controller(bystander);
            let mut canopen = CanOpenNode::new(5);
            let (report, traffic) =
                run_at(driven, vec![&mut driven_node, &mut other, &mut canopen]);
            assert!(report.passed, "{}", report.summary());
            assert_eq!(
                report.frames_digest,
                alone(driven),
                "node {driven} answers as alone"
            );
            assert!(report.foreign_frames > 250, "{}", report.foreign_frames);
            let statistics = other.controller().statistics();
            assert_eq!(statistics.samples_accepted, 0);
            assert_eq!(statistics.frames_rejected, 0);
            assert_eq!(statistics.frames_ignored, statistics.frames_received);
            assert!(only_heartbeats(&traffic, 1, bystander) >= 39);
            let driven_statistics = driven_node.controller().statistics();
            assert_eq!(driven_statistics.frames_rejected, 0);
            check_canopen(&canopen);
        }
    }

    /// The firmware in QEMU as node 1, an in-process controller as node 2.
    #[test]
    fn with_the_firmware_as_node_1() {
        if !qemu_available() {
            return;
        }
        let elf = build_firmware().unwrap();
        for driven in [2u8, 1] {
            let mut firmware = Qemu::launch(&elf, &QemuOptions::default()).unwrap();
            let mut other = controller(2);
            let mut canopen = CanOpenNode::new(1);
            let (report, traffic) = run_at(driven, vec![&mut firmware, &mut other, &mut canopen]);
            drop(firmware);
            assert!(report.passed, "{}", report.summary());
            assert_eq!(
                report.frames_digest,
                alone(driven),
                "node {driven} answers as alone"
            );
            if driven == 2 {
                assert!(only_heartbeats(&traffic, 0, 1) >= 39);
            } else {
                assert!(only_heartbeats(&traffic, 1, 2) >= 39);
                assert_eq!(other.controller().statistics().samples_accepted, 0);
            }
            check_canopen(&canopen);
        }
    }
}
