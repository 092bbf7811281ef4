#!/usr/bin/env bash
# svin-core from C: checks that include/svin.h is current, converts the golden files into
# the C test's case file, builds the svin-ffi static library and tests/c/golden_cases.c for
# the host (cc) and for the Cortex-M4F (arm-none-eabi-gcc + newlib semihosting, run under
# QEMU mps2-an386), and runs both; then builds and runs the example examples/plan.c (the
# terrain model embedded by examples/bin2c.c) on both and checks they print the same route.
# Installs what it needs when missing. Standard output is exactly two lines:
#   N/N golden cases match (C API, host)
#   N/N golden cases match (C API, Cortex-M4F)
# Build logs, the firmware's flash/RAM and stack figures and the example's output go to
# standard error.
set -euo pipefail
cd "$(dirname "$0")/.."

log() { printf '%s\n' "$*" >&2; }
out=target/c-api
mkdir -p "$out"
thumb=thumbv7em-none-eabihf

# --- set-up: Rust target, Debian packages (each only when missing) ---
rustup target list --installed | grep -qx "$thumb" || rustup target add "$thumb" >&2
missing=()
command -v cc >/dev/null || missing+=(gcc)
command -v arm-none-eabi-gcc >/dev/null || missing+=(gcc-arm-none-eabi)
[[ -f /usr/lib/arm-none-eabi/newlib/thumb/v7e-m+fp/hard/librdimon.a ]] || missing+=(libnewlib-arm-none-eabi)
command -v qemu-system-arm >/dev/null || missing+=(qemu-system-arm)
if ((${#missing[@]})); then
    log "installing: ${missing[*]}"
    apt-get update -qq >&2
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi

# --- the header must be what cbindgen makes of svin-ffi today (svin-ffi/tests/header.rs) ---
# `--workspace` (not `-p svin-ffi`): the workspace's feature set, so scripts/test-all.sh's
# test build is reused instead of rebuilding svin-ffi's dependencies with its own features.
cargo test --release -q --workspace --test header >&2

# --- the golden cases as a flat, C-friendly file ---
cargo build --release -q --workspace --example c_cases >&2
"${CARGO_TARGET_DIR:-target}/release/examples/c_cases" weights "$out/cases.bin" >&2

# --- the static library: only the staticlib crate type, so the c-lib profile's LTO applies ---
cargo rustc -q -p svin-ffi --lib --profile c-lib --crate-type staticlib >&2
cargo rustc -q -p svin-ffi --lib --profile c-lib --crate-type staticlib --target "$thumb" >&2

cflags=(-std=c11 -O2 -Wall -Wextra -Werror -Iinclude "-DSVIN_CASES_FILE=\"$out/cases.bin\"")
srcs=(tests/c/golden_cases.c tests/c/cases.S)

# --- host ---
cc "${cflags[@]}" "${srcs[@]}" target/c-lib/libsvin_ffi.a -lpthread -ldl -lm -o "$out/golden_cases_host"
"$out/golden_cases_host"

# --- Cortex-M4F under QEMU (memory map and flags as firmware-sim/firmware) ---
m4=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16)
elf="$out/golden_cases_m4f.elf"
arm-none-eabi-gcc "${m4[@]}" "${cflags[@]}" '-DSVIN_TARGET_NAME="Cortex-M4F"' \
    -ffunction-sections -fdata-sections --specs=rdimon.specs -nostartfiles \
    -T tests/c/m4f/mps2-an386.ld -Wl,--gc-sections -Wl,-z,noexecstack -Wl,-Map="$out/golden_cases_m4f.map" \
    "${srcs[@]}" tests/c/m4f/startup.c "target/$thumb/c-lib/libsvin_ffi.a" -lm -o "$elf"
arm-none-eabi-size -A "$elf" | grep -E '^\.(vectors|text|rodata|data|bss) ' >&2 || true
# Flash of the C layer: the svin_* functions (svin_model_parse apart: it is svin-core's parser)
# and svin-ffi's own helpers; svin-core's code (the per-kind plans in WsMut::plan, the views'
# queries, copies and rollout) is not counted.
c_layer=0
while read -r _ size _ name; do
    [[ $name == svin_model_parse || $name == svin_ffi::workspace::WsMut::plan ]] && continue
    [[ $name =~ ^svin_[a-z0-9_]+$ || $name == *svin_ffi::* ]] && c_layer=$((c_layer + 16#$size))
done < <(arm-none-eabi-nm -S --size-sort -C "$elf")
log "flash of the C layer (Cortex-M4F): $c_layer B"
qemu() {
    timeout 1400 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
        -serial none -semihosting-config enable=on,target=native -kernel "$1"
}
qemu "$elf" 2>"$out/golden_m4f.err" || { rc=$?; cat "$out/golden_m4f.err" >&2; exit $rc; }
cat "$out/golden_m4f.err" >&2
# The header states each kind's stack (svin_workspace_kind's docs): the measured figure must
# not exceed it, and be at least 95% of it (the header is current).
stated=$(awk '/Stack on the Cortex-M4F:/ { sub(/.*M4F:/, ""); gsub(/[^0-9B,]/, ""); split($0, f, /B,?/); p = f[1]; r = f[2] }
    /SVIN_WORKSPACE_KIND_[A-Z0-9_]+ =/ { k = $1; sub(/SVIN_WORKSPACE_KIND_/, "", k); print k, p, r; p = ""; r = "" }' include/svin.h)
while read -r kind plan roll; do
    line=$(grep -E "^stack \(C API, Cortex-M4F.* $kind svin_plan " "$out/golden_m4f.err") ||
        { log "no stack figure for $kind"; exit 1; }
    read -r mplan mroll < <(sed -E 's/.* svin_plan ([0-9]+) B, svin_rollout ([0-9]+) B/\1 \2/' <<<"$line")
    for pair in "svin_plan $mplan $plan" "svin_rollout $mroll $roll"; do
        read -r call m st <<<"$pair"
        if ((m > st || 100 * m < 95 * st)); then
            log "include/svin.h states $st B of stack for $call on $kind, measured $m B:"
            log "  update the figures in svin-ffi/src/workspace.rs and regenerate the header"
            exit 1
        fi
    done
done <<<"$stated"
(($(wc -l <<<"$stated") == 4)) || { log "include/svin.h does not state the stack of the four kinds"; exit 1; }

# --- examples/plan.c on both targets: the same output, route included ---
# The README's C snippet is the example's core, verbatim.
snippet=$(awk '/^## Use from C/ { s = 1 } s && /^```$/ { exit } s && c { print } s && /^```c$/ { c = 1 }' README.md)
if [[ -z $snippet || $(cat examples/plan.c) != *"$snippet"* ]]; then
    log "README.md's C snippet (Use from C) is not a verbatim part of examples/plan.c"
    exit 1
fi
cc -std=c11 -O2 -Wall -Wextra -Wpedantic -Wconversion -Werror examples/bin2c.c -o "$out/bin2c"
"$out/bin2c" weights/terrain-svin.svin terrain_model "$out/terrain_model.c"
ex=(examples/plan.c "$out/terrain_model.c")
excflags=(-std=c11 -O2 -Wall -Wextra -Wpedantic -Wconversion -Wshadow -Werror -Iinclude)
cc "${excflags[@]}" "${ex[@]}" target/c-lib/libsvin_ffi.a -lpthread -ldl -lm -o "$out/plan_host"
# startup.c (a vector table: data pointers as function pointers) is not ISO C: no -Wpedantic.
arm-none-eabi-gcc "${m4[@]}" -std=c11 -O2 -Wall -Wextra -Werror -c tests/c/m4f/startup.c \
    -o "$out/startup_m4f.o"
arm-none-eabi-gcc "${m4[@]}" "${excflags[@]}" -ffunction-sections -fdata-sections \
    --specs=rdimon.specs -nostartfiles -T tests/c/m4f/mps2-an386.ld -Wl,--gc-sections \
    -Wl,-z,noexecstack "${ex[@]}" "$out/startup_m4f.o" "target/$thumb/c-lib/libsvin_ffi.a" -lm \
    -o "$out/plan_m4f.elf"
log "examples/plan.c on the Cortex-M4F: $(arm-none-eabi-size -A "$out/plan_m4f.elf" |
    awk '$1 ~ /^\.(data|bss)$/ { printf "%s%s %s B", sep, $1, $2; sep = ", " }')"
for t in host m4f; do
    rc=0
    if [[ $t == host ]]; then "$out/plan_host" >"$out/plan_$t.txt" || rc=$?
    else qemu "$out/plan_m4f.elf" >"$out/plan_$t.txt" || rc=$?; fi
    if ((rc)); then
        cat "$out/plan_$t.txt" >&2
        log "examples/plan.c failed on $t (exit $rc)"
        exit 1
    fi
done
cat "$out/plan_host.txt" >&2
if ! cmp -s "$out/plan_host.txt" "$out/plan_m4f.txt"; then
    diff -u "$out/plan_host.txt" "$out/plan_m4f.txt" >&2 || true
    log "examples/plan.c prints another route on the Cortex-M4F than on the host"
    exit 1
fi
log "examples/plan.c: the same output on host and Cortex-M4F ($(grep -c . "$out/plan_host.txt") lines)"
