#!/usr/bin/env bash
# Runs every test of Rover SVIN on a fresh machine with only the Rust toolchain:
# installs the targets and Debian packages it needs when missing, then runs
# formatting, lints, API docs, unit/integration/doc tests, the no_std embedded builds,
# and the emulated-target parity runs.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s (at %ds)\n' "$*" "$SECONDS"; }

step "set-up: Rust targets"
for target in thumbv7em-none-eabihf powerpc-unknown-linux-gnu riscv64gc-unknown-linux-gnu; do
    rustup target list --installed | grep -qx "$target" || rustup target add "$target"
done

step "set-up: Debian packages (QEMU for Cortex-M4F, PowerPC and RISC-V, their linkers; GDAL)"
# command -> package; apt-get update runs once, only when something is missing.
missing=()
command -v qemu-system-arm >/dev/null || missing+=(qemu-system-arm)
command -v powerpc-linux-gnu-gcc >/dev/null || missing+=(gcc-powerpc-linux-gnu)
command -v riscv64-linux-gnu-gcc >/dev/null || missing+=(gcc-riscv64-linux-gnu)
command -v qemu-ppc >/dev/null || missing+=(qemu-user)
command -v qemu-riscv64 >/dev/null || missing+=(qemu-user)
# svin-geo links the system GDAL (its headers and gdal-config).
command -v gdal-config >/dev/null || missing+=(libgdal-dev)
if ((${#missing[@]})); then
    echo "installing: ${missing[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"
fi
qemu-system-arm --version | head -n 1
qemu-ppc --version | head -n 1
qemu-riscv64 --version | head -n 1
echo "GDAL $(gdal-config --version)"

step "format"
cargo fmt --all -- --check
# Crates outside the workspace (built for thumbv7em-none-eabihf on their own).
for krate in firmware-sim/firmware firmware-sim/rt firmware-sim/nopanic; do
    cargo fmt --manifest-path "$krate/Cargo.toml" -- --check
done

step "ground-side only: GDAL stays out of the flight crates, the C API and the simulator"
for krate in svin-core svin-ffi firmware-sim; do
    if cargo tree -p "$krate" -e normal --prefix none | grep -q '^gdal'; then
        echo "$krate depends on gdal"; exit 1
    fi
done

step "clippy"
cargo clippy --workspace --all-targets -- -D warnings

step "API docs build without warnings (broken links, stray HTML)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps

step "tests (workspace)"
cargo test --workspace --release

step "svin-core no_std builds for thumbv7em-none-eabihf"
for features in "" "fixed" "defmt" "fixed,defmt"; do
    echo "features: [${features}]"
    cargo build -p svin-core --release --target thumbv7em-none-eabihf --no-default-features ${features:+--features "$features"}
done

# --- Parity on emulated targets, the no-panic proof ---
# The self-made fixture (svin-testkit's test code, host-computed expectations) is
# written by x86-64; the other targets check their own bits against it.
fixture="$PWD/firmware-sim/firmware/target/fixture"
cargo run --release -q -p svin-testkit --bin write-fixture -- --out "$fixture"

# The simulator binary the workspace tests built: `cargo run` would rebuild it with the
# feature set of a plain build (dev-dependencies unify more features), about a minute.
sim="${CARGO_TARGET_DIR:-target}/release/firmware-sim"

step "parity: host svin-core against the golden files"
"$sim" check

step "parity: Cortex-M4F firmware under QEMU mps2-an386 (flash, RAM, stack, cost)"
# firmware-sim/tests/parity_qemu.rs ran it during the workspace tests (same as
# `cargo run --release -p firmware-sim -- qemu`); print its report.
cat firmware-sim/firmware/target/qemu-report.txt

step "real-time app: RTIC 1 kHz control task beside the planner on the Cortex-M4F (QEMU, every golden case)"
# Fails unless >= 10 replans, no missed control deadline and every golden case matches.
"$sim" rt

step "C API: every golden case from C on the host and on the Cortex-M4F (QEMU), header current"
bash scripts/test-c-api.sh

step "firmware crate lints (thumbv7em-none-eabihf)"
[[ -d weights/golden ]] && ls weights/golden/*.golden >/dev/null 2>&1 || export SVIN_FW_DATA="$fixture"
# One target folder for the three lints, so that svin-core and the shared crates are
# checked once (the builds keep their own folders).
lint_target="$PWD/target/thumb-lint"
(cd firmware-sim/firmware && CARGO_TARGET_DIR="$lint_target" cargo clippy --release -- -D warnings)
(cd firmware-sim/rt && CARGO_TARGET_DIR="$lint_target" cargo clippy --release -- -D warnings)
(cd firmware-sim/nopanic && CARGO_TARGET_DIR="$lint_target" cargo clippy --release --features locate -- -D warnings)
unset SVIN_FW_DATA

step "no-panic proof: svin-core parse/plan/rollout and the svin-ffi C functions link with an undefined panic handler"
(cd firmware-sim/nopanic && cargo build --release) || {
    echo "no-panic build failed: a panic path remains; list it with scripts/nopanic-locate.sh (see firmware-sim/nopanic/README.md)" >&2
    exit 1
}

# On the emulated targets (about 50x slower per case) the property tests run 64 cases
# each, and the 64x64 k=150 cost-map bound test is left to the host: what an emulated
# target must show is its own bits, which the golden parity test after each checks whole.
emulated_core_tests() {
    PROPTEST_CASES=64 cargo test --release --target "$1" -p svin-core --features fixed \
        -- --skip q16_vs_f32_within_bound_cost_maps
}

step "big-endian PowerPC (qemu-ppc): svin-core tests"
emulated_core_tests powerpc-unknown-linux-gnu

step "big-endian PowerPC (qemu-ppc): golden parity, x86-64-written fixture and shipped files"
SVIN_GOLDEN_DIRS="$fixture" cargo test --release --target powerpc-unknown-linux-gnu -p rover-svin --test parity_golden

step "RISC-V 64 (qemu-riscv64): svin-core tests"
emulated_core_tests riscv64gc-unknown-linux-gnu

step "RISC-V 64 (qemu-riscv64): golden parity, x86-64-written fixture and shipped files"
SVIN_GOLDEN_DIRS="$fixture" cargo test --release --target riscv64gc-unknown-linux-gnu -p rover-svin --test parity_golden

step "all tests passed"
