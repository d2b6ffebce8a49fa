//! The way out: frames encoded into the caller's outbox, and the
//! transport's bus-off and recovery.

use super::Controller;
use super::outbox::{CapacityError, Outbox};
use crate::CanFrame;
use crate::cost::Stage;
use crate::time::Instant;
use crate::wire::{FaultCode, FaultFlags, Message};

/// What the transport under the controller reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransportEvent {
    /// Bus-off: the CAN controller has left the bus.
    BusOff,
    /// Back on the bus.
    Recovered,
}

impl Controller {
    /// The transport's state changed at `now` (the firmware's CAN driver,
    /// the simulator's bus). On [`TransportEvent::BusOff`] the frames
    /// queued in `outbox` are dropped (stale by any recovery) and nothing is
    /// queued until [`TransportEvent::Recovered`], which sends one
    /// `bus-off` fault and sets [`FaultFlags::BUS_OFF`] in the next
    /// heartbeat, and sends the heartbeat at once. Input keeps being read:
    /// the held posture and the stale timer go on as they would.
    pub fn transport<const N: usize>(
        &mut self,
        now: Instant,
        event: TransportEvent,
        outbox: &mut Outbox<N>,
    ) {
        match event {
            TransportEvent::BusOff => {
                let dropped = u32::try_from(outbox.as_slice().len()).unwrap_or(u32::MAX);
                self.statistics.frames_dropped =
                    self.statistics.frames_dropped.wrapping_add(dropped);
                outbox.clear();
                self.bus_off = true;
            }
            TransportEvent::Recovered => {
                if core::mem::take(&mut self.bus_off) {
                    self.reported = self.reported.union(FaultFlags::BUS_OFF);
                    self.send_fault(FaultCode::BusOff, 0, 0, outbox);
                    self.next_heartbeat_at = Some(now);
                }
            }
        }
    }

    /// Encodes and queues `message`; false when the outbox was full.
    pub(super) fn send<const N: usize>(
        &mut self,
        message: &Message,
        outbox: &mut Outbox<N>,
    ) -> bool {
        let encode = self.meter.start();
        let frame = self.encoder.encode(message);
        self.meter.stop(Stage::Encode, encode);
        self.push(frame, outbox)
    }

    fn push<const N: usize>(&mut self, frame: CanFrame, outbox: &mut Outbox<N>) -> bool {
        if self.bus_off {
            // Nothing can go out; by the recovery it would be stale.
            self.statistics.frames_dropped = self.statistics.frames_dropped.wrapping_add(1);
            return false;
        }
        match outbox.push(frame) {
            Ok(()) => {
                self.statistics.frames_sent = self.statistics.frames_sent.wrapping_add(1);
                true
            }
            Err(CapacityError(_dropped)) => {
                self.statistics.frames_dropped = self.statistics.frames_dropped.wrapping_add(1);
                self.overflowed = self.overflowed.saturating_add(1);
                self.reported = self.reported.union(FaultFlags::TX_OVERFLOW);
                false
            }
        }
    }

    /// After frames were refused by a full outbox: a `tx-overflow` fault
    /// frame (detail: how many, at most 255) as soon as the outbox the
    /// caller flushed has room, so the loss is on the bus, not only in a
    /// flag.
    pub(super) fn report_overflow<const N: usize>(&mut self, outbox: &mut Outbox<N>) {
        if self.overflowed != 0 {
            self.send_overflow_fault(outbox);
        }
    }

    #[inline(never)]
    fn send_overflow_fault<const N: usize>(&mut self, outbox: &mut Outbox<N>) {
        if outbox.len() >= N || self.bus_off {
            return;
        }
        let dropped = u8::try_from(self.overflowed).unwrap_or(u8::MAX);
        self.overflowed = 0;
        self.send_fault(FaultCode::TxOverflow, dropped, 0, outbox);
    }
}
