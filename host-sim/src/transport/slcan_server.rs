//! `handctl serve`: a [`Controller`] as an SLCAN device on TCP, for any
//! number of clients at once.
//!
//! Each client sees the bus as a node on a real CAN bus would: every frame
//! the controller sends, and every frame another client puts on the bus;
//! its own frames are acknowledged (`z`), not echoed. The controller keeps
//! its state across clients, as a device does across reconnections; time
//! is the wall clock since the server started (this is the real-time
//! device: it refuses the virtual-time lines).
//!
//! Nothing a client does can stall the others: every socket is
//! non-blocking, what a client has not read yet waits in a buffer of at
//! most [`ServeOptions::max_pending`] bytes, and a client that lets it
//! overflow is dropped with a message (its socket closed, counted in
//! [`ServeCounters::clients_dropped`]). The stop flag is looked at every
//! millisecond, so a signal ends the server at once, and the log is
//! flushed at least once a second.

use super::TransportError;
use crate::files::candump::FrameLog;
use handctl_core::CanFrame;
use handctl_core::Instant as CoreInstant;
use handctl_core::controller::{Controller, ControllerConfig, Outbox, RECOMMENDED_OUTBOX};
use handctl_core::slcan::{self, DeviceLink};
use std::io::{ErrorKind, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How [`serve_controller`] behaves.
#[derive(Clone, Debug)]
pub struct ServeOptions {
    /// The controller's configuration.
    pub config: ControllerConfig,
    /// Return when the first client leaves.
    pub once: bool,
    /// The most bytes a client may leave unread before it is dropped.
    pub max_pending: usize,
}

impl ServeOptions {
    /// `config`, every client welcome, 1 MiB unread at most per client.
    pub fn new(config: ControllerConfig) -> Self {
        ServeOptions {
            config,
            once: false,
            max_pending: 1 << 20,
        }
    }
}

/// Counters of one [`serve_controller`] run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ServeCounters {
    /// Clients served.
    pub sessions: u64,
    /// Frames from clients.
    pub frames_in: u64,
    /// Frames the controller sent (each counted once, whatever the number
    /// of clients).
    pub frames_out: u64,
    /// Clients dropped because they did not read.
    pub clients_dropped: u64,
}

/// One connected client.
struct Client {
    stream: TcpStream,
    peer: String,
    link: DeviceLink,
    /// Bytes for the client that its socket did not take yet.
    pending: Vec<u8>,
    gone: bool,
}

impl Client {
    /// Writes what the socket takes; true while the client is fine.
    fn write_pending(&mut self) -> bool {
        while !self.pending.is_empty() {
            match self.stream.write(&self.pending) {
                Ok(0) => return false,
                Ok(n) => {
                    self.pending.drain(..n);
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => return true,
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(_) => return false,
            }
        }
        true
    }
}

/// A frame on the bus and the client that sent it (`None`: the controller).
type BusFrame = (Option<usize>, CanFrame);

/// Exposes a controller as an SLCAN device on `listener` until `stop` is
/// set (or, with [`ServeOptions::once`], until the first client leaves).
/// Every frame on the bus, from a client or from the controller, is written
/// to `log` when one is given.
pub fn serve_controller(
    listener: &TcpListener,
    options: &ServeOptions,
    stop: &Arc<AtomicBool>,
    mut log: Option<&mut FrameLog>,
) -> Result<ServeCounters, TransportError> {
    let io = |context: &'static str| {
        move |source| TransportError::Io {
            context: context.to_string(),
            source,
        }
    };
    listener
        .set_nonblocking(true)
        .map_err(io("set non-blocking"))?;
    let started = Instant::now();
    let mut controller = Controller::new(options.config);
    let mut outbox: Outbox<RECOMMENDED_OUTBOX> = Outbox::new();
    // The settings' and the calibration's saves, kept while it serves.
    let mut store = handctl_core::acquisition::RamStore::new();
    let mut counters = ServeCounters::default();
    let mut clients: Vec<Client> = Vec::new();
    let mut flushed = Instant::now();
    let mut buffer = [0u8; 4096];
    while !stop.load(Ordering::Relaxed) {
        if flushed.elapsed() >= Duration::from_secs(1) {
            if let Some(log) = log.as_deref_mut() {
                let _ = log.flush();
            }
            flushed = Instant::now();
        }
        loop {
            match listener.accept() {
                Ok((stream, peer)) => {
                    stream
                        .set_nonblocking(true)
                        .map_err(io("set non-blocking"))?;
                    stream.set_nodelay(true).map_err(io("set TCP_NODELAY"))?;
                    counters.sessions += 1;
                    clients.push(Client {
                        stream,
                        peer: peer.to_string(),
                        link: DeviceLink::new(),
                        pending: Vec::new(),
                        gone: false,
                    });
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) => return Err(io("accept")(e)),
            }
        }
        let mut busy = false;
        let mut bus: Vec<BusFrame> = Vec::new();
        for i in 0..clients.len() {
            let now = CoreInstant::from_micros(started.elapsed().as_micros() as u64);
            let Some(client) = clients.get_mut(i) else {
                continue;
            };
            let n = match client.stream.read(&mut buffer) {
                Ok(0) => {
                    client.gone = true;
                    continue;
                }
                Ok(n) => n,
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::Interrupted) => {
                    continue;
                }
                Err(_) => {
                    client.gone = true;
                    continue;
                }
            };
            busy = true;
            for &byte in buffer.get(..n).unwrap_or_default() {
                let Some(action) = client.link.feed(byte) else {
                    continue;
                };
                client.pending.extend_from_slice(action.reply.bytes());
                if action.step.is_some() {
                    client
                        .pending
                        .extend_from_slice(slcan::Reply::Error.bytes());
                }
                if let Some(frame) = action.frame {
                    counters.frames_in += 1;
                    if let Some(log) = log.as_deref_mut() {
                        log.record(&frame);
                    }
                    bus.push((Some(i), frame));
                    // Each frame's answers out before the next frame, as the
                    // firmware's loop does: a burst does not overflow the
                    // outbox.
                    controller.receive(now, &frame, &mut outbox);
                    crate::target::inproc::serve_save(&mut controller, &mut store, &mut outbox);
                    take_outbox(&mut outbox, &mut bus, &mut counters, log.as_deref_mut());
                }
            }
        }
        let now = CoreInstant::from_micros(started.elapsed().as_micros() as u64);
        controller.poll(now, &mut outbox);
        take_outbox(&mut outbox, &mut bus, &mut counters, log.as_deref_mut());
        while controller.has_work() {
            controller.work(&mut outbox);
            take_outbox(&mut outbox, &mut bus, &mut counters, log.as_deref_mut());
        }
        for (j, client) in clients.iter_mut().enumerate() {
            if client.link.is_open() {
                for (from, frame) in &bus {
                    if *from != Some(j) {
                        let mut line = [0u8; slcan::MAX_LINE];
                        let len = slcan::encode_frame(frame, &mut line);
                        client
                            .pending
                            .extend_from_slice(line.get(..len).unwrap_or_default());
                    }
                }
            }
            if !client.write_pending() {
                client.gone = true;
            } else if client.pending.len() > options.max_pending {
                eprintln!(
                    "handctl: serve: dropped {}: it left {} bytes unread (at most {})",
                    client.peer,
                    client.pending.len(),
                    options.max_pending
                );
                counters.clients_dropped += 1;
                client.gone = true;
            }
        }
        let before = clients.len();
        clients.retain(|c| !c.gone);
        if options.once && clients.len() < before {
            break;
        }
        if !busy {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    for client in &mut clients {
        client.write_pending();
    }
    Ok(counters)
}

/// The controller's frames onto the bus, and into the log.
fn take_outbox(
    outbox: &mut Outbox<RECOMMENDED_OUTBOX>,
    bus: &mut Vec<BusFrame>,
    counters: &mut ServeCounters,
    mut log: Option<&mut FrameLog>,
) {
    for frame in outbox.as_slice() {
        counters.frames_out += 1;
        if let Some(log) = log.as_deref_mut() {
            log.record(frame);
        }
        bus.push((None, *frame));
    }
    outbox.clear();
}
