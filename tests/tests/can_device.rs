//! The controller as a node on a CAN port (`handctl serve --socketcan`'s
//! loop) and the simulator's bus target, over the in-process bus: on the
//! bus's clock frames the run is frame for frame the in-process one, with
//! foreign frames flooding the bus beside it, and a second run on the same
//! server starts afresh; clock frames lost either way, or sent again
//! before their answer came, cost retries and change nothing. The same loop
//! runs on a kernel `vcan0` in the CAN lab (tests/tests/can_lab.rs).

use embedded_can::nb::Can;
use handctl_core::CanFrame;
use handctl_core::controller::ControllerConfig;
use handctl_host_sim::files::scenario::Scenario;
use handctl_host_sim::runs::sim;
use handctl_host_sim::target::bus::Bus;
use handctl_host_sim::target::inproc::InProcess;
use handctl_host_sim::transport::TransportError;
use handctl_host_sim::transport::bus_clock::{ClockFrame, RunToken, Step};
use handctl_host_sim::transport::can_device::{DeviceClock, DeviceCounters, serve_port};
use handctl_host_sim::transport::virtual_bus::{self, Endpoint};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

/// xorshift64: the tests' own reproducible draws.
fn xorshift(seed: &mut u64) -> u64 {
    *seed ^= *seed << 13;
    *seed ^= *seed >> 7;
    *seed ^= *seed << 17;
    *seed
}

/// A port that passes everything through and, before each frame it
/// delivers, delivers `flood` foreign frames: extended identifiers, another
/// node's, identifiers no node uses.
struct Flooded {
    inner: Endpoint,
    flood: usize,
    queued: std::collections::VecDeque<CanFrame>,
    seed: u64,
}

impl Flooded {
    fn next(&mut self) -> u64 {
        xorshift(&mut self.seed)
    }

    fn foreign(&mut self) -> CanFrame {
        let r = self.next();
        let data = r.to_le_bytes();
        let len = (r % 9) as usize;
        match r % 3 {
            // Any extended identifier (a clock frame needs its two magic
            // bytes as well: 1 in 65 536 of these 1 in 2^27).
            0 => CanFrame::extended((r >> 8) as u32 & 0x1FFF_FFFF, &data[..len]).unwrap(),
            // Node 2's identifiers.
            1 => CanFrame::standard(0x102 + 8 * ((r >> 8) % 16) as u16, &data[..len]).unwrap(),
            // Identifiers outside both pools.
            _ => CanFrame::standard(0x200 + ((r >> 8) % 0x500) as u16, &data[..len]).unwrap(),
        }
    }
}

impl Can for Flooded {
    type Frame = CanFrame;
    type Error = TransportError;
    fn transmit(&mut self, frame: &CanFrame) -> nb::Result<Option<CanFrame>, TransportError> {
        self.inner.transmit(frame)
    }
    fn receive(&mut self) -> nb::Result<CanFrame, TransportError> {
        if let Some(frame) = self.queued.pop_front() {
            return Ok(frame);
        }
        let frame = self.inner.receive()?;
        for _ in 0..self.flood {
            let foreign = self.foreign();
            self.queued.push_back(foreign);
        }
        self.queued.push_back(frame);
        Ok(self.queued.pop_front().unwrap())
    }
}

fn start(device: Endpoint, flood: usize) -> (Arc<AtomicBool>, JoinHandle<DeviceCounters>) {
    let stop = Arc::new(AtomicBool::new(false));
    let handle = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut port = Flooded {
                inner: device,
                flood,
                queued: Default::default(),
                seed: 0x9E37_79B9_7F4A_7C15,
            };
            serve_port(
                &mut port,
                ControllerConfig::default(),
                DeviceClock::Virtual,
                &stop,
                None,
            )
            .unwrap()
        })
    };
    (stop, handle)
}

fn in_process(scenario: &Scenario) -> sim::Report {
    let mut target = InProcess::new(ControllerConfig::default());
    sim::run(scenario, &mut target, None, &mut |_, _| true).unwrap()
}

#[test]
fn on_the_bus_clock_a_served_controller_answers_frame_for_frame_as_in_process() {
    let scenario = Scenario::builtin().unwrap();
    let expected = in_process(&scenario);
    assert!(expected.passed, "{}", expected.summary());
    for flood in [0, 3] {
        let (host, device) = virtual_bus::pair();
        let (stop, server) = start(device, flood);
        let mut bus = Bus::virtual_time(host, "socketcan").unwrap();
        // Two runs on one server: the start frame begins each afresh.
        for run in 0..2 {
            let report = sim::run(&scenario, &mut bus, None, &mut |_, _| true).unwrap();
            assert!(
                report.passed,
                "flood {flood}, run {run}: {}",
                report.summary()
            );
            assert_eq!(
                report.frames_digest, expected.frames_digest,
                "flood {flood}, run {run}"
            );
            assert_eq!(report.joint_frames_digest, expected.joint_frames_digest);
            assert_eq!(report.heartbeats, expected.heartbeats);
            bus = Bus::virtual_time(bus.into_port(), "socketcan").unwrap();
        }
        stop.store(true, Ordering::Relaxed);
        let counters = server.join().unwrap();
        assert!(
            counters.steps > 0 && counters.frames_out > 0,
            "{counters:?}"
        );
    }
}

#[test]
fn a_bus_target_whose_controller_keeps_the_wall_clock_says_so() {
    // A node that never answers a step: the error names the fix.
    let (host, _device) = virtual_bus::pair();
    let mut bus = Bus::virtual_time(host, "socketcan")
        .unwrap()
        .with_step_timeout(std::time::Duration::from_millis(200));
    let scenario = Scenario::builtin().unwrap();
    let error = sim::run(&scenario, &mut bus, None, &mut |_, _| true).unwrap_err();
    let text = error.to_string();
    assert!(text.contains("--clock virtual"), "{text}");
}

/// The host's side of a bus that loses clock frames, or repeats them: each
/// clock frame the host sends, and each the controller answers with, is
/// dropped with odds of one in `one_in`, as an overflowing socket queue
/// drops them; with `repeat`, every start and every step goes out twice,
/// as a host whose retry came before the answer sends them.
struct Lossy {
    inner: Endpoint,
    one_in: u64,
    repeat: bool,
    seed: u64,
    dropped: u64,
    /// The step being sent, since its begin.
    sending: Vec<CanFrame>,
}

impl Lossy {
    fn loses(&mut self, frame: &CanFrame) -> bool {
        let lost = ClockFrame::parse(frame).is_some()
            && xorshift(&mut self.seed).is_multiple_of(self.one_in);
        self.dropped += u64::from(lost);
        lost
    }
}

impl Can for Lossy {
    type Frame = CanFrame;
    type Error = TransportError;
    fn transmit(&mut self, frame: &CanFrame) -> nb::Result<Option<CanFrame>, TransportError> {
        if self.repeat {
            match ClockFrame::parse(frame) {
                Some(ClockFrame::Start(_)) => self.inner.transmit(frame)?,
                Some(ClockFrame::Begin(_)) => {
                    self.sending.clear();
                    None
                }
                _ => None,
            };
            self.sending.push(*frame);
            if let Some(ClockFrame::End(_)) = ClockFrame::parse(frame) {
                self.inner.transmit(frame)?;
                for again in std::mem::take(&mut self.sending) {
                    self.inner.transmit(&again)?;
                }
                return Ok(None);
            }
        }
        if self.loses(frame) {
            return Ok(None);
        }
        self.inner.transmit(frame)
    }
    fn receive(&mut self) -> nb::Result<CanFrame, TransportError> {
        loop {
            let frame = self.inner.receive()?;
            if !self.loses(&frame) {
                return Ok(frame);
            }
        }
    }
}

/// Clock frames lost either way (a start, begins, ends, the controller's
/// answers: the host sends again what went unanswered), or every start and
/// step sent twice: each repeat is taken as one, and the run is frame for
/// frame the in-process one.
#[test]
fn lost_and_repeated_clock_frames_cost_retries_and_change_nothing() {
    let scenario = Scenario::builtin().unwrap();
    let expected = in_process(&scenario);
    for (one_in, repeat) in [(4, false), (u64::MAX, true)] {
        let (host, device) = virtual_bus::pair();
        let (stop, server) = start(device, 0);
        let lossy = Lossy {
            inner: host,
            one_in,
            repeat,
            seed: 0x2545_F491_4F6C_DD1D,
            dropped: 0,
            sending: Vec::new(),
        };
        // Retries soon, for a short test: how soon changes only how many.
        let mut bus = Bus::virtual_time(lossy, "socketcan")
            .unwrap()
            .with_retry_interval(Duration::from_millis(2));
        let report = sim::run(&scenario, &mut bus, None, &mut |_, _| true).unwrap();
        let case = format!("one in {one_in}, repeat {repeat}");
        assert!(report.passed, "{case}: {}", report.summary());
        assert_eq!(report.frames_digest, expected.frames_digest, "{case}");
        assert_eq!(report.joint_frames_digest, expected.joint_frames_digest);
        assert_eq!(report.heartbeats, expected.heartbeats);
        let retries = bus.retries();
        let lossy = bus.into_port();
        stop.store(true, Ordering::Relaxed);
        let counters = server.join().unwrap();
        if repeat {
            // Every step twice, the start too; each repeat answered alone.
            assert!(counters.repeated > counters.steps, "{case}: {counters:?}");
        } else {
            // Of the thousand-odd clock frames a quarter were lost: some
            // were the controller's answers, whose steps came again.
            assert!(lossy.dropped > 0 && retries > 0, "{case}");
            assert!(counters.repeated > 0, "{case}: {counters:?}");
        }
    }
}

/// The controller's side of virtual time, frame by frame: a start is
/// answered, and resets only for a token it has not seen; a step is run
/// once, at its end, and a repeat of it is answered alone; a step begun
/// again drops its first begin's frames; frames outside a step are
/// dropped and counted; time does not go back.
#[test]
fn the_served_controller_takes_each_start_and_step_once() {
    use handctl_core::Instant;
    let (mut host, device) = virtual_bus::pair();
    let (stop, server) = start(device, 0);
    let settle = |host: &mut Endpoint| -> Vec<CanFrame> {
        // The server answers within its loop's period; wait for quiet.
        let mut all = Vec::new();
        let mut quiet = 0;
        while quiet < 50 {
            std::thread::sleep(Duration::from_millis(2));
            let got = host.drain();
            quiet = if got.is_empty() { quiet + 1 } else { 0 };
            all.extend(got);
        }
        all
    };
    let send = |host: &mut Endpoint, frame: ClockFrame| host.transmit(&frame.emit()).unwrap();
    use handctl_core::wire::{Encoder, Mode, ModeCommand, NodeId};
    let command = Encoder::new(NodeId::DEFAULT).encode(
        &ModeCommand {
            mode: Mode::Exoskeleton,
        }
        .into(),
    );
    let token = RunToken::new(7);
    send(&mut host, ClockFrame::Start(token));
    send(&mut host, ClockFrame::Start(token));
    let got = settle(&mut host);
    assert_eq!(
        got.iter().filter_map(ClockFrame::parse).collect::<Vec<_>>(),
        [ClockFrame::Started(token); 2]
    );
    // Outside a step: dropped.
    host.transmit(&command).unwrap();
    let at = Step {
        number: 0,
        sending: 0,
        at: Instant::from_micros(20_000),
    };
    // A begin, a frame, a lost end; the step begun again with its frame.
    send(&mut host, ClockFrame::Begin(at));
    host.transmit(&command).unwrap();
    send(&mut host, ClockFrame::Begin(at));
    host.transmit(&command).unwrap();
    send(&mut host, ClockFrame::End(at));
    let first = settle(&mut host);
    assert_eq!(
        first.last().and_then(ClockFrame::parse),
        Some(ClockFrame::Done(at))
    );
    let answers: Vec<CanFrame> = first
        .iter()
        .filter(|f| ClockFrame::parse(f).is_none())
        .copied()
        .collect();
    // The whole step again: answered, nothing run.
    send(&mut host, ClockFrame::Begin(at));
    host.transmit(&command).unwrap();
    send(&mut host, ClockFrame::End(at));
    assert_eq!(settle(&mut host), [ClockFrame::Done(at).emit()]);
    // A step before the last: ignored.
    let earlier = Step {
        number: 1,
        sending: 0,
        at: Instant::from_micros(10_000),
    };
    send(&mut host, ClockFrame::Begin(earlier));
    send(&mut host, ClockFrame::End(earlier));
    assert_eq!(settle(&mut host), []);
    stop.store(true, Ordering::Relaxed);
    let counters = server.join().unwrap();
    assert_eq!(counters.steps, 1, "{counters:?}");
    assert_eq!(counters.repeated, 2, "{counters:?}");
    assert_eq!(counters.outside_steps, 1, "{counters:?}");
    // The one step ran its one frame: the same answers as a fresh
    // controller given that frame alone at that instant.
    let mut alone = InProcess::new(ControllerConfig::default());
    let expected = {
        use handctl_host_sim::target::Target;
        alone.send(&command).unwrap();
        alone.advance(Duration::from_micros(20_000)).unwrap();
        let mut frames = Vec::new();
        while let Some(frame) = alone.receive(Duration::ZERO).unwrap() {
            frames.push(frame);
        }
        frames
    };
    assert!(!expected.is_empty());
    assert_eq!(answers, expected);
}
