//! A panic handler that cannot be linked.
//!
//! The core promises not to panic, and the firmware is built to keep that
//! promise: the handler calls a function that exists nowhere. This board's
//! ELF holds the whole application (`handctl-app`, the core and its
//! models) and nothing else that could panic, so its link is the proof for
//! the application on every board. When the
//! optimiser proves every panic unreachable, the handler is removed and the
//! ELF links; if any panic path survives, the link fails with an undefined
//! reference to `handctl_firmware_has_a_reachable_panic`, naming the problem.

use core::panic::PanicInfo;

unsafe extern "C" {
    /// Deliberately undefined: see the module documentation.
    fn handctl_firmware_has_a_reachable_panic() -> !;
}

#[panic_handler]
fn panic(_info: &PanicInfo) -> ! {
    // SAFETY: never executed: a reachable call fails the link.
    unsafe { handctl_firmware_has_a_reachable_panic() }
}
