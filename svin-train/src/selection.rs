//! Model selection without the test split: a validation split
//! carved from the training maps, and the choice of the best evaluation.
//!
//! The validation demos are those of a seeded random subset of the maps the
//! training demos use, so no validation map is ever trained on (the same rule
//! as the train/test split). The trainer ([`crate::train::Trainer`]) carves it
//! itself, so every dataset kind and every caller gets the same split.

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use svin_worlds::Demo;

/// How much of the training maps to hold out for validation, and the seed of
/// the choice.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct ValidationSplit {
    /// Share of the training maps (0 = no validation split).
    pub fraction: f64,
    /// Seed of the map choice (independent of the training seed, so runs
    /// with other seeds are selected on the same maps).
    pub seed: u64,
}

impl ValidationSplit {
    /// No validation split: every training demo is trained on.
    pub const NONE: ValidationSplit = ValidationSplit {
        fraction: 0.0,
        seed: 0,
    };

    /// `svin-train train`'s default: a tenth of the training maps, seed 0.
    pub const DEFAULT: ValidationSplit = ValidationSplit {
        fraction: 0.1,
        seed: 0,
    };

    /// An error unless the fraction is in [0, 1) (a split that leaves maps to train on).
    pub fn check(&self) -> anyhow::Result<()> {
        anyhow::ensure!(
            (0.0..1.0).contains(&self.fraction),
            "validation fraction must be in [0, 1), got {}",
            self.fraction
        );
        Ok(())
    }

    /// Indices into `demos` of the (training, validation) demos, each in the
    /// original order. With two or more maps and a fraction > 0, at least one
    /// map goes to each side.
    pub fn carve(&self, demos: &[Demo]) -> (Vec<usize>, Vec<usize>) {
        let mut maps: Vec<usize> = demos.iter().map(|d| d.map).collect();
        maps.sort_unstable();
        maps.dedup();
        let wanted = (maps.len() as f64 * self.fraction).round() as usize;
        let n_val = if self.fraction <= 0.0 || maps.len() < 2 {
            0
        } else {
            wanted.clamp(1, maps.len() - 1)
        };
        maps.shuffle(&mut ChaCha8Rng::seed_from_u64(self.seed));
        let mut held = vec![false; maps.iter().max().map_or(0, |&m| m + 1)];
        for &m in &maps[..n_val] {
            held[m] = true;
        }
        (0..demos.len()).partition(|&i| !held[demos[i].map])
    }
}

/// The best of a run's validation evaluations, given as (step, accuracy):
/// the highest accuracy, the earliest step among equals.
pub fn best_step(evals: impl IntoIterator<Item = (u64, f64)>) -> Option<(u64, f64)> {
    evals
        .into_iter()
        .fold(None, |best, (step, acc)| match best {
            Some((_, b)) if b >= acc => best,
            _ => Some((step, acc)),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demos(maps: &[usize]) -> Vec<Demo> {
        maps.iter()
            .map(|&map| Demo {
                map,
                goal: (0, 0),
                path: vec![(0, 0)],
            })
            .collect()
    }

    #[test]
    fn carve_splits_by_map_and_is_seeded() {
        let d = demos(&[0, 0, 1, 1, 2, 3, 3, 4, 5, 6, 7, 8, 9, 9]);
        let split = ValidationSplit {
            fraction: 0.2,
            seed: 3,
        };
        let (train, val) = split.carve(&d);
        assert_eq!(train.len() + val.len(), d.len());
        let val_maps: std::collections::BTreeSet<_> = val.iter().map(|&i| d[i].map).collect();
        assert_eq!(val_maps.len(), 2);
        assert!(train.iter().all(|&i| !val_maps.contains(&d[i].map)));
        assert_eq!(split.carve(&d), (train, val));
        let other = ValidationSplit { seed: 4, ..split };
        let none = ValidationSplit::NONE.carve(&d);
        assert_eq!(none, ((0..d.len()).collect(), vec![]));
        // Some seed among a few picks other maps.
        assert!(
            (4..10).any(|s| ValidationSplit { seed: s, ..other }.carve(&d).1 != split.carve(&d).1)
        );
    }

    #[test]
    fn best_is_highest_then_earliest() {
        assert_eq!(best_step([]), None);
        assert_eq!(
            best_step([(0, 0.5), (10, 0.7), (20, 0.7), (30, 0.6)]),
            Some((10, 0.7))
        );
    }
}
