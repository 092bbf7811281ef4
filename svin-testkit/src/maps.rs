//! Terrain-like test maps, computed without libm (glibc's PowerPC `sin`/`cos` trap under
//! qemu-ppc, and the tests must run on the big-endian target too).

use crate::Rng;

/// Smooth periodic wave in [-1, 1] with period 1 (piecewise parabola, no libm: glibc's
/// PowerPC sin/cos trap under qemu-ppc, and tests must run on the big-endian target too).
pub fn wave(x: f64) -> f64 {
    let t = x - (x as i64) as f64; // x >= 0 here
    if t < 0.5 {
        16.0 * t * (0.5 - t)
    } else {
        -16.0 * (t - 0.5) * (1.0 - t)
    }
}

/// Terrain-like inputs: smooth image in [0, 1] and elevation in about [-2, 2] (units of 10 m).
pub fn terrain_map(rng: &mut Rng, h: usize, w: usize) -> Vec<f32> {
    let (a, b, c, d) = (
        rng.range(0.01, 0.05),
        rng.range(0.01, 0.05),
        rng.range(0.0, 1.0),
        rng.range(0.0, 1.0),
    );
    let mut m = vec![0.0f32; 2 * h * w];
    for r in 0..h {
        for col in 0..w {
            let img =
                0.5 + 0.3 * (wave(a * r as f64 + c) * wave(b * col as f64 + d)) + 0.1 * rng.f64();
            let elev =
                1.5 * (wave(b * r as f64 + d) + wave(a * col as f64)) * 0.5 + 0.2 * rng.f64();
            m[r * w + col] = img as f32;
            m[h * w + r * w + col] = elev as f32;
        }
    }
    m
}
