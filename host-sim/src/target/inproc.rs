//! The controller in this process, behind the in-process bus.

use super::Target;
use crate::transport::{TransportError, virtual_bus};
use embedded_can::nb::Can;
use handctl_core::acquisition::{CalibrationStore, RamStore};
use handctl_core::controller::{Controller, ControllerConfig, Outbox, RECOMMENDED_OUTBOX};
use handctl_core::{CanFrame, Instant};
use std::time::Duration;

/// A controller stepped on simulated time: every [`Target::advance`] is one
/// step at its instant, as the firmware's loop runs one: each frame the bus
/// delivered since the last step received and its answers sent, then the
/// timers run.
pub struct InProcess {
    host: virtual_bus::Endpoint,
    device: virtual_bus::Endpoint,
    controller: Controller,
    outbox: Outbox<RECOMMENDED_OUTBOX>,
    store: RamStore,
}

/// What a board's loop does after each call: the record a save asked for
/// written to `store`, and the save answered.
pub fn serve_save<const N: usize>(
    controller: &mut Controller,
    store: &mut RamStore,
    outbox: &mut Outbox<N>,
) {
    if let Some(record) = controller.take_pending_save() {
        let stored = store.save(&record.emit()).is_ok();
        controller.save_done(stored, outbox);
    }
}

impl InProcess {
    /// A fresh controller with `config`.
    pub fn new(config: ControllerConfig) -> Self {
        let (host, device) = virtual_bus::pair();
        InProcess {
            host,
            device,
            controller: Controller::new(config),
            outbox: Outbox::new(),
            store: RamStore::new(),
        }
    }

    /// The controller's store (a RAM one, as the emulated board's).
    pub fn store(&self) -> &RamStore {
        &self.store
    }

    /// The outbox onto the bus, as the firmware's loop flushes it.
    fn flush(&mut self) -> Result<(), TransportError> {
        serve_save(&mut self.controller, &mut self.store, &mut self.outbox);
        for frame in self.outbox.as_slice() {
            self.device.transmit(frame).map_err(nb_error)?;
        }
        self.outbox.clear();
        Ok(())
    }

    /// The controller, for inspection.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }
}

impl Target for InProcess {
    fn name(&self) -> &'static str {
        "inproc"
    }

    fn send(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
        self.host.transmit(frame).map_err(nb_error)?;
        Ok(())
    }

    fn advance(&mut self, at: Duration) -> Result<(), TransportError> {
        let now = Instant::from_micros(at.as_micros() as u64);
        for frame in self.device.drain() {
            self.outbox.clear();
            self.controller.receive(now, &frame, &mut self.outbox);
            self.flush()?;
        }
        self.outbox.clear();
        self.controller.poll(now, &mut self.outbox);
        self.flush()?;
        // The period's background work (a plan being computed) in the
        // step, slice by slice, as the firmware's loop does in the idle time.
        while self.controller.has_work() {
            self.outbox.clear();
            self.controller.work(&mut self.outbox);
            self.flush()?;
        }
        Ok(())
    }

    fn receive(&mut self, _wait: Duration) -> Result<Option<CanFrame>, TransportError> {
        match self.host.receive() {
            Ok(frame) => Ok(Some(frame)),
            Err(nb::Error::WouldBlock) => Ok(None),
            Err(nb::Error::Other(error)) => Err(error),
        }
    }

    fn response_timeout(&self) -> Duration {
        Duration::ZERO
    }

    fn transport(
        &mut self,
        at: Duration,
        event: handctl_core::controller::TransportEvent,
    ) -> Result<(), TransportError> {
        // Frames the controller queued and the bus has not delivered are
        // lost with the bus-off, as a CAN controller's transmit buffers are.
        if event == handctl_core::controller::TransportEvent::BusOff {
            while self.host.receive().is_ok() {}
        }
        self.outbox.clear();
        let now = Instant::from_micros(at.as_micros() as u64);
        self.controller.transport(now, event, &mut self.outbox);
        self.flush()
    }
}

pub(crate) fn nb_error(error: nb::Error<TransportError>) -> TransportError {
    match error {
        nb::Error::Other(error) => error,
        nb::Error::WouldBlock => TransportError::Timeout(Duration::ZERO),
    }
}
