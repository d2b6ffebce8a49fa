//! The stack's high-water mark, by painting.
//!
//! At reset, before anything else runs, [`paint`] fills the free stack (from
//! the end of the static data up to a little below the current stack
//! pointer) with [`PAINT`]. [`high_water`] later finds the lowest word that
//! no longer holds the pattern: the stack has reached at least that deep.
//! Painting costs one pass over the stack at boot; reading it back, one
//! scan up to the deepest use, done only when the host asks for the
//! footprint (`CostRequest`, report).

/// The pattern of a never-used stack word.
const PAINT: u32 = 0xA5C3_5A3C;

/// Bytes below the stack pointer that `paint` leaves alone: its own frame.
const MARGIN: usize = 64;

unsafe extern "C" {
    /// The first byte of RAM (cortex-m-rt's `link.x`, from `memory.x`).
    static _ram_start: u32;
    /// The first byte above the static data (`.data`, `.bss`, `.uninit`):
    /// the stack's lowest address (cortex-m-rt's `link.x`).
    static _stack_end: u32;
    /// The initial stack pointer: the stack's top.
    static _stack_start: u32;
}

fn stack_end() -> usize {
    // Only the symbol's address is taken, never its value.
    core::ptr::addr_of!(_stack_end) as usize
}

fn ram_start() -> usize {
    // As above.
    core::ptr::addr_of!(_ram_start) as usize
}

fn stack_start() -> usize {
    // As above.
    core::ptr::addr_of!(_stack_start) as usize
}

/// The stack's size, bytes.
pub fn size() -> usize {
    stack_start() - stack_end()
}

/// Statically allocated RAM, bytes: everything below the stack.
pub fn static_ram() -> usize {
    stack_end() - ram_start()
}

/// Paints the unused stack. Call first thing in `main`.
#[inline(never)]
pub fn paint() {
    let sp = cortex_m::register::msp::read() as usize;
    let mut word = stack_end();
    while word + 4 <= sp - MARGIN {
        // SAFETY: `[stack_end, sp - MARGIN)` is stack below every live
        // frame (this function's own lies above `sp - MARGIN`); nothing
        // reads it before it is written by a deeper call.
        unsafe { core::ptr::write_volatile(word as *mut u32, PAINT) };
        word += 4;
    }
}

/// The deepest stack use since reset, bytes.
pub fn high_water() -> usize {
    let mut word = stack_end();
    let top = stack_start();
    while word < top {
        // SAFETY: an aligned word of the stack region, read only.
        if unsafe { core::ptr::read_volatile(word as *const u32) } != PAINT {
            break;
        }
        word += 4;
    }
    top - word
}
