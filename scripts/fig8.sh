#!/usr/bin/env bash
# The paper's Fig. 8 on two grid-world sources: SVIN and VIN, each with the
# paper's discount 0.98 and with 1, on
#   ours   = `gen gridworld --seed 1` (expert ties: the default, dijkstra)
#   public = a set in VIN's .npz layout from the public PyTorch VIN generator
# then a few tries on the public set (inverse temperature, k, learning rate,
# schedule, a wider 1x1 net). Every run keeps its best validation checkpoint;
# `eval` scores that checkpoint on the whole held-out split (eval.json).
#
#   scripts/fig8.sh PUBLIC.npz            # about 60 min on 2 cores
#   STEPS=1000 TRY_STEPS=500 scripts/fig8.sh PUBLIC.npz   # a quick look
#
# Outputs: data/fig8/*.svds, runs/fig8/<source>-<model>-g<gamma>/ and
# runs/fig8/try-*/ (metrics.jsonl, best.json, eval.json), the curves in
# lab/figures/fig8-<source>-<metric>.png. lab/README.md ("Grid world: ties and
# Fig. 8") tabulates them.
set -euo pipefail
cd "$(dirname "$0")/.."
PUBLIC=${1:?usage: scripts/fig8.sh PUBLIC_VIN_SET.npz}
STEPS=${STEPS:-4000}
TRY_STEPS=${TRY_STEPS:-4000}
THREADS=${THREADS:-2}
DATA=${DATA:-data/fig8}
RUNS=${RUNS:-runs/fig8}
FIGS=${FIGS:-lab/figures}
# BIN: a prebuilt svin-train (default: build this checkout).
[ -n "${BIN:-}" ] || { cargo build --release -q -p svin-train; BIN=${CARGO_TARGET_DIR:-target}/release/svin-train; }
mkdir -p "$DATA" "$RUNS" "$FIGS"
step() { printf '\n==> %s\n' "$*"; }

[ -f "$DATA/ours.svds" ] || $BIN gen gridworld --seed 1 --out "$DATA/ours.svds"
[ -f "$DATA/public.svds" ] || $BIN gen --import-npz "$PUBLIC" --out "$DATA/public.svds"

# run NAME DATASET STEPS [train options...]: train, then evaluate the best
# validation checkpoint on the whole held-out split.
run() {
    local name=$1 data=$2 steps=$3
    shift 3
    step "$name ($steps steps: $*)"
    $BIN train --force --dataset "$data" --out "$RUNS/$name" --steps "$steps" --seed 1 \
        --eval-every 250 --eval-limit 1000 --threads "$THREADS" --quiet "$@"
    $BIN eval --model "$RUNS/$name/best-model.json" --dataset "$data" --json > "$RUNS/$name/eval.json"
}

for src in ours public; do
    for gamma in 1 0.98; do
        run "$src-svin-g$gamma" "$DATA/$src.svds" "$STEPS" --gamma "$gamma"
        run "$src-vin-g$gamma" "$DATA/$src.svds" "$STEPS" --gamma "$gamma" --hard
    done
    for metric in accuracy tie_aware_accuracy accuracy_on_ties loss; do
        logs=()
        for pair in "svin-g1:SVIN, gamma 1" "vin-g1:VIN, gamma 1" "svin-g0.98:SVIN, gamma 0.98" "vin-g0.98:VIN, gamma 0.98"; do
            logs+=(--log "$RUNS/$src-${pair%%:*}/metrics.jsonl" --label "${pair#*:}")
        done
        $BIN render curves --force "${logs[@]}" --metric "$metric" --title "$src: test $metric" \
            --out "$FIGS/fig8-$src-$metric.png"
    done
done

# Tries on the public set (SVIN, gamma 1 unless said otherwise).
P="$DATA/public.svds"
run try-beta0.5 "$P" "$TRY_STEPS" --gamma 1 --beta 0.5
run try-beta2 "$P" "$TRY_STEPS" --gamma 1 --beta 2
run try-beta4 "$P" "$TRY_STEPS" --gamma 1 --beta 4
run try-k100 "$P" "$TRY_STEPS" --gamma 1 --k 100
run try-lr1e-3 "$P" "$TRY_STEPS" --gamma 1 --lr 1e-3
run try-cosine "$P" "$TRY_STEPS" --gamma 1 --lr-schedule cosine
run try-wide "$P" "$TRY_STEPS" --gamma 1 --net gridworld-wide
step "done: $RUNS/*/eval.json"
