//! The terrain of a route from a DTM: slope (Horn's 3x3 method, as `gdaldem
//! slope`), a hillshade (a stand-in image when no orthoimage is given), the
//! passable cells under a slope limit and which cells a start can reach.

use rayon::prelude::*;

/// The slope (degrees) at which [`Dtm::slope_cost`] doubles a flat cell's cost.
pub const SLOPE_COST_SCALE_DEG: f32 = 15.0;

/// The step cost of a cell of slope `slope_deg` for a planner without learning:
/// `1 + (slope / SLOPE_COST_SCALE_DEG)^2`, infinite (impassable) where steeper than
/// `max_slope_deg` or without data (NaN).
pub fn slope_cost(slope_deg: f32, max_slope_deg: f32) -> f32 {
    if slope_deg <= max_slope_deg {
        1.0 + (slope_deg / SLOPE_COST_SCALE_DEG).powi(2)
    } else {
        f32::INFINITY
    }
}

/// The steepest slope a route enters by default (degrees): the terrain expert's limit.
pub const DEFAULT_MAX_SLOPE_DEG: f32 = 25.0;

/// A DTM on a grid of `height` x `width` cells of `cell_m` (x, y) metres;
/// `elevation` in metres, `row * width + col`, NaN for nodata.
#[derive(Debug, Clone, PartialEq)]
pub struct Dtm {
    /// Rows.
    pub height: usize,
    /// Columns.
    pub width: usize,
    /// Cell size on the ground (x, y), metres.
    pub cell_m: (f64, f64),
    /// Elevation (metres), NaN for nodata.
    pub elevation: Vec<f32>,
}

impl Dtm {
    /// The 3x3 neighbourhood of (r, c), edges clamped, nodata replaced by the centre.
    fn window(&self, r: usize, c: usize) -> Option<[f64; 9]> {
        let z0 = self.elevation[r * self.width + c];
        if !z0.is_finite() {
            return None;
        }
        let mut z = [0f64; 9];
        for (k, zk) in z.iter_mut().enumerate() {
            let rr = (r as isize + k as isize / 3 - 1).clamp(0, self.height as isize - 1) as usize;
            let cc = (c as isize + k as isize % 3 - 1).clamp(0, self.width as isize - 1) as usize;
            let v = self.elevation[rr * self.width + cc];
            *zk = if v.is_finite() { v as f64 } else { z0 as f64 };
        }
        Some(z)
    }

    /// Gradient (dz/dx east, dz/dy south) of cell (r, c) by Horn's method.
    fn gradient(&self, r: usize, c: usize) -> Option<(f64, f64)> {
        let z = self.window(r, c)?;
        let (dx, dy) = self.cell_m;
        let gx = ((z[2] + 2.0 * z[5] + z[8]) - (z[0] + 2.0 * z[3] + z[6])) / (8.0 * dx);
        let gy = ((z[6] + 2.0 * z[7] + z[8]) - (z[0] + 2.0 * z[1] + z[2])) / (8.0 * dy);
        Some((gx, gy))
    }

    /// Slope of cell (r, c) in degrees, NaN on nodata.
    pub fn slope_at(&self, r: usize, c: usize) -> f32 {
        self.gradient(r, c)
            .map_or(f32::NAN, |(gx, gy)| gx.hypot(gy).atan().to_degrees() as f32)
    }

    /// Slope of every cell (degrees, NaN on nodata).
    pub fn slope_deg(&self) -> Vec<f32> {
        self.per_cell(|r, c| self.slope_at(r, c))
    }

    /// Hillshade 0..1 (sun at azimuth 315 deg, altitude 45 deg), NaN on nodata.
    pub fn hillshade(&self) -> Vec<f32> {
        let (az, alt) = (315f64.to_radians(), 45f64.to_radians());
        self.per_cell(|r, c| {
            self.gradient(r, c).map_or(f32::NAN, |(gx, gy)| {
                let slope = gx.hypot(gy).atan();
                // Aspect: the downhill direction, clockwise from north (y grows south).
                let aspect = (-gx).atan2(gy);
                let v = alt.sin() * slope.cos() + alt.cos() * slope.sin() * (az - aspect).cos();
                v.clamp(0.0, 1.0) as f32
            })
        })
    }

    /// Passable cells: elevation known and slope at most `max_slope_deg`.
    pub fn passable(&self, max_slope_deg: f32) -> Vec<bool> {
        let w = self.width;
        let mut out = vec![false; self.height * w];
        out.par_chunks_mut(w).enumerate().for_each(|(r, row)| {
            for (c, p) in row.iter_mut().enumerate() {
                *p = self.slope_at(r, c) <= max_slope_deg;
            }
        });
        out
    }

    /// The cost a planner without learning would use, from the DTM alone
    /// ([`slope_cost`] of each cell's slope).
    pub fn slope_cost(&self, max_slope_deg: f32) -> Vec<f32> {
        self.slope_deg()
            .into_iter()
            .map(|s| slope_cost(s, max_slope_deg))
            .collect()
    }

    fn per_cell(&self, f: impl Fn(usize, usize) -> f32 + Sync) -> Vec<f32> {
        let w = self.width;
        let mut out = vec![0f32; self.height * w];
        out.par_chunks_mut(w).enumerate().for_each(|(r, row)| {
            for (c, v) in row.iter_mut().enumerate() {
                *v = f(r, c);
            }
        });
        out
    }
}

/// The passable cell (slope at most `limit`) nearest to the point at
/// fractional cell position (`row`, `col`) (cell (r, c) spans r..r+1), at most
/// `radius_m` on the ground from it, and that distance: a start or goal given
/// on a steep or nodata cell is moved to firm ground nearby, never far.
pub fn snap_to_passable(
    dtm: &Dtm,
    (row, col): (f64, f64),
    radius_m: f64,
    limit: f32,
) -> Option<((usize, usize), f64)> {
    let (dx, dy) = dtm.cell_m;
    let (rr, rc) = (
        (radius_m / dy).ceil() as isize + 1,
        (radius_m / dx).ceil() as isize + 1,
    );
    let (r0, c0) = (row.floor() as isize, col.floor() as isize);
    let mut best: Option<((usize, usize), f64)> = None;
    for r in (r0 - rr).max(0)..=(r0 + rr).min(dtm.height as isize - 1) {
        for c in (c0 - rc).max(0)..=(c0 + rc).min(dtm.width as isize - 1) {
            let d = ((r as f64 + 0.5 - row) * dy).hypot((c as f64 + 0.5 - col) * dx);
            let inside = r == r0 && c == c0;
            let firm = dtm.slope_at(r as usize, c as usize) <= limit; // false on nodata (NaN)
            if (d > radius_m && !inside) || !firm {
                continue;
            }
            let d = if inside { 0.0 } else { d };
            if best.is_none_or(|(_, b)| d < b) {
                best = Some(((r as usize, c as usize), d));
            }
        }
    }
    best
}

/// Whether `to` can be reached from `from` through passable cells (the
/// planner's eight moves), by a flood fill.
pub fn reachable(
    passable: &[bool],
    h: usize,
    w: usize,
    from: (usize, usize),
    to: (usize, usize),
) -> bool {
    let mut seen = vec![false; h * w];
    let start = from.0 * w + from.1;
    let target = to.0 * w + to.1;
    if !passable[start] || !passable[target] {
        return false;
    }
    let mut stack = vec![start];
    seen[start] = true;
    while let Some(s) = stack.pop() {
        if s == target {
            return true;
        }
        let (r, c) = ((s / w) as isize, (s % w) as isize);
        for dr in -1..=1 {
            for dc in -1..=1 {
                let (rr, cc) = (r + dr, c + dc);
                if rr < 0 || cc < 0 || rr >= h as isize || cc >= w as isize {
                    continue;
                }
                let n = rr as usize * w + cc as usize;
                if passable[n] && !seen[n] {
                    seen[n] = true;
                    stack.push(n);
                }
            }
        }
    }
    false
}

/// `v` with its NaN cells replaced by the mean of the finite ones (0.5 if none):
/// model inputs must be finite, and nodata cells are never entered anyway.
pub fn fill_nodata(v: &mut [f32], if_empty: f32) {
    let (sum, n) = v
        .iter()
        .filter(|x| x.is_finite())
        .fold((0f64, 0usize), |(s, n), &x| (s + x as f64, n + 1));
    let fill = if n == 0 {
        if_empty
    } else {
        (sum / n as f64) as f32
    };
    v.iter_mut()
        .filter(|x| !x.is_finite())
        .for_each(|x| *x = fill);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(h: usize, w: usize, gx: f32) -> Dtm {
        Dtm {
            height: h,
            width: w,
            cell_m: (1.0, 1.0),
            elevation: (0..h * w).map(|i| gx * (i % w) as f32).collect(),
        }
    }

    #[test]
    fn slope_of_a_plane_is_its_angle() {
        let d = plane(5, 6, 1.0);
        assert!((d.slope_at(2, 3) - 45.0).abs() < 1e-4);
        let mut d2 = plane(5, 6, 0.0);
        d2.cell_m = (2.0, 2.0);
        assert_eq!(d2.slope_at(2, 2), 0.0);
        let steep = d.passable(30.0);
        assert!(!steep[2 * 6 + 3]);
        assert!(d.passable(46.0)[2 * 6 + 3]);
    }

    #[test]
    fn slope_cost_doubles_at_the_scale_and_stops_at_the_limit() {
        let flat = plane(4, 4, 0.0).slope_cost(DEFAULT_MAX_SLOPE_DEG);
        assert!(flat.iter().all(|&c| c == 1.0));
        let tan15 = 15f32.to_radians().tan();
        let c = plane(4, 4, tan15).slope_cost(DEFAULT_MAX_SLOPE_DEG);
        assert!((c[5] - 2.0).abs() < 1e-4, "{}", c[5]);
        assert!(plane(4, 4, 1.0).slope_cost(DEFAULT_MAX_SLOPE_DEG)[5].is_infinite());
    }

    #[test]
    fn nodata_is_never_passable_and_blocks_reach() {
        let mut d = plane(5, 5, 0.0);
        for r in 0..5 {
            d.elevation[r * 5 + 2] = f32::NAN;
        }
        let p = d.passable(25.0);
        assert!(!p[2] && p[0]);
        assert!(!reachable(&p, 5, 5, (0, 0), (0, 4)));
        assert!(reachable(&p, 5, 5, (0, 0), (4, 1)));
        assert!(d.slope_at(0, 2).is_nan());
    }

    #[test]
    fn snapping_moves_to_the_nearest_passable_cell_within_the_radius() {
        let mut d = plane(5, 7, 0.0);
        // A steep step between columns 3 and 4: the cells around it are steep.
        for r in 0..5 {
            for c in 4..7 {
                d.elevation[r * 7 + c] = 10.0;
            }
        }
        let p = d.passable(25.0);
        assert!(!p[2 * 7 + 3] && !p[2 * 7 + 4] && p[2 * 7 + 2] && p[2 * 7 + 5]);
        let (cell, dist) = snap_to_passable(&d, (2.5, 3.6), 2.0, 25.0).unwrap();
        assert_eq!(cell, (2, 2));
        assert!((dist - 1.1).abs() < 1e-9);
        assert!(snap_to_passable(&d, (2.5, 3.6), 0.5, 25.0).is_none());
        assert_eq!(
            snap_to_passable(&d, (1.2, 1.7), 0.0, 25.0),
            Some(((1, 1), 0.0))
        );
    }

    #[test]
    fn fill_nodata_uses_the_mean() {
        let mut v = vec![1.0, f32::NAN, 3.0];
        fill_nodata(&mut v, 0.5);
        assert_eq!(v, vec![1.0, 2.0, 3.0]);
        let mut e = vec![f32::NAN; 2];
        fill_nodata(&mut e, 0.5);
        assert_eq!(e, vec![0.5, 0.5]);
    }
}
