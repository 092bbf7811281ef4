//! Cutting the orbital tile around the rover and choosing the tile's goal.
//!
//! The tile has the model's grid size and is centred on the rover, shifted inwards where it
//! would cross the world border, so it always lies inside the world and contains the rover.
//!
//! Tile goal (documented rule):
//! 1. the world goal itself when it lies inside the tile;
//! 2. otherwise the border-ring cell where the straight line from the rover to the goal
//!    leaves the tile ([`ray_exit`]: exact on the axis it leaves by, the other coordinate
//!    rounded half away from zero);
//! 3. if that cell does not *look* passable from orbit, the nearest cell along the border ring
//!    (walking both ways) that does, ties broken by the smaller Euclidean distance to the
//!    world goal, then by the clockwise direction. "Looks passable" uses only orbital
//!    knowledge: the slope of the orbital elevation model is at most `safe_slope_deg`
//!    (default 15 degrees, the generator's stricter, sand threshold, since the terrain class
//!    is not known from orbit). If no ring cell looks passable, rule 2's cell is kept.
//!
//! Why: the value map pulls the rover towards the tile goal. Rule 2 keeps that pull pointing
//! at the world goal. The tile cell nearest the goal (row and column clamped, the rule until
//! 2026-12-24) is a corner for every goal outside the tile's row and column bands, which is
//! most directions once the goal is far: the pull then points up to 45 degrees away from the
//! goal, and the rover zig-zags or stalls (firmware-sim/SIM.md, "Tile goal along the line to
//! the goal"). Rule 3: a goal on a cliff would pull the rover into ground it must then detour
//! around, while a nearby gentle cell on the same side keeps the pull towards the world goal.

/// Where a tile sits in the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tile {
    /// World row of the tile's row 0.
    pub row0: usize,
    /// World column of the tile's column 0.
    pub col0: usize,
    /// Tile rows.
    pub h: usize,
    /// Tile columns.
    pub w: usize,
}

impl Tile {
    /// The `h` x `w` tile centred on `rover` (cell (h/2, w/2) of the tile), clamped inside a
    /// `world_h` x `world_w` world. Panics if the tile is larger than the world.
    pub fn around(
        rover: (usize, usize),
        h: usize,
        w: usize,
        world_h: usize,
        world_w: usize,
    ) -> Tile {
        assert!(h <= world_h && w <= world_w, "tile larger than the world");
        let row0 = rover.0.saturating_sub(h / 2).min(world_h - h);
        let col0 = rover.1.saturating_sub(w / 2).min(world_w - w);
        Tile { row0, col0, h, w }
    }

    /// Whether the world cell lies inside the tile.
    pub fn contains(&self, cell: (usize, usize)) -> bool {
        cell.0 >= self.row0
            && cell.0 < self.row0 + self.h
            && cell.1 >= self.col0
            && cell.1 < self.col0 + self.w
    }

    /// World cell -> tile-local cell (caller ensures [`Tile::contains`]).
    pub fn local(&self, cell: (usize, usize)) -> (usize, usize) {
        (cell.0 - self.row0, cell.1 - self.col0)
    }

    /// Tile-local cell -> world cell.
    pub fn world(&self, local: (usize, usize)) -> (usize, usize) {
        (local.0 + self.row0, local.1 + self.col0)
    }

    /// Number of cells on the border ring.
    pub fn ring_len(&self) -> usize {
        if self.h == 1 || self.w == 1 {
            self.h * self.w
        } else {
            2 * (self.h + self.w) - 4
        }
    }

    /// Tile-local cell number `i` of the border ring, clockwise from the top-left corner:
    /// top row left to right, right column downwards, bottom row right to left, left column
    /// upwards.
    pub fn ring_cell(&self, i: usize) -> (usize, usize) {
        let (h, w) = (self.h, self.w);
        if h == 1 {
            return (0, i);
        }
        if w == 1 {
            return (i, 0);
        }
        let i = i % self.ring_len();
        if i < w {
            (0, i)
        } else if i < w + h - 1 {
            (i - w + 1, w - 1)
        } else if i < 2 * w + h - 2 {
            (h - 1, w - 1 - (i - (w + h - 2)))
        } else {
            (h - 1 - (i - (2 * w + h - 3)), 0)
        }
    }

    /// Ring index of a tile-local border cell.
    fn ring_index(&self, c: (usize, usize)) -> usize {
        (0..self.ring_len())
            .find(|&i| self.ring_cell(i) == c)
            .expect("cell is on the border ring")
    }
}

/// `n / d` rounded half away from zero (`d > 0`).
fn div_round(n: i64, d: i64) -> i64 {
    if n >= 0 {
        (2 * n + d) / (2 * d)
    } else {
        -((-2 * n + d) / (2 * d))
    }
}

/// The tile-local border cell where the straight line from `rover` (a world cell inside the
/// tile) towards `goal` (a world cell outside it) leaves the tile: on the axis the line leaves
/// by, the border row or column itself; on the other, the line's coordinate there, rounded half
/// away from zero. Through a corner (both axes at once) it is the corner. Integer arithmetic,
/// so every target picks the same cell.
pub fn ray_exit(tile: &Tile, rover: (usize, usize), goal: (usize, usize)) -> (usize, usize) {
    let (rr, rc) = tile.local(rover);
    let (rr, rc) = (rr as i64, rc as i64);
    let dr = goal.0 as i64 - rover.0 as i64;
    let dc = goal.1 as i64 - rover.1 as i64;
    // Cells the line can go along each axis before the border.
    let room = |d: i64, pos: i64, len: usize| if d > 0 { len as i64 - 1 - pos } else { pos };
    let (ar, ac) = (room(dr, rr, tile.h), room(dc, rc, tile.w));
    // It leaves by a row border first iff ar / |dr| <= ac / |dc| (dc = 0: always). Then the
    // column moves by |dc| ar / |dr| <= ac, rounded, so it stays inside the tile (and the same
    // for a column border): no clamping is needed.
    let (r, c) = if dr != 0 && (dc == 0 || ar * dc.abs() <= ac * dr.abs()) {
        (rr + dr.signum() * ar, rc + div_round(dc * ar, dr.abs()))
    } else {
        (rr + div_round(dr * ac, dc.abs()), rc + dc.signum() * ac)
    };
    (r as usize, c as usize)
}

/// The tile goal (tile-local) for world goal `goal` seen from the world cell `rover` (inside
/// the tile), by the rule of the module docs. `orbital_slope_deg` is the world's DEM slope map
/// (`row * world_w + col`).
pub fn tile_goal(
    tile: &Tile,
    rover: (usize, usize),
    goal: (usize, usize),
    orbital_slope_deg: &[f32],
    world_w: usize,
    safe_slope_deg: f32,
) -> (usize, usize) {
    if tile.contains(goal) {
        return tile.local(goal);
    }
    let exit = ray_exit(tile, rover, goal);
    let looks_ok = |l: (usize, usize)| {
        let (r, c) = tile.world(l);
        orbital_slope_deg[r * world_w + c] <= safe_slope_deg
    };
    if looks_ok(exit) {
        return exit;
    }
    let n = tile.ring_len();
    let start = tile.ring_index(exit);
    let dist2 = |l: (usize, usize)| {
        let (r, c) = tile.world(l);
        (r as f64 - goal.0 as f64).powi(2) + (c as f64 - goal.1 as f64).powi(2)
    };
    for d in 1..=n / 2 {
        let cw = tile.ring_cell((start + d) % n);
        let ccw = tile.ring_cell((start + n - d) % n);
        match (looks_ok(cw), looks_ok(ccw)) {
            (true, true) => return if dist2(ccw) < dist2(cw) { ccw } else { cw },
            (true, false) => return cw,
            (false, true) => return ccw,
            (false, false) => {}
        }
    }
    exit
}
