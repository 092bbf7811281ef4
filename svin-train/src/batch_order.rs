//! The seeded order in which a training run visits its items (demos for `train`, maps
//! for the cost regression): a function of (seed, position) only, so a run resumed at
//! step t draws the batches an uninterrupted one would.
//!
//! Global position `i` is item `i mod n` of epoch `i / n`'s permutation of `0..n`,
//! drawn from ChaCha8(seed) on stream `epoch + 1` (stream 0 is left to the weights'
//! initialization).

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The epoch permutations of `n` items under one seed, the current epoch's cached.
#[derive(Debug, Clone)]
pub struct EpochOrder {
    seed: u64,
    n: usize,
    perm: Option<(u64, Vec<usize>)>,
}

impl EpochOrder {
    /// The order of `n >= 1` items under `seed`.
    pub fn new(seed: u64, n: usize) -> Self {
        EpochOrder {
            seed,
            n: n.max(1),
            perm: None,
        }
    }

    /// The item (in `0..n`) at global position `i`.
    pub fn item(&mut self, i: u64) -> usize {
        let n = self.n as u64;
        let (epoch, pos) = (i / n, (i % n) as usize);
        if self.perm.as_ref().map(|p| p.0) != Some(epoch) {
            let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
            rng.set_stream(epoch + 1);
            let mut p: Vec<usize> = (0..self.n).collect();
            p.shuffle(&mut rng);
            self.perm = Some((epoch, p));
        }
        self.perm.as_ref().map_or(0, |p| p.1[pos])
    }

    /// The items of batch `step` (`batch` of them, positions `step * batch ..`).
    pub fn batch(&mut self, step: u64, batch: usize) -> Vec<usize> {
        let b = batch as u64;
        (0..b).map(|j| self.item(step * b + j)).collect()
    }
}
