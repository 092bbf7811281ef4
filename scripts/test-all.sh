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

step "set-up: Debian packages (QEMU, cross compilers and their C libraries, GDAL)"
# command or file -> package, every package of the run in one apt pass (scripts/test-c-api.sh
# names its own for when it runs alone); apt-get update runs only when something is missing,
# recommended packages (GUIs, firmware images, documentation) are left out.
missing=()
command -v qemu-system-arm >/dev/null || missing+=(qemu-system-arm)
command -v qemu-ppc >/dev/null || missing+=(qemu-user)
command -v qemu-riscv64 >/dev/null || missing+=(qemu-user)
command -v powerpc-linux-gnu-gcc >/dev/null || missing+=(gcc-powerpc-linux-gnu libc6-dev-powerpc-cross)
command -v riscv64-linux-gnu-gcc >/dev/null || missing+=(gcc-riscv64-linux-gnu libc6-dev-riscv64-cross)
# The C API's Cortex-M4F test: the bare-metal compiler and newlib's semihosting library.
command -v arm-none-eabi-gcc >/dev/null || missing+=(gcc-arm-none-eabi)
[[ -f /usr/lib/arm-none-eabi/newlib/thumb/v7e-m+fp/hard/librdimon.a ]] || missing+=(libnewlib-arm-none-eabi)
# svin-geo links the system GDAL (its headers, gdal-config and pkg-config).
command -v gdal-config >/dev/null || missing+=(libgdal-dev)
command -v pkg-config >/dev/null || missing+=(pkgconf)
if ((${#missing[@]})); then
    mapfile -t missing < <(printf '%s\n' "${missing[@]}" | sort -u)
    echo "installing: ${missing[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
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

# Lints and docs in the release profile, the tests' profile: the build scripts and proc
# macros they compile are the ones the test build then reuses.
step "clippy"
cargo clippy --release --workspace --all-targets -- -D warnings

step "API docs build without warnings (broken links, stray HTML)"
RUSTDOCFLAGS="-D warnings" cargo doc --release --workspace --no-deps

step "tests (workspace)"
cargo test --workspace --release --no-run

# From here three jobs run in the background beside the host's tests, each in a target
# folder of its own (cargo locks the folder it builds in) and with its own log, printed
# where the job is joined. Most of their time is single-threaded (QEMU, single-unit LTO
# links), so together with the host steps they keep both cores busy.
jobs_dir="$PWD/target/ci-jobs"
mkdir -p "$jobs_dir"
declare -A job_pid job_begun job_title
begin_job() { # KEY TITLE FUNCTION: runs FUNCTION in the background, output to KEY's log
    job_title[$1]=$2
    job_begun[$1]=$SECONDS
    ("$3") >"$jobs_dir/$1.log" 2>&1 &
    job_pid[$1]=$!
}
join_job() { # KEY: waits for the job, prints its log, fails the run if the job failed
    local rc=0
    step "${job_title[$1]} (begun at ${job_begun[$1]}s in the background)"
    wait "${job_pid[$1]}" || rc=$?
    cat "$jobs_dir/$1.log"
    ((rc == 0)) || { echo "${job_title[$1]}: failed" >&2; exit 1; }
}
trap 'kill "${job_pid[@]}" 2>/dev/null || true' EXIT

# The simulator binary the workspace tests built: `cargo run` would rebuild it with the
# feature set of a plain build (dev-dependencies unify more features), about a minute.
sim="${CARGO_TARGET_DIR:-target}/release/firmware-sim"
ppc=powerpc-unknown-linux-gnu
riscv=riscv64gc-unknown-linux-gnu
cross_target="$PWD/target/cross"

# The self-made fixture (svin-testkit's test code, host-computed expectations) is
# written by x86-64; the other targets check their own bits against it.
fixture="$PWD/firmware-sim/target/fixture"
cargo run --release -q -p svin-testkit --bin write-fixture -- --out "$fixture"

# The Cortex-M4F parity test (firmware-sim/tests/parity_qemu.rs, the same run as `cargo run
# --release -p firmware-sim -- qemu`: the firmware's build in the thumb crates' folder
# firmware-sim/target, then QEMU for minutes); its report is kept in that folder.
qemu_test=$(cargo test --workspace --release --test parity_qemu --no-run --message-format=json |
    python3 -c 'import json, sys
print(next(m["executable"] for m in map(json.loads, sys.stdin)
           if m.get("target", {}).get("kind") == ["test"] and m["target"]["name"] == "parity_qemu"))')
m4f_parity() {
    (cd firmware-sim && "$qemu_test")
    cat firmware-sim/target/qemu-report.txt
}
begin_job m4f-parity "parity: Cortex-M4F firmware under QEMU mps2-an386 (flash, RAM, stack, cost)" m4f_parity

# The real-time app and the no-panic proof build in the same folder, on the svin-core,
# svin-golden and svin-ffi the firmware build compiles there (cargo waits for its lock).
m4f_rt() {
    step "real-time app: RTIC 1 kHz control task beside the planner on the Cortex-M4F (QEMU, every golden case)"
    # Fails unless >= 10 replans, no missed control deadline and every golden case matches.
    "$sim" rt
    step "no-panic proof: svin-core parse/plan/rollout and the svin-ffi C functions link with an undefined panic handler"
    (cd firmware-sim/nopanic && CARGO_TARGET_DIR="$PWD/../target" cargo build --release) || {
        echo "no-panic build failed: a panic path remains; list it with scripts/nopanic-locate.sh (see firmware-sim/nopanic/README.md)"
        return 1
    }
}
begin_job m4f-rt "real-time app and no-panic proof on the Cortex-M4F" m4f_rt

# svin-core for thumbv7em-none-eabihf with every feature set (a library is not linked, so
# checking it shows all that building it would; the jobs above and the C library build it
# for real) and the thumb crates' lints, checked in one folder with the emulated targets'
# test builds, which share nothing with the host's but build scripts and proc macros.
# Emulated targets run about 50x slower per case. Big-endian 32-bit PowerPC runs svin-core's
# own tests (64 cases per property test; the 64x64 k=150 cost-map bound test is left to the
# host) and the golden parity; little-endian RISC-V 64 runs the golden parity, which checks
# its bits whole.
other_targets() {
    export CARGO_TARGET_DIR="$cross_target"
    for features in "" "fixed" "defmt" "fixed,defmt"; do
        step "svin-core is no_std for thumbv7em-none-eabihf, features: [${features}]"
        cargo check -p svin-core --release --target thumbv7em-none-eabihf --no-default-features ${features:+--features "$features"}
    done
    step "firmware crate lints (thumbv7em-none-eabihf)"
    [[ -d weights/golden ]] && ls weights/golden/*.golden >/dev/null 2>&1 || export SVIN_FW_DATA="$fixture"
    (cd firmware-sim/firmware && cargo clippy --release -- -D warnings)
    (cd firmware-sim/rt && cargo clippy --release -- -D warnings)
    (cd firmware-sim/nopanic && cargo clippy --release --features locate -- -D warnings)
    unset SVIN_FW_DATA
    step "big-endian PowerPC (qemu-ppc): svin-core tests"
    PROPTEST_CASES=64 cargo test --release --target "$ppc" -p svin-core --features fixed \
        -- --skip q16_vs_f32_within_bound_cost_maps
    for target in "$ppc" "$riscv"; do
        step "$target (QEMU user mode): golden parity, x86-64-written fixture and shipped files"
        SVIN_GOLDEN_DIRS="$fixture" cargo test --release --target "$target" -p rover-svin --test parity_golden
    done
}
begin_job other-targets "svin-core no_std and the firmware crates' lints on thumbv7em-none-eabihf; PowerPC and RISC-V under QEMU user mode" other_targets

cargo test --workspace --release -- --skip firmware_under_qemu_matches_host_digests

step "parity: host svin-core against the golden files"
"$sim" check

step "C API: every golden case from C on the host and on the Cortex-M4F (QEMU), header current"
bash scripts/test-c-api.sh

join_job m4f-parity
join_job m4f-rt
join_job other-targets

step "all tests passed"
