use super::*;

fn encoded(frame: &CanFrame) -> ([u8; MAX_LINE], usize) {
    let mut out = [0u8; MAX_LINE];
    let len = encode_frame(frame, &mut out);
    (out, len)
}

#[test]
fn encodes_lawicel_lines() {
    let frame = CanFrame::standard(0x110, &[0x00, 0x11, 0xAB]).unwrap();
    let (out, len) = encoded(&frame);
    assert_eq!(&out[..len], b"t11030011AB\r");
    let frame = CanFrame::extended(0x1234567, &[]).unwrap();
    let (out, len) = encoded(&frame);
    assert_eq!(&out[..len], b"T012345670\r");
    let frame = CanFrame::remote(frame.id(), 2).unwrap();
    let (out, len) = encoded(&frame);
    assert_eq!(&out[..len], b"R012345672\r");
}

#[test]
fn each_malformed_line_gets_its_error() {
    assert_eq!(
        Command::parse(b"t11"),
        Err(SlcanError::BadLength { length: 3 })
    );
    assert_eq!(
        Command::parse(b"t1G00"),
        Err(SlcanError::BadHex { position: 2 })
    );
    assert_eq!(Command::parse(b"t8000"), Err(SlcanError::IdOutOfRange));
    assert_eq!(Command::parse(b"T200000000"), Err(SlcanError::IdOutOfRange));
    assert_eq!(
        Command::parse(b"t1109"),
        Err(SlcanError::DlcOutOfRange { dlc: 9 })
    );
    assert_eq!(
        Command::parse(b"t1101AABB"),
        Err(SlcanError::BadLength { length: 9 })
    );
    assert_eq!(
        Command::parse(b"S9"),
        Err(SlcanError::UnknownBitrate { byte: b'9' })
    );
    assert_eq!(
        Command::parse(b"Q"),
        Err(SlcanError::UnknownCommand { byte: b'Q' })
    );
    assert_eq!(
        Command::parse(b"OO"),
        Err(SlcanError::BadLength { length: 2 })
    );
    assert_eq!(
        Command::parse(b"S6"),
        Ok(Command::SetBitrate(Bitrate::K500))
    );
    assert_eq!(Command::parse(b""), Ok(Command::Empty));
}

#[test]
fn device_follows_the_lawicel_state_rules() {
    let mut device = Device::new();
    assert_eq!(device.handle(b"t1100").reply, Reply::Error, "closed");
    assert_eq!(device.handle(b"S6").reply, Reply::Ok);
    assert_eq!(device.handle(b"O").reply, Reply::Ok);
    assert_eq!(
        device.handle(b"S4").reply,
        Reply::Error,
        "bit rate while open"
    );
    let action = device.handle(b"t1101FF");
    assert_eq!(action.reply, Reply::Transmitted { extended: false });
    assert_eq!(action.frame.unwrap().data(), &[0xFF]);
    assert_eq!(device.handle(b"C").reply, Reply::Ok);
    assert!(!device.is_open());
    assert_eq!(device.handle(b"L").reply, Reply::Ok);
    assert_eq!(device.handle(b"t1100").reply, Reply::Error, "listen-only");
    assert_eq!(device.bitrate(), Some(Bitrate::K500));
}

#[test]
fn line_buffer_splits_and_discards_overlong_lines() {
    let mut lines = LineBuffer::<4>::new();
    let mut events = [None; 3];
    let mut count = 0;
    for &b in b"O\r\nabcdef\r\x07" {
        if let Some(event) = lines.push(b) {
            events[count] = Some(match event {
                LineEvent::Line(l) => l.len() as i32,
                LineEvent::Overflow => -1,
                LineEvent::Bell => -2,
            });
            count += 1;
        }
    }
    assert_eq!(events, [Some(1), Some(-1), Some(-2)]);
}

#[test]
fn host_side_reads_frames_and_acknowledgements() {
    assert_eq!(DeviceLine::parse(b""), Ok(DeviceLine::Ok));
    assert_eq!(DeviceLine::parse(b"z"), Ok(DeviceLine::Transmitted));
    assert!(matches!(
        DeviceLine::parse(b"t3000"),
        Ok(DeviceLine::Frame(_))
    ));
    assert!(DeviceLine::parse(b"x").is_err());
}

#[test]
fn a_step_of_virtual_time_is_begun_ended_and_answered_in_order() {
    let mut device = Device::new();
    let begin = |at: u64| {
        let mut out = [0u8; MAX_LINE];
        let len = virtual_time::encode_instant(Instant::from_micros(at), &mut out);
        (out, len)
    };
    let (line, len) = begin(1_000_000);
    assert_eq!(&line[..len], b"@00000000000F4240\r");
    assert_eq!(device.virtual_now(), None);
    let action = device.handle(&line[..len - 1]);
    assert_eq!(action.reply, Reply::Silent);
    assert_eq!(
        action.step,
        Some(StepLine::Begin(Instant::from_micros(1_000_000)))
    );
    assert_eq!(device.virtual_now(), Some(Instant::from_micros(1_000_000)));
    // The clock may be set again before the end.
    assert_eq!(device.handle(&line[..len - 1]).reply, Reply::Silent);
    assert_eq!(
        device.handle(b"!B").step,
        Some(StepLine::Bus(BusEvent::BusOff))
    );
    assert_eq!(device.handle(b"@").step, Some(StepLine::End));
    // An end before any begin, and time going back, are refused.
    assert_eq!(Device::new().handle(b"@").reply, Reply::Error);
    let (earlier, len) = begin(999_999);
    assert_eq!(device.handle(&earlier[..len - 1]).reply, Reply::Error);
    assert_eq!(device.virtual_now(), Some(Instant::from_micros(1_000_000)));
    // The same instant again is a new step.
    assert_eq!(device.handle(&line[..18 - 1]).reply, Reply::Silent);
    // The host reads the device's answer.
    assert_eq!(
        DeviceLine::parse(&line[..len - 1]),
        Ok(DeviceLine::StepDone(Instant::from_micros(1_000_000)))
    );
}

#[test]
fn malformed_virtual_time_lines_are_refused() {
    let mut device = Device::new();
    for line in [
        &b"@12"[..],
        b"@00000000000F424G",
        b"@00000000000F42400",
        b"!",
        b"!X",
        b"!BB",
    ] {
        let action = device.handle(line);
        assert_eq!(action.reply, Reply::Error, "{line:?}");
        assert_eq!(action.step, None);
    }
    let mut out = [0u8; MAX_LINE];
    let len = virtual_time::encode_instant(Instant::from_micros(u64::MAX), &mut out);
    assert_eq!(
        virtual_time::parse_instant(&out[..len - 1]),
        Ok(Instant::from_micros(u64::MAX))
    );
}
