//! Fault reporting: the active fault flags, the `Fault` frames, and the
//! rule that the first of each code between two heartbeats is sent.

use super::Controller;
use super::outbox::Outbox;
use crate::wire::{Fault, FaultCode, FaultFlags, MessageKind};

impl Controller {
    /// Active faults: the stale and channel conditions plus those seen
    /// since the last heartbeat.
    pub fn faults(&self) -> FaultFlags {
        let mut flags = self.reported;
        if self.mode.stale() {
            flags = flags.union(FaultFlags::INPUT_STALE);
        }
        if self.channel_faults.iter().any(Option::is_some) {
            flags = flags.union(FaultFlags::CHANNEL);
        }
        if self.tracking_failures_reported {
            flags = flags.union(FaultFlags::TRACKING_HELD);
        }
        if self.input_invalid {
            flags = flags.union(FaultFlags::INPUT_INVALID);
        }
        if self.uncalibrated {
            flags = flags.union(FaultFlags::UNCALIBRATED);
        }
        if self.watchdog_heartbeats > 0 {
            flags = flags.union(FaultFlags::WATCHDOG_RESET);
        }
        flags
    }

    /// Counts a refused command from `source` and reports the first
    /// refusal between two heartbeats.
    pub(super) fn reject_command_from<const N: usize>(
        &mut self,
        source: MessageKind,
        detail: u8,
        outbox: &mut Outbox<N>,
    ) {
        self.statistics.frames_rejected = self.statistics.frames_rejected.wrapping_add(1);
        self.reported = self.reported.union(FaultFlags::COMMAND_REJECTED);
        let code_bit = 1u16 << FaultCode::CommandRejected.index();
        if self.reported_codes & code_bit == 0 {
            self.reported_codes |= code_bit;
            self.send_fault(
                FaultCode::CommandRejected,
                detail,
                source.can_id(self.config.node),
                outbox,
            );
        }
    }

    /// Sends a `Fault` frame; its register is the active flags.
    pub(super) fn send_fault<const N: usize>(
        &mut self,
        code: FaultCode,
        detail: u8,
        source_id: u16,
        outbox: &mut Outbox<N>,
    ) {
        let fault = Fault {
            code,
            register: self.faults().bits() as u8,
            detail,
            source_id,
        };
        self.send(&fault.into(), outbox);
    }
}
