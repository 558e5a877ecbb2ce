#!/usr/bin/env bash
# The main job of the README: installs dependencies, builds Curb and runs the pipeline end to end
# on the bundled real NGSIM US-101 windows. Outputs land in out/quickstart/.
set -euo pipefail
cd "$(dirname "$0")/.."
./deploy/install-deps.sh
./deploy/build.sh

BIN="${CURB_BUILD_DIR:-build}/bin"
OUT=out/quickstart
mkdir -p "$OUT"
DATA=(data/ngsim/us101_crwin_*.csv)

echo "== 1. Ingestion and scene statistics (${#DATA[@]} windows)"
"$BIN/curb" stats --data "${DATA[@]}" | tee "$OUT/stats.txt"

echo "== 2. Occupancy grids of a real demonstration (CSV and CommonRoad XML)"
"$BIN/curb" render --data data/ngsim/us101_crwin_02.csv --vehicle 514 --frame 0 --out "$OUT/grid_csv_t0.png" --scale 4
"$BIN/curb" render --data data/ngsim/us101_crwin_02.csv --vehicle 514 --frame 0 --t 5 --out "$OUT/grid_csv_t5.png" --scale 4
"$BIN/curb" render --data data/ngsim/USA_US101-2_1_T-1.xml --vehicle 514 --frame 0 --out "$OUT/grid_xml_t0.png" --scale 4
echo "pictures written to $OUT/"

echo "== 3. Serve the bundled model: curbd (backend learned, models/default) on loopback"
DOMAIN="${CURB_DOMAIN:-73}"
PROFILE=config/fastdds_loopback.xml
HELD_OUT=(data/ngsim/us101_crwin_05.csv data/ngsim/us101_crwin_13.csv data/ngsim/us101_crwin_20.csv data/ngsim/us101_crwin_27.csv)  # not used to train models/default (docs/learning.md)
"$BIN/curbd" --config config/curbd.yaml --backend learned --model-dir models/default \
  --domain "$DOMAIN" --profile "$PROFILE" > "$OUT/curbd.log" 2>&1 &
CURBD_PID=$!
stop_curbd() {
  if kill -0 "$CURBD_PID" 2>/dev/null; then
    kill -TERM "$CURBD_PID"
    wait "$CURBD_PID" || true
  fi
}
trap stop_curbd EXIT

echo "== 4. Drive the reference planner through curbd over the held-out windows (results table)"
"$BIN/curb" eval --model models/default --data "${HELD_OUT[@]}" --frame-stride 10 \
  --json "$OUT/eval.json" --curbd --domain "$DOMAIN" --profile "$PROFILE" | tee "$OUT/eval.md"

echo "== 5. Drivable-area masks from curbd"
for slice in 0 4 10; do
  "$BIN/curb" query --data data/ngsim/us101_crwin_02.csv --vehicle 514 --frame 0 --slice "$slice" \
    --out "$OUT/mask_slice$slice.png" --scale 4 --domain "$DOMAIN" --profile "$PROFILE"
done

echo "== 6. Stop curbd"
kill -TERM "$CURBD_PID"
wait "$CURBD_PID"
echo "curbd exited with $?"
trap - EXIT
tail -n 3 "$OUT/curbd.log"
echo "results: $OUT/eval.md, $OUT/eval.json; pictures: $OUT/*.png"
