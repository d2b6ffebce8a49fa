//! A CANopen node (CiA 301) for a shared bus: what a motor drive beside
//! the hand controller sends and listens to, so a test can show that the
//! two leave each other alone.
//!
//! It sends its boot-up message, then its heartbeat (`0x700 + m`, NMT state
//! operational) every 100 ms and a transmit PDO (`0x180 + m`) every 20 ms,
//! and it records every frame on an identifier it listens to: NMT
//! (`0x000`), SYNC (`0x080`), TIME (`0x100`), its four receive PDOs
//! (`0x200 + m` to `0x500 + m`), its SDO server (`0x600 + m`) and LSS
//! (`0x7E5`). A frame it would take as its own is in
//! [`CanOpenNode::taken`].

use super::Target;
use crate::transport::TransportError;
use handctl_core::CanFrame;
use std::collections::VecDeque;
use std::time::Duration;

/// NMT state byte of a heartbeat: operational.
const OPERATIONAL: u8 = 0x05;
/// The heartbeat's period (object 0x1017, a common setting).
const HEARTBEAT_PERIOD: Duration = Duration::from_millis(100);
/// The transmit PDO's period.
const PDO_PERIOD: Duration = Duration::from_millis(20);

/// A simulated CANopen node `m` (1-127).
pub struct CanOpenNode {
    node: u16,
    outgoing: VecDeque<CanFrame>,
    booted: bool,
    next_heartbeat: Duration,
    next_pdo: Duration,
    pdo_count: u16,
    taken: Vec<CanFrame>,
    seen: usize,
}

impl CanOpenNode {
    /// CANopen node `node` (1-127), about to boot.
    pub fn new(node: u8) -> Self {
        CanOpenNode {
            node: u16::from(node.clamp(1, 127)),
            outgoing: VecDeque::new(),
            booted: false,
            next_heartbeat: Duration::ZERO,
            next_pdo: Duration::ZERO,
            pdo_count: 0,
            taken: Vec::new(),
            seen: 0,
        }
    }

    /// The identifiers this node listens to.
    pub fn listens_to(&self, id: u16) -> bool {
        let m = self.node;
        matches!(id, 0x000 | 0x080 | 0x100 | 0x7E5)
            || [0x200, 0x300, 0x400, 0x500, 0x600]
                .iter()
                .any(|base| id == base + m)
    }

    /// The frames it took as its own (NMT, SYNC, its PDOs, its SDO).
    pub fn taken(&self) -> &[CanFrame] {
        &self.taken
    }

    /// Frames it saw on the bus.
    pub fn seen(&self) -> usize {
        self.seen
    }

    fn queue(&mut self, id: u16, data: &[u8]) {
        if let Some(frame) = CanFrame::standard(id, data) {
            self.outgoing.push_back(frame);
        }
    }
}

impl Target for CanOpenNode {
    fn name(&self) -> &'static str {
        "canopen"
    }

    fn send(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
        self.seen += 1;
        if let Some(id) = frame.standard_id()
            && self.listens_to(id)
        {
            self.taken.push(*frame);
        }
        Ok(())
    }

    fn advance(&mut self, at: Duration) -> Result<(), TransportError> {
        if !self.booted {
            self.booted = true;
            self.queue(0x700 + self.node, &[0x00]);
            self.next_heartbeat = at + HEARTBEAT_PERIOD;
            self.next_pdo = at;
        }
        while self.next_heartbeat <= at {
            self.queue(0x700 + self.node, &[OPERATIONAL]);
            self.next_heartbeat += HEARTBEAT_PERIOD;
        }
        while self.next_pdo <= at {
            let [c0, c1] = self.pdo_count.to_le_bytes();
            // A drive's statusword and actual position.
            self.queue(0x180 + self.node, &[0x37, 0x02, c0, c1, 0, 0]);
            self.pdo_count = self.pdo_count.wrapping_add(1);
            self.next_pdo += PDO_PERIOD;
        }
        Ok(())
    }

    fn receive(&mut self, _wait: Duration) -> Result<Option<CanFrame>, TransportError> {
        Ok(self.outgoing.pop_front())
    }

    fn response_timeout(&self) -> Duration {
        Duration::ZERO
    }
}
