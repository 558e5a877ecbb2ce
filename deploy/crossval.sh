#!/usr/bin/env bash
# Cross-validation over the bundled windows (docs/learning.md, "Cross-validation"): the 22
# windows in five folds; for each fold, `curb train` with config/train.yaml on the other 17-18
# windows (its own seeded validation split among them) and `curb eval` on the fold's windows,
# which that model never saw. The fold 05 13 20 27 is the shipped model's held-out set and is
# evaluated with models/default itself. Each trained fold model then gets g's distilled student
# (`curb distill` with config/distill.yaml on the same windows), so that `curb eval` reports
# learned_distilled beside g and the dense model. Finally `curb pool` pools the five
# evaluations' per-demonstration rows into one table with vehicle-bootstrap intervals.
#
#   deploy/crossval.sh [OUT_DIR]        (default out/crossval)
#
# Environment: CURB_BUILD_DIR (default build), CURB_CV_FRAME_STRIDE (eval frame stride,
# default 2: a vehicle's consecutive frames fail together, so every 2nd frame loses little),
# CURB_CV_JOBS (folds run at once, default 1; every step is single-threaded, so 2 uses both
# cores: about 55 min on 2 cores with 2 jobs). A fold whose OUT_DIR/fold_*/eval.json exists is
# not redone.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN="${CURB_BUILD_DIR:-build}/bin"
OUT="${1:-out/crossval}"
STRIDE="${CURB_CV_FRAME_STRIDE:-2}"
JOBS="${CURB_CV_JOBS:-1}"
mkdir -p "$OUT"

ALL=(02 03 04 05 06 08 09 11 12 13 14 15 16 17 18 20 23 24 25 26 27 28)
FOLDS=("05 13 20 27" "02 03 04 06 08" "09 11 12 14" "15 16 17 18 23" "24 25 26 28")

csv() { echo "data/ngsim/us101_crwin_$1.csv"; }

# One fold: train (except the shipped model's fold), distill, evaluate.
run_fold() {
  local fold="$1" name dir model held=() train=() start
  name="fold_${fold// /_}"
  dir="$OUT/$name"
  mkdir -p "$dir"
  for w in $fold; do held+=("$(csv "$w")"); done
  if [[ -f "$dir/eval.json" ]]; then
    echo "== $name: done before ($dir/eval.json)"
    return 0
  fi
  for w in "${ALL[@]}"; do
    [[ " $fold " == *" $w "* ]] || train+=("$(csv "$w")")
  done
  if [[ "$fold" == "05 13 20 27" ]]; then
    model=models/default
  else
    model="$dir/model"
    echo "== $name: curb train on ${#train[@]} windows"
    start=$SECONDS
    "$BIN/curb" train --config config/train.yaml --out "$model" --data "${train[@]}" > "$dir/train.log" 2>&1
    echo "== $name: trained in $((SECONDS - start)) s"
  fi
  if [[ ! -f "$model/distilled.pt" ]]; then
    start=$SECONDS
    "$BIN/curb" distill --model "$model" --config config/distill.yaml --data "${train[@]}" > "$dir/distill.log" 2>&1
    echo "== $name: distilled in $((SECONDS - start)) s"
  fi
  echo "== $name: curb eval on ${fold} (model $model)"
  "$BIN/curb" eval --model "$model" --data "${held[@]}" --frame-stride "$STRIDE" \
    --json "$dir/eval.json.tmp" --details "$dir/details.csv" > "$dir/eval.md"
  mv "$dir/eval.json.tmp" "$dir/eval.json"
}

DETAILS=()
for fold in "${FOLDS[@]}"; do
  DETAILS+=("$OUT/fold_${fold// /_}")
  run_fold "$fold" &
  while [[ $(jobs -rp | wc -l) -ge $JOBS ]]; do wait -n || true; done
done
wait || true
# A fold that failed left no eval.json (it is moved into place last).
for d in "${DETAILS[@]}"; do
  [[ -f "$d/eval.json" ]] || { echo "crossval: $d failed (see its train.log, distill.log, eval.md)" >&2; exit 1; }
done
DETAILS=("${DETAILS[@]/%//details.csv}")

echo "== pooled over the five folds (every window held out once)"
"$BIN/curb" pool --details "${DETAILS[@]}" --json "$OUT/pooled.json" | tee "$OUT/pooled.md"

# The distilled student against g, paired on the same demonstrations (issue 17): its rows
# renamed `learned` (and `learned_distilled_strict` -> `learned_strict`) beside the human rows,
# compared by `curb pool --baseline` with the folds' own g.
PAIRED=()
mkdir -p "$OUT/distilled_as_learned"
for d in "${DETAILS[@]}"; do
  fold=$(basename "$(dirname "$d")")
  awk -F, 'BEGIN { OFS = "," }
    NR == 1 { print; next }
    $4 == "human" { print; next }
    $4 == "learned_distilled" { $4 = "learned"; print; next }
    $4 == "learned_distilled_strict" { $4 = "learned_strict"; print; next }' "$d" > "$OUT/distilled_as_learned/$fold.csv"
  PAIRED+=("$OUT/distilled_as_learned/$fold.csv")
done
echo "== learned_distilled against learned (g), paired over the same demonstrations"
"$BIN/curb" pool --details "${PAIRED[@]}" --baseline "${DETAILS[@]}" --json "$OUT/distilled_vs_g.json" \
  | tee "$OUT/distilled_vs_g.md"
