//! Linux SocketCAN (cargo feature `socketcan`), through the `socketcan`
//! crate. Needs a kernel with AF_CAN and an interface such as `vcan0`:
//!
//! ```sh
//! sudo modprobe vcan && sudo ip link add vcan0 type vcan && sudo ip link set vcan0 up
//! ```

use super::TransportError;
use super::bus_clock;
use embedded_can::Frame as _;
use handctl_board::filters::{MaskFilter, controller_filters};
use handctl_core::CanFrame;
use handctl_core::wire::NodeId;
use socketcan::{CanFilter, CanSocket, Socket, SocketOptions};

/// The receive queue a socket asks for: about 10 000 frames, a second of a
/// flooded bus at 1 Mbit/s, for a reader that a loaded host stalls.
/// Granted in full where the process may pass the system's limit
/// (`SO_RCVBUFFORCE`, root or `CAP_NET_ADMIN`), up to `net.core.rmem_max`
/// elsewhere.
pub const RECEIVE_QUEUE_BYTES: usize = 8 << 20;

/// The flags of a raw CAN identifier (linux/can.h): extended frame.
const CAN_EFF_FLAG: u32 = 0x8000_0000;

/// A raw CAN socket bound to one interface, non-blocking.
pub struct SocketCan {
    socket: CanSocket,
}

impl SocketCan {
    /// Opens `interface` (e.g. `"vcan0"`).
    pub fn open(interface: &str) -> Result<Self, TransportError> {
        let io = |source| TransportError::Io {
            context: format!("opening SocketCAN interface {interface}"),
            source,
        };
        let socket = CanSocket::open(interface).map_err(io)?;
        socket.set_nonblocking(true).map_err(io)?;
        enlarge_receive_queue(&socket, RECEIVE_QUEUE_BYTES);
        Ok(SocketCan { socket })
    }

    /// Lets through, in the kernel, only what the controller at `node`
    /// accepts: its own identifiers, by the board's acceptance filters
    /// ([`handctl_board::filters::controller_filters`], the same blocks the
    /// NUCLEO's bxCAN is given), data or remote, and with `clock_frames`
    /// the block of the lab's clock frames ([`bus_clock::CLOCK_ID_MASK`]).
    /// The rest of a busy bus then never reaches the socket's queue.
    pub fn accept_controller(
        &self,
        node: NodeId,
        clock_frames: bool,
    ) -> Result<(), TransportError> {
        let mut standard = [MaskFilter { id: 0, mask: 0 }; 8];
        let count =
            controller_filters(node, &mut standard).map_err(|error| TransportError::Io {
                context: "the controller's acceptance filters".into(),
                source: std::io::Error::other(error.to_string()),
            })?;
        let filters = kernel_filters(standard.get(..count).unwrap_or(&[]), clock_frames);
        self.socket
            .set_filters(&filters)
            .map_err(|source| TransportError::Io {
                context: "setting the SocketCAN acceptance filters".into(),
                source,
            })
    }
}

/// The kernel's filters (`CAN_RAW_FILTER`, each passing a frame whose
/// identifier and flags agree with `id` wherever `mask` is set) for the
/// standard mask filters `standard` and, with `clock_frames`, the clock
/// frames' block. The extended-frame flag is in every mask, so a standard
/// filter passes no extended frame; the remote flag is in none.
fn kernel_filters(standard: &[MaskFilter], clock_frames: bool) -> Vec<CanFilter> {
    let mut filters: Vec<CanFilter> = standard
        .iter()
        .map(|f| CanFilter::new(u32::from(f.id), u32::from(f.mask) | CAN_EFF_FLAG))
        .collect();
    if clock_frames {
        filters.push(CanFilter::new(
            bus_clock::BEGIN_ID | CAN_EFF_FLAG,
            bus_clock::CLOCK_ID_MASK | CAN_EFF_FLAG,
        ));
    }
    filters
}

/// Asks for a receive queue of `bytes`, forced past the system's limit
/// where the process may, else up to it; a refusal keeps the default
/// queue (the run then only loses frames sooner on a stalled host).
fn enlarge_receive_queue(socket: &CanSocket, bytes: usize) {
    use nix::sys::socket::{setsockopt, sockopt};
    if setsockopt(socket, sockopt::RcvBufForce, &bytes).is_err() {
        let _ = setsockopt(socket, sockopt::RcvBuf, &bytes);
    }
}

fn io_error(error: socketcan::Error) -> TransportError {
    TransportError::Io {
        context: "SocketCAN".into(),
        source: std::io::Error::other(error.to_string()),
    }
}

fn to_core(frame: &socketcan::CanFrame) -> Option<CanFrame> {
    if frame.is_remote_frame() {
        CanFrame::remote(frame.id(), frame.dlc() as u8)
    } else {
        CanFrame::new(frame.id(), frame.data())
    }
}

impl embedded_can::nb::Can for SocketCan {
    type Frame = CanFrame;
    type Error = TransportError;

    fn transmit(&mut self, frame: &CanFrame) -> nb::Result<Option<CanFrame>, TransportError> {
        let out = if frame.is_remote() {
            socketcan::CanFrame::new_remote(frame.id(), usize::from(frame.dlc()))
        } else {
            socketcan::CanFrame::new(frame.id(), frame.data())
        }
        .ok_or(nb::Error::Other(TransportError::Closed))?;
        embedded_can::nb::Can::transmit(&mut self.socket, &out)
            .map(|replaced| replaced.as_ref().and_then(to_core))
            .map_err(|e| e.map(io_error))
    }

    fn receive(&mut self) -> nb::Result<CanFrame, TransportError> {
        loop {
            let frame =
                embedded_can::nb::Can::receive(&mut self.socket).map_err(|e| e.map(io_error))?;
            // Error frames carry no CAN data frame: skip them.
            if let Some(frame) = to_core(&frame) {
                return Ok(frame);
            }
        }
    }
}
