//! Which failed rollouts `svin-lab failures` draws: per requested kind, the first
//! N failures in demo order, or a seeded sample of them; deterministic.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use svin_metrics::{DemoRollout, RolloutFailure};

/// A kind of failure to show.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KindFilter {
    /// Any failure.
    Any,
    /// Failures of one kind.
    Only(RolloutFailure),
}

impl KindFilter {
    /// Whether `f` is of this kind.
    pub fn matches(self, f: RolloutFailure) -> bool {
        match self {
            KindFilter::Any => true,
            KindFilter::Only(k) => k == f,
        }
    }

    /// The kind's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            KindFilter::Any => "any",
            KindFilter::Only(f) => failure_name(f),
        }
    }
}

/// A failure kind's name on the command line and in captions.
pub fn failure_name(f: RolloutFailure) -> &'static str {
    match f {
        RolloutFailure::Blocked => "blocked",
        RolloutFailure::Loop => "loop",
        RolloutFailure::Impassable => "impassable",
    }
}

/// One `--kind KIND[:N]`: the kind, and how many (None = `--count`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KindRequest {
    /// The kind.
    pub kind: KindFilter,
    /// How many of it; `None` takes `--count`.
    pub count: Option<usize>,
}

/// The kinds `--kind` takes.
pub const KIND_NAMES: [&str; 4] = ["impassable", "blocked", "loop", "any"];

/// Parses `KIND[:N]` (KIND one of [`KIND_NAMES`]).
pub fn parse_kind(s: &str) -> Result<KindRequest, String> {
    let (name, count) = match s.split_once(':') {
        Some((k, n)) => {
            let n =
                n.parse::<usize>().ok().filter(|&n| n > 0).ok_or_else(|| {
                    format!("expected KIND:N with N a positive integer, got {s:?}")
                })?;
            (k, Some(n))
        }
        None => (s, None),
    };
    let kind = match name {
        "any" => KindFilter::Any,
        "impassable" => KindFilter::Only(RolloutFailure::Impassable),
        "blocked" => KindFilter::Only(RolloutFailure::Blocked),
        "loop" => KindFilter::Only(RolloutFailure::Loop),
        _ => {
            return Err(svin_train::cli::names::unknown(
                "failure kind",
                name,
                &KIND_NAMES,
            ))
        }
    };
    Ok(KindRequest { kind, count })
}

/// How the failures of a kind are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Order {
    /// The first ones in demo order.
    First,
    /// A sample drawn with this seed, shown in demo order.
    Seeded(u64),
}

/// Per request of `wanted` (kind and count), the indices into `rollouts` of the
/// failures to show, in demo order; a demo picked by an earlier request is not
/// picked again. A request gets fewer than its count when there are no more.
pub fn select_failures(
    rollouts: &[DemoRollout],
    wanted: &[(KindFilter, usize)],
    order: Order,
) -> Vec<Vec<usize>> {
    let mut taken = vec![false; rollouts.len()];
    let mut rng = match order {
        Order::Seeded(s) => Some(ChaCha8Rng::seed_from_u64(s)),
        Order::First => None,
    };
    let mut out = Vec::new();
    for &(kind, count) in wanted {
        let candidates: Vec<usize> = rollouts
            .iter()
            .enumerate()
            .filter(|&(i, r)| !taken[i] && r.trace.failure.is_some_and(|f| kind.matches(f.kind)))
            .map(|(i, _)| i)
            .collect();
        let mut picked: Vec<usize> = match rng.as_mut() {
            None => candidates.iter().take(count).copied().collect(),
            Some(rng) => {
                let n = count.min(candidates.len());
                rand::seq::index::sample(rng, candidates.len(), n)
                    .into_iter()
                    .map(|k| candidates[k])
                    .collect()
            }
        };
        picked.sort_unstable();
        for &i in &picked {
            taken[i] = true;
        }
        out.push(picked);
    }
    out
}
