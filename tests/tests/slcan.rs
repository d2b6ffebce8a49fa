//! Property tests of the SLCAN codec and the device link.

use handctl_core::CanFrame;
use handctl_core::slcan::{
    Command, DeviceLine, DeviceLink, LineBuffer, LineEvent, MAX_LINE, Reply, encode_frame,
};
use proptest::prelude::*;

fn any_frame() -> impl Strategy<Value = CanFrame> {
    prop_oneof![
        (0u16..0x800, proptest::collection::vec(any::<u8>(), 0..=8))
            .prop_map(|(id, data)| CanFrame::standard(id, &data).unwrap()),
        (
            0u32..0x2000_0000,
            proptest::collection::vec(any::<u8>(), 0..=8)
        )
            .prop_map(|(id, data)| CanFrame::extended(id, &data).unwrap()),
        (0u16..0x800, 0u8..=8).prop_map(|(id, dlc)| {
            CanFrame::remote(
                embedded_can::Id::Standard(embedded_can::StandardId::new(id).unwrap()),
                dlc,
            )
            .unwrap()
        }),
    ]
}

proptest! {
    #[test]
    fn every_frame_round_trips_through_a_line(frame in any_frame()) {
        let mut line = [0u8; MAX_LINE];
        let len = encode_frame(&frame, &mut line);
        prop_assert_eq!(line[len - 1], b'\r');
        prop_assert_eq!(Command::parse(&line[..len - 1]), Ok(Command::Transmit(frame)));
        prop_assert_eq!(DeviceLine::parse(&line[..len - 1]), Ok(DeviceLine::Frame(frame)));
    }

    #[test]
    fn arbitrary_bytes_never_panic_the_codec(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        let _ = Command::parse(&bytes);
        let _ = DeviceLine::parse(&bytes);
        let mut lines = LineBuffer::<MAX_LINE>::new();
        let mut link: DeviceLink = DeviceLink::new();
        for &b in &bytes {
            if let Some(LineEvent::Line(line)) = lines.push(b) {
                prop_assert!(line.len() <= MAX_LINE);
            }
            let _ = link.feed(b);
        }
    }

    /// Printable garbage sent to an open device gets an error reply, never
    /// a frame, unless it is a valid frame line.
    #[test]
    fn the_device_answers_every_line(text in "[ -~]{0,30}") {
        let mut link: DeviceLink = DeviceLink::new();
        for &b in b"O\r" {
            let _ = link.feed(b);
        }
        let mut actions = Vec::new();
        for &b in text.as_bytes().iter().chain(b"\r") {
            if let Some(action) = link.feed(b) {
                actions.push(action);
            }
        }
        prop_assert_eq!(actions.len(), 1);
        let action = actions[0];
        let parsed = Command::parse(text.as_bytes());
        match parsed {
            Ok(Command::Transmit(frame)) => prop_assert_eq!(action.frame, Some(frame)),
            Err(_) => prop_assert_eq!(action.reply, Reply::Error),
            Ok(_) => prop_assert_eq!(action.frame, None),
        }
    }
}
