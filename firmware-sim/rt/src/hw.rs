//! The two clocks of the app on QEMU `mps2-an386`, both from the board's 25 MHz system clock
//! (under `-icount shift=S` one tick is `40 / 2^S` instructions):
//!
//! - SysTick (core clock source) wraps every [`PERIOD_TICKS`]: the 1 kHz control interrupt.
//!   Its current value says how long ago the interrupt fell due.
//! - CMSDK APB TIMER0 (0x4000_0000) counts down from `u32::MAX` and never stops: the
//!   monotonic time base that also sees periods the control task missed altogether.

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::{SCB, SYST};

/// System clock of the board (Hz): SysTick's and TIMER0's tick rate.
pub const TICK_HZ: u32 = 25_000_000;

/// Control period: 1 ms.
pub const PERIOD_TICKS: u32 = TICK_HZ / 1000;

/// SysTick reload: the counter runs RELOAD..=0, one period.
const RELOAD: u32 = PERIOD_TICKS - 1;

/// TIMER0 registers.
const TIMER0_CTRL: *mut u32 = 0x4000_0000 as *mut u32;
const TIMER0_VALUE: *mut u32 = 0x4000_0004 as *mut u32;
const TIMER0_RELOAD: *mut u32 = 0x4000_0008 as *mut u32;

/// Starts TIMER0 free-running from `u32::MAX` (about 171 s to wrap).
pub fn start_timer0() {
    // SAFETY: TIMER0's documented registers on this board; written once at start-up.
    unsafe {
        core::ptr::write_volatile(TIMER0_RELOAD, u32::MAX);
        core::ptr::write_volatile(TIMER0_VALUE, u32::MAX);
        core::ptr::write_volatile(TIMER0_CTRL, 1);
    }
}

/// TIMER0 ticks since [`start_timer0`] (monotonic for the 171 s before it wraps; the app
/// checks its run stays below that).
#[inline(always)]
pub fn now() -> u32 {
    // SAFETY: read-only access to TIMER0's counter.
    !unsafe { core::ptr::read_volatile(TIMER0_VALUE) }
}

/// Starts SysTick: core clock, one interrupt per [`PERIOD_TICKS`].
pub fn start_systick(syst: &mut SYST) {
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(RELOAD);
    syst.clear_current();
    syst.enable_interrupt();
    syst.enable_counter();
}

/// Ticks since the current period's SysTick interrupt fell due (the counter reloads then).
#[inline(always)]
pub fn since_due() -> u32 {
    // SAFETY: read-only access to the SysTick current value register.
    let cvr = unsafe { (*SYST::PTR).cvr.read() } & 0x00FF_FFFF;
    RELOAD.saturating_sub(cvr)
}

/// True when the next SysTick interrupt is already pending (its period began).
#[inline(always)]
pub fn systick_pending() -> bool {
    SCB::is_pendst_pending()
}

/// Spins `n` iterations of exactly two instructions (`subs`, `bne`).
#[inline(never)]
pub fn spin(n: u32) {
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

/// Instructions per tick, measured: two spins whose difference is exactly
/// `2 * (large - small)` instructions (call overhead cancels). Returns
/// (ticks of the small spin, ticks of the large one, instructions of the difference).
pub fn calibrate() -> (u32, u32, u32) {
    const SMALL: u32 = 200_000;
    const LARGE: u32 = 1_200_000;
    let t0 = now();
    spin(SMALL);
    let t1 = now();
    spin(LARGE);
    let t2 = now();
    (t1 - t0, t2 - t1, 2 * (LARGE - SMALL))
}
