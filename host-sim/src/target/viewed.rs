//! A target that logs every frame it passes, both directions, to a Rerun
//! recording ([`crate::view::View`]), stamped like [`super::logged`]'s: the
//! simulated instant the run last advanced the target to.

use super::Target;
use crate::transport::TransportError;
use crate::view::View;
use handctl_core::CanFrame;
use handctl_core::controller::TransportEvent;
use std::time::Duration;

/// `target`, with every frame in and out logged to `view`.
pub struct Viewed<'a> {
    target: &'a mut dyn Target,
    view: &'a mut View,
    at: Duration,
    /// The first error the recording met; the run goes on without it.
    pub error: Option<anyhow::Error>,
}

impl<'a> Viewed<'a> {
    /// Logs what passes through `target` into `view`.
    pub fn new(target: &'a mut dyn Target, view: &'a mut View) -> Self {
        Viewed {
            target,
            view,
            at: Duration::ZERO,
            error: None,
        }
    }

    fn record(&mut self, frame: &CanFrame) {
        if let Err(error) = self.view.frame(self.at, frame) {
            self.error.get_or_insert(error);
        }
    }
}

impl Target for Viewed<'_> {
    fn name(&self) -> &'static str {
        self.target.name()
    }

    fn send(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
        self.record(frame);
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
            self.record(frame);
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
