//! The firmware ELF in QEMU's `mps2-an386` (Cortex-M4F), reached over SLCAN
//! on CMSDK UART0, which QEMU connects to a TCP socket this side listens on.
//!
//! On [`QemuClock::Virtual`], the default, the simulator owns the
//! firmware's clock through SLCAN's virtual-time extension
//! ([`handctl_core::slcan::virtual_time`]): each [`Target::advance`] is one
//! step, the frames sent since the last one received at its instant, the
//! timers run at it, and the step answered once every frame it produced is
//! on the link. The run is then a function of the ELF and the input alone,
//! frame for frame the in-process controller's, on a quiet host or a
//! loaded one; the emulator runs with `-icount shift=0`, so the cost table
//! counts instructions. [`QemuClock::RealTime`] keeps the firmware on its
//! own clock and paces the run on the wall clock, for what needs wall time
//! (latency); its frames are not a basis for comparison.
//!
//! The QEMU process is killed and reaped when [`Qemu`] is dropped, so every
//! exit path (success, error, panic, Ctrl-C handled by the caller) shuts it
//! down.

use super::Target;
use crate::transport::slcan_tcp::SlcanClient;
use crate::transport::{TransportError, receive_timeout};
use embedded_can::nb::Can;
use handctl_core::CanFrame;
use handctl_core::controller::TransportEvent;
use handctl_core::slcan::{self, Bitrate, BusEvent};
use std::io::ErrorKind;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Why the emulated target could not be started.
#[derive(Debug, thiserror::Error)]
pub enum QemuError {
    /// `qemu-system-arm` is not installed or could not start.
    #[error(
        "could not start {program}: {source} (install it with `apt-get install -y qemu-system-arm`)"
    )]
    Spawn {
        /// The program.
        program: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The firmware ELF does not exist.
    #[error("firmware ELF {0} not found")]
    MissingElf(PathBuf),
    /// Building the firmware failed.
    #[error("building the firmware failed: {0}")]
    Build(String),
    /// QEMU exited before the firmware connected.
    #[error("QEMU exited early ({status}); its output is in {log}")]
    Exited {
        /// Its exit status.
        status: String,
        /// Where its output went.
        log: PathBuf,
    },
    /// The UART never connected.
    #[error("the firmware's UART did not connect within {0:?}")]
    ConnectTimeout(Duration),
    /// The SLCAN link failed.
    #[error("SLCAN link: {0}")]
    Link(#[from] TransportError),
    /// Local I/O.
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

/// Whose clock the emulated firmware runs on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum QemuClock {
    /// The simulator's, step by step over the link; one instruction per
    /// nanosecond for the cost table (`-icount shift=0`). Deterministic.
    #[default]
    Virtual,
    /// Its own SysTick on the host's wall clock, QEMU as fast as the host
    /// allows, the run paced on the wall clock: for latency measurements,
    /// never for comparing frames.
    RealTime,
}

/// How long a step may take before the firmware counts as dead (only a
/// bound on a hung emulator: in virtual time a slow step changes nothing).
const STEP_TIMEOUT: Duration = Duration::from_secs(60);

/// Options for [`Qemu::launch`].
#[derive(Clone, Debug)]
pub struct QemuOptions {
    /// The `qemu-system-arm` binary.
    pub program: String,
    /// The machine (`mps2-an386`).
    pub machine: String,
    /// Where QEMU's own output goes.
    pub log: PathBuf,
    /// Whose clock the firmware runs on.
    pub clock: QemuClock,
    /// More QEMU arguments (from `HANDCTL_QEMU_ARGS`, split on spaces).
    pub extra_args: Vec<String>,
}

impl Default for QemuOptions {
    fn default() -> Self {
        QemuOptions {
            program: "qemu-system-arm".into(),
            machine: "mps2-an386".into(),
            log: std::env::temp_dir().join("handctl-qemu.log"),
            clock: QemuClock::Virtual,
            extra_args: std::env::var("HANDCTL_QEMU_ARGS")
                .map(|a| a.split_whitespace().map(String::from).collect())
                .unwrap_or_default(),
        }
    }
}

/// The root of the source tree this binary was built from.
pub fn repository_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The release firmware ELF's path in the source tree.
pub fn default_elf() -> PathBuf {
    repository_root().join("firmware/target/thumbv7em-none-eabihf/release/handctl-firmware")
}

/// Builds the release firmware (`cargo build --release` in `firmware/`) and
/// returns its ELF. Cargo makes this a no-op when it is up to date.
pub fn build_firmware() -> Result<PathBuf, QemuError> {
    let firmware = repository_root().join("firmware");
    let output = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args(["build", "--release", "--quiet"])
        .current_dir(&firmware)
        .env_remove("CARGO_TARGET_DIR")
        .env_remove("CARGO_BUILD_TARGET")
        .output()
        .map_err(|source| QemuError::Spawn {
            program: "cargo".into(),
            source,
        })?;
    if !output.status.success() {
        return Err(QemuError::Build(
            String::from_utf8_lossy(&output.stderr).into_owned(),
        ));
    }
    let elf = default_elf();
    if elf.exists() {
        Ok(elf)
    } else {
        Err(QemuError::MissingElf(elf))
    }
}

/// A running QEMU with the firmware, and the SLCAN link to it.
pub struct Qemu {
    child: Child,
    monitor_port: u16,
    link: SlcanClient,
    started: Instant,
    clock: QemuClock,
    /// Virtual time: the frame lines of the next step.
    pending: Vec<u8>,
    /// The instant of the last step.
    last_step: Duration,
}

impl Qemu {
    /// Starts QEMU with `elf`, waits for its UART to connect (up to 20 s)
    /// and opens the SLCAN channel at 500 kbit/s.
    pub fn launch(elf: &Path, options: &QemuOptions) -> Result<Self, QemuError> {
        if !elf.exists() {
            return Err(QemuError::MissingElf(elf.to_path_buf()));
        }
        let listener = TcpListener::bind("127.0.0.1:0")?;
        listener.set_nonblocking(true)?;
        let port = listener.local_addr()?.port();
        let log = std::fs::File::create(&options.log)?;
        let icount = match options.clock {
            QemuClock::Virtual => vec!["-icount".to_string(), "shift=0".to_string()],
            QemuClock::RealTime => Vec::new(),
        };
        // The human monitor on a local socket, for a guest reset.
        let monitor_listener = TcpListener::bind("127.0.0.1:0")?;
        let monitor_port = monitor_listener.local_addr()?.port();
        drop(monitor_listener);
        let child = Command::new(&options.program)
            .args(["-M", &options.machine, "-display", "none", "-nodefaults"])
            .args([
                "-monitor",
                &format!("tcp:127.0.0.1:{monitor_port},server=on,wait=off"),
            ])
            .args(icount)
            // nodelay: without it Nagle's algorithm holds QEMU's small writes
            // for a delayed ACK, 40 ms per exchange.
            .args(["-serial", &format!("tcp:127.0.0.1:{port},nodelay=on")])
            .args(options.extra_args.iter())
            .arg("-kernel")
            .arg(elf)
            .stdin(Stdio::null())
            .stdout(log.try_clone()?)
            .stderr(log)
            .spawn()
            .map_err(|source| QemuError::Spawn {
                program: options.program.clone(),
                source,
            })?;
        // From here on `guard` kills QEMU if anything fails.
        let mut guard = ChildGuard(Some(child));
        let timeout = Duration::from_secs(20);
        let deadline = Instant::now() + timeout;
        let stream = loop {
            match listener.accept() {
                Ok((stream, _)) => break stream,
                Err(e) if e.kind() == ErrorKind::WouldBlock => {
                    if let Some(status) = guard.try_wait()? {
                        return Err(QemuError::Exited {
                            status: status.to_string(),
                            log: options.log.clone(),
                        });
                    }
                    if Instant::now() >= deadline {
                        return Err(QemuError::ConnectTimeout(timeout));
                    }
                    std::thread::sleep(Duration::from_millis(10));
                }
                Err(e) => return Err(e.into()),
            }
        };
        let mut link = SlcanClient::from_stream(stream)?;
        if options.clock == QemuClock::Virtual {
            // The whole session on the simulator's clock, from its zero.
            link.write_bytes(&SlcanClient::begin_line(handctl_core::Instant::ZERO))?;
        }
        link.open(Bitrate::K500, Duration::from_secs(5))?;
        let child = guard
            .0
            .take()
            .ok_or_else(|| std::io::Error::other("QEMU process lost"))?;
        Ok(Qemu {
            child,
            monitor_port,
            link,
            started: Instant::now(),
            clock: options.clock,
            pending: Vec::new(),
            last_step: Duration::ZERO,
        })
    }

    /// The instant of the last [`Target::advance`].
    pub fn last_step(&self) -> Duration {
        self.last_step
    }

    /// Whose clock the firmware runs on.
    pub fn clock(&self) -> QemuClock {
        self.clock
    }

    /// The SLCAN link's reply counters.
    pub fn link_counters(&self) -> crate::transport::slcan_tcp::ClientCounters {
        self.link.counters()
    }

    /// Resets the guest (QEMU's `system_reset`, as the reset button does:
    /// RAM keeps its contents, the firmware starts again from its reset
    /// vector) and opens the SLCAN channel again, which a reset closes.
    pub fn reset(&mut self) -> Result<(), QemuError> {
        use std::io::{BufRead, BufReader, Write};
        let mut monitor = std::net::TcpStream::connect(("127.0.0.1", self.monitor_port))?;
        monitor.set_read_timeout(Some(Duration::from_secs(5)))?;
        let mut reader = BufReader::new(monitor.try_clone()?);
        // The banner, then the prompt is answered by the command's echo.
        let mut line = String::new();
        reader.read_line(&mut line)?;
        monitor.write_all(b"system_reset\n")?;
        monitor.flush()?;
        line.clear();
        reader.read_line(&mut line)?;
        drop(monitor);
        // The firmware's SLCAN device starts closed, on its own clock until
        // the host's takes over again.
        self.pending.clear();
        if self.clock == QemuClock::Virtual {
            self.link
                .write_bytes(&SlcanClient::begin_line(core_instant(self.last_step)))?;
        }
        let deadline = Instant::now() + Duration::from_secs(5);
        loop {
            match self.link.open(Bitrate::K500, Duration::from_millis(500)) {
                Ok(()) => return Ok(()),
                Err(_) if Instant::now() < deadline => continue,
                Err(error) => return Err(error.into()),
            }
        }
    }
}

struct ChildGuard(Option<Child>);

impl ChildGuard {
    fn try_wait(&mut self) -> std::io::Result<Option<std::process::ExitStatus>> {
        match self.0.as_mut() {
            Some(child) => child.try_wait(),
            None => Ok(None),
        }
    }
}

impl Drop for ChildGuard {
    fn drop(&mut self) {
        if let Some(mut child) = self.0.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

impl Drop for Qemu {
    fn drop(&mut self) {
        let _ = self.link.close(Duration::from_millis(200));
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Target for Qemu {
    fn name(&self) -> &'static str {
        "qemu"
    }

    /// Real time: on the link now. Virtual time: in the next step.
    fn send(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
        match self.clock {
            QemuClock::RealTime => {
                self.link.transmit(frame).map_err(super::inproc::nb_error)?;
            }
            QemuClock::Virtual => {
                let mut line = [0u8; slcan::MAX_LINE];
                let len = slcan::encode_frame(frame, &mut line);
                self.pending
                    .extend_from_slice(line.get(..len).unwrap_or_default());
            }
        }
        Ok(())
    }

    /// Real time: waits for the wall clock to reach `at`. Virtual time: the
    /// step at `at`, answered.
    fn advance(&mut self, at: Duration) -> Result<(), TransportError> {
        self.last_step = self.last_step.max(at);
        match self.clock {
            QemuClock::RealTime => {
                let target = self.started + at;
                let now = Instant::now();
                if target > now {
                    std::thread::sleep(target - now);
                }
            }
            QemuClock::Virtual => {
                let body = std::mem::take(&mut self.pending);
                self.link.step(core_instant(at), &body, STEP_TIMEOUT)?;
            }
        }
        Ok(())
    }

    fn receive(&mut self, wait: Duration) -> Result<Option<CanFrame>, TransportError> {
        match self.clock {
            QemuClock::RealTime => receive_timeout(&mut self.link, wait),
            // Every answer of a step is here when the step returns.
            QemuClock::Virtual => receive_timeout(&mut self.link, Duration::ZERO),
        }
    }

    fn response_timeout(&self) -> Duration {
        match self.clock {
            QemuClock::RealTime => Duration::from_secs(2),
            QemuClock::Virtual => Duration::ZERO,
        }
    }

    /// Virtual time only: the clock set to `at` and the event sent; the
    /// firmware takes it before the next step's frames (the fault
    /// injection's next step is at `at`). A bus-off loses the frames
    /// received and not yet taken.
    fn transport(&mut self, at: Duration, event: TransportEvent) -> Result<(), TransportError> {
        if self.clock == QemuClock::RealTime {
            return Err(TransportError::Refused {
                command: "a transport event on the real-time link".into(),
            });
        }
        if event == TransportEvent::BusOff {
            self.link.discard_received()?;
        }
        let line = match event {
            TransportEvent::BusOff => BusEvent::BusOff,
            TransportEvent::Recovered => BusEvent::Recovered,
        }
        .line();
        self.link
            .write_bytes(&SlcanClient::begin_line(core_instant(at)))?;
        self.link.write_bytes(line)
    }
}

fn core_instant(at: Duration) -> handctl_core::Instant {
    handctl_core::Instant::from_micros(u64::try_from(at.as_micros()).unwrap_or(u64::MAX))
}
