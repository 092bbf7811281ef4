//! A drive's polyline as a path of grid cells, the form a demonstration takes:
//! 8-connected (consecutive cells one king move apart), no cell twice.
//!
//! Each segment visits every cell it passes through (an exact grid traversal;
//! through a corner it moves diagonally). Two moves round a corner (the
//! staircase of a diagonal line) become the one diagonal move, and a loop
//! (the drive returning to a cell it left, e.g. a turn on the spot or
//! wiggles inside a cell) is cut, so the path is the drive's simple route.

/// The cells (row, col) along the polyline through `points`, given as
/// fractional grid positions (row, col): cell (r, c) spans r..r+1, c..c+1.
/// Cells may lie off the grid (negative or past its size): the caller checks.
pub fn rasterise_polyline(points: &[(f64, f64)]) -> Vec<(i64, i64)> {
    let mut cells = Vec::new();
    match points {
        [] => {}
        [p] => cells.push(cell_of(*p)),
        _ => {
            for s in points.windows(2) {
                segment_cells(s[0], s[1], &mut cells);
            }
        }
    }
    simple_king_path(&cells)
}

fn cell_of(p: (f64, f64)) -> (i64, i64) {
    (p.0.floor() as i64, p.1.floor() as i64)
}

fn chebyshev(a: (i64, i64), b: (i64, i64)) -> i64 {
    (a.0 - b.0).abs().max((a.1 - b.1).abs())
}

/// Appends the cells segment `a`-`b` passes through, in order (Amanatides and
/// Woo's traversal; both axes step at once where it crosses a cell corner).
fn segment_cells(a: (f64, f64), b: (f64, f64), out: &mut Vec<(i64, i64)>) {
    let (mut cur, end) = (cell_of(a), cell_of(b));
    out.push(cur);
    let axis = |from: f64, to: f64, cell: i64| -> (i64, f64, f64) {
        let d = to - from;
        if d > 0.0 {
            (1, ((cell + 1) as f64 - from) / d, 1.0 / d)
        } else if d < 0.0 {
            (-1, (cell as f64 - from) / d, -1.0 / d)
        } else {
            (0, f64::INFINITY, f64::INFINITY)
        }
    };
    let (sr, mut tr, dr) = axis(a.0, b.0, cur.0);
    let (sc, mut tc, dc) = axis(a.1, b.1, cur.1);
    let budget = (end.0 - cur.0).abs() + (end.1 - cur.1).abs();
    for _ in 0..budget {
        if cur == end {
            break;
        }
        let tie = (tr - tc).abs() <= 1e-12 * tr.abs().max(1.0);
        let (row, col) = (tie || tr < tc, tie || tc < tr);
        if row {
            cur.0 += sr;
            tr += dr;
        }
        if col {
            cur.1 += sc;
            tc += dc;
        }
        out.push(cur);
    }
    // Rounding can stop short of the end cell: finish by king moves toward it.
    while cur != end {
        cur.0 += (end.0 - cur.0).signum();
        cur.1 += (end.1 - cur.1).signum();
        out.push(cur);
    }
}

/// `cells` (each one king move or none from the last) as a simple 8-connected
/// path: repeats dropped, loops cut, corners taken diagonally.
fn simple_king_path(cells: &[(i64, i64)]) -> Vec<(i64, i64)> {
    let mut out: Vec<(i64, i64)> = Vec::with_capacity(cells.len());
    for &c in cells {
        if out.last() == Some(&c) {
            continue;
        }
        if let Some(i) = out.iter().position(|&x| x == c) {
            out.truncate(i + 1);
            continue;
        }
        while out.len() >= 2 && chebyshev(out[out.len() - 2], c) == 1 {
            out.pop();
        }
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn connected_and_simple(p: &[(i64, i64)]) -> bool {
        let simple = p.iter().enumerate().all(|(i, c)| !p[..i].contains(c));
        simple && p.windows(2).all(|w| chebyshev(w[0], w[1]) == 1)
    }

    #[test]
    fn a_diagonal_is_diagonal_moves() {
        let p = rasterise_polyline(&[(0.5, 0.5), (4.5, 4.5)]);
        assert_eq!(p, (0..5).map(|i| (i, i)).collect::<Vec<_>>());
        // Off the exact diagonal the staircase becomes diagonal moves too.
        let q = rasterise_polyline(&[(0.3, 0.6), (5.6, 5.2)]);
        assert_eq!((q[0], *q.last().unwrap()), ((0, 0), (5, 5)));
        assert_eq!(q.len(), 6);
        assert!(connected_and_simple(&q));
    }

    #[test]
    fn a_shallow_line_mixes_straight_and_diagonal_moves() {
        let p = rasterise_polyline(&[(0.5, 0.5), (2.5, 8.5)]);
        assert_eq!((p[0], *p.last().unwrap()), ((0, 0), (2, 8)));
        assert_eq!(p.len(), 9, "{p:?}");
        assert!(connected_and_simple(&p));
        let back = rasterise_polyline(&[(2.5, 8.5), (0.5, 0.5)]);
        assert_eq!(back.len(), 9);
        assert!(connected_and_simple(&back));
    }

    #[test]
    fn sub_cell_segments_and_loops_collapse() {
        // Many vertices inside one cell: one cell.
        let wiggle = [(3.1, 3.1), (3.9, 3.2), (3.5, 3.8), (3.2, 3.3)];
        assert_eq!(rasterise_polyline(&wiggle), vec![(3, 3)]);
        // Sub-cell steps along a line: the same cells as the line.
        let fine: Vec<(f64, f64)> = (0..=40).map(|i| (0.5, 0.5 + 0.1 * i as f64)).collect();
        assert_eq!(
            rasterise_polyline(&fine),
            (0..5).map(|c| (0, c)).collect::<Vec<_>>()
        );
        // Out and back: the loop is cut, the path ends where the drive ended.
        let there_and_back = rasterise_polyline(&[(0.5, 0.5), (0.5, 4.5), (0.5, 2.5)]);
        assert_eq!(there_and_back, vec![(0, 0), (0, 1), (0, 2)]);
        assert_eq!(rasterise_polyline(&[]), vec![]);
    }

    #[test]
    fn through_a_corner_and_off_the_grid() {
        // Exactly through the corner between four cells: one diagonal move.
        let p = rasterise_polyline(&[(0.5, 0.5), (1.5, 1.5)]);
        assert_eq!(p, vec![(0, 0), (1, 1)]);
        let off = rasterise_polyline(&[(-1.5, 0.5), (1.5, 0.5)]);
        assert_eq!(off, vec![(-2, 0), (-1, 0), (0, 0), (1, 0)]);
    }
}
