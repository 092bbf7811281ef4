//! Convolution kernels: im2col/col2im, a GEMM wrapper, direct 1x1 loops.

/// `c (m x n, row stride n) = [c +] a . b`, where `a[i][j] = a[i * a_rs + j * a_cs]`
/// (m x k) and `b[j][l] = b[j * b_rs + l * b_cs]` (k x n). Single-threaded.
#[allow(clippy::too_many_arguments)]
pub(crate) fn matmul(
    m: usize,
    n: usize,
    k: usize,
    a: &[f32],
    a_rs: usize,
    a_cs: usize,
    b: &[f32],
    b_rs: usize,
    b_cs: usize,
    c: &mut [f32],
    accumulate: bool,
) {
    if m == 0 || n == 0 {
        return;
    }
    assert!(c.len() >= m * n, "matmul: output too small");
    if k == 0 {
        if !accumulate {
            c[..m * n].fill(0.0);
        }
        return;
    }
    assert!(
        a.len() > (m - 1) * a_rs + (k - 1) * a_cs,
        "matmul: lhs too small"
    );
    assert!(
        b.len() > (k - 1) * b_rs + (n - 1) * b_cs,
        "matmul: rhs too small"
    );
    // What the `gemm` facade does before its kernel, so that the kernel gets the same
    // arguments and gives the same bits: a row-major destination goes in transposed
    // (c^T = b^T a^T), the layout its microkernels prefer.
    let (m, n, dst_cs, dst_rs, lhs, lhs_cs, lhs_rs, rhs, rhs_cs, rhs_rs) = if 1 < n {
        (n, m, n, 1, b.as_ptr(), b_rs, b_cs, a.as_ptr(), a_rs, a_cs)
    } else {
        (m, n, 1, n, a.as_ptr(), a_cs, a_rs, b.as_ptr(), b_cs, b_rs)
    };
    // SAFETY: the asserts above keep every index the strides reach in bounds.
    unsafe {
        gemm_f32::gemm::f32::get_gemm_fn()(
            m,
            n,
            k,
            c.as_mut_ptr(),
            dst_cs as isize,
            dst_rs as isize,
            accumulate,
            lhs,
            lhs_cs as isize,
            lhs_rs as isize,
            rhs,
            rhs_cs as isize,
            rhs_rs as isize,
            1.0f32,
            1.0f32,
            false,
            false,
            false,
            gemm_common::Parallelism::None,
        )
    }
}

/// Sum in 8 fixed lanes (vectorizes, and the order never changes).
pub(crate) fn sum(x: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let chunks = x.chunks_exact(8);
    let rest = chunks.remainder();
    for ch in chunks {
        for i in 0..8 {
            acc[i] += ch[i];
        }
    }
    let mut s = acc.iter().sum::<f32>();
    for &v in rest {
        s += v;
    }
    s
}

/// Dot product in 8 fixed lanes.
pub(crate) fn dot(x: &[f32], y: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &y[..n]);
    let cx = x.chunks_exact(8);
    let cy = y.chunks_exact(8);
    let (rx, ry) = (cx.remainder(), cy.remainder());
    for (a, b) in cx.zip(cy) {
        for i in 0..8 {
            acc[i] += a[i] * b[i];
        }
    }
    let mut s = acc.iter().sum::<f32>();
    for (a, b) in rx.iter().zip(ry) {
        s += a * b;
    }
    s
}

crate::simd::simd_fn! {
    /// `y[o] = b[o] + sum_i w[o][i] x[i]` per pixel.
    pub(crate) fn conv1x1_forward(
        cin: usize,
        cout: usize,
        hw: usize,
        w: &[f32],
        b: &[f32],
        x: &[f32],
        y: &mut [f32],
    ) {
        for o in 0..cout {
            let yo = &mut y[o * hw..(o + 1) * hw];
            yo.fill(b[o]);
            for i in 0..cin {
                let wv = w[o * cin + i];
                let xi = &x[i * hw..(i + 1) * hw];
                for (yv, &xv) in yo.iter_mut().zip(xi) {
                    *yv += wv * xv;
                }
            }
        }
    }
}

crate::simd::simd_fn! {
    /// Backward of [`conv1x1_forward`]: `gw += g x^T`, and `gx = w^T g` if wanted.
    pub(crate) fn conv1x1_backward(
        cin: usize,
        cout: usize,
        hw: usize,
        w: &[f32],
        x: &[f32],
        g: &[f32],
        gw: &mut [f32],
        gx: &mut [f32],
        need_gx: bool,
    ) {
        for o in 0..cout {
            let go = &g[o * hw..(o + 1) * hw];
            for i in 0..cin {
                gw[o * cin + i] += dot(go, &x[i * hw..(i + 1) * hw]);
            }
        }
        if need_gx {
            for i in 0..cin {
                let gi = &mut gx[i * hw..(i + 1) * hw];
                gi.fill(0.0);
                for o in 0..cout {
                    let wv = w[o * cin + i];
                    let go = &g[o * hw..(o + 1) * hw];
                    for (gv, &v) in gi.iter_mut().zip(go) {
                        *gv += wv * v;
                    }
                }
            }
        }
    }
}

/// Column range `[lo, hi)` of output pixels whose source column `x + dx` is on the map.
fn span(w: usize, dx: isize) -> (usize, usize) {
    let lo = (-dx).max(0) as usize;
    let hi = (w as isize - dx).clamp(0, w as isize) as usize;
    (lo.min(hi), hi)
}

crate::simd::simd_fn! {
    /// `col[(ci * k + ky) * k + kx][y * w + x] = x[ci][y + ky - k/2][x + kx - k/2]` (0 outside).
    pub(crate) fn im2col(x: &[f32], cin: usize, h: usize, w: usize, k: usize, col: &mut Vec<f32>) {
        let hw = h * w;
        let p = (k / 2) as isize;
        col.resize(cin * k * k * hw, 0.0);
        for ci in 0..cin {
            let xc = &x[ci * hw..(ci + 1) * hw];
            for ky in 0..k {
                let dy = ky as isize - p;
                for kx in 0..k {
                    let dx = kx as isize - p;
                    let (lo, hi) = span(w, dx);
                    let row = &mut col[((ci * k + ky) * k + kx) * hw..][..hw];
                    for y in 0..h {
                        let dst = &mut row[y * w..(y + 1) * w];
                        let sy = y as isize + dy;
                        if sy < 0 || sy >= h as isize {
                            dst.fill(0.0);
                            continue;
                        }
                        let src = &xc[sy as usize * w..(sy as usize + 1) * w];
                        dst[..lo].fill(0.0);
                        dst[hi..].fill(0.0);
                        let s0 = (lo as isize + dx) as usize;
                        dst[lo..hi].copy_from_slice(&src[s0..s0 + (hi - lo)]);
                    }
                }
            }
        }
    }
}

crate::simd::simd_fn! {
    /// Adjoint of [`im2col`]: `gx` (overwritten) gathers every column entry back.
    pub(crate) fn col2im(col: &[f32], cin: usize, h: usize, w: usize, k: usize, gx: &mut [f32]) {
        let hw = h * w;
        let p = (k / 2) as isize;
        gx[..cin * hw].fill(0.0);
        for ci in 0..cin {
            let gc = &mut gx[ci * hw..(ci + 1) * hw];
            for ky in 0..k {
                let dy = ky as isize - p;
                for kx in 0..k {
                    let dx = kx as isize - p;
                    let (lo, hi) = span(w, dx);
                    let row = &col[((ci * k + ky) * k + kx) * hw..][..hw];
                    for y in 0..h {
                        let sy = y as isize + dy;
                        if sy < 0 || sy >= h as isize {
                            continue;
                        }
                        let src = &row[y * w + lo..y * w + hi];
                        let s0 = (lo as isize + dx) as usize;
                        let dst = &mut gc[sy as usize * w + s0..sy as usize * w + s0 + (hi - lo)];
                        for (d, &s) in dst.iter_mut().zip(src) {
                            *d += s;
                        }
                    }
                }
            }
        }
    }
}
