//! The border input of the onboard planner: global values on the ring of cells
//! just outside a tile, in the svin-core border-input order.

/// World cells of the ring around the `h` x `w` tile at (`row0`, `col0`), in
/// the svin-core border order: top row (row0 - 1) from column -1 to w
/// (w + 2 cells), bottom row (row0 + h) from column -1 to w (w + 2), left
/// column (col0 - 1) rows 0..h, right column (col0 + w) rows 0..h; tile
/// coordinates relative to (row0, col0). Cells may lie outside the world.
pub fn ring_cells(row0: usize, col0: usize, h: usize, w: usize) -> Vec<(isize, isize)> {
    let (r0, c0, h, w) = (row0 as isize, col0 as isize, h as isize, w as isize);
    let cols = (-1..=w).map(move |c| c0 + c);
    let rows = (0..h).map(move |r| r0 + r);
    let top = cols.clone().map(|c| (r0 - 1, c));
    let bottom = cols.map(|c| (r0 + h, c));
    let left = rows.clone().map(|r| (r, c0 - 1));
    let right = rows.map(|r| (r, c0 + w));
    top.chain(bottom).chain(left).chain(right).collect()
}

/// The ring values of the `h` x `w` tile at (`row0`, `col0`) of a
/// `world_h` x `world_w` value map (`row * world_w + col`), in the order of
/// `ring_cells` (length `svin_core::border_len(h, w)`), shifted so that their maximum is 0.
///
/// A ring cell outside the world gets the ring's own minimum over the cells
/// inside: an exit out of the world is never better than the worst real exit,
/// so the planner never heads for it. The shift keeps the values in the
/// onboard fixed-point range near 0; adding a constant to every border value
/// does not change which path the planner prefers.
///
/// `None` when the tile does not lie inside the world, is empty, the map is
/// not `world_h * world_w` long, or no ring cell is inside the world (the tile
/// is the whole world: there is no exit).
pub fn border_ring(
    values: &[f32],
    world_h: usize,
    world_w: usize,
    row0: usize,
    col0: usize,
    h: usize,
    w: usize,
) -> Option<Vec<f32>> {
    if values.len() != world_h.checked_mul(world_w)?
        || h == 0
        || w == 0
        || row0.checked_add(h)? > world_h
        || col0.checked_add(w)? > world_w
    {
        return None;
    }
    let inside = |(r, c): (isize, isize)| {
        (r >= 0 && c >= 0 && (r as usize) < world_h && (c as usize) < world_w)
            .then(|| values[r as usize * world_w + c as usize] as f64)
    };
    let raw: Vec<Option<f64>> = ring_cells(row0, col0, h, w)
        .into_iter()
        .map(inside)
        .collect();
    let (lo, hi) = raw
        .iter()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return None;
    }
    Some(raw.iter().map(|v| (v.unwrap_or(lo) - hi) as f32).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 6x7 world whose value at (r, c) is -(10 r + c).
    fn world() -> Vec<f32> {
        (0..42).map(|i| -((i / 7 * 10 + i % 7) as f32)).collect()
    }

    #[test]
    fn global_ring_order_inside_the_world() {
        let v = world();
        let ring = border_ring(&v, 6, 7, 1, 2, 3, 4).unwrap();
        assert_eq!(ring.len(), svin_core::border_len(3, 4));
        // Raw ring: top row 0, cols 1..=6; bottom row 4, cols 1..=6;
        // left col 1, rows 1..=3; right col 6, rows 1..=3. Max is -1 (0, 1).
        let raw: Vec<f32> = [1, 2, 3, 4, 5, 6]
            .iter()
            .map(|&c| -(c as f32))
            .chain([1, 2, 3, 4, 5, 6].iter().map(|&c| -(40.0 + c as f32)))
            .chain([1, 2, 3].iter().map(|&r| -(10.0 * r as f32 + 1.0)))
            .chain([1, 2, 3].iter().map(|&r| -(10.0 * r as f32 + 6.0)))
            .collect();
        let want: Vec<f32> = raw.iter().map(|x| x + 1.0).collect();
        assert_eq!(ring, want);
    }

    #[test]
    fn global_ring_at_the_world_edge() {
        let v = world();
        // Tile at the top-left corner: the top row and the left column are
        // outside; they get the ring minimum.
        let ring = border_ring(&v, 6, 7, 0, 0, 3, 4).unwrap();
        // Inside: bottom row 3, cols 0..=4 (col -1 outside), right col 4, rows 0..=2.
        let lo = -34.0f32;
        let hi = -4.0f32;
        let mut want = vec![lo; 6];
        want.push(lo);
        want.extend((0..=4).map(|c| -(30.0 + c as f32)));
        want.extend([lo; 3]);
        want.extend((0..3).map(|r| -(10.0 * r as f32 + 4.0)));
        let want: Vec<f32> = want.iter().map(|x| x - hi).collect();
        assert_eq!(ring, want);
        assert!(ring.iter().all(|&x| x <= 0.0) && ring.contains(&0.0));
    }

    #[test]
    fn global_ring_rejects_bad_tiles() {
        let v = world();
        assert!(border_ring(&v, 6, 7, 4, 0, 3, 4).is_none());
        assert!(border_ring(&v, 6, 7, 0, 0, 0, 4).is_none());
        assert!(border_ring(&v, 6, 7, 0, 0, 6, 7).is_none());
        assert!(border_ring(&v[1..], 6, 7, 0, 0, 3, 4).is_none());
    }
}
