//! Any byte stream into both ends of an SLCAN link: the adapter's
//! `DeviceLink` (line splitting, commands) and the host's `DeviceLine`
//! parser. Neither may panic; a frame parsed from a line encodes back to a
//! line that parses to the same frame.
#![no_main]

use handctl_core::slcan::{Command, DeviceLine, DeviceLink, MAX_LINE, encode_frame};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut link = DeviceLink::<MAX_LINE>::new();
    for &byte in data {
        let _ = link.feed(byte);
    }
    for line in data.split(|&b| b == b'\r') {
        let _ = DeviceLine::parse(line);
        if let Ok(Command::Transmit(frame)) = Command::parse(line) {
            let mut out = [0u8; MAX_LINE];
            let len = encode_frame(&frame, &mut out);
            let encoded = out.get(..len.saturating_sub(1)).unwrap_or(&[]);
            match Command::parse(encoded) {
                Ok(Command::Transmit(back)) => assert_eq!(back, frame),
                other => panic!("{frame:?} encoded as {encoded:?}: {other:?}"),
            }
        }
    }
});
