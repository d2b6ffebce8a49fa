//! Linux SocketCAN (cargo feature `socketcan`), through the `socketcan`
//! crate. Needs a kernel with AF_CAN and an interface such as `vcan0`:
//!
//! ```sh
//! sudo modprobe vcan && sudo ip link add vcan0 type vcan && sudo ip link set vcan0 up
//! ```

use super::TransportError;
use embedded_can::Frame as _;
use handctl_core::CanFrame;
use socketcan::{CanSocket, Socket};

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
        Ok(SocketCan { socket })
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
