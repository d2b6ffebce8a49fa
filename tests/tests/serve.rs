//! `serve_controller` as an SLCAN device, driven by the SLCAN client over TCP.

use embedded_can::nb::Can;
use handctl_core::controller::ControllerConfig;
use handctl_core::slcan::Bitrate;
use handctl_core::wire::{Encoder, FaultCode, Message, Mode, ModeCommand, PotSamples};
use handctl_host_sim::transport::receive_timeout;
use handctl_host_sim::transport::slcan_server::{ServeOptions, serve_controller};
use handctl_host_sim::transport::slcan_tcp::SlcanClient;
use std::net::TcpListener;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// A server on a free port of the loopback in a thread: its address, its
/// stop flag and the thread, which returns its counters.
fn start_server(
    options: ServeOptions,
) -> (
    std::net::SocketAddr,
    Arc<AtomicBool>,
    std::thread::JoinHandle<handctl_host_sim::transport::slcan_server::ServeCounters>,
) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let server = {
        let stop = stop.clone();
        std::thread::spawn(move || serve_controller(&listener, &options, &stop, None).unwrap())
    };
    (address, stop, server)
}

#[test]
fn a_client_gets_joint_commands_and_heartbeats() {
    let (address, _stop, server) = start_server(ServeOptions {
        once: true,
        ..ServeOptions::new(ControllerConfig::default())
    });
    let mut client = SlcanClient::connect(address).unwrap();
    // Frames are refused while the channel is closed.
    assert!(client.command("t1100", Duration::from_secs(2)).is_err());
    client.open(Bitrate::K500, Duration::from_secs(2)).unwrap();
    let mut encoder = Encoder::new(handctl_core::wire::NodeId::DEFAULT);
    client
        .transmit(
            &encoder.encode(
                &ModeCommand {
                    mode: Mode::Exoskeleton,
                }
                .into(),
            ),
        )
        .unwrap();
    for group in 0..4 {
        let frame = encoder.encode(&PotSamples::new(group, [2048 + 512; 4]).unwrap().into());
        client.transmit(&frame).unwrap();
    }
    let mut joints = Vec::new();
    let mut heartbeats = 0;
    while joints.len() < 4 || heartbeats == 0 {
        let frame = receive_timeout(&mut client, Duration::from_secs(5))
            .unwrap()
            .expect("an answer");
        match Message::parse(&frame, handctl_core::wire::NodeId::DEFAULT)
            .unwrap()
            .0
        {
            Message::JointCommand(command) => joints.push(command),
            Message::Status(_) => heartbeats += 1,
            // One sample and then silence: the input goes stale after 60 ms.
            Message::Fault(fault) => assert_eq!(fault.code, FaultCode::InputTimeout),
            other => panic!("unexpected {other:?}"),
        }
    }
    assert!(joints.iter().all(|j| j.decidegrees() == [375; 4]));
    assert_eq!(client.counters().transmit_acks, 5);
    drop(client);
    let counters = server.join().unwrap();
    assert_eq!(counters.sessions, 1);
    assert_eq!(counters.frames_in, 5);
}

/// 200 samples in one TCP write (800 frames): every one answered with its
/// four joint commands, none lost to a full outbox.
#[test]
fn a_burst_in_one_write_is_answered_in_full() {
    let (address, _stop, server) = start_server(ServeOptions {
        once: true,
        ..ServeOptions::new(ControllerConfig::default())
    });
    let mut client = SlcanClient::connect(address).unwrap();
    client.open(Bitrate::K500, Duration::from_secs(2)).unwrap();
    let mut encoder = Encoder::new(handctl_core::wire::NodeId::DEFAULT);
    let mut burst = Vec::new();
    let line = |frame: &handctl_core::CanFrame, burst: &mut Vec<u8>| {
        let mut out = [0u8; handctl_core::slcan::MAX_LINE];
        let len = handctl_core::slcan::encode_frame(frame, &mut out);
        burst.extend_from_slice(&out[..len]);
    };
    let select = encoder.encode(
        &ModeCommand {
            mode: Mode::Exoskeleton,
        }
        .into(),
    );
    line(&select, &mut burst);
    let samples = 200;
    for k in 0..samples {
        for group in 0..4 {
            let counts = [2048 + (k % 50) as u16; 4];
            let frame = encoder.encode(&PotSamples::new(group, counts).unwrap().into());
            line(&frame, &mut burst);
        }
    }
    client.write_bytes(&burst).unwrap();
    let mut joints = 0;
    let deadline = std::time::Instant::now() + Duration::from_secs(20);
    while joints < 4 * samples && std::time::Instant::now() < deadline {
        let Some(frame) = receive_timeout(&mut client, Duration::from_millis(500)).unwrap() else {
            continue;
        };
        match Message::parse(&frame, handctl_core::wire::NodeId::DEFAULT)
            .unwrap()
            .0
        {
            Message::JointCommand(_) => joints += 1,
            Message::Fault(fault) => assert_ne!(fault.code, FaultCode::TxOverflow),
            _ => {}
        }
    }
    assert_eq!(joints, 4 * samples);
    drop(client);
    let counters = server.join().unwrap();
    assert_eq!(counters.frames_in, 1 + 4 * samples as u64);
}

/// Three clients at once: one that opens the channel and never reads, one
/// that sends a sample and then only reads, one that sends 150 bursts of
/// 1 000 frames (each read back before the next). Each sees the bus; the sample and every
/// burst are answered in full; the silent client is dropped once what it
/// left unread passes the bound (after the kernel's buffers are full, a few
/// megabytes at most); the server ends when told to.
#[test]
fn three_clients_at_once_and_one_that_never_reads() {
    use std::io::Write;
    let (address, stop, server) = start_server(ServeOptions {
        max_pending: 256 << 10,
        ..ServeOptions::new(ControllerConfig::default())
    });
    let mut silent = std::net::TcpStream::connect(address).unwrap();
    silent.write_all(b"C\rS6\rO\r").unwrap();
    let mut sampler = SlcanClient::connect(address).unwrap();
    sampler.open(Bitrate::K500, Duration::from_secs(5)).unwrap();
    let mut burster = SlcanClient::connect(address).unwrap();
    burster.open(Bitrate::K500, Duration::from_secs(5)).unwrap();
    let joints_until = |client: &mut SlcanClient, want: usize| {
        let mut joints = 0;
        let deadline = std::time::Instant::now() + Duration::from_secs(60);
        while joints < want {
            assert!(std::time::Instant::now() < deadline, "{joints} of {want}");
            if let Some(frame) = receive_timeout(client, Duration::from_millis(100)).unwrap()
                && let Message::JointCommand(_) =
                    Message::parse(&frame, handctl_core::wire::NodeId::DEFAULT)
                        .unwrap()
                        .0
            {
                joints += 1;
            }
        }
    };
    let mut encoder = Encoder::new(handctl_core::wire::NodeId::DEFAULT);
    let line = |frame: &handctl_core::CanFrame, out: &mut Vec<u8>| {
        let mut bytes = [0u8; handctl_core::slcan::MAX_LINE];
        let len = handctl_core::slcan::encode_frame(frame, &mut bytes);
        out.extend_from_slice(&bytes[..len]);
    };
    let mut first = Vec::new();
    line(
        &encoder.encode(
            &ModeCommand {
                mode: Mode::Exoskeleton,
            }
            .into(),
        ),
        &mut first,
    );
    for group in 0..4 {
        line(
            &encoder.encode(&PotSamples::new(group, [2048; 4]).unwrap().into()),
            &mut first,
        );
    }
    sampler.write_bytes(&first).unwrap();
    joints_until(&mut sampler, 4);
    for burst in 0..150u32 {
        let mut bytes = Vec::new();
        for k in 0..250u32 {
            for group in 0..4 {
                let counts = [2048 + ((burst + k) % 50) as u16; 4];
                line(
                    &encoder.encode(&PotSamples::new(group, counts).unwrap().into()),
                    &mut bytes,
                );
            }
        }
        burster.write_bytes(&bytes).unwrap();
        joints_until(&mut burster, 1000);
        // The sampler keeps reading: it sees the burster's frames and the
        // answers to them, as a node on the bus does.
        while receive_timeout(&mut sampler, Duration::ZERO)
            .unwrap()
            .is_some()
        {}
    }
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let counters = server.join().unwrap();
    assert_eq!(counters.sessions, 3);
    assert_eq!(counters.clients_dropped, 1, "{counters:?}");
    assert_eq!(counters.frames_in, 5 + 150 * 1000);
    drop(silent);
}
