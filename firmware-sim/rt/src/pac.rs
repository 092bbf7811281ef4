//! The device definitions RTIC needs for QEMU's `mps2-an386` (Cortex-M4F): the interrupt
//! used as the software-task dispatcher, the priority bits and the interrupt vector.
//! No peripheral access crate covers this board; the app reaches its two timers through
//! [`crate::hw`].

/// Priority bits of the Cortex-M4 in the MPS2 images (QEMU implements all eight; RTIC only
/// writes values that are valid with three).
pub const NVIC_PRIO_BITS: u8 = 3;

/// The external interrupts the app uses. IRQ 14 (I2S on the board) has no model in QEMU,
/// so only the app pends it: the dispatcher of the low-priority software tasks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u16)]
pub enum Interrupt {
    /// Software-task dispatcher.
    I2S = 14,
}

/// RTIC looks the dispatcher up as `device::interrupt::NAME`.
pub use Interrupt as interrupt;

// SAFETY: the numbers are valid IRQ numbers of the board (it has 32).
unsafe impl cortex_m::interrupt::InterruptNumber for Interrupt {
    fn number(self) -> u16 {
        self as u16
    }
}

extern "C" {
    fn I2S();
    fn DefaultHandler();
}

/// One entry of the interrupt vector.
#[repr(C)]
#[derive(Clone, Copy)]
pub union Vector {
    handler: unsafe extern "C" fn(),
}

/// IRQs of the board.
const IRQS: usize = 32;

/// The interrupt part of the vector table (cortex-m-rt places it after the exceptions).
#[link_section = ".vector_table.interrupts"]
#[no_mangle]
pub static __INTERRUPTS: [Vector; IRQS] = {
    let mut v = [Vector {
        handler: DefaultHandler,
    }; IRQS];
    v[Interrupt::I2S as usize] = Vector { handler: I2S };
    v
};
