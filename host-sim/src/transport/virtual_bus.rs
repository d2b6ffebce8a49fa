//! An in-process CAN bus between two endpoints: what one transmits, the other
//! receives, in order, without loss. Thread-safe, so either end may live on
//! another thread.

use super::TransportError;
use handctl_core::CanFrame;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

type Queue = Arc<Mutex<VecDeque<CanFrame>>>;

/// One end of a [`pair`].
#[derive(Debug)]
pub struct Endpoint {
    inbox: Queue,
    peer_inbox: Queue,
}

/// Two connected endpoints.
pub fn pair() -> (Endpoint, Endpoint) {
    let a: Queue = Arc::default();
    let b: Queue = Arc::default();
    (
        Endpoint {
            inbox: a.clone(),
            peer_inbox: b.clone(),
        },
        Endpoint {
            inbox: b,
            peer_inbox: a,
        },
    )
}

impl Endpoint {
    /// Takes every frame received so far.
    pub fn drain(&mut self) -> Vec<CanFrame> {
        lock(&self.inbox).drain(..).collect()
    }
}

fn lock(queue: &Queue) -> std::sync::MutexGuard<'_, VecDeque<CanFrame>> {
    // A panic while holding the lock leaves a queue of whole frames behind,
    // which stays valid: recover it rather than propagate the poison.
    queue
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl embedded_can::nb::Can for Endpoint {
    type Frame = CanFrame;
    type Error = TransportError;

    fn transmit(&mut self, frame: &CanFrame) -> nb::Result<Option<CanFrame>, TransportError> {
        lock(&self.peer_inbox).push_back(*frame);
        Ok(None)
    }

    fn receive(&mut self) -> nb::Result<CanFrame, TransportError> {
        lock(&self.inbox).pop_front().ok_or(nb::Error::WouldBlock)
    }
}

impl embedded_can::blocking::Can for Endpoint {
    type Frame = CanFrame;
    type Error = TransportError;

    fn transmit(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
        lock(&self.peer_inbox).push_back(*frame);
        Ok(())
    }

    fn receive(&mut self) -> Result<CanFrame, TransportError> {
        loop {
            if let Some(frame) = lock(&self.inbox).pop_front() {
                return Ok(frame);
            }
            std::thread::sleep(std::time::Duration::from_micros(100));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_can::nb::Can;

    #[test]
    fn frames_cross_in_order() {
        let (mut a, mut b) = pair();
        let f1 = CanFrame::standard(1, &[1]).unwrap();
        let f2 = CanFrame::standard(2, &[2]).unwrap();
        a.transmit(&f1).unwrap();
        a.transmit(&f2).unwrap();
        assert_eq!(b.receive().unwrap(), f1);
        assert_eq!(b.receive().unwrap(), f2);
        assert!(matches!(b.receive(), Err(nb::Error::WouldBlock)));
        assert!(matches!(a.receive(), Err(nb::Error::WouldBlock)));
    }
}
