//! The hand controller's application, for any board: the control loop and
//! the controller's construction, on a board's capabilities.
//!
//! The loop is the whole program: read the clock, hand every received CAN
//! frame to the controller, run its timers, send what it produced, save a
//! calibration the controller asks to keep, feed the watchdog after each
//! completed pass, sleep until the controller's next deadline. No heap, no
//! interrupts, no global state: a board's binary puts the controller, its
//! outbox and its parts in `cortex_m::singleton!`s (static memory, handed
//! over once), so the stack keeps its budget for the solvers, and calls
//! [`run`].
//!
//! The capabilities a board provides, one trait each, are in
//! [`capabilities`]; [`stack`] measures the stack by painting it (any
//! cortex-m-rt board). Each board's binary brings its panic handler: the
//! emulated board's cannot be linked, so its ELF proves that no panic is
//! reachable from the application; the F446's resets the chip, because its
//! flash store and HAL keep a few asserts of their own (docs/board.md). The
//! boards: `firmware/mps2-an386` (QEMU, SLCAN over its UART, the HIL rig and
//! the instruction-count bench) and `firmware/nucleo-f446re` (STM32F446RE,
//! bxCAN).
#![no_std]

pub mod capabilities;
pub mod stack;

use capabilities::{BusEvents, CycleCount, Monotonic, Sleep, Watchdog};
use core::mem::MaybeUninit;
use embedded_can::nb::Can;
use handctl_core::CanFrame;
use handctl_core::acquisition::{CalibrationRecord, CalibrationStore, RECORD_LEN};
use handctl_core::controller::{Boot, Controller, ControllerConfig, Outbox};
use handctl_core::settings::Settings;
use handctl_core::wire::{Footprint, NodeId, SettingEffect};

/// The controller's node ID on the bus (1 to 7) without a stored setting,
/// from `HANDCTL_NODE_ID` at build time (`HANDCTL_NODE_ID=2 cargo build
/// --release`); node 1 unless set. A build with another value fails here,
/// at compile time.
pub const NODE: NodeId = node_id(option_env!("HANDCTL_NODE_ID"));

const fn node_id(text: Option<&str>) -> NodeId {
    let Some(text) = text else {
        return NodeId::DEFAULT;
    };
    let node = match text.as_bytes() {
        [digit] if digit.is_ascii_digit() => NodeId::new(*digit - b'0'),
        _ => None,
    };
    match node {
        Some(node) => node,
        None => panic!("HANDCTL_NODE_ID: a node ID from 1 to 7"),
    }
}

/// The CAN bit rate in kbit/s without a stored setting, from
/// `HANDCTL_CAN_BITRATE` (bit/s) at build time: 500 unless set; one of 125,
/// 250, 500 and 1000, or the build fails here.
pub const BITRATE_KBIT: u16 = bitrate_kbit(option_env!("HANDCTL_CAN_BITRATE"));

const fn bitrate_kbit(text: Option<&str>) -> u16 {
    let Some(text) = text else {
        return 500;
    };
    let bytes = text.as_bytes();
    let mut value: u32 = 0;
    let mut i = 0;
    while i < bytes.len() {
        let digit = bytes[i];
        if !digit.is_ascii_digit() || value > 10_000_000 {
            panic!("HANDCTL_CAN_BITRATE: 125000, 250000, 500000 or 1000000");
        }
        value = value * 10 + (digit - b'0') as u32;
        i += 1;
    }
    match value {
        125_000 => 125,
        250_000 => 250,
        500_000 => 500,
        1_000_000 => 1000,
        _ => panic!("HANDCTL_CAN_BITRATE: 125000, 250000, 500000 or 1000000"),
    }
}

/// A board's parts, each by the capability the loop uses it for.
pub struct Parts<'a, C, W, P, S, D> {
    /// Time since boot, and the cycle counter of the cost meter.
    pub clock: &'a mut C,
    /// Waiting for the next deadline or a frame.
    pub sleep: &'a mut W,
    /// The CAN port, with its bus events.
    pub can: &'a mut P,
    /// The calibration store.
    pub store: &'a mut S,
    /// The watchdog, fed after every completed pass of the loop.
    pub watchdog: &'a mut D,
}

/// Puts a board, the controller with the stored calibration and the
/// outbox in their `cortex_m::singleton!`s, inside a function returning
/// `Option` (`None` if one was taken before):
/// `let (board, controller, outbox) = handctl_app::singletons!(Board = board, watchdog_reset);`.
/// The board is a struct whose fields are named after the capabilities
/// (`clock`, `sleep`, `can`, `store`, `watchdog`), as [`run_board!`] takes
/// them.
#[macro_export]
macro_rules! singletons {
    ($board_type:ty = $board:expr, $watchdog_reset:expr) => {{
        use $crate::capabilities::CycleCount as _;
        let board = ::cortex_m::singleton!(: $board_type = $board)?;
        let counter = board.clock.cycle_counter();
        // The controller is built in its static memory, not on the stack
        // and then moved there: its singleton is uninitialised memory.
        let controller = $crate::fresh_controller(
            ::cortex_m::singleton!(
                : ::core::mem::MaybeUninit<::handctl_core::controller::Controller> =
                    ::core::mem::MaybeUninit::uninit()
            )?,
            &mut board.store,
            counter,
            $watchdog_reset,
        );
        let outbox = ::cortex_m::singleton!(
            : ::handctl_core::controller::Outbox<{ ::handctl_core::controller::RECOMMENDED_OUTBOX }> =
                ::handctl_core::controller::Outbox::new()
        )?;
        (board, controller, outbox)
    }};
}

/// Runs the loop ([`run`]) on a board struct whose fields are named after
/// the capabilities, each handed over by the capability it is.
#[macro_export]
macro_rules! run_board {
    ($board:expr, $controller:expr, $outbox:expr) => {{
        let board = $board;
        $crate::run(
            $crate::Parts {
                clock: &mut board.clock,
                sleep: &mut board.sleep,
                can: &mut board.can,
                store: &mut board.store,
                watchdog: &mut board.watchdog,
            },
            $controller,
            $outbox,
        )
    }};
}

/// The control loop, for any board's parts.
pub fn run<C, W, P, S, D, const N: usize>(
    parts: Parts<'_, C, W, P, S, D>,
    controller: &mut Controller,
    outbox: &mut Outbox<N>,
) -> !
where
    C: Monotonic + CycleCount,
    W: Sleep,
    P: Can<Frame = CanFrame> + BusEvents,
    S: CalibrationStore,
    D: Watchdog,
{
    let Parts {
        clock,
        sleep,
        can,
        store,
        watchdog,
    } = parts;
    loop {
        let mut busy = false;
        // Each frame at the instant it is taken: the port may move the clock
        // (the emulated board's virtual time moves at a step's first line).
        while let Ok(frame) = can.receive() {
            transport_events(clock, can, store, controller, outbox);
            let now = now(clock, store, controller);
            controller.receive(now, &frame, outbox);
            flush(can, outbox);
            busy = true;
        }
        transport_events(clock, can, store, controller, outbox);
        let now = now(clock, store, controller);
        controller.poll(now, outbox);
        flush(can, outbox);
        // Background work (a plan being computed) in the idle time, a slice
        // at a time, until the period's share is done or a frame waits.
        while controller.has_work() && !can.frame_waiting() {
            controller.work(outbox);
            flush(can, outbox);
        }
        busy |= controller.has_work();
        if let Some(record) = controller.take_pending_save() {
            // A failed write leaves the old record; the next save retries.
            let stored = store.save(&record.emit()).is_ok();
            controller.save_done(stored, outbox);
            flush(can, outbox);
        }
        if controller.take_footprint_request() {
            let footprint = Footprint {
                stack_peak: saturate(stack::high_water()),
                stack_size: saturate(stack::size()),
                static_ram: saturate(stack::static_ram()),
            };
            controller.report_footprint(footprint, outbox);
            flush(can, outbox);
        }
        // Every frame taken and every deadline served: the loop is alive.
        watchdog.feed();
        if !busy {
            // Asleep until the controller's next deadline or a frame.
            let now = clock.now();
            sleep.sleep_until(now, controller.poll_at(now));
        }
    }
}

/// Hands the port's bus events to the controller, in order.
fn transport_events<C, P, S, const N: usize>(
    clock: &mut C,
    can: &mut P,
    store: &mut S,
    controller: &mut Controller,
    outbox: &mut Outbox<N>,
) where
    C: Monotonic + CycleCount,
    P: Can<Frame = CanFrame> + BusEvents,
    S: CalibrationStore,
{
    while let Some(event) = can.transport_event() {
        let now = now(clock, store, controller);
        controller.transport(now, event, outbox);
        flush(can, outbox);
    }
}

/// The clock's reading. When the board has replaced its clock, the
/// controller starts afresh on the new one first.
fn now<C, S>(clock: &mut C, store: &mut S, controller: &mut Controller) -> handctl_core::Instant
where
    C: Monotonic + CycleCount,
    S: CalibrationStore,
{
    if clock.replaced() {
        restart(controller, store, clock.cycle_counter());
    }
    clock.now()
}

/// The controller started afresh with the stored calibration and settings,
/// in place ([`Controller::restart`]: no second controller on the stack).
/// Not inlined, so that its temporaries (a `ControllerConfig` and the
/// record, about 3 KiB) leave the stack at once.
#[inline(never)]
fn restart<S: CalibrationStore>(
    controller: &mut Controller,
    store: &mut S,
    counter: handctl_core::cost::CycleCounter,
) {
    // A restart on the emulated board's new clock is no reset of the chip.
    controller.restart(boot_config(store, false));
    controller.set_cycle_counter(counter);
}

/// The controller with the stored calibration and settings, metered by
/// `counter`: the one construction of the start and of a restart. Without a
/// valid record, node [`NODE`] at [`BITRATE_KBIT`] with the default
/// settings; in a store that survives power-off, the nominal calibration
/// then, and heartbeats that say `UNCALIBRATED` until a calibration is
/// applied. After a reset by the watchdog (`watchdog_reset`, from the
/// board's reset flags) they say `WATCHDOG_RESET` for a second.
///
/// Built in `slot`, the controller's static memory: built on the stack and
/// moved there, it took its whole size (8.5 KiB) of the stack at the start,
/// beside the configuration's construction.
#[inline(never)]
pub fn fresh_controller<'s, S: CalibrationStore>(
    slot: &'s mut MaybeUninit<Controller>,
    store: &mut S,
    counter: handctl_core::cost::CycleCounter,
    watchdog_reset: bool,
) -> &'s mut Controller {
    let controller = slot.write(Controller::new(boot_config(store, watchdog_reset)));
    controller.set_cycle_counter(counter);
    controller
}

/// The configuration of a start: the build's node and bit rate and the
/// defaults, with the stored calibration and settings applied.
#[inline(never)]
fn boot_config<S: CalibrationStore>(store: &mut S, watchdog_reset: bool) -> ControllerConfig {
    let mut config = ControllerConfig {
        node: NODE,
        bitrate_kbit: BITRATE_KBIT,
        boot: Boot {
            uncalibrated: false,
            watchdog_reset,
        },
        ..ControllerConfig::default()
    };
    if !restore(store, &mut config) {
        config.boot.uncalibrated = store.survives_power_off();
    }
    config
}

/// Every effect: at a start, every stored setting is applied.
const ALL_EFFECTS: [SettingEffect; 3] = [
    SettingEffect::Now,
    SettingEffect::AfterGrasp,
    SettingEffect::NextBoot,
];

/// The stored calibration and settings applied to `config`; false, and
/// `config` unchanged, when the store is empty, its record is corrupt or it
/// cannot be read (never garbage). The settings the record does not hold
/// stay `config`'s. Not inlined: its buffer leaves the stack before the
/// controller is built.
#[inline(never)]
pub fn restore<S: CalibrationStore>(store: &mut S, config: &mut ControllerConfig) -> bool {
    let mut bytes = [0u8; RECORD_LEN];
    if !matches!(store.load(&mut bytes), Ok(true)) {
        return false;
    }
    let mut record = CalibrationRecord {
        calibration: config.calibration,
        settings: Settings::of(config),
    };
    if record.parse_into(&bytes).is_err() {
        return false;
    }
    config.calibration = record.calibration;
    record.settings.apply(config, &ALL_EFFECTS);
    true
}

fn flush<P: Can<Frame = CanFrame>, const N: usize>(can: &mut P, outbox: &mut Outbox<N>) {
    for frame in outbox.as_slice() {
        // A port whose transmit fails has lost its bus; the controller's
        // next heartbeat will report what it can. Nothing to retry here.
        let _ = nb::block!(can.transmit(frame));
    }
    outbox.clear();
}

fn saturate(bytes: usize) -> u16 {
    u16::try_from(bytes).unwrap_or(u16::MAX)
}

/// Stops: the board could not be brought up.
pub fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}
