#!/usr/bin/env bash
# How much does the planner calibration of the free-logit thresholds matter? For every fold
# of a cross-validation run (deploy/crossval.sh CVDIR), this recalibrates a copy of the fold's
# model on that fold's own validation windows in four ways (`curb calibrate`):
#   all600  600 of all validation demonstrations (what training did: reproduces its thresholds)
#   c600    600 of the consistent validation demonstrations
#   call    every consistent validation demonstration
#   aall    every validation demonstration
# sweeps the thresholds on the fold's held-out windows (`curb eval --threshold-sweep
# --consistent-only`, the cross-validation's frame stride), and pools, per calibration, the
# held-out rates at the chosen thresholds. It also prints the best threshold of each fold chosen
# on its held-out windows themselves (not a method: the most any calibration could get) and
# single thresholds for all folds. About 20 min on 2 cores.
#
# Usage: deploy/calibration_study.sh CVDIR [OUT]   (OUT default: CVDIR/calibration)
# Environment: CURB_BUILD_DIR (default build), CURB_CV_FRAME_STRIDE (default 2, as crossval.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
CV=${1:?usage: deploy/calibration_study.sh CVDIR [OUT]}
OUT=${2:-$CV/calibration}
BIN=${CURB_BUILD_DIR:-build}/bin
STRIDE=${CURB_CV_FRAME_STRIDE:-2}
FOLDS=("05 13 20 27" "02 03 04 06 08" "09 11 12 14" "15 16 17 18 23" "24 25 26 28")
mkdir -p "$OUT"

for fold in "${FOLDS[@]}"; do
  name="fold_${fold// /_}"
  model="$CV/$name/model"
  [ -f "$model/model.yaml" ] || model=models/default  # crossval.sh evaluates the first fold with it
  # The validation windows training chose for this model (its log, or model.yaml's record).
  log="$CV/$name/train.log"
  [ -f "$log" ] || log="$model/training_log.txt"
  val=$(grep -m1 'validation windows:' "$log" | sed 's/.*validation windows://; s/;.*//')
  [ -n "$val" ] || { echo "$name: no validation windows in $log" >&2; exit 1; }
  vfiles=(); for w in $val; do vfiles+=("data/ngsim/$w.csv"); done
  hfiles=(); for w in $fold; do hfiles+=("data/ngsim/us101_crwin_$w.csv"); done
  for variant in all600 c600 call aall; do
    case $variant in
      all600) opts=(--subset all --max-demos 600) ;;
      c600) opts=(--subset consistent --max-demos 600) ;;
      call) opts=(--subset consistent --max-demos 100000000) ;;
      aall) opts=(--subset all --max-demos 100000000) ;;
    esac
    [ -s "$OUT/$name.$variant.log" ] && continue
    rm -rf "$OUT/$name.$variant.model"
    cp -r "$model" "$OUT/$name.$variant.model"
    echo "== $name: curb calibrate $variant on${val}"
    "$BIN/curb" calibrate --model "$OUT/$name.$variant.model" --data "${vfiles[@]}" "${opts[@]}" \
      > "$OUT/$name.$variant.log.tmp"
    mv "$OUT/$name.$variant.log.tmp" "$OUT/$name.$variant.log"
    rm -rf "$OUT/$name.$variant.model"
  done
  if [ ! -s "$OUT/$name.heldout_sweep.txt" ]; then
    echo "== $name: held-out threshold sweep on ${fold}"
    "$BIN/curb" eval --model "$model" --data "${hfiles[@]}" --frame-stride "$STRIDE" --threshold-sweep \
      --consistent-only --json /dev/null > "$OUT/$name.heldout_sweep.tmp"
    mv "$OUT/$name.heldout_sweep.tmp" "$OUT/$name.heldout_sweep.txt"
  fi
done

# Pooling: each fold's held-out rates at a threshold, weighted by its demonstrations.
names=(); for fold in "${FOLDS[@]}"; do names+=("fold_${fold// /_}"); done
awk -v names="${names[*]}" -v out="$OUT" '
function sweep(file, variant,   line, f, cur, n) {
  delete rate
  cur = ""
  while ((getline line < file) > 0) {
    if (line ~ /^learned(_dense)?: model threshold/) { split(line, f, ":"); cur = f[1]; continue }
    if (cur == variant && line ~ /^\| -?[0-9]/) {
      n = split(line, f, "|")
      t = sprintf("%.2f", f[2] + 0)
      rate[t] = (f[3] + 0) " " (f[4] + 0) " " (f[5] + 0) " " (f[7] + 0)
    }
  }
  close(file)
}
function chosen(file, variant,   line, f) {
  while ((getline line < file) > 0) {
    if (index(line, variant ": free-logit threshold ") == 1) {
      split(line, f, " -> "); split(f[2], f, " "); close(file); return sprintf("%.2f", f[1] + 0)
    }
  }
  close(file); return "none"
}
function add(key, r,   v) { split(r, v, " "); C[key] += v[1] * v[4]; O[key] += v[2] * v[4]; S[key] += v[3] * v[4]; N[key] += v[4] }
function show(key, label) { printf "| %s | %.2f | %.2f | %.2f | %.2f |\n", label, C[key] / N[key], O[key] / N[key], S[key] / N[key], (C[key] + O[key] + S[key]) / N[key] }
BEGIN {
  nf = split(names, fold, " ")
  split("learned learned_dense", variants, " ")
  for (vi = 1; vi <= 2; ++vi) {
    v = variants[vi]
    printf "\n%s, consistent held-out demonstrations of the five folds (collision / off-road / no solution %%)\n\n", v
    printf "| fold | trained | all600 | c600 | call | aall | best on its held-out windows |\n|---|---|---|---|---|---|---|\n"
    for (i = 1; i <= nf; ++i) {
      sweep(out "/" fold[i] ".heldout_sweep.txt", v)
      row = "| " fold[i]
      for (k = 0; k < 5; ++k) {
        cal = k <= 1 ? "all600" : (k == 2 ? "c600" : (k == 3 ? "call" : "aall"))
        file = out "/" fold[i] "." cal ".log"
        if (k == 0) {  # the model'"'"'s own threshold: the one before the all600 recalibration
          while ((getline line < file) > 0) if (index(line, v ": free-logit threshold ") == 1) { split(line, f, "threshold "); split(f[2], f, " "); t = sprintf("%.2f", f[1] + 0) }
          close(file)
        } else {
          t = chosen(file, v)
        }
        label = k == 0 ? "trained" : cal
        if (!(t in rate)) { print "no sweep row at " t " for " fold[i] > "/dev/stderr"; exit 1 }
        add(v " " label, rate[t]); split(rate[t], r, " ")
        row = row sprintf(" | %s: %.2f / %.2f / %.2f", t, r[1], r[2], r[3])
      }
      best = ""; bs = 1e9
      for (t in rate) { split(rate[t], r, " "); if (r[1] + r[2] + r[3] < bs - 1e-9 || (r[1] + r[2] + r[3] <= bs + 1e-9 && t + 0 > best + 0)) { bs = r[1] + r[2] + r[3]; best = t } }
      add(v " best", rate[best]); split(rate[best], r, " ")
      print row sprintf(" | %s: %.2f / %.2f / %.2f |", best, r[1], r[2], r[3])
      for (t = -2; t <= 1.001; t += 0.5) { key = sprintf("%.2f", t); if (key in rate) add(v " fixed " key, rate[key]) }
    }
    printf "\n| pooled over the folds | collision %% | off-road %% | no solution %% | sum %% |\n|---|---:|---:|---:|---:|\n"
    show(v " trained", "trained (the fold models as trained)")
    show(v " all600", "all600 (training'"'"'s calibration, recomputed)")
    show(v " c600", "c600 (600 consistent)")
    show(v " call", "call (every consistent)")
    show(v " aall", "aall (every validation demonstration)")
    show(v " best", "best threshold per fold on its held-out windows (a bound, not a method)")
    for (t = -2; t <= 1.001; t += 0.5) { key = sprintf("%.2f", t); show(v " fixed " key, "one threshold " key " for all folds") }
  }
}' | tee "$OUT/summary.md"
