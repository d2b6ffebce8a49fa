//! The controller as a node on a CAN port (`handctl serve --socketcan`'s
//! loop) and the simulator's bus target, over the in-process bus: on the
//! bus's clock frames the run is frame for frame the in-process one, with
//! foreign frames flooding the bus beside it, and a second run on the same
//! server starts afresh. The same loop runs on a kernel `vcan0` in the CAN
//! lab (tests/tests/can_lab.rs).

use embedded_can::nb::Can;
use handctl_core::CanFrame;
use handctl_core::controller::ControllerConfig;
use handctl_host_sim::files::scenario::Scenario;
use handctl_host_sim::runs::sim;
use handctl_host_sim::target::bus::Bus;
use handctl_host_sim::target::inproc::InProcess;
use handctl_host_sim::transport::TransportError;
use handctl_host_sim::transport::can_device::{DeviceClock, DeviceCounters, serve_port};
use handctl_host_sim::transport::virtual_bus::{self, Endpoint};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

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
        self.seed ^= self.seed << 13;
        self.seed ^= self.seed >> 7;
        self.seed ^= self.seed << 17;
        self.seed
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
