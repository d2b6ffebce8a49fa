//! The CAN controller's error state, from its counters and flag.
//!
//! ISO 11898-1: a node is error-active while both error counters are below
//! 128, error-passive from 128 (it then signals errors recessively), and
//! bus-off when its transmit error counter passes 255 (the peripheral's
//! flag, bxCAN's `ESR.BOFF`, says so). A bus-off node rejoins after 128
//! occurrences of 11 recessive bits (bxCAN's automatic bus-off management,
//! `MCR.ABOM`, does this). [`BusMonitor`] turns successive readings into the
//! two transitions the controller is told of.

/// Error-active, error-passive or bus-off.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorState {
    /// Both counters below 128.
    Active,
    /// A counter at 128 or more, not bus-off.
    Passive,
    /// Off the bus.
    BusOff,
}

impl ErrorState {
    /// The state of `transmit_errors` and `receive_errors` with the
    /// peripheral's bus-off flag.
    pub const fn of(transmit_errors: u8, receive_errors: u8, bus_off: bool) -> ErrorState {
        if bus_off {
            ErrorState::BusOff
        } else if transmit_errors >= 128 || receive_errors >= 128 {
            ErrorState::Passive
        } else {
            ErrorState::Active
        }
    }
}

impl ErrorState {
    /// The state in bxCAN's error status register (`CAN_ESR`): the
    /// transmit error counter in bits 16-23, the receive error counter in
    /// bits 24-31, the bus-off flag in bit 2.
    pub const fn of_bxcan_esr(esr: u32) -> ErrorState {
        let [_, _, transmit_errors, receive_errors] = esr.to_le_bytes();
        ErrorState::of(transmit_errors, receive_errors, esr & (1 << 2) != 0)
    }
}

/// A change the controller must hear of (`Controller::transport`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BusChange {
    /// The node went bus-off.
    BusOff,
    /// It is back on the bus.
    Recovered,
}

/// The last state seen, and what a new reading changes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BusMonitor {
    state: ErrorState,
}

impl Default for BusMonitor {
    fn default() -> Self {
        Self::new()
    }
}

impl BusMonitor {
    /// Error-active, as after reset.
    pub const fn new() -> Self {
        BusMonitor {
            state: ErrorState::Active,
        }
    }

    /// The state last seen.
    pub const fn state(&self) -> ErrorState {
        self.state
    }

    /// A new reading: the bus-off it starts or the recovery it ends.
    pub fn update(&mut self, reading: ErrorState) -> Option<BusChange> {
        let before = core::mem::replace(&mut self.state, reading);
        match (before == ErrorState::BusOff, reading == ErrorState::BusOff) {
            (false, true) => Some(BusChange::BusOff),
            (true, false) => Some(BusChange::Recovered),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_states_follow_iso_11898_1() {
        assert_eq!(ErrorState::of(0, 0, false), ErrorState::Active);
        assert_eq!(ErrorState::of(127, 127, false), ErrorState::Active);
        assert_eq!(ErrorState::of(128, 0, false), ErrorState::Passive);
        assert_eq!(ErrorState::of(0, 200, false), ErrorState::Passive);
        assert_eq!(ErrorState::of(255, 0, true), ErrorState::BusOff);
        // The flag decides: a counter that wrapped past 255 reads low.
        assert_eq!(ErrorState::of(3, 0, true), ErrorState::BusOff);
    }

    #[test]
    fn the_bxcan_status_register_reads_as_its_fields() {
        // RM0390 (STM32F446) 30.9.2: REC 31:24, TEC 23:16, BOFF bit 2,
        // EPVF bit 1, EWGF bit 0.
        assert_eq!(ErrorState::of_bxcan_esr(0), ErrorState::Active);
        assert_eq!(ErrorState::of_bxcan_esr(0x007F_0001), ErrorState::Active);
        assert_eq!(ErrorState::of_bxcan_esr(0x0080_0003), ErrorState::Passive);
        assert_eq!(ErrorState::of_bxcan_esr(0x8000_0003), ErrorState::Passive);
        assert_eq!(ErrorState::of_bxcan_esr(0x00F8_0007), ErrorState::BusOff);
        // The error code bits (LEC, 6:4) change nothing.
        assert_eq!(ErrorState::of_bxcan_esr(0x0000_0070), ErrorState::Active);
    }

    #[test]
    fn only_entering_and_leaving_bus_off_are_changes() {
        let mut monitor = BusMonitor::new();
        let readings = [
            (ErrorState::Passive, None),
            (ErrorState::BusOff, Some(BusChange::BusOff)),
            (ErrorState::BusOff, None),
            (ErrorState::Passive, Some(BusChange::Recovered)),
            (ErrorState::Active, None),
            (ErrorState::BusOff, Some(BusChange::BusOff)),
            (ErrorState::Active, Some(BusChange::Recovered)),
        ];
        for (reading, change) in readings {
            assert_eq!(monitor.update(reading), change, "{reading:?}");
            assert_eq!(monitor.state(), reading);
        }
    }
}
