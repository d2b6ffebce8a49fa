//! Controller modes and the `ModeCommand` message, `0x0A0`.

use super::{E2ePayload, Error, Field};

/// What the controller does with its inputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Mode {
    /// Decode and supervise inputs, command nothing.
    Idle = 0,
    /// Mirror the exoskeleton: calibrated potentiometer angles become joint
    /// commands. The mode after reset.
    #[default]
    Exoskeleton = 1,
    /// Stream joint commands from radius profiles of the wrap model
    /// ([`super::ProfileCommand`]).
    Profile = 2,
}

impl Mode {
    /// The mode with wire code `code`, if any.
    pub const fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(Mode::Idle),
            1 => Some(Mode::Exoskeleton),
            2 => Some(Mode::Profile),
            _ => None,
        }
    }

    /// The wire code.
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// A lower-case name for logs and files.
    pub const fn name(self) -> &'static str {
        match self {
            Mode::Idle => "idle",
            Mode::Exoskeleton => "exoskeleton",
            Mode::Profile => "profile",
        }
    }
}

/// Asks the controller to switch mode.
///
/// Layout: byte 1 high nibble reserved; byte 2 the mode code; bytes 3..8
/// reserved (zero).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModeCommand {
    /// The requested mode.
    pub mode: Mode,
}

impl ModeCommand {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        payload.check_flags(0)?;
        let [code, rest @ ..] = payload.signals();
        if let Some(offset) = rest.iter().position(|&b| b != 0) {
            return Err(Error::ReservedBits {
                id: payload.id(),
                byte: 3 + offset as u8,
            });
        }
        let mode = Mode::from_code(code).ok_or(Error::OutOfRange {
            id: payload.id(),
            field: Field::Mode,
            raw: i32::from(code),
        })?;
        Ok(ModeCommand { mode })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        E2ePayload::with_signals(0, [self.mode.code(), 0, 0, 0, 0, 0])
    }
}
