//! Import of VIN grid-world datasets in the `.npz` layout of the VIN
//! reference implementations (Tamar et al. 2016, and the PyTorch port's
//! `make_training_data.py`).
//!
//! Layout: `arr_0..arr_3` = train `X`, `S1`, `S2`, `labels`; `arr_4..arr_7` =
//! the same for test. One entry per labelled state:
//! - `X`: N x 2 x H x W (N x H x W x 2 is accepted too). Channel 0 is the
//!   obstacle image, 1 on obstacles and 0 on free cells; channel 1 is the goal
//!   image, a single positive cell (10 in VIN) at the goal, 0 elsewhere.
//! - `S1`, `S2`: the state's row and column (N or N x 1).
//! - `labels`: the expert's action at the state, in VIN's order
//!   0 N, 1 S, 2 E, 3 W, 4 NE, 5 NW, 6 SE, 7 SW.
//!
//! VIN writes the states of each trajectory in order, from the start to the
//! state before the goal; its 8 actions have no "stay" and the goal carries no
//! label. Mapping onto our actions (DESIGN.md section 3):
//!
//! | VIN | 0 N | 1 S | 2 E | 3 W | 4 NE | 5 NW | 6 SE | 7 SW |
//! |-----|-----|-----|-----|-----|------|------|------|------|
//! | ours| 1   | 5   | 3   | 7   | 2    | 8    | 4    | 6    |
//!
//! The importer chains consecutive entries with the same `X` into paths
//! (state + action = next state) that end where the action reaches the goal,
//! and appends the goal, so each imported path also carries our goal "stay"
//! label (VIN's own accuracy counts one label fewer per path). Consecutive
//! entries with the same obstacle image share a map. The hidden cost is
//! rebuilt as VIN's planner had it: 1 on free cells, +inf on obstacles, with
//! the default step weights (VIN's diagonals cost sqrt(2)). Entries that are
//! shuffled out of trajectory order are refused with an error naming the
//! entry.

use crate::{Dataset, DatasetKind, DatasetMeta, Demo, Map, DEFAULT_STEP_WEIGHTS};
use anyhow::{bail, Context};
use ndarray::ArrayD;
use ndarray_npy::{NpzReader, ReadNpyError, ReadNpzError};
use std::path::Path;
use svin_core::model::MapChannel;
use svin_core::ACTIONS;

/// Our action index for each VIN action index.
pub const VIN_TO_OURS: [usize; 8] = [1, 5, 3, 7, 2, 8, 4, 6];

/// VIN's action index for each of ours (`None` for stay).
pub fn ours_to_vin(a: usize) -> Option<usize> {
    VIN_TO_OURS.iter().position(|&o| o == a)
}

fn read_entry<R: std::io::Read + std::io::Seek>(
    npz: &mut NpzReader<R>,
    name: &str,
) -> anyhow::Result<ArrayD<f64>> {
    macro_rules! try_as {
        ($($t:ty),*) => {
            $(
                match npz.by_name::<ndarray::OwnedRepr<$t>, ndarray::IxDyn>(name) {
                    Ok(a) => return Ok(a.mapv(|v| v as f64)),
                    Err(ReadNpzError::Npy(ReadNpyError::WrongDescriptor(_))) => {}
                    Err(e) => return Err(anyhow::Error::new(e).context(format!("array {name}"))),
                }
            )*
        };
    }
    try_as!(f32, f64, u8, i64, i32, i16, i8, u16, u32, u64);
    bail!("array {name}: unsupported element type")
}

struct Split {
    x: ArrayD<f64>,
    s1: Vec<f64>,
    s2: Vec<f64>,
    labels: Vec<f64>,
}

fn flat_n(a: ArrayD<f64>, n: usize, what: &str) -> anyhow::Result<Vec<f64>> {
    let ok = match a.shape() {
        [m] => *m == n,
        [m, 1] => *m == n,
        _ => false,
    };
    if !ok {
        bail!(
            "{what} has shape {:?}, expected ({n},) or ({n}, 1)",
            a.shape()
        );
    }
    Ok(a.iter().copied().collect())
}

/// Imports a VIN `.npz` grid-world dataset (see the module docs).
pub fn import_npz(path: &Path) -> anyhow::Result<Dataset> {
    import_npz_inner(path).with_context(|| format!("VIN dataset {}", path.display()))
}

fn import_npz_inner(path: &Path) -> anyhow::Result<Dataset> {
    let f = std::fs::File::open(path).context("cannot open")?;
    let mut npz = NpzReader::new(std::io::BufReader::new(f)).context("not a readable .npz")?;
    let mut splits = Vec::new();
    for base in [0, 4] {
        let x = read_entry(&mut npz, &format!("arr_{base}"))?;
        let n = x.shape().first().copied().unwrap_or(0);
        let s1 = flat_n(read_entry(&mut npz, &format!("arr_{}", base + 1))?, n, "S1")?;
        let s2 = flat_n(read_entry(&mut npz, &format!("arr_{}", base + 2))?, n, "S2")?;
        let labels = flat_n(
            read_entry(&mut npz, &format!("arr_{}", base + 3))?,
            n,
            "labels",
        )?;
        splits.push(Split { x, s1, s2, labels });
    }
    let dims = |x: &ArrayD<f64>| -> anyhow::Result<(bool, usize, usize)> {
        match *x.shape() {
            [_, 2, h, w] => Ok((true, h, w)),
            [_, h, w, 2] => Ok((false, h, w)),
            ref s => bail!("X has shape {s:?}, expected N x 2 x H x W"),
        }
    };
    let (nchw, h, w) = dims(&splits[0].x)?;
    let (nchw_t, ht, wt) = dims(&splits[1].x)?;
    if (ht, wt) != (h, w) || nchw_t != nchw {
        bail!("train X is {h}x{w} but test X is {ht}x{wt}");
    }
    if h == 0 || w == 0 || h > u16::MAX as usize || w > u16::MAX as usize {
        bail!("grid size {h}x{w} out of range");
    }
    let mut ds = Dataset {
        meta: DatasetMeta {
            kind: DatasetKind::GridWorld,
            height: h,
            width: w,
            map_channels: vec![MapChannel::Obstacle],
            step_weights: DEFAULT_STEP_WEIGHTS,
            seed: 0,
            generator: format!("imported from VIN npz {}", path.display()),
        },
        maps: Vec::new(),
        train: Vec::new(),
        test: Vec::new(),
    };
    for (si, sp) in splits.iter().enumerate() {
        let name = if si == 0 { "train" } else { "test" };
        let demos = chain_split(sp, nchw, h, w, &mut ds.maps)
            .with_context(|| format!("{name} split (arr_{}..arr_{})", si * 4, si * 4 + 3))?;
        if si == 0 {
            ds.train = demos;
        } else {
            ds.test = demos;
        }
    }
    ds.validate().map_err(anyhow::Error::msg)?;
    Ok(ds)
}

fn chain_split(
    sp: &Split,
    nchw: bool,
    h: usize,
    w: usize,
    maps: &mut Vec<Map>,
) -> anyhow::Result<Vec<Demo>> {
    let n = sp.s1.len();
    let hw = h * w;
    let xs = sp.x.as_standard_layout();
    let flat = xs.as_slice().expect("standard layout");
    // (obstacle image, goal image) of entry i, as row-major H x W.
    let planes = |i: usize| -> (Vec<f64>, Vec<f64>) {
        let base = &flat[i * 2 * hw..(i + 1) * 2 * hw];
        if nchw {
            (base[..hw].to_vec(), base[hw..].to_vec())
        } else {
            (
                base.iter().step_by(2).copied().collect(),
                base.iter().skip(1).step_by(2).copied().collect(),
            )
        }
    };
    let mut demos = Vec::new();
    let mut cur_obs: Option<Vec<f64>> = None;
    let mut cur_goal_img: Option<Vec<f64>> = None;
    let mut goal = (0u16, 0u16);
    let mut path: Vec<(u16, u16)> = Vec::new();
    let mut expected: Option<(u16, u16)> = None;
    let first_map = maps.len();
    for i in 0..n {
        let (obs, gimg) = planes(i);
        let (r, c, label) = entry_state(sp, i, h, w)?;
        let same_x = cur_obs.as_ref() == Some(&obs) && cur_goal_img.as_ref() == Some(&gimg);
        if !path.is_empty() {
            if !same_x || expected != Some((r as u16, c as u16)) {
                bail!(
                    "entry {i}: state ({r}, {c}) does not continue the trajectory of entry {} (entries must be in VIN's trajectory order)",
                    i - 1
                );
            }
        } else if !same_x {
            // New domain: new goal; a new map unless the obstacles repeat.
            if obs.iter().any(|v| !v.is_finite()) || gimg.iter().any(|v| !v.is_finite()) {
                bail!("entry {i}: X holds a non-finite value");
            }
            goal = goal_of(i, &gimg, w)?;
            if cur_obs.as_ref() != Some(&obs) || maps.len() == first_map {
                maps.push(obstacle_map(&obs));
            }
            cur_obs = Some(obs);
            cur_goal_img = Some(gimg);
        }
        if (r as u16, c as u16) == goal {
            bail!("entry {i}: state ({r}, {c}) is the goal, which VIN never labels");
        }
        path.push((r as u16, c as u16));
        let next = next_of((r as u16, c as u16), VIN_TO_OURS[label])
            .filter(|&(nr, nc)| (nr as usize) < h && (nc as usize) < w)
            .with_context(|| format!("entry {i}: action {label} leaves the grid"))?;
        expected = Some(next);
        if next == goal {
            path.push(goal);
            demos.push(Demo {
                map: maps.len() - 1,
                goal,
                path: std::mem::take(&mut path),
            });
        }
    }
    if !path.is_empty() {
        bail!(
            "the trajectory ending at entry {} does not reach its goal",
            n - 1
        );
    }
    Ok(demos)
}

/// State `(S1, S2)` and VIN label of entry `i`, checked.
fn entry_state(sp: &Split, i: usize, h: usize, w: usize) -> anyhow::Result<(usize, usize, usize)> {
    let as_int = |v: f64, what: &str| -> anyhow::Result<usize> {
        if v.fract() != 0.0 || v < 0.0 {
            bail!("entry {i}: {what} {v} is not a cell index");
        }
        Ok(v as usize)
    };
    let (r, c) = (as_int(sp.s1[i], "S1")?, as_int(sp.s2[i], "S2")?);
    if r >= h || c >= w {
        bail!("entry {i}: state ({r}, {c}) outside the {h}x{w} grid");
    }
    let label = as_int(sp.labels[i], "label")?;
    if label >= 8 {
        bail!("entry {i}: label {label} is not one of VIN's 8 actions");
    }
    Ok((r, c, label))
}

/// The goal cell of entry `i`'s goal image: its one positive cell.
fn goal_of(i: usize, gimg: &[f64], w: usize) -> anyhow::Result<(u16, u16)> {
    let gcells: Vec<usize> = (0..gimg.len()).filter(|&k| gimg[k] != 0.0).collect();
    if gcells.len() != 1 || gimg[gcells[0]] < 0.0 {
        bail!(
            "entry {i}: the goal image has {} nonzero cells, expected one positive cell",
            gcells.len()
        );
    }
    Ok(((gcells[0] / w) as u16, (gcells[0] % w) as u16))
}

/// A grid-world map from an obstacle image: obstacles (> 0.5) impassable, cost 1 elsewhere.
fn obstacle_map(obs: &[f64]) -> Map {
    let layers: Vec<f32> = obs
        .iter()
        .map(|&v| if v > 0.5 { 1.0 } else { 0.0 })
        .collect();
    let cost = layers
        .iter()
        .map(|&o| if o > 0.5 { f32::INFINITY } else { 1.0 })
        .collect();
    Map { layers, cost }
}

fn next_of(s: (u16, u16), a: usize) -> Option<(u16, u16)> {
    let (dr, dc) = ACTIONS[a];
    let r = s.0 as i32 + dr as i32;
    let c = s.1 as i32 + dc as i32;
    (r >= 0 && c >= 0 && r <= u16::MAX as i32 && c <= u16::MAX as i32)
        .then_some((r as u16, c as u16))
}

/// Writes a grid-world dataset (one [`MapChannel::Obstacle`] layer) in VIN's
/// `.npz` layout (compressed, atomically), the inverse of [`import_npz`]:
/// one entry per path state before the goal, `X` as u8 (obstacle 1, goal
/// 10; VIN's loaders cast it to float), `S1`, `S2`, `labels` as N x 1 i64.
/// Our goal "stay" labels have no VIN counterpart and are dropped. Memory:
/// the whole `X` (2 H W bytes per entry) is built in memory.
pub fn export_npz(ds: &Dataset, path: &Path) -> anyhow::Result<()> {
    use ndarray::{Array2, Array4};
    if ds.meta.map_channels != [MapChannel::Obstacle] {
        bail!(
            "writing {}: VIN .npz holds grid worlds (one obstacle layer), this dataset has {:?}",
            path.display(),
            ds.meta.map_channels
        );
    }
    let (h, w) = (ds.meta.height, ds.meta.width);
    let hw = h * w;
    let split = |demos: &[Demo]| -> anyhow::Result<(Array4<u8>, [Array2<i64>; 3])> {
        let n: usize = demos.iter().map(|d| d.path.len() - 1).sum();
        let mut x = Vec::with_capacity(n * 2 * hw);
        let (mut s1, mut s2, mut lab) = (Vec::new(), Vec::new(), Vec::new());
        for d in demos {
            let m = &ds.maps[d.map];
            let mut goal = vec![0u8; hw];
            goal[d.goal.0 as usize * w + d.goal.1 as usize] = 10;
            let obs: Vec<u8> = m.layers[..hw].iter().map(|&v| (v > 0.5) as u8).collect();
            for p in d.path.windows(2) {
                let a = crate::action_between(p[0], p[1])
                    .and_then(ours_to_vin)
                    .context("path step is not a move")?;
                x.extend_from_slice(&obs);
                x.extend_from_slice(&goal);
                s1.push(p[0].0 as i64);
                s2.push(p[0].1 as i64);
                lab.push(a as i64);
            }
        }
        let col = |v: Vec<i64>| Array2::from_shape_vec((n, 1), v).expect("n entries");
        Ok((
            Array4::from_shape_vec((n, 2, h, w), x).expect("n entries"),
            [col(s1), col(s2), col(lab)],
        ))
    };
    let (xtr, [s1tr, s2tr, ltr]) = split(&ds.train)?;
    let (xte, [s1te, s2te, lte]) = split(&ds.test)?;
    crate::fs::atomic_write(path, |wr| {
        let mut npz = ndarray_npy::NpzWriter::new_compressed(wr);
        npz.add_array("arr_0", &xtr)?;
        npz.add_array("arr_1", &s1tr)?;
        npz.add_array("arr_2", &s2tr)?;
        npz.add_array("arr_3", &ltr)?;
        npz.add_array("arr_4", &xte)?;
        npz.add_array("arr_5", &s1te)?;
        npz.add_array("arr_6", &s2te)?;
        npz.add_array("arr_7", &lte)?;
        npz.finish()?;
        Ok(())
    })
}
