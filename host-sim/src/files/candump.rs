//! The candump log format of can-utils (`candump -l`), which python-can,
//! cantools and `canplayer` read:
//!
//! ```text
//! (1735270496.916858) can0 110#00112233
//! ```
//!
//! A standard identifier has 3 hex digits, an extended one 8; `#R` marks a
//! remote frame (optionally followed by its DLC digit).

use handctl_core::CanFrame;
use std::fmt::Write as _;
use std::io::{BufRead, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// One line of a log.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LogEntry {
    /// Microseconds since the Unix epoch.
    pub timestamp_micros: u64,
    /// The frame.
    pub frame: CanFrame,
}

/// A line that is not candump log format.
#[derive(Debug, thiserror::Error)]
#[error("{path}:{line}: {what}")]
pub struct CandumpError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line number.
    pub line: usize,
    /// What is wrong.
    pub what: String,
}

/// Formats one frame as a log line, without newline.
pub fn format_line(timestamp_micros: u64, interface: &str, frame: &CanFrame) -> String {
    let mut line = format!(
        "({}.{:06}) {interface} ",
        timestamp_micros / 1_000_000,
        timestamp_micros % 1_000_000
    );
    if frame.is_extended() {
        let _ = write!(line, "{:08X}#", frame.raw_id());
    } else {
        let _ = write!(line, "{:03X}#", frame.raw_id());
    }
    if frame.is_remote() {
        let _ = write!(line, "R{}", frame.dlc());
    } else {
        for byte in frame.data() {
            let _ = write!(line, "{byte:02X}");
        }
    }
    line
}

/// Parses one log line.
pub fn parse_line(line: &str) -> Result<LogEntry, String> {
    let mut fields = line.split_whitespace();
    let stamp = fields.next().ok_or("empty line")?;
    let stamp = stamp
        .strip_prefix('(')
        .and_then(|s| s.strip_suffix(')'))
        .ok_or("timestamp must look like (seconds.micros)")?;
    let (seconds, fraction) = stamp
        .split_once('.')
        .ok_or("timestamp needs a fractional part")?;
    let seconds: u64 = seconds.parse().map_err(|_| "bad timestamp seconds")?;
    if fraction.len() > 6 || !fraction.bytes().all(|b| b.is_ascii_digit()) {
        return Err("bad timestamp fraction (at most six digits)".into());
    }
    let micros: u64 = format!("{fraction:0<6}")
        .parse()
        .map_err(|_| "bad timestamp fraction")?;
    let timestamp_micros = seconds
        .checked_mul(1_000_000)
        .and_then(|m| m.checked_add(micros))
        .filter(|&t| t <= MAX_TIMESTAMP_MICROS)
        .ok_or_else(|| format!("timestamp {seconds}.{fraction} is beyond the year 9999"))?;
    let _interface = fields.next().ok_or("missing interface name")?;
    let frame = fields.next().ok_or("missing frame")?;
    let (id, data) = frame
        .split_once('#')
        .ok_or("frame must look like ID#DATA")?;
    let raw_id = u32::from_str_radix(id, 16).map_err(|_| format!("bad identifier {id:?}"))?;
    let frame = if let Some(dlc) = data.strip_prefix('R') {
        let dlc = if dlc.is_empty() {
            0
        } else {
            dlc.parse().map_err(|_| "bad remote DLC")?
        };
        let id = if id.len() > 3 {
            embedded_can::ExtendedId::new(raw_id).map(embedded_can::Id::Extended)
        } else {
            u16::try_from(raw_id)
                .ok()
                .and_then(embedded_can::StandardId::new)
                .map(embedded_can::Id::Standard)
        };
        id.and_then(|id| CanFrame::remote(id, dlc))
    } else {
        if data.len() % 2 != 0 || data.len() > 16 {
            return Err(format!("bad data {data:?}"));
        }
        let bytes: Result<Vec<u8>, _> = (0..data.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(data.get(i..i + 2).unwrap_or("?"), 16))
            .collect();
        let bytes = bytes.map_err(|_| format!("bad data {data:?}"))?;
        if id.len() > 3 {
            CanFrame::extended(raw_id, &bytes)
        } else {
            u16::try_from(raw_id)
                .ok()
                .and_then(|id| CanFrame::standard(id, &bytes))
        }
    }
    .ok_or_else(|| format!("identifier {id} out of range"))?;
    Ok(LogEntry {
        timestamp_micros,
        frame,
    })
}

/// The latest timestamp a log may carry: 9999-12-31, in microseconds since
/// the Unix epoch.
pub const MAX_TIMESTAMP_MICROS: u64 = 253_402_300_799_999_999;

/// The longest line a log may have, bytes (a candump line is under 60).
pub const MAX_LINE_BYTES: usize = 1024;

/// The most entries a log may have: 50 Hz of four frames both ways for
/// about 35 hours; a longer recording is split.
pub const MAX_ENTRIES: usize = 50_000_000;

/// Reads a whole log file, a line at a time: a line longer than
/// [`MAX_LINE_BYTES`], more than [`MAX_ENTRIES`] entries, invalid UTF-8 or a
/// malformed line is an error naming the line, so that no input (not even
/// `/dev/zero`) can make it allocate without bound.
pub fn read_log(path: &Path) -> Result<Vec<LogEntry>, CandumpError> {
    use std::io::Read;
    let error = |line, what: String| CandumpError {
        path: path.to_path_buf(),
        line,
        what,
    };
    let file = std::fs::File::open(path).map_err(|e| error(0, e.to_string()))?;
    let mut reader = std::io::BufReader::new(file);
    let mut entries = Vec::new();
    let mut bytes = Vec::with_capacity(MAX_LINE_BYTES + 1);
    for number in 1.. {
        bytes.clear();
        let read = (&mut reader)
            .take(MAX_LINE_BYTES as u64 + 1)
            .read_until(b'\n', &mut bytes)
            .map_err(|e| error(number, e.to_string()))?;
        if read == 0 {
            break;
        }
        if bytes.len() > MAX_LINE_BYTES {
            return Err(error(
                number,
                format!("line longer than {MAX_LINE_BYTES} bytes"),
            ));
        }
        let line =
            std::str::from_utf8(&bytes).map_err(|_| error(number, "not UTF-8 text".into()))?;
        if line.trim().is_empty() {
            continue;
        }
        if entries.len() == MAX_ENTRIES {
            return Err(error(
                number,
                format!("more than {MAX_ENTRIES} entries: split the log"),
            ));
        }
        entries.push(parse_line(line.trim_end()).map_err(|what| error(number, what))?);
    }
    Ok(entries)
}

/// Writes frames to a candump log file.
///
/// A log to a regular file is written beside it as `NAME.partial` and
/// renamed over `NAME` when it is finished (or dropped): `NAME` is never
/// half written, and a run killed outright leaves the old file and the
/// partial one. A device or a pipe (`/dev/stdout`, `/dev/full`) is
/// written directly.
pub struct FrameLog {
    out: BufWriter<std::fs::File>,
    interface: String,
    epoch_micros: u64,
    /// The first write that failed: a log never stops a run, but
    /// [`FrameLog::finish`] reports it.
    failed: Option<std::io::Error>,
    /// The partial file and the name it gets when done.
    rename: Option<(std::path::PathBuf, std::path::PathBuf)>,
}

impl FrameLog {
    /// Creates the log at `path` (replacing it when done). Simulated times
    /// are counted from now.
    pub fn create(path: &Path, interface: &str) -> std::io::Result<Self> {
        let epoch = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap_or_default();
        Self::create_at(path, interface, epoch.as_micros() as u64)
    }

    /// Creates the log at `path`, simulated times counted from
    /// `epoch_micros` after the Unix epoch: with a fixed epoch, the same run
    /// writes the same bytes (the golden logs of `tests/golden/`).
    pub fn create_at(path: &Path, interface: &str, epoch_micros: u64) -> std::io::Result<Self> {
        let special = std::fs::metadata(path).is_ok_and(|m| !m.is_file());
        let (file, rename) = if special {
            (std::fs::OpenOptions::new().write(true).open(path)?, None)
        } else {
            let mut name = path.file_name().unwrap_or_default().to_os_string();
            name.push(".partial");
            let partial = path.with_file_name(name);
            let file = std::fs::File::create(&partial)?;
            (file, Some((partial, path.to_path_buf())))
        };
        Ok(FrameLog {
            out: BufWriter::new(file),
            interface: interface.to_string(),
            epoch_micros,
            failed: None,
            rename,
        })
    }

    /// Logs `frame` at the current wall-clock time.
    pub fn record(&mut self, frame: &CanFrame) {
        let now = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap_or_default();
        self.write(now.as_micros() as u64, frame);
    }

    /// Logs `frame` at `offset` after the log was created (simulated time).
    pub fn record_at(&mut self, offset: Duration, frame: &CanFrame) {
        self.write(self.epoch_micros + offset.as_micros() as u64, frame);
    }

    fn write(&mut self, timestamp_micros: u64, frame: &CanFrame) {
        // A full disk must not stop the simulation; `finish` reports it.
        if self.failed.is_some() {
            return;
        }
        if let Err(error) = writeln!(
            self.out,
            "{}",
            format_line(timestamp_micros, &self.interface, frame)
        ) {
            self.failed = Some(error);
        }
    }

    /// Flushes to disk.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    /// Flushes and closes the log and gives it its name: the first write
    /// that failed, or the flush's or the rename's error (the partial file
    /// then stays).
    pub fn finish(mut self) -> std::io::Result<()> {
        if let Some(error) = self.failed.take() {
            self.rename = None;
            return Err(error);
        }
        self.out.flush()?;
        self.out.get_ref().sync_all().or_else(|error| {
            // Character devices and pipes cannot sync; their writes went
            // out already.
            match error.kind() {
                std::io::ErrorKind::InvalidInput | std::io::ErrorKind::Unsupported => Ok(()),
                _ => Err(error),
            }
        })?;
        match self.rename.take() {
            Some((partial, path)) => std::fs::rename(partial, path),
            None => Ok(()),
        }
    }
}

impl Drop for FrameLog {
    /// A log not finished (a run that failed or was interrupted) still
    /// keeps what it recorded, under its name.
    fn drop(&mut self) {
        if self.out.flush().is_ok()
            && let Some((partial, path)) = self.rename.take()
        {
            let _ = std::fs::rename(partial, path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_replaces_its_file_only_when_done() {
        let dir = std::env::temp_dir().join(format!("handctl-log-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("run.log");
        let partial = dir.join("run.log.partial");
        std::fs::write(&path, "the old log\n").unwrap();
        let frame = CanFrame::standard(0x110, &[1, 2]).unwrap();
        let mut log = FrameLog::create_at(&path, "can0", 0).unwrap();
        log.record_at(Duration::from_micros(20), &frame);
        log.flush().unwrap();
        // While it runs, the old file is whole and the new one beside it.
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "the old log\n");
        assert!(partial.exists());
        log.finish().unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "(0.000020) can0 110#0102\n"
        );
        assert!(!partial.exists());
        // Dropped unfinished (a failed run): what it recorded, under its name.
        let mut log = FrameLog::create_at(&path, "can0", 0).unwrap();
        log.record_at(Duration::from_micros(40), &frame);
        drop(log);
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "(0.000040) can0 110#0102\n"
        );
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn formats_like_candump() {
        let frame = CanFrame::standard(0x110, &[0x00, 0x11, 0x22, 0x33]).unwrap();
        assert_eq!(
            format_line(1_735_270_496_916_858, "can0", &frame),
            "(1735270496.916858) can0 110#00112233"
        );
        let frame = CanFrame::extended(0x1ABCDE, &[]).unwrap();
        assert_eq!(
            format_line(5, "vcan0", &frame),
            "(0.000005) vcan0 001ABCDE#"
        );
    }

    proptest::proptest! {
        #[test]
        fn lines_round_trip(ts in 0u64..4_000_000_000_000_000, id in 0u16..0x800, data in proptest::collection::vec(proptest::num::u8::ANY, 0..=8)) {
            let frame = CanFrame::standard(id, &data).unwrap();
            let entry = parse_line(&format_line(ts, "can0", &frame)).unwrap();
            proptest::prop_assert_eq!(entry, LogEntry { timestamp_micros: ts, frame });
        }

        #[test]
        fn arbitrary_text_never_panics(line in ".{0,64}") {
            let _ = parse_line(&line);
        }
    }
}
