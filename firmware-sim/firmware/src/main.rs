//! Cortex-M4F golden-vector parity firmware for svin-core (QEMU mps2-an386).
//!
//! Runs every embedded golden case, compares every output bit for bit on the
//! target, and prints over semihosting (one record per line, space-separated
//! `key value` pairs after a tag, parsed by `firmware-sim qemu`):
//!
//! ```text
//! calibration ticks_small <t1> ticks_large <t2> instructions <n>
//! model <name> cases <n> model_bytes <b> golden_bytes <b>
//! case <i> <backend> digest <hex> ok|MISMATCH
//! measure <model> <i> <backend> ticks <t> stack_bytes <s> saturations <n>
//! mismatch <text>                      (after a MISMATCH line)
//! stack_high_water <bytes>
//! summary <matched>/<total>
//! ```
//!
//! and exits with status 0 only if every case matched. SysTick runs from the
//! core clock with reload 0xFFFFFF and an exception counting wraps; under
//! `-icount shift=0` its count is proportional to instructions executed. The
//! calibration loop (2 instructions per iteration, run twice with a known
//! difference in iterations) gives the factor.
#![no_std]
#![no_main]

use core::fmt::Write as _;
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::{debug, hio};

mod run;

include!(concat!(env!("OUT_DIR"), "/embedded.rs"));

/// Word painted over free stack before it is used.
const PAINT: u32 = 0x5AFE_C0DE;

/// SysTick wraps (each 2^24 ticks).
static WRAPS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

extern "C" {
    /// End of static RAM (.bss/.uninit), the lowest address the stack may use
    /// (cortex-m-rt's link.x).
    static mut __sheap: u32;
}

fn stack_bottom() -> usize {
    // SAFETY: only the symbol's address is taken, never its value.
    unsafe { core::ptr::addr_of_mut!(__sheap) as usize }
}

/// Paints from the stack bottom up to 256 bytes below the current stack
/// pointer (so this function's own frame is never overwritten), at most
/// `limit` bytes. Returns the painted range [lo, hi).
#[inline(never)]
fn paint(limit: usize) -> (usize, usize) {
    let sp = cortex_m::register::msp::read() as usize;
    let hi = (sp - 256) & !3;
    let lo = stack_bottom().max(hi.saturating_sub(limit));
    let mut p = lo;
    while p < hi {
        // SAFETY: [lo, hi) lies between the end of static data and the live
        // stack, which nothing else uses; word-aligned.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
    (lo, hi)
}

/// Bytes of [lo, hi) that were overwritten since [`paint`], counted from the
/// lowest word that no longer holds the paint up to `hi`.
fn used_since_paint((lo, hi): (usize, usize)) -> usize {
    let mut p = lo;
    // SAFETY: as in `paint`.
    while p < hi && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    hi - p
}

/// Monotonic SysTick count (ticks since start).
fn ticks() -> u64 {
    let syst = cortex_m::peripheral::SYST::PTR;
    loop {
        let w1 = WRAPS.load(Ordering::SeqCst);
        // SAFETY: read-only access to the SysTick current value register.
        let cvr = unsafe { (*syst).cvr.read() } & 0x00FF_FFFF;
        let w2 = WRAPS.load(Ordering::SeqCst);
        if w1 == w2 {
            return (u64::from(w1) << 24) + u64::from(0x00FF_FFFF - cvr);
        }
    }
}

/// Spins `n` iterations of exactly two instructions (`subs`, `bne`).
#[inline(never)]
fn spin(n: u32) {
    // SAFETY: register-only loop.
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {0}, {0}, #1",
            "bne 2b",
            inout(reg) n.max(1) => _,
            options(nomem, nostack)
        );
    }
}

struct Out(hio::HostStream);

impl Out {
    fn line(&mut self, args: core::fmt::Arguments<'_>) {
        let _ = self.0.write_fmt(args);
        let _ = self.0.write_str("\n");
    }
}

fn exit(ok: bool) -> ! {
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    #[allow(clippy::empty_loop)]
    loop {}
}

#[entry]
fn main() -> ! {
    // Paint the whole free stack once for the overall high-water mark.
    let whole = paint(usize::MAX);
    let Ok(stdout) = hio::hstdout() else { exit(false) };
    let mut out = Out(stdout);

    let mut cp = match cortex_m::Peripherals::take() {
        Some(cp) => cp,
        None => exit(false),
    };
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(0x00FF_FFFF);
    cp.SYST.clear_current();
    cp.SYST.enable_interrupt();
    cp.SYST.enable_counter();

    // Calibration: the difference of two spins is exactly 2 * (large - small)
    // instructions; call overhead cancels.
    const SMALL: u32 = 1_000_000;
    const LARGE: u32 = 5_000_000;
    let t0 = ticks();
    spin(SMALL);
    let t1 = ticks();
    spin(LARGE);
    let t2 = ticks();
    out.line(format_args!(
        "calibration ticks_small {} ticks_large {} instructions {}",
        t1 - t0,
        t2 - t1,
        2 * u64::from(LARGE - SMALL)
    ));

    let mut total = 0usize;
    let mut matched = 0usize;
    for &(name, model_bytes, golden_bytes) in EMBEDDED {
        out.line(format_args!(
            "model {} model_bytes {} golden_bytes {}",
            name,
            model_bytes.len(),
            golden_bytes.len()
        ));
        let (t, m) = run::run_file(&mut out, name, model_bytes, golden_bytes);
        total += t;
        matched += m;
    }
    out.line(format_args!("stack_high_water {}", used_since_paint(whole)));
    out.line(format_args!("summary {matched}/{total}"));
    exit(total > 0 && matched == total)
}
