//! Any sequence of frames and instants into the controller, as the
//! firmware feeds it: `receive` per frame, `poll` per step. It must never
//! panic and never exceed its outbox. Most frames are sealed with a valid
//! CRC and counter, so the fuzzer reaches the controller's states (modes,
//! calibration, profiles, grasps, plans) and not only the CRC check.
//!
//! Input: records of 10 bytes: byte 0 the milliseconds to advance (its
//! top bit: send the frame raw, unsealed), byte 1 which message kind,
//! byte 2 its counter (low nibble) and the length of a raw frame, bytes
//! 3-9 the payload after the CRC byte.
#![no_main]

use handctl_core::controller::{Controller, ControllerConfig, Outbox, RECOMMENDED_OUTBOX};
use handctl_core::e2e::{AliveCounter, protect};
use handctl_core::wire::MessageKind;
use handctl_core::{CanFrame, Instant};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut controller = Controller::new(ControllerConfig::default());
    let mut outbox = Outbox::<RECOMMENDED_OUTBOX>::new();
    let mut now_ms = 0u64;
    for record in data.chunks_exact(10) {
        let [step, kind, counter, payload @ ..] = record else {
            continue;
        };
        now_ms += u64::from(step & 0x7F);
        let kind = MessageKind::ALL[usize::from(*kind) % MessageKind::ALL.len()];
        let mut bytes = [0u8; 8];
        bytes[1..].copy_from_slice(payload);
        let frame = if step & 0x80 == 0 {
            let counter = AliveCounter::new(counter & 0x0F).unwrap_or_default();
            protect(
                kind.data_id(handctl_core::wire::NodeId::DEFAULT),
                counter,
                &mut bytes,
            );
            CanFrame::standard(kind.can_id(handctl_core::wire::NodeId::DEFAULT), &bytes)
        } else {
            let len = usize::from(counter >> 4).min(8);
            CanFrame::standard(
                kind.can_id(handctl_core::wire::NodeId::DEFAULT),
                &bytes[..len],
            )
        };
        let Some(frame) = frame else { continue };
        let at = Instant::from_millis(now_ms);
        outbox.clear();
        controller.receive(at, &frame, &mut outbox);
        controller.poll(at, &mut outbox);
        while controller.work(&mut outbox) {}
        assert!(outbox.as_slice().len() <= RECOMMENDED_OUTBOX);
    }
});
