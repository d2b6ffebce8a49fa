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

/// True when `qemu-system-arm` runs. Where it does not, says the test is
/// skipped, unless `HANDCTL_REQUIRE_QEMU=1` (set by `.ci/run`): then panics.
pub fn qemu_available() -> bool {
    let found = std::process::Command::new("qemu-system-arm")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        assert!(
            std::env::var("HANDCTL_REQUIRE_QEMU").as_deref() != Ok("1"),
            "HANDCTL_REQUIRE_QEMU=1 but qemu-system-arm is not installed"
        );
        eprintln!("skipped: qemu-system-arm not found (apt-get install -y qemu-system-arm)");
    }
    found
}
