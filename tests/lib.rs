//! Shared helpers of the integration tests.

use handctl_core::CanFrame;
use handctl_core::e2e::{self, AliveCounter};
use handctl_core::wire::MessageKind;

/// A frame of `kind` with `payload`, CRC and counter recomputed, so a test
/// can build frames that pass the CRC but break another rule.
pub fn sealed(kind: MessageKind, counter: u8, mut payload: [u8; 8]) -> CanFrame {
    e2e::protect(
        kind.data_id(),
        AliveCounter::from_low_nibble(counter),
        &mut payload,
    );
    CanFrame::standard(kind.can_id(), &payload).expect("catalogue identifiers are 11-bit")
}

/// The repository root.
pub fn repository_root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}
