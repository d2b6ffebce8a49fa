//! The SocketCAN backend on a real `vcan0`, where one exists: in the CAN
//! lab's guest (scripts/can-lab.sh), which sets `HANDCTL_REQUIRE_SOCKETCAN`
//! so that a missing interface fails instead of skipping. The development
//! machine's kernel has no AF_CAN, so there the test reports that it was
//! skipped and why; the backend is still compiled with every test build.

use embedded_can::nb::Can;
use handctl_core::CanFrame;
use handctl_host_sim::transport::receive_timeout;
use handctl_host_sim::transport::socketcan::SocketCan;
use std::time::Duration;

#[test]
fn frames_cross_vcan0() {
    if !std::path::Path::new("/sys/class/net/vcan0").exists() {
        assert!(
            std::env::var_os("HANDCTL_REQUIRE_SOCKETCAN").is_none(),
            "HANDCTL_REQUIRE_SOCKETCAN is set and there is no vcan0"
        );
        eprintln!(
            "skipped: no vcan0 interface (needs a kernel with AF_CAN and `ip link add vcan0 type vcan`)"
        );
        return;
    }
    let mut a = SocketCan::open("vcan0").unwrap();
    let mut b = SocketCan::open("vcan0").unwrap();
    let frame = CanFrame::standard(0x110, &[1, 2, 3, 4, 5, 6, 7, 8]).unwrap();
    a.transmit(&frame).unwrap();
    assert_eq!(
        receive_timeout(&mut b, Duration::from_secs(1)).unwrap(),
        Some(frame)
    );
}
