//! A target that writes every frame it passes, both directions, to a
//! candump log: `Logged::new(target, log)` logs any run without the run
//! knowing.
//!
//! A frame is stamped with the simulated instant the run last advanced the
//! target to (`Target::advance`): what the exoskeleton sends after an
//! advance, and what the controller answers before the next one.

use super::Target;
use crate::files::candump::FrameLog;
use crate::transport::TransportError;
use handctl_core::CanFrame;
use handctl_core::controller::TransportEvent;
use std::time::Duration;

/// `target`, with every frame in and out written to `log`.
pub struct Logged<'a> {
    target: &'a mut dyn Target,
    log: &'a mut FrameLog,
    at: Duration,
}

impl<'a> Logged<'a> {
    /// Logs what passes through `target` into `log`.
    pub fn new(target: &'a mut dyn Target, log: &'a mut FrameLog) -> Self {
        Logged {
            target,
            log,
            at: Duration::ZERO,
        }
    }
}

impl Target for Logged<'_> {
    fn name(&self) -> &'static str {
        self.target.name()
    }

    fn send(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
        self.log.record_at(self.at, frame);
        self.target.send(frame)
    }

    fn advance(&mut self, at: Duration) -> Result<(), TransportError> {
        self.at = self.at.max(at);
        self.target.advance(at)
    }

    fn sending_at(&mut self, at: Duration) {
        self.at = self.at.max(at);
        self.target.sending_at(at);
    }

    fn receive(&mut self, wait: Duration) -> Result<Option<CanFrame>, TransportError> {
        let frame = self.target.receive(wait)?;
        if let Some(frame) = &frame {
            self.log.record_at(self.at, frame);
        }
        Ok(frame)
    }

    fn response_timeout(&self) -> Duration {
        self.target.response_timeout()
    }

    fn transport(&mut self, at: Duration, event: TransportEvent) -> Result<(), TransportError> {
        self.target.transport(at, event)
    }
}
