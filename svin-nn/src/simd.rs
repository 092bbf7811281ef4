//! Runtime dispatch of hot loops to the widest x86-64 vector unit present.
//!
//! The trainer is built for baseline x86-64 (SSE2) so that one binary runs
//! everywhere; `simd_fn!` defines a function that runs its body from a copy
//! compiled with AVX-512 or AVX2 + FMA enabled, where the body (and what it
//! inlines) gets vectorized for that unit. Code run this way must give the same bits
//! in every version: no reductions whose order depends on the vector width
//! and fused multiply-adds only through `mul_add` (`tests/simd_versions.rs`
//! checks it). `SVIN_SIMD=avx2` or `SVIN_SIMD=baseline` caps the level, to
//! compare the versions.

/// The vector unit chosen once per process.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// AVX-512 F + VL (with AVX2 and FMA).
    Avx512,
    /// AVX2 + FMA.
    Avx2,
    /// Whatever the build targets (SSE2 on x86-64, NEON on aarch64).
    Baseline,
}

/// The level `simd_fn!` functions use.
pub fn level() -> Level {
    static LEVEL: std::sync::OnceLock<Level> = std::sync::OnceLock::new();
    *LEVEL.get_or_init(detect)
}

#[cfg(target_arch = "x86_64")]
fn detect() -> Level {
    let cap = std::env::var("SVIN_SIMD").unwrap_or_default();
    let fma = std::is_x86_feature_detected!("avx2")
        && std::is_x86_feature_detected!("fma")
        && cap != "baseline";
    let avx512 = std::is_x86_feature_detected!("avx512f")
        && std::is_x86_feature_detected!("avx512vl")
        && cap != "avx2";
    match (fma, avx512) {
        (true, true) => Level::Avx512,
        (true, false) => Level::Avx2,
        _ => Level::Baseline,
    }
}

#[cfg(not(target_arch = "x86_64"))]
fn detect() -> Level {
    Level::Baseline
}

/// Defines a function whose body runs from a copy compiled for [`level`]:
/// the body is written once, as an `#[inline(always)]` inner function, and
/// inlined into one copy per vector unit, each vectorized for it.
///
/// ```ignore
/// simd_fn! {
///     /// Docs of the function.
///     pub(crate) fn scale(x: &mut [f32], by: f32) {
///         x.iter_mut().for_each(|v| *v *= by);
///     }
/// }
/// ```
macro_rules! simd_fn {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$meta])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn body($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
                #[allow(clippy::too_many_arguments)]
                unsafe fn avx512($($arg: $ty),*) $(-> $ret)? {
                    body($($arg),*)
                }
                #[target_feature(enable = "avx2,fma")]
                #[allow(clippy::too_many_arguments)]
                unsafe fn avx2($($arg: $ty),*) $(-> $ret)? {
                    body($($arg),*)
                }
                match $crate::simd::level() {
                    // SAFETY: `level` checked that the CPU has these features.
                    $crate::simd::Level::Avx512 => return unsafe { avx512($($arg),*) },
                    // SAFETY: as above.
                    $crate::simd::Level::Avx2 => return unsafe { avx2($($arg),*) },
                    $crate::simd::Level::Baseline => {}
                }
            }
            body($($arg),*)
        }
    };
}
pub(crate) use simd_fn;
