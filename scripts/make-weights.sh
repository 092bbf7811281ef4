#!/usr/bin/env bash
# Regenerates every shipped model in weights/ from seeds: generates the default
# datasets, trains grid-world SVIN, grid-world VIN (hard baseline) and terrain
# SVIN and terrain VIN (the simulator's hard baseline), exports each (quantized .svin, model card .json/.md, golden vectors) and
# draws the figures in weights/figures/, replacing the shipped files on purpose (the
# commands' --force). Deterministic: same seeds, same bytes
# (training results do not depend on the thread count).
#
#   scripts/make-weights.sh                      # the shipped settings (see weights/RESULTS.md)
#   GRID_STEPS=2000 TERRAIN_STEPS=300 scripts/make-weights.sh   # a quick look
#   MODELS=grid scripts/make-weights.sh          # only the grid-world pair
#
# Datasets go to $DATA (default data/), training runs to $RUNS (default runs/),
# both git-ignored; the binary is built in $CARGO_TARGET_DIR (default target/).
set -euo pipefail
cd "$(dirname "$0")/.."

DATA=${DATA:-data}
RUNS=${RUNS:-runs}
OUT=${OUT:-weights}
# Optimizer steps (batch 20) and evaluation cadence of the shipped models; see
# weights/RESULTS.md.
GRID_SVIN_STEPS=${GRID_SVIN_STEPS:-${GRID_STEPS:-20000}}
GRID_VIN_STEPS=${GRID_VIN_STEPS:-${GRID_STEPS:-20000}}
GRID_EVAL_EVERY=${GRID_EVAL_EVERY:-1000}
# Terrain: a hard-max base run of 10 epochs (21,870 steps) at lr 3e-3, then 6 hard
# epochs at lr 1e-3 from its best model, then from that run's best 2000
# quantization-aware steps (train --qat) at lr 1e-4 for each shipped model: the VIN
# hard, the SVIN soft at beta $TERRAIN_SVIN_BETA (the same start and budget, only the
# backup differs). TERRAIN_STEPS=N / TERRAIN_FT_STEPS=N / TERRAIN_QAT_STEPS=N override.
TERRAIN_EPOCHS=${TERRAIN_EPOCHS:-10}
TERRAIN_FT_EPOCHS=${TERRAIN_FT_EPOCHS:-6}
TERRAIN_QAT_STEPS=${TERRAIN_QAT_STEPS:-2000}
TERRAIN_QAT_LR=${TERRAIN_QAT_LR:-0.0001}
TERRAIN_SVIN_BETA=${TERRAIN_SVIN_BETA:-8}
TERRAIN_EVAL_EVERY=${TERRAIN_EVAL_EVERY:-1000}
TERRAIN_LR=${TERRAIN_LR:-0.003}
TERRAIN_FT_LR=${TERRAIN_FT_LR:-0.001}
TERRAIN_MAX_TEST=${TERRAIN_MAX_TEST:-300}
# Training seed of every terrain run (the dataset keeps its own, 2). Seed 2 is the
# best of seeds 1-3 on validation for both models (lab/README.md, "SVIN against VIN
# on terrain", seeds).
TERRAIN_SEED=${TERRAIN_SEED:-2}
GRID_MAX_TEST=${GRID_MAX_TEST:-1000}
THREADS=${THREADS:-2}

# BIN: a prebuilt svin-train (default: build this checkout).
[ -n "${BIN:-}" ] || { cargo build --release -p svin-train; BIN=${CARGO_TARGET_DIR:-target}/release/svin-train; }
mkdir -p "$DATA" "$RUNS" "$OUT/figures"

step() { printf '\n==> %s\n' "$*"; }

# Which families to remake: "grid terrain" (default), or one of them.
MODELS=${MODELS:-grid terrain}
want() { [[ " $MODELS " == *" $1 "* ]]; }

if want grid; then
    # Grid world: expert ties in Dijkstra order (the generator's default),
    # discount 1, 10% of the training maps validate; the shipped model is the
    # best by validation accuracy (best-model.json).
    step "grid-world dataset"
    [ -f "$DATA/gridworld.svds" ] || $BIN gen gridworld --seed 1 --out "$DATA/gridworld.svds"
    step "train grid-world SVIN ($GRID_SVIN_STEPS steps)"
    $BIN train --force --dataset "$DATA/gridworld.svds" --out "$RUNS/gridworld-svin" --steps "$GRID_SVIN_STEPS" \
        --seed 1 --eval-every "$GRID_EVAL_EVERY" --eval-limit 500 --threads "$THREADS" --quiet
    step "train grid-world VIN ($GRID_VIN_STEPS steps)"
    $BIN train --force --dataset "$DATA/gridworld.svds" --out "$RUNS/gridworld-vin" --hard --steps "$GRID_VIN_STEPS" \
        --seed 1 --eval-every "$GRID_EVAL_EVERY" --eval-limit 500 --threads "$THREADS" --quiet
    step "export grid world"
    for m in svin vin; do
        $BIN export --force --model "$RUNS/gridworld-$m/best-model.json" --dataset "$DATA/gridworld.svds" \
            --out "$OUT/gridworld-$m.svin" --figures "$OUT/figures" --max-test "$GRID_MAX_TEST"
    done
    for metric in accuracy tie_aware_accuracy accuracy_on_ties loss; do
        $BIN render curves --force --log "$RUNS/gridworld-svin/metrics.jsonl" --label SVIN \
            --log "$RUNS/gridworld-vin/metrics.jsonl" --label VIN --metric "$metric" \
            --title "grid world 32x32: held-out $metric" --out "$OUT/figures/gridworld-$metric.png"
    done
fi

if want terrain; then
    # Terrain: discount 1 (the trainer's default), 10% of
    # the training maps validate (200 demos per evaluation), every model is its run's
    # best by validation accuracy (best-model.json). A hard-max (VIN) base run at lr
    # 3e-3 on a cosine schedule, then 6 more hard epochs at lr 1e-3 cosine from its
    # best model. From that run's best both shipped models train 2000 steps through
    # the int8 rounding that export deploys (--qat, validation on 1000 demos every 250
    # steps), so that the exported model is the best deployed one and loses nothing to
    # rounding: the VIN hard, the SVIN soft at beta 8. Soft from the start, the SVIN
    # ends behind (from scratch 3.4 points, from the base at beta 1 0.5); the soft
    # backup at beta 8 from the VIN's model is the best SVIN that exports (beta 16
    # and 32 overflow f32 on the q16-saturation golden case). lab/README.md, "SVIN
    # against VIN on terrain" and "Quantization: bias correction and
    # quantization-aware training".
    step "terrain dataset"
    [ -f "$DATA/terrain.svds" ] || $BIN gen terrain --seed 2 --out "$DATA/terrain.svds"
    length=(--epochs "$TERRAIN_EPOCHS")
    [ -z "${TERRAIN_STEPS:-}" ] || length=(--steps "$TERRAIN_STEPS")
    ft_length=(--epochs "$TERRAIN_FT_EPOCHS")
    [ -z "${TERRAIN_FT_STEPS:-}" ] || ft_length=(--steps "$TERRAIN_FT_STEPS")
    common=(--seed "$TERRAIN_SEED" --eval-every "$TERRAIN_EVAL_EVERY" --eval-limit 200 --threads "$THREADS" --quiet)
    step "train terrain VIN base (${length[*]}, lr $TERRAIN_LR cosine)"
    $BIN train --force --dataset "$DATA/terrain.svds" --out "$RUNS/terrain-vin-base" --hard "${length[@]}" \
        --lr "$TERRAIN_LR" --lr-schedule cosine "${common[@]}"
    step "train terrain VIN from the base (${ft_length[*]}, lr $TERRAIN_FT_LR cosine)"
    $BIN train --force --dataset "$DATA/terrain.svds" --out "$RUNS/terrain-vin" --hard "${ft_length[@]}" \
        --init "$RUNS/terrain-vin-base/best-model.json" --lr "$TERRAIN_FT_LR" --lr-schedule cosine \
        "${common[@]}"
    for m in svin vin; do
        backup=(--beta "$TERRAIN_SVIN_BETA")
        [ "$m" = vin ] && backup=(--hard)
        step "quantization-aware terrain $m (${backup[*]}, ${TERRAIN_QAT_STEPS} steps, lr $TERRAIN_QAT_LR cosine)"
        $BIN train --force --dataset "$DATA/terrain.svds" --out "$RUNS/terrain-$m-qat" "${backup[@]}" --qat \
            --steps "$TERRAIN_QAT_STEPS" --init "$RUNS/terrain-vin/best-model.json" \
            --lr "$TERRAIN_QAT_LR" --lr-schedule cosine --seed "$TERRAIN_SEED" --eval-every 250 --eval-limit 1000 \
            --threads "$THREADS" --quiet
    done
    step "export terrain"
    for m in svin vin; do
        $BIN export --force --model "$RUNS/terrain-$m-qat/best-model.json" --dataset "$DATA/terrain.svds" \
            --out "$OUT/terrain-$m.svin" --figures "$OUT/figures" --max-test "$TERRAIN_MAX_TEST"
    done
    # The replanning simulator's svin_float method runs the float terrain model.
    cp "$RUNS/terrain-svin-qat/best-model.json" "$OUT/terrain-svin.float.json"
    for metric in accuracy rollout_success cost_ratio; do
        $BIN render curves --force --log "$RUNS/terrain-svin-qat/metrics.jsonl" --label "SVIN, beta $TERRAIN_SVIN_BETA" \
            --log "$RUNS/terrain-vin-qat/metrics.jsonl" --label "VIN" --metric "$metric" \
            --title "terrain 64x64, quantization-aware from the 6-epoch VIN: $metric" \
            --out "$OUT/figures/terrain-$metric.png"
    done
fi

step "done: $OUT/*.svin, cards, golden/, figures/"
