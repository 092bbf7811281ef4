//! Line output over semihosting and the exit status.

use core::fmt::Write as _;

use cortex_m_semihosting::{debug, hio};

/// The host's standard output, opened once; owned by the planner task, the only writer.
pub struct Out(Option<hio::HostStream>);

impl Out {
    /// Opens the host's standard output (no output when that fails; the host runner then
    /// reports the missing records).
    pub fn open() -> Self {
        Out(hio::hstdout().ok())
    }

    /// Writes one record.
    pub fn line(&mut self, args: core::fmt::Arguments<'_>) {
        if let Some(out) = self.0.as_mut() {
            let _ = out.write_fmt(args);
            let _ = out.write_str("\n");
        }
    }
}

/// Ends the emulation: QEMU exits 0 when `ok`, 1 otherwise.
pub fn exit(ok: bool) -> ! {
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    #[allow(clippy::empty_loop)]
    loop {}
}

/// A panic is a failed run: report it and exit non-zero.
#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    if let Ok(mut err) = hio::hstderr() {
        let _ = writeln!(err, "panic {info}");
    }
    exit(false)
}
