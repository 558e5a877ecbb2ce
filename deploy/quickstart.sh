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
