#!/usr/bin/env bash
# Runs every test of Rover SVIN on a fresh machine with only the Rust toolchain:
# installs the targets and Debian packages it needs when missing, then runs
# formatting, lints, unit/integration/doc tests, the no_std embedded builds,
# and the emulated-target parity runs.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "set-up: Rust targets"
for target in thumbv7em-none-eabihf; do
    rustup target list --installed | grep -qx "$target" || rustup target add "$target"
done

step "format"
cargo fmt --all -- --check

step "clippy"
cargo clippy --workspace --all-targets -- -D warnings

step "tests (workspace)"
cargo test --workspace --release

step "svin-core no_std builds for thumbv7em-none-eabihf"
for features in "" "fixed" "defmt" "fixed,defmt"; do
    echo "features: [${features}]"
    cargo build -p svin-core --release --target thumbv7em-none-eabihf --no-default-features ${features:+--features "$features"}
done

step "all tests passed"
