//! Host benchmarks of svin-core (`benches/`): `cargo bench -p svin-core-bench --bench vi`
//! times soft value iteration alone, `--bench stages` the per-stage split of one plan. The
//! library itself is empty.
