//! Stack measurement by painting: fill free stack with a pattern, run, then find the deepest
//! word that no longer holds it.
//!
//! Safe beside the control interrupt: a preempting task stacks its frame below the painter's
//! stack pointer, but it runs to completion before painting resumes, so painting never
//! overwrites a live frame; frames that land in painted memory count as used, which is
//! what the planner's context must budget.

/// Word painted over free stack before it is used.
const PAINT: u32 = 0x5AFE_C0DE;

/// Bytes below the stack pointer that [`paint`] leaves alone (its own frame: the compiler
/// may read SP before pushing it).
const PAINT_GAP: usize = 64;

extern "C" {
    /// End of static RAM, the lowest address the stack may use (cortex-m-rt's link.x).
    static mut __sheap: u32;
}

/// Current stack pointer.
#[inline(always)]
pub fn sp() -> usize {
    cortex_m::register::msp::read() as usize
}

/// A painted range [lo, hi).
#[derive(Clone, Copy)]
pub struct Painted(usize, usize);

/// Paints at most `limit` bytes of free stack from [`PAINT_GAP`] below the stack pointer down.
#[inline(never)]
pub fn paint(limit: usize) -> Painted {
    let hi = sp().saturating_sub(PAINT_GAP) & !3;
    let bottom = core::ptr::addr_of_mut!(__sheap) as usize;
    let lo = bottom.max(hi.saturating_sub(limit));
    let mut p = lo;
    while p < hi {
        // SAFETY: [lo, hi) lies between the end of static data and this function's frame,
        // below every live frame (see the module docs for preemption); word-aligned.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
    Painted(lo, hi)
}

/// Bytes used below `base` since `painted` was painted: `base` minus the lowest address that
/// no longer holds the pattern; `None` when even the lowest word was overwritten (the
/// stack went deeper than the painted range).
pub fn used_below(base: usize, Painted(lo, hi): Painted) -> Option<usize> {
    let mut p = lo;
    // SAFETY: as in `paint`; reads only.
    while p < hi && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    if p == lo {
        None
    } else {
        Some(base.saturating_sub(p))
    }
}
