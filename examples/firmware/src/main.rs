//! rowfollow on a Cortex-M4F: the `pl-ekf` follower of row-core replays a
//! short embedded sequence (16 simulated `lane-a` scans with the gyro and
//! wheel-odometry samples between them) and prints its estimate after each
//! scan over semihosting, then exits.
//!
//! Built for `thumbv7em-none-eabihf` and run under QEMU's `mps2-an386` board
//! (see README.md). The host's `firmware-sequence expect` replays the same
//! bytes with the same code; `firmware-sequence compare` checks the two agree.
//!
//! Besides the `est` lines it prints, per scan, the SysTick ticks `on_scan`
//! took and the instructions they stand for (`insn` lines): a calibration
//! loop of known length, run first, gives instructions per tick. Under
//! `qemu-system-arm -icount shift=0` virtual time advances 1 ns per executed
//! instruction, so this counts instructions (not cycles). Without `-icount`
//! the ticks follow the host's clock and the counts mean nothing. At the end
//! it prints the deepest stack use (found by painting the stack).
#![no_std]
#![no_main]

use core::fmt::{self, Write};
use core::mem::MaybeUninit;

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};
use panic_semihosting as _;
use row_core::{BeamGeometry, Follower, FollowerConfig, PipelineName, Scan, UST10LX_BEAMS};

#[allow(dead_code)] // the encoder half is the host's
mod sequence;

/// The sequence `firmware-sequence record` wrote.
static SEQUENCE: &[u8] = include_bytes!("../data/lane-a.seq");

/// Iterations of the calibration loop; two instructions each.
const CALIBRATION_ITERATIONS: u32 = 1_000_000;
/// SysTick counts down through 24 bits.
const SYST_MASK: u32 = 0x00FF_FFFF;

/// One output line, sent with a single semihosting write.
struct Line {
    buf: [u8; 160],
    len: usize,
}

impl Line {
    const fn new() -> Self {
        Line {
            buf: [0; 160],
            len: 0,
        }
    }

    fn send(&mut self, out: &mut Option<hio::HostStream>) {
        if let Some(s) = out.as_mut() {
            let _ = s.write_all(self.buf.get(..self.len).unwrap_or(&[]));
        }
        self.len = 0;
    }
}

impl Write for Line {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let end = self.len + s.len();
        let dst = self.buf.get_mut(self.len..end).ok_or(fmt::Error)?;
        dst.copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

/// Bytes below the stack pointer painted to find the deepest stack use.
const PAINTED: usize = 64 * 1024;
/// Left alone below the stack pointer while painting (the painter's frame).
const PAINT_MARGIN: usize = 64;
const PAINT: u32 = 0x5EED_F00D;

/// Fills `PAINTED` bytes below the current stack (less a margin) with a
/// pattern; returns the stack pointer it started from.
#[inline(never)]
fn paint_stack() -> usize {
    let sp = cortex_m::register::msp::read() as usize;
    let top = (sp - PAINT_MARGIN) & !3;
    let mut p = top - PAINTED;
    while p < top {
        // SAFETY: RAM below the live stack that nothing uses yet (4 MB of
        // RAM, interrupts are off, the image sits at its bottom).
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
    sp
}

extern "C" {
    /// The initial stack pointer (top of RAM), from cortex-m-rt's link.x.
    static _stack_start: u32;
}

/// Deepest stack use since reset, bytes, given the stack pointer
/// `paint_stack` returned (at least the painted depth if the pattern is gone
/// everywhere).
fn stack_used(sp: usize) -> usize {
    let stack_top = core::ptr::addr_of!(_stack_start) as usize;
    let top = (sp - PAINT_MARGIN) & !3;
    let mut p = top - PAINTED;
    // SAFETY: the same words `paint_stack` wrote, all below the live stack.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    stack_top - p
}

/// Ticks from `earlier` to `later` readings of the down-counting SysTick.
fn ticks_between(earlier: u32, later: u32) -> u32 {
    earlier.wrapping_sub(later) & SYST_MASK
}

/// `n` iterations of a two-instruction loop (`subs`, `bne`).
#[inline(never)]
fn calibration_loop(n: u32) {
    // SAFETY: only a scratch register and the flags are touched.
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {0}, #1",
            "bne 2b",
            inout(reg) n.max(1) => _,
            options(nomem, nostack),
        );
    }
}

/// The `pl-ekf` follower for 0.76 m rows, built into `slot`. `for_pipeline`
/// returns the follower by value, so its construction needs stack for it
/// (the firmware's deepest stack use); kept out of `run`'s frame.
#[inline(never)]
fn build_follower(
    slot: &'static mut MaybeUninit<Follower>,
) -> Result<&'static mut Follower, row_core::ConfigError> {
    let config = FollowerConfig::for_lane_width(0.76);
    Ok(slot.write(Follower::for_pipeline(PipelineName::PlEkf, &config)?))
}

/// Why the firmware stopped early.
enum Failure {
    /// The follower refused its configuration.
    Config(row_core::ConfigError),
    /// The sequence is malformed or the follower refused an input.
    Replay(sequence::ReplayError),
}

impl From<sequence::ReplayError> for Failure {
    fn from(e: sequence::ReplayError) -> Self {
        Failure::Replay(e)
    }
}

impl From<sequence::FormatError> for Failure {
    fn from(e: sequence::FormatError) -> Self {
        Failure::Replay(e.into())
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::Config(e) => write!(f, "the follower refused its configuration: {e}"),
            Failure::Replay(e) => write!(f, "{e}"),
        }
    }
}

#[entry]
fn main() -> ! {
    // `static mut` inside the entry function: cortex-m-rt hands out a
    // `&'static mut`, so the 23 kB follower and the 4.3 kB scan buffer live
    // in RAM outside the stack.
    static mut FOLLOWER: MaybeUninit<Follower> = MaybeUninit::uninit();
    static mut SCAN: Scan<UST10LX_BEAMS> = Scan::empty(BeamGeometry::UST10LX);

    let painted_from = paint_stack();
    let mut out = hio::hstdout().ok();
    let mut line = Line::new();
    let code = match run(FOLLOWER, SCAN, &mut out, &mut line, painted_from) {
        Ok(()) => debug::EXIT_SUCCESS,
        Err(e) => {
            let _ = writeln!(line, "error: {e}");
            line.send(&mut out);
            debug::EXIT_FAILURE
        }
    };
    debug::exit(code);
    #[allow(clippy::empty_loop)]
    loop {}
}

fn run(
    follower: &'static mut MaybeUninit<Follower>,
    scan: &'static mut Scan<UST10LX_BEAMS>,
    out: &mut Option<hio::HostStream>,
    line: &mut Line,
    painted_from: usize,
) -> Result<(), Failure> {
    let mut syst = cortex_m::Peripherals::take().map(|p| p.SYST);
    if let Some(s) = syst.as_mut() {
        s.set_clock_source(SystClkSource::Core);
        s.set_reload(SYST_MASK);
        s.clear_current();
        s.enable_counter();
    }
    let now = || SYST::get_current();

    // Instructions per SysTick tick, from a loop of known length (meaningful
    // under `-icount`, where virtual time counts instructions).
    let before = now();
    calibration_loop(CALIBRATION_ITERATIONS);
    let calibration_ticks = u64::from(ticks_between(before, now())).max(1);
    let calibration_insns = 2 * u64::from(CALIBRATION_ITERATIONS);
    let insns = |ticks: u64| ticks * calibration_insns / calibration_ticks;

    let (header, events) = sequence::parse(SEQUENCE)?;
    let follower = build_follower(follower).map_err(Failure::Config)?;
    let construction_stack = stack_used(painted_from);
    let painted_from = paint_stack();
    let _ = writeln!(
        line,
        "rowfollow-firmware: pl-ekf, {} scans of {} beams, {} events, follower {} bytes",
        header.scans,
        header.beams,
        header.events,
        core::mem::size_of::<Follower>()
    );
    line.send(out);
    let _ = writeln!(
        line,
        "calibration {calibration_insns} instructions in {calibration_ticks} ticks"
    );
    line.send(out);

    let mut index = 0usize;
    let (mut total, mut least, mut most) = (0u64, u64::MAX, 0u64);
    for event in events {
        let event = event?;
        let sequence::Event::Scan { stamp, millimetres } = event else {
            sequence::feed(follower, scan, &event)?;
            continue;
        };
        // Decoding the millimetres stands in for the LiDAR driver; only the
        // follower's work on the scan is counted.
        sequence::fill_scan(scan, millimetres, stamp)?;
        let before = now();
        let step = follower.on_scan(scan);
        let ticks = u64::from(ticks_between(before, now()));
        let step = step.map_err(sequence::ReplayError::Input)?;
        let _ = sequence::write_estimate(line, index, &step);
        line.send(out);
        let n = insns(ticks);
        let _ = writeln!(line, "insn {index} {ticks} ticks {n} instructions");
        line.send(out);
        total += n;
        least = least.min(n);
        most = most.max(n);
        index += 1;
    }

    let _ = writeln!(
        line,
        "on_scan: {} instructions per scan on average (least {}, most {}) over {index} scans",
        total / (index as u64).max(1),
        if index == 0 { 0 } else { least },
        most
    );
    line.send(out);
    let _ = writeln!(
        line,
        "stack: {construction_stack} bytes at most building the follower, {} bytes at most replaying",
        stack_used(painted_from)
    );
    line.send(out);
    let _ = writeln!(line, "done {index} scans");
    line.send(out);
    Ok(())
}
