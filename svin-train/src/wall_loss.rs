//! The wall term of the training loss (`train --wall-weight`): the policy is
//! told which moves step onto impassable ground.
//!
//! Demonstrations only show where the expert went, never where it could not
//! go; nearly every failed greedy rollout on terrain steps onto an impassable
//! cell the learned reward marks as dear but not as a wall (weights/RESULTS.md,
//! "Rollout failures"). Where the training maps' true cost is known (every
//! generated set), this term adds, at every passable cell next to an
//! impassable one, the negative log-probability that `softmax(Q_k(s, .))`
//! keeps off the impassable cells:
//!
//! `-log sum_{a safe} p_a = lse(Q over valid a) - lse(Q over safe a)`,
//!
//! where the safe actions are the valid ones that do not end on an impassable
//! cell ("stay" is always safe: s itself is passable). Its gradient is
//! `p_a - [a safe] q_a`, with `q` the softmax over the safe actions only. It
//! flows through the same value-iteration backward pass as the demonstration
//! loss, so the net learns walls as the planner sees them.

use anyhow::{ensure, Result};
use svin_nn::vi::{ViParams, ViTape};
use svin_worlds::planner::step;
use svin_worlds::Dataset;

/// Checks a run's wall weight: finite, >= 0, and, when > 0, a set with at least
/// one impassable cell (otherwise the term would be 0 and the flag a mistake).
pub fn check_weight(weight: f32, data: &Dataset) -> Result<()> {
    ensure!(
        weight.is_finite() && weight >= 0.0,
        "the wall weight (--wall-weight) must be a finite number >= 0, got {weight}"
    );
    ensure!(
        weight == 0.0
            || data
                .maps
                .iter()
                .any(|m| m.cost.iter().any(|c| c.is_infinite())),
        "no impassable cell in the set, so the wall term (--wall-weight) would be 0"
    );
    Ok(())
}

/// Appends to `gq` the gradients of `weight` times the mean wall loss over the
/// map's [`wall_moves`] at the Q_k of `tape` (reward map `r`, true cost `cost`),
/// and returns that weighted mean.
pub fn push_wall_grads(
    p: &ViParams,
    r: &[f32],
    tape: &ViTape,
    cost: &[f32],
    weight: f32,
    gq: &mut Vec<(usize, [f32; 9])>,
) -> f64 {
    let walls = wall_moves(cost, p.h, p.w);
    let per_cell = weight / walls.len().max(1) as f32;
    let mut sum = 0.0;
    for (cell, mask) in walls {
        let (row, col) = (cell as usize / p.w, cell as usize % p.w);
        let (l, mut g) = avoid_loss(&tape.q_at(p, r, row, col), mask);
        sum += l;
        g.iter_mut().for_each(|v| *v *= per_cell);
        gq.push((cell as usize, g));
    }
    sum * per_cell as f64
}

/// Every passable cell with at least one move onto impassable ground
/// (`cost` is `+inf` there), as `(row * w + col, bit mask of those actions)`.
pub fn wall_moves(cost: &[f32], h: usize, w: usize) -> Vec<(u32, u16)> {
    let impassable = |r: usize, c: usize| cost[r * w + c].is_infinite();
    let mut out = Vec::new();
    for row in 0..h {
        for col in 0..w {
            if impassable(row, col) {
                continue;
            }
            let mask = (0..9).fold(0u16, |m, a| match step(h, w, row, col, a) {
                Some((r, c)) if impassable(r, c) => m | 1 << a,
                _ => m,
            });
            if mask != 0 {
                out.push(((row * w + col) as u32, mask));
            }
        }
    }
    out
}

/// The wall loss at one cell and its gradient with respect to `q` (`-inf` =
/// invalid action): `lse(q) - lse(q over the actions not in mask)`. The mask
/// must leave at least one valid action out (a passable cell's "stay").
pub fn avoid_loss(q: &[f32; 9], mask: u16) -> (f64, [f32; 9]) {
    let safe = |a: usize| mask & (1 << a) == 0;
    let m = q.iter().cloned().fold(f32::NEG_INFINITY, f32::max) as f64;
    let (mut z_all, mut z_safe) = (0.0f64, 0.0f64);
    let mut e = [0.0f64; 9];
    for a in 0..9 {
        if q[a] > f32::NEG_INFINITY {
            e[a] = (q[a] as f64 - m).exp();
            z_all += e[a];
            if safe(a) {
                z_safe += e[a];
            }
        }
    }
    let mut g = [0.0f32; 9];
    for a in 0..9 {
        let p = e[a] / z_all;
        let q_safe = if safe(a) { e[a] / z_safe } else { 0.0 };
        g[a] = (p - q_safe) as f32;
    }
    (z_all.ln() - z_safe.ln(), g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_moves_mark_the_moves_onto_impassable_cells() {
        // 3x3, impassable centre: every other cell has exactly one move onto it.
        let mut cost = vec![1.0f32; 9];
        cost[4] = f32::INFINITY;
        let moves = wall_moves(&cost, 3, 3);
        assert_eq!(moves.len(), 8);
        for (cell, mask) in moves {
            assert_eq!(mask.count_ones(), 1, "cell {cell}");
            let a = mask.trailing_zeros() as usize;
            let (r, c) = (cell as usize / 3, cell as usize % 3);
            assert_eq!(step(3, 3, r, c, a), Some((1, 1)));
        }
        assert!(wall_moves(&[1.0; 9], 3, 3).is_empty());
    }

    #[test]
    fn avoid_loss_gradient_matches_finite_differences() {
        let q = [
            0.3f32,
            -1.0,
            2.0,
            f32::NEG_INFINITY,
            0.0,
            1.5,
            -0.2,
            0.9,
            0.1,
        ];
        let mask = 0b0010_0100; // actions 2 and 5
        let (l, g) = avoid_loss(&q, mask);
        assert!(l > 0.0);
        assert_eq!(g[3], 0.0);
        assert!((g.iter().map(|&v| v as f64).sum::<f64>()).abs() < 1e-6);
        for a in [0usize, 2, 5, 8] {
            let h = 1e-3f32;
            let (mut up, mut dn) = (q, q);
            up[a] += h;
            dn[a] -= h;
            let fd = (avoid_loss(&up, mask).0 - avoid_loss(&dn, mask).0) / (2.0 * h as f64);
            assert!(
                (fd - g[a] as f64).abs() < 1e-3,
                "action {a}: {fd} vs {}",
                g[a]
            );
        }
        // Raising a wall action's Q raises the loss, raising a safe one lowers it.
        assert!(g[2] > 0.0 && g[5] > 0.0 && g[0] < 0.0);
    }
}
