//! The group-reward maps of the fast value iteration: `l_g R(s)` for the stay, straight and
//! diagonal action groups, computed once per plan into free scratch rows so that a
//! [`super::vi_arith::Proven`] sweep reads them instead of multiplying per cell and sweep.

use super::vi_reference::ViParams;
use crate::scalar::Scalar;

/// `l_g R(s)` of the stay, straight and diagonal groups as maps, computed once per plan so
/// that a [`super::vi_arith::Proven`] sweep reads them instead of multiplying per cell and sweep (the same
/// products, so the same bits). A group whose weight is 1 reads the reward map itself
/// (`1 * R` is `R` on both backends), one with the weight of an earlier group shares its map.
pub(super) type GroupMaps<'a, S, const W: usize> = [&'a [[S; W]]; 3];

/// Scratch rows a sweep needs besides the group maps: the W ring (3 rows, 5 with a border)
/// or the padded rows (`5 * (w + 2)` values).
fn sweep_rows(w: usize, width_cap: usize) -> usize {
    (5 * (w + 2))
        .checked_div(width_cap)
        .map_or(5, |n| n.max(5) + 1)
}

/// Computes the [`GroupMaps`] into the front of `scratch` when the backend gains by them
/// ([`super::vi_ops::ViOps::GROUP_MAPS`]), `groups` holds the plan's step weights (stay,
/// straight, diagonal; the caller passes `None` unless they are grouped and no `l_a R(s)`
/// saturates) and `scratch` has room for them beside [`sweep_rows`]; returns them (or
/// `None`) and the scratch left for the sweeps. With `fill` false the maps are taken as
/// computed by an earlier call with the same arguments (a plan's later sweeps).
pub(super) fn group_maps<'a, S: Scalar, const W: usize>(
    p: &ViParams<S>,
    groups: Option<[S; 3]>,
    reward: &'a [[S; W]],
    scratch: &'a mut [[S; W]],
    fill: bool,
) -> (Option<GroupMaps<'a, S, W>>, &'a mut [[S; W]]) {
    let (h, w) = (p.height, p.width);
    let (Some(l), true) = (groups, S::GROUP_MAPS) else {
        return (None, scratch);
    };
    // Which map each group reads: None = R itself, Some(i) = computed map i.
    let mut slot = [None; 3];
    let mut weights = [S::ONE; 3];
    let mut maps = 0;
    for (s, &lg) in slot.iter_mut().zip(&l) {
        if lg.same_bits(S::ONE) {
            continue;
        }
        let earlier = weights.iter().take(maps).position(|x| x.same_bits(lg));
        *s = Some(earlier.unwrap_or(maps));
        if let (None, Some(new)) = (earlier, weights.get_mut(maps)) {
            *new = lg;
            maps += 1;
        }
    }
    if scratch.len() < maps * h + sweep_rows(w, W) {
        return (None, scratch);
    }
    // Cannot fail after the test above; split_at without a panic path.
    let (front, rest) = match scratch.split_at_mut_checked(maps * h) {
        Some(parts) => parts,
        None => (&mut [][..], &mut [][..]),
    };
    // Row i * h + y of `front` is row y of map i.
    let mut dst_rows = front.iter_mut();
    for &lg in weights.iter().take(if fill { maps } else { 0 }) {
        for (dst, src) in dst_rows.by_ref().zip(reward).take(h) {
            for (d, &r) in dst.iter_mut().zip(src).take(w) {
                *d = S::step_times(lg, r);
            }
        }
    }
    let front = &*front;
    let map = |s: Option<usize>| match s {
        None => Some(reward),
        Some(i) => front.get(i * h..(i + 1) * h),
    };
    match (map(slot[0]), map(slot[1]), map(slot[2])) {
        (Some(a), Some(b), Some(c)) => (Some([a, b, c]), rest),
        _ => (None, rest),
    }
}

/// Row `r` of the group maps.
pub(super) fn group_row<'a, S, const W: usize>(
    maps: Option<&GroupMaps<'a, S, W>>,
    r: usize,
) -> Option<[&'a [S]; 3]> {
    let [a, b, c] = maps?;
    Some([&a.get(r)?[..], &b.get(r)?[..], &c.get(r)?[..]])
}
