//! Any classic CAN frame into the wire decoders: `Message::parse` and the
//! stateful `Decoder` (counter supervision) must answer, never panic, and
//! a message that parses must emit the same payload back.
//!
//! Input: two bytes of identifier (11 bits used), one of length (mod 9),
//! then the data; the rest of the input is further frames for the decoder.
#![no_main]

use handctl_core::CanFrame;
use handctl_core::e2e::AliveCounter;
use handctl_core::wire::{Decoder, Message};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut decoder = Decoder::new(handctl_core::wire::NodeId::DEFAULT, 3);
    let mut rest = data;
    while let [lo, hi, len, tail @ ..] = rest {
        let id = u16::from_le_bytes([*lo, *hi]) & 0x7FF;
        let len = usize::from(*len % 9).min(tail.len());
        let (payload, next) = tail.split_at(len);
        rest = next;
        let Some(frame) = CanFrame::standard(id, payload) else {
            continue;
        };
        let _ = decoder.decode(&frame);
        if let Ok((message, counter)) = Message::parse(&frame, handctl_core::wire::NodeId::DEFAULT)
        {
            // What parses re-emits bit for bit (the CRC and the counter
            // included), and parses again to the same message.
            let again = message.emit(handctl_core::wire::NodeId::DEFAULT, counter);
            assert_eq!(again.data(), frame.data(), "{message:?}");
            assert_eq!(
                Message::parse(&again, handctl_core::wire::NodeId::DEFAULT).ok(),
                Some((message, counter))
            );
            let _ = AliveCounter::new(counter.value());
        }
    }
});
