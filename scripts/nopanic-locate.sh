#!/usr/bin/env bash
# Lists the panic call sites that keep firmware-sim/nopanic from linking:
# builds it with --features locate (defines the missing symbol), disassembles,
# and maps every call into core's panic machinery to its inlined source chain.
set -euo pipefail
cd "$(dirname "$0")/../firmware-sim/nopanic"
cargo build --release --features locate
elf=target/thumbv7em-none-eabihf/release/svin-nopanic
objdump=$(command -v llvm-objdump || true)
addr2line=$(command -v llvm-addr2line || true)
if [[ -z "$objdump" || -z "$addr2line" ]]; then
    echo "needs llvm-objdump and llvm-addr2line (apt-get install llvm)" >&2
    exit 2
fi
"$objdump" -d --no-show-raw-insn -C "$elf" \
    | grep -E '\s(bl|b|b\.w)\s.*<core::(panicking|slice::index|result|option)' \
    | awk '{print $1}' | tr -d ':' \
    | while read -r addr; do
        echo "== 0x$addr"
        "$addr2line" -e "$elf" -i -f -C "0x$addr" | paste - - | sed 's#/root/.cargo/registry/src/[^/]*/##'
    done
