//! Settings over the bus: `SettingRequest` (host to controller) and
//! `SettingResponse` (controller to host), one setting per exchange.
//!
//! A request reads, writes or lists one setting by its key (a byte; the
//! keys, units and ranges are the controller's, `docs/protocol.md`), saves
//! every setting with the calibration, or restores the defaults. Every
//! request is answered by one response: the operation and key echoed, a
//! status (done, or why not), when a written value takes effect, and the
//! setting's value after the request.

use super::{E2ePayload, Error, Field};

/// What a [`SettingRequest`] asks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum SettingOp {
    /// The setting's value.
    Read = 0,
    /// Sets the setting to the request's value, if valid.
    Write = 1,
    /// Stores every setting with the calibration in the persistent store.
    Save = 2,
    /// Every setting back to its default (not stored until a save).
    Defaults = 3,
    /// The first setting whose key is above the request's: lists them all,
    /// from key 0. `Unknown` after the last.
    Next = 4,
}

impl SettingOp {
    /// The operation with wire code `code`.
    pub const fn from_code(code: u8) -> Option<Self> {
        Some(match code {
            0 => SettingOp::Read,
            1 => SettingOp::Write,
            2 => SettingOp::Save,
            3 => SettingOp::Defaults,
            4 => SettingOp::Next,
            _ => return None,
        })
    }

    /// The wire code.
    pub const fn code(self) -> u8 {
        self as u8
    }
}

/// How a request ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum SettingStatus {
    /// Done.
    Ok = 0,
    /// No setting has this key (a newer host's, or a typo): nothing changed.
    UnknownKey = 1,
    /// The value is outside the setting's range: nothing changed.
    OutOfRange = 2,
    /// The value contradicts another setting (a joint's lower limit above
    /// its upper one): nothing changed.
    Inconsistent = 3,
    /// The store refused the record: the stored settings are the old ones.
    StoreFailed = 4,
}

impl SettingStatus {
    /// The status with wire code `code`.
    pub const fn from_code(code: u8) -> Option<Self> {
        Some(match code {
            0 => SettingStatus::Ok,
            1 => SettingStatus::UnknownKey,
            2 => SettingStatus::OutOfRange,
            3 => SettingStatus::Inconsistent,
            4 => SettingStatus::StoreFailed,
            _ => return None,
        })
    }

    /// A lower-case name for tools.
    pub const fn name(self) -> &'static str {
        match self {
            SettingStatus::Ok => "ok",
            SettingStatus::UnknownKey => "unknown-key",
            SettingStatus::OutOfRange => "out-of-range",
            SettingStatus::Inconsistent => "inconsistent",
            SettingStatus::StoreFailed => "store-failed",
        }
    }
}

/// When a setting's value takes effect.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum SettingEffect {
    /// It is in effect.
    Now = 0,
    /// At the end of the grasp or plan in progress (never in the middle of
    /// one).
    AfterGrasp = 1,
    /// At the next start, from the store: save it first (node ID, bit
    /// rate).
    NextBoot = 2,
}

impl SettingEffect {
    /// The effect with wire code `code`.
    pub const fn from_code(code: u8) -> Option<Self> {
        Some(match code {
            0 => SettingEffect::Now,
            1 => SettingEffect::AfterGrasp,
            2 => SettingEffect::NextBoot,
            _ => return None,
        })
    }
}

/// Reads, writes, lists, saves or resets settings.
///
/// Layout: byte 1 high nibble the operation ([`SettingOp`]); byte 2 the
/// key; bytes 3-6 the value (i32 LE; zero unless writing); byte 7 reserved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SettingRequest {
    /// What is asked.
    pub op: SettingOp,
    /// The setting (for `Next`, the key before the one wanted).
    pub key: u8,
    /// The value to write.
    pub value: i32,
}

impl SettingRequest {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let op = SettingOp::from_code(payload.flags()).ok_or(Error::OutOfRange {
            id: payload.id(),
            field: Field::SettingOp,
            raw: i32::from(payload.flags()),
        })?;
        let [key, v0, v1, v2, v3, reserved] = payload.signals();
        if reserved != 0 {
            return Err(Error::ReservedBits {
                id: payload.id(),
                byte: 7,
            });
        }
        Ok(SettingRequest {
            op,
            key,
            value: i32::from_le_bytes([v0, v1, v2, v3]),
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let [v0, v1, v2, v3] = self.value.to_le_bytes();
        E2ePayload::with_signals(self.op.code(), [self.key, v0, v1, v2, v3, 0])
    }
}

/// The answer to one [`SettingRequest`].
///
/// Layout: byte 1 high nibble the status ([`SettingStatus`]); byte 2 the
/// operation (bits 0-3) and the effect (bits 4-7, [`SettingEffect`]);
/// byte 3 the key; bytes 4-7 the setting's value after the request (i32 LE;
/// zero for an unknown key, a save or a reset).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SettingResponse {
    /// How it ended.
    pub status: SettingStatus,
    /// The operation answered.
    pub op: SettingOp,
    /// When the value takes effect.
    pub effect: SettingEffect,
    /// The setting.
    pub key: u8,
    /// Its value now.
    pub value: i32,
}

impl SettingResponse {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let out_of_range = |field, raw: u8| Error::OutOfRange {
            id: payload.id(),
            field,
            raw: i32::from(raw),
        };
        let status = SettingStatus::from_code(payload.flags())
            .ok_or(out_of_range(Field::SettingStatus, payload.flags()))?;
        let [codes, key, v0, v1, v2, v3] = payload.signals();
        let op = SettingOp::from_code(codes & 0x0F)
            .ok_or(out_of_range(Field::SettingOp, codes & 0x0F))?;
        let effect = SettingEffect::from_code(codes >> 4)
            .ok_or(out_of_range(Field::SettingEffect, codes >> 4))?;
        Ok(SettingResponse {
            status,
            op,
            effect,
            key,
            value: i32::from_le_bytes([v0, v1, v2, v3]),
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let [v0, v1, v2, v3] = self.value.to_le_bytes();
        let codes = self.op.code() | ((self.effect as u8) << 4);
        E2ePayload::with_signals(self.status as u8, [codes, self.key, v0, v1, v2, v3])
    }
}
