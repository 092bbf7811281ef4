//! 95% confidence intervals over demonstrations by the percentile bootstrap:
//! demos are resampled with replacement (a demo's states stay together, since
//! the states of one path are not independent), 2000 times from a fixed seed,
//! so the same scores give the same interval. Paired intervals resample the
//! same demos for two planners, for the interval of their difference.

use super::DemoScore;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Resamples per interval.
pub const RESAMPLES: usize = 2000;
const SEED: u64 = 0x5EED_B007;

/// Pooled accuracy: correct states over all states.
pub fn accuracy<'a>(s: impl Iterator<Item = &'a DemoScore>) -> f64 {
    let (c, n) = s.fold((0, 0), |(c, n), d| (c + d.correct, n + d.states));
    c as f64 / n.max(1) as f64
}

/// Mean over demos of the deviation (demos without one left out; NaN if none has).
pub fn mean_deviation<'a>(s: impl Iterator<Item = &'a DemoScore>) -> f64 {
    let (sum, n) = s
        .filter(|d| d.deviation_m.is_finite())
        .fold((0.0, 0usize), |(a, n), d| (a + d.deviation_m, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        sum / n as f64
    }
}

/// A 95% interval `[low, high]`.
pub type Interval = [f64; 2];

/// The 2.5% and 97.5% quantiles of `stat` over resamples of the demos of each
/// of `runs` (equal lengths: one planner, or two on the same demos), paired.
fn interval(runs: &[&[DemoScore]], stat: impl Fn(&[Vec<DemoScore>]) -> f64) -> Interval {
    let n = runs[0].len();
    if n == 0 {
        return [f64::NAN; 2];
    }
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let mut v: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            let idx: Vec<usize> = (0..n).map(|_| rng.random_range(0..n)).collect();
            let pick: Vec<Vec<DemoScore>> = runs
                .iter()
                .map(|r| idx.iter().map(|&i| r[i]).collect())
                .collect();
            stat(&pick)
        })
        .filter(|x| x.is_finite())
        .collect();
    if v.is_empty() {
        return [f64::NAN; 2];
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((p * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
    [q(0.025), q(0.975)]
}

/// 95% intervals of one planner's accuracy and mean deviation.
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct Intervals {
    /// Of the accuracy.
    pub accuracy: Interval,
    /// Of the mean deviation (m).
    pub mean_deviation_m: Interval,
}

/// The intervals of `s`.
pub fn intervals(s: &[DemoScore]) -> Intervals {
    Intervals {
        accuracy: interval(&[s], |p| accuracy(p[0].iter())),
        mean_deviation_m: interval(&[s], |p| mean_deviation(p[0].iter())),
    }
}

/// The paired intervals of `a` minus `b` (the same demos, in the same order).
pub fn paired_difference(a: &[DemoScore], b: &[DemoScore]) -> Intervals {
    assert_eq!(a.len(), b.len(), "paired scores of the same demos");
    Intervals {
        accuracy: interval(&[a, b], |p| accuracy(p[0].iter()) - accuracy(p[1].iter())),
        mean_deviation_m: interval(&[a, b], |p| {
            mean_deviation(p[0].iter()) - mean_deviation(p[1].iter())
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn score(correct: usize, deviation_m: f64) -> DemoScore {
        DemoScore {
            states: 10,
            correct,
            success: true,
            deviation_m,
        }
    }

    #[test]
    fn intervals_hold_the_estimate_and_shrink_with_agreement() {
        let s: Vec<DemoScore> = (0..20).map(|i| score(i % 10, i as f64 / 4.0)).collect();
        let iv = intervals(&s);
        let acc = accuracy(s.iter());
        assert!(iv.accuracy[0] < acc && acc < iv.accuracy[1], "{iv:?}");
        let same: Vec<DemoScore> = (0..20).map(|_| score(7, 1.0)).collect();
        assert_eq!(intervals(&same).accuracy, [0.7, 0.7]);
        // A planner better on every demo by exactly 0.1: the difference is 0.1 for sure.
        let better: Vec<DemoScore> = s
            .iter()
            .map(|d| score(d.correct + 1, d.deviation_m - 0.5))
            .collect();
        let d = paired_difference(&better, &s);
        assert!((d.accuracy[0] - 0.1).abs() < 1e-12 && (d.accuracy[1] - 0.1).abs() < 1e-12);
        assert!((d.mean_deviation_m[0] + 0.5).abs() < 1e-12);
        assert!(intervals(&[]).accuracy[0].is_nan());
    }
}
