//! Board support for real CAN controllers, as pure functions.
//!
//! What a board with a CAN peripheral (bxCAN on an STM32F4, FDCAN in
//! classic mode on a G4 or H7) must compute before it writes a register,
//! kept out of the board so that the host tests it:
//!
//! * [`bit_timing`]: the prescaler and segments for a bit rate from the
//!   peripheral's clock, the sample point closest to CiA 301's 87.5 %, and
//!   bxCAN's `BTR` word.
//! * [`filters`]: mask filters that pass exactly the identifiers the
//!   controller accepts (`MessageKind::TO_CONTROLLER`), fewest first.
//! * [`bus_state`]: the error state (active, passive, bus-off) from the
//!   peripheral's counters and flag, and the transitions the controller is
//!   told of.
//! * [`store`]: the calibration record in wear-levelled flash
//!   (`sequential-storage`), safe against a power cut, as the core's
//!   `CalibrationStore`.
//!
//! `no_std`, no allocation, no `unsafe`; every fallible function returns a
//! small typed error. The register writes stay in the board's module
//! (`firmware/nucleo-f446re`), on the HAL.
#![no_std]
#![forbid(unsafe_code)]

pub mod bit_timing;
pub mod bus_state;
pub mod filters;
pub mod store;
