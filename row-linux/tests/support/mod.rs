//! Helpers that many row-linux tests share: the `row-follow` binary as a
//! command, a deadline for a test body, and the BNO055's replayed I2C
//! transactions.
#![allow(dead_code)]

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use row_linux::scip::reply_len;

/// The `row-follow` binary this test run built, as a command to add
/// arguments to.
pub fn row_follow() -> Command {
    Command::new(env!("CARGO_BIN_EXE_row-follow"))
}

/// Writes `contents` to the file `name` in `dir`; returns its path.
pub fn write_file(dir: &Path, name: &str, contents: impl AsRef<[u8]>) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

/// Writes `contents` to the file `name` in a new temporary folder; returns
/// the folder (removed when dropped) and the file's path.
pub fn temp_file(name: &str, contents: impl AsRef<[u8]>) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(dir.path(), name, contents);
    (dir, path)
}

/// `row-follow sim ARGS…`, run to its end.
pub fn sim(args: &[&str]) -> Output {
    row_follow().arg("sim").args(args).output().unwrap()
}

/// `row-follow replay ARGS…`, run to its end.
pub fn replay(args: &[&str]) -> Output {
    row_follow().arg("replay").args(args).output().unwrap()
}

/// Stdout of a command that prints one JSON document a line, parsed.
pub fn json_lines(stdout: Vec<u8>) -> Vec<serde_json::Value> {
    String::from_utf8(stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Fails the test, showing stderr, unless the command succeeded.
pub fn assert_success(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A TCP connection to `addr` (at most 1 s to connect) whose reads and
/// writes give up after 500 ms.
pub fn connect_bounded(addr: SocketAddr) -> TcpStream {
    let stream = TcpStream::connect_timeout(&addr, Duration::from_secs(1)).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_millis(500)))
        .unwrap();
    stream
        .set_write_timeout(Some(Duration::from_millis(500)))
        .unwrap();
    stream
}

/// A raw SCIP session over [`connect_bounded`]: send lines, frame replies
/// by their empty line.
pub struct RawScip {
    /// The connection.
    pub stream: TcpStream,
    rx: Vec<u8>,
}

impl RawScip {
    /// Connects to a SCIP server at `addr`.
    pub fn connect(addr: SocketAddr) -> RawScip {
        RawScip {
            stream: connect_bounded(addr),
            rx: Vec::new(),
        }
    }

    /// Sends `line` as it is.
    pub fn send(&mut self, line: &[u8]) {
        self.stream.write_all(line).unwrap();
    }

    /// The next reply and the instant its last byte was read.
    pub fn reply_at(&mut self) -> (Vec<u8>, Instant) {
        let mut chunk = [0u8; 8192];
        loop {
            if let Some(n) = reply_len(&self.rx) {
                return (self.rx.drain(..n).collect(), Instant::now());
            }
            let n = self.stream.read(&mut chunk).expect("a reply in time");
            assert!(n > 0, "server closed");
            self.rx.extend_from_slice(&chunk[..n]);
        }
    }

    /// The next reply.
    pub fn reply(&mut self) -> Vec<u8> {
        self.reply_at().0
    }

    /// Sends `line` and returns the next reply.
    pub fn ask(&mut self, line: &[u8]) -> Vec<u8> {
        self.send(line);
        self.reply()
    }
}

/// Runs `f` on its own thread and fails if it takes longer than `limit`.
pub fn within<T: Send + 'static>(limit: Duration, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(limit) {
        Ok(v) => v,
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("test took longer than {limit:?}"),
        Err(mpsc::RecvTimeoutError::Disconnected) => panic!("test body panicked"),
    }
}

/// The BNO055 on the I2C bus as embedded-hal-mock replays it. The register
/// sequence is the `bno055` 0.4 crate's: every access first selects
/// register page 0 (`PAGE_ID` 0x07), reads are write-then-read of a register
/// address, writes are `[register, value]`.
pub mod bno055 {
    use embedded_hal_mock::eh1::i2c::Transaction as T;

    /// The chip's I2C address.
    pub const ADDR: u8 = 0x28;

    /// Selecting register page 0.
    pub fn page0() -> T {
        T::write(ADDR, vec![0x07, 0x00])
    }

    /// `init()`: page, chip id, soft reset, normal power, clear SYS_TRIGGER.
    pub fn init() -> Vec<T> {
        vec![
            page0(),
            page0(),
            T::write_read(ADDR, vec![0x00], vec![0xA0]),
            page0(),
            T::write(ADDR, vec![0x3F, 0x20]),
            page0(),
            T::write(ADDR, vec![0x3E, 0x00]),
            T::write(ADDR, vec![0x3F, 0x00]),
        ]
    }

    /// The start of `init()` on a chip whose id register answers `id`
    /// (a BNO055 answers 0xA0), where a driver must stop.
    pub fn chip_id_read(id: u8) -> Vec<T> {
        vec![page0(), page0(), T::write_read(ADDR, vec![0x00], vec![id])]
    }

    /// Switching to the IMU fusion mode.
    pub fn imu_mode() -> Vec<T> {
        vec![page0(), T::write(ADDR, vec![0x3D, 0x08])]
    }

    /// `init()`, IMU mode, then one gyro read per bias sample (raw z).
    pub fn start_sequence(bias_samples: &[i16]) -> Vec<T> {
        let mut t = init();
        t.extend(imu_mode());
        for z in bias_samples {
            t.extend(gyro_read(*z));
        }
        t
    }

    /// One gyro read returning raw z (1/16 °/s).
    pub fn gyro_read(z: i16) -> Vec<T> {
        let [zl, zh] = z.to_le_bytes();
        vec![
            page0(),
            T::write_read(ADDR, vec![0x14], vec![0x05, 0x00, 0xFB, 0xFF, zl, zh]),
        ]
    }
}
