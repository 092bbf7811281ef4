//! Hot kernels of the planner, each a set of free functions over slices and arrays, beside
//! the literal reference they must match bit for bit.

pub(crate) mod conv;
pub(crate) mod vi_arith;
mod vi_backup;
#[cfg(feature = "fixed")]
pub(crate) mod vi_div;
pub(crate) mod vi_fast;
mod vi_group_maps;
mod vi_group_rewards;
mod vi_interior;
pub(crate) mod vi_ops;
pub(crate) mod vi_policy;
pub(crate) mod vi_reference;
pub(crate) mod vi_rows;
#[cfg(all(test, feature = "fixed"))]
mod vi_tests;

/// Cases of a kernel property test: `default`, or `PROPTEST_CASES` when it was set at build
/// time. The emulated targets of `scripts/test-all.sh` set it lower: there every case runs
/// about 50x slower, and the golden parity test is what checks their bits; the host runs
/// the full count. Read at compile time (`option_env!`, which cargo tracks, so a change
/// rebuilds) so that svin-core needs no `std`, not even in its tests.
#[cfg(test)]
pub(crate) fn proptest_cases(default: u32) -> u32 {
    option_env!("PROPTEST_CASES")
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}
