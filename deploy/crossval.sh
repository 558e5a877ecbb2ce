#!/usr/bin/env bash
# Cross-validation over the bundled windows (docs/learning.md, "Cross-validation"): the 22
# windows in five folds; for each fold, `curb train` with config/train.yaml on the other 17-18
# windows (its own seeded validation split among them) and `curb eval` on the fold's windows,
# which that model never saw. The fold 05 13 20 27 is the shipped model's held-out set and is
# evaluated with models/default itself. Finally `curb pool` pools the five evaluations'
# per-demonstration rows into one table with vehicle-bootstrap intervals.
#
#   deploy/crossval.sh [OUT_DIR]        (default out/crossval; about 40 min on 2 cores)
#
# Environment: CURB_BUILD_DIR (default build), CURB_CV_FRAME_STRIDE (eval frame stride,
# default 2: a vehicle's consecutive frames fail together, so every 2nd frame loses little).
# A fold whose OUT_DIR/fold_*/eval.json exists is not redone.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN="${CURB_BUILD_DIR:-build}/bin"
OUT="${1:-out/crossval}"
STRIDE="${CURB_CV_FRAME_STRIDE:-2}"
mkdir -p "$OUT"

ALL=(02 03 04 05 06 08 09 11 12 13 14 15 16 17 18 20 23 24 25 26 27 28)
FOLDS=("05 13 20 27" "02 03 04 06 08" "09 11 12 14" "15 16 17 18 23" "24 25 26 28")

csv() { echo "data/ngsim/us101_crwin_$1.csv"; }

DETAILS=()
for fold in "${FOLDS[@]}"; do
  name="fold_${fold// /_}"
  dir="$OUT/$name"
  mkdir -p "$dir"
  held=()
  for w in $fold; do held+=("$(csv "$w")"); done
  DETAILS+=("$dir/details.csv")
  if [[ -f "$dir/eval.json" ]]; then
    echo "== $name: done before ($dir/eval.json)"
    continue
  fi
  if [[ "$fold" == "05 13 20 27" ]]; then
    model=models/default
  else
    model="$dir/model"
    train=()
    for w in "${ALL[@]}"; do
      [[ " $fold " == *" $w "* ]] || train+=("$(csv "$w")")
    done
    echo "== $name: curb train on ${#train[@]} windows"
    start=$SECONDS
    "$BIN/curb" train --config config/train.yaml --out "$model" --data "${train[@]}" > "$dir/train.log" 2>&1
    echo "trained in $((SECONDS - start)) s"
  fi
  echo "== $name: curb eval on ${fold} (model $model)"
  "$BIN/curb" eval --model "$model" --data "${held[@]}" --frame-stride "$STRIDE" \
    --json "$dir/eval.json.tmp" --details "$dir/details.csv" > "$dir/eval.md"
  mv "$dir/eval.json.tmp" "$dir/eval.json"
done

echo "== pooled over the five folds (every window held out once)"
"$BIN/curb" pool --details "${DETAILS[@]}" --json "$OUT/pooled.json" | tee "$OUT/pooled.md"
