//! Cortex-M4F golden-vector parity firmware for svin-core (QEMU mps2-an386).
//!
//! Runs every embedded golden case, compares every output bit for bit on the
//! target, and prints over semihosting (one record per line, space-separated
//! `key value` pairs after a tag, parsed by `firmware-sim qemu`):
//!
//! ```text
//! calibration ticks_small <t1> ticks_large <t2> instructions <n>
//! sizes workspace_f32 <b> workspace_q16 <b> runner <b>   (size_of on the target)
//! model <name> model_bytes <b> golden_bytes <b>
//! cases <name> <n>
//! case <i> <backend> digest <hex> ok|MISMATCH
//! measure <model> <i> <backend> ticks <t> stack_bytes <s> saturations <n>
//! stages <model> <i> <backend> net <t> vi <t> rest <t> macs <n> cell_iterations <n> cells <n>
//! slices <model> <i> <backend> <h> <w> <border> <steps> ok|MISMATCH   (sliced, 1 step each)
//! adversarial <model> <backend> <case> <h> <w> <border> <steps> saturations <n>
//! adversarial <model> <backend> <case> <h> <w> <border> refused <error>
//! error <text>                         (a file or case that could not run)
//! mismatch <text>                      (after a MISMATCH line)
//! stack_high_water <bytes>             (from reset: top of RAM - deepest SP)
//! summary <matched>/<total>
//! ```
//!
//! `<steps>` is `begin <t> net_max <t> net_sum <t> prepare <t> sweep_max <t> sweep_sum <t>
//! sweeps <n> policy <t> steps <n> total <t>` (ticks of each kind of step of a sliced plan;
//! a golden case's `begin` includes decoding its maps). A case matches only if its sliced
//! run matches too.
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

mod adversarial;
mod run;
mod steps;

include!(concat!(env!("OUT_DIR"), "/embedded.rs"));

/// Word painted over free stack before it is used.
const PAINT: u32 = 0x5AFE_C0DE;

/// Bytes below the stack pointer that [`paint`] leaves alone (its own frame).
const PAINT_GAP: usize = 64;

/// SysTick wraps (each 2^24 ticks).
static WRAPS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

extern "C" {
    /// Initial stack pointer: top of RAM (cortex-m-rt's link.x).
    static mut _stack_start: u32;
    /// End of static RAM (.bss/.uninit), the lowest address the stack may use
    /// (cortex-m-rt's link.x).
    static mut __sheap: u32;
}

fn stack_bottom() -> usize {
    // Only the symbol's address is taken, never its value.
    core::ptr::addr_of_mut!(__sheap) as usize
}

/// Paints the free stack from its bottom up to [`PAINT_GAP`] bytes below the
/// stack pointer, at most `limit` bytes. Returns the painted range [lo, hi).
///
/// The gap matters: the compiler may read SP before this function pushes its
/// own frame (shrink-wrapping), so painting right up to SP would overwrite
/// the saved return address.
#[inline(never)]
fn paint(limit: usize) -> (usize, usize) {
    let hi = (cortex_m::register::msp::read() as usize).saturating_sub(PAINT_GAP) & !3;
    let lo = stack_bottom().max(hi.saturating_sub(limit));
    let mut p = lo;
    while p < hi {
        // SAFETY: [lo, hi) lies between the end of static data and this
        // function's frame, below every live frame; word-aligned.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
    (lo, hi)
}

/// Lowest address of [lo, hi) that no longer holds the paint (`hi` when all
/// of it does): the deepest the stack has reached since [`paint`].
fn deepest((lo, hi): (usize, usize)) -> usize {
    let mut p = lo;
    // SAFETY: as in `paint`.
    while p < hi && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    p
}

/// Current stack pointer.
#[inline(always)]
fn sp() -> usize {
    cortex_m::register::msp::read() as usize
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

/// A panic is a failed run: report it and exit non-zero (QEMU exits 1).
#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    if let Ok(mut err) = hio::hstderr() {
        let _ = writeln!(err, "panic {info}");
    }
    exit(false)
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
    let stack_top = core::ptr::addr_of_mut!(_stack_start) as usize;
    let Ok(stdout) = hio::hstdout() else {
        exit(false)
    };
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
    // The first reload after enabling may or may not count as a wrap; start
    // measuring only once the counter runs from its reload value.
    spin(1000);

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

    out.line(format_args!(
        "sizes workspace_f32 {} workspace_q16 {} runner {}",
        core::mem::size_of::<svin_ffi::kinds::TerrainF32>(),
        core::mem::size_of::<svin_ffi::kinds::TerrainQ16>(),
        core::mem::size_of::<svin_golden::GoldenRunner>()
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
        if let Ok(model) = svin_core::Model::parse(model_bytes) {
            adversarial::run_model(&mut out, name, &model);
        }
    }
    out.line(format_args!(
        "stack_high_water {}",
        stack_top - deepest(whole)
    ));
    out.line(format_args!("summary {matched}/{total}"));
    exit(total > 0 && matched == total)
}
