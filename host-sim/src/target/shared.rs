//! Several nodes on one bus: every frame the host sends reaches every
//! node, and every frame a node sends reaches the host and every other
//! node, as on a CAN bus (where a sender does not receive its own frame).

use super::Target;
use crate::transport::TransportError;
use handctl_core::CanFrame;
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// A frame on the shared bus and who sent it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sender {
    /// The host (the simulator).
    Host,
    /// The node at this index of [`SharedBus::new`]'s list.
    Node(usize),
}

/// The nodes of one bus behind one [`Target`]: the host's frames go to all,
/// each node's to the host and to the others, in the order they were
/// taken; [`SharedBus::traffic`] keeps every frame with its sender.
pub struct SharedBus<'a> {
    nodes: Vec<&'a mut dyn Target>,
    /// Frames taken from a node and not yet handed to the host.
    pending: VecDeque<CanFrame>,
    traffic: Vec<(Sender, CanFrame)>,
    /// The node to poll first next time, so no node starves the others.
    next: usize,
}

impl<'a> SharedBus<'a> {
    /// A bus of `nodes`.
    pub fn new(nodes: Vec<&'a mut dyn Target>) -> Self {
        SharedBus {
            nodes,
            pending: VecDeque::new(),
            traffic: Vec::new(),
            next: 0,
        }
    }

    /// Every frame on the bus so far, with its sender.
    pub fn traffic(&self) -> &[(Sender, CanFrame)] {
        &self.traffic
    }

    /// Takes what each node has sent (waiting at most `wait` for the first
    /// frame), forwards it to the other nodes and queues it for the host;
    /// true when a frame was taken.
    fn take(&mut self, wait: Duration) -> Result<bool, TransportError> {
        let count = self.nodes.len();
        let deadline = Instant::now() + wait;
        loop {
            for offset in 0..count {
                let from = (self.next + offset) % count;
                let Some(node) = self.nodes.get_mut(from) else {
                    continue;
                };
                if let Some(frame) = node.receive(Duration::ZERO)? {
                    for (to, other) in self.nodes.iter_mut().enumerate() {
                        if to != from {
                            other.send(&frame)?;
                        }
                    }
                    self.traffic.push((Sender::Node(from), frame));
                    self.pending.push_back(frame);
                    self.next = (from + 1) % count;
                    return Ok(true);
                }
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Ok(false);
            }
            std::thread::sleep(left.min(Duration::from_millis(1)));
        }
    }
}

impl Target for SharedBus<'_> {
    fn name(&self) -> &'static str {
        "shared"
    }

    fn send(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
        self.traffic.push((Sender::Host, *frame));
        for node in &mut self.nodes {
            node.send(frame)?;
        }
        Ok(())
    }

    /// Every node runs up to `at`; what they send meanwhile is forwarded
    /// between them, and each runs again at `at` on what it received, until
    /// the bus is quiet.
    fn advance(&mut self, at: Duration) -> Result<(), TransportError> {
        loop {
            for node in &mut self.nodes {
                node.advance(at)?;
            }
            let before = self.pending.len();
            while self.take(Duration::ZERO)? {}
            if self.pending.len() == before {
                return Ok(());
            }
        }
    }

    fn receive(&mut self, wait: Duration) -> Result<Option<CanFrame>, TransportError> {
        if self.pending.is_empty() {
            self.take(wait)?;
        }
        Ok(self.pending.pop_front())
    }

    fn response_timeout(&self) -> Duration {
        self.nodes
            .iter()
            .map(|node| node.response_timeout())
            .max()
            .unwrap_or(Duration::ZERO)
    }
}
