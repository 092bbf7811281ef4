//! Seeded hash noise: the random fields the world generator is built from.

pub(super) fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

pub(super) fn hash2(seed: u64, x: i64, y: i64) -> u64 {
    splitmix(seed ^ splitmix((x as u64).wrapping_mul(0x9E37_79B1) ^ (y as u64).rotate_left(32)))
}

/// Uniform in [0, 1) from a hash.
pub(super) fn unit(hv: u64) -> f32 {
    (hv >> 40) as f32 / (1u64 << 24) as f32
}

/// Unit vectors at multiples of 22.5 degrees.
const GRADIENTS: [(f32, f32); 16] = [
    (1.0, 0.0),
    (0.923_879_5, 0.382_683_43),
    (0.707_106_77, 0.707_106_77),
    (0.382_683_43, 0.923_879_5),
    (0.0, 1.0),
    (-0.382_683_43, 0.923_879_5),
    (-0.707_106_77, 0.707_106_77),
    (-0.923_879_5, 0.382_683_43),
    (-1.0, 0.0),
    (-0.923_879_5, -0.382_683_43),
    (-0.707_106_77, -0.707_106_77),
    (-0.382_683_43, -0.923_879_5),
    (0.0, -1.0),
    (0.382_683_43, -0.923_879_5),
    (0.707_106_77, -0.707_106_77),
    (0.923_879_5, -0.382_683_43),
];

/// Seeded 2-D gradient noise (Perlin-style, hashed lattice gradients,
/// quintic fade), about -1..1, and its fractal sum.
#[derive(Debug, Clone, Copy)]
pub struct Noise {
    seed: u64,
}

impl Noise {
    /// A noise field.
    pub fn new(seed: u64) -> Self {
        Noise { seed }
    }

    fn grad(&self, ix: i64, iy: i64, dx: f32, dy: f32) -> f32 {
        // One of 16 evenly spaced unit gradients (a table: no sin/cos).
        let (gx, gy) = GRADIENTS[(hash2(self.seed, ix, iy) >> 60) as usize];
        gx * dx + gy * dy
    }

    /// Noise at (x, y) in lattice units.
    pub fn at(&self, x: f32, y: f32) -> f32 {
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (ix, iy) = (x0 as i64, y0 as i64);
        let fade = |t: f32| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
        let (u, v) = (fade(fx), fade(fy));
        let n00 = self.grad(ix, iy, fx, fy);
        let n10 = self.grad(ix + 1, iy, fx - 1.0, fy);
        let n01 = self.grad(ix, iy + 1, fx, fy - 1.0);
        let n11 = self.grad(ix + 1, iy + 1, fx - 1.0, fy - 1.0);
        let a = n00 + u * (n10 - n00);
        let b = n01 + u * (n11 - n01);
        (a + v * (b - a)) * std::f32::consts::SQRT_2
    }

    /// Fractal Brownian motion: `octaves` octaves, lacunarity 2, gain 0.5,
    /// normalized to about -1..1; `scale` is the first octave's wavelength.
    pub fn fbm(&self, x: f32, y: f32, scale: f32, octaves: u32) -> f32 {
        let (mut sum, mut amp, mut norm, mut f) = (0.0, 1.0, 0.0, 1.0 / scale);
        for o in 0..octaves {
            let n = Noise::new(self.seed.wrapping_add(o as u64 * 0x51ED));
            sum += amp * n.at(x * f, y * f);
            norm += amp;
            amp *= 0.5;
            f *= 2.0;
        }
        sum / norm
    }
}
