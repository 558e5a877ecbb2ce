#!/usr/bin/env bash
# Regenerates the seed corpora and dictionaries of tests/fuzz from the repository's real files
# (their output is committed; rerun after a format change):
#   corpus/ngsim       the first 50 lines (header + 49 rows) of 4 bundled NGSIM windows, one of
#                      them whitespace-separated and one without its header
#   corpus/commonroad  3 bundled CommonRoad scenarios cut to their lanelets, planning problem and
#                      the first 3 obstacles with 8 trajectory states each (valid documents)
#   corpus/config      every config/*.yaml behind the selector byte of fuzz_config.cpp, the
#                      grid keys and the architecture sections of model.yaml
#   corpus/model_metadata  models/default/model.yaml and the small model's
#   corpus/dds, corpus/model_dir, data/small_model   written by curb_fuzz_make_corpus (C++: real
#                      serialized samples, a small model directory)
#   dict/*.dict        the YAML keys of each config, XML names, NGSIM columns, CDR bytes
# Files named crash-* or hang-* in corpus/<target>/ are inputs that once crashed or hung a target
# (each named after what it found): kept as they are.
# Usage: tests/fuzz/make_corpus.sh [BUILD_DIR]   (default build-fuzz, configured by deploy/fuzz.sh)
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD_DIR="${1:-build-fuzz}"
F=tests/fuzz
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1
cmake --build "$BUILD_DIR" -j"${CURB_JOBS:-2}" --target curb_fuzz_make_corpus
# Inputs that once crashed or hung a target (crash-*, hang-*) stay: they are regression seeds.
[ -d "$F/corpus" ] && find "$F/corpus" -type f ! -name 'crash-*' ! -name 'hang-*' -delete
rm -rf "$F/dict"
mkdir -p "$F/corpus"/{ngsim,commonroad,config,model_metadata,dds,model_dir} "$F/dict"
"$BUILD_DIR/bin/curb_fuzz_make_corpus" "$F"

/usr/bin/python3 - "$F" <<'EOF'
import os, re, sys
import xml.etree.ElementTree as ET

F = sys.argv[1]
C = os.path.join(F, "corpus")

def write(path, data):
    with open(path, "wb") as f:
        f.write(data)

# NGSIM: small slices of real windows.
for name in ["us101_crwin_02", "us101_crwin_05", "us101_crwin_13", "us101_crwin_26"]:
    lines = open(f"data/ngsim/{name}.csv", encoding="utf-8").read().splitlines(True)[:50]
    if name == "us101_crwin_05":
        lines = [l.replace(",", " ") for l in lines]  # whitespace-separated, as the original release
        name += "_spaces"
    if name == "us101_crwin_13":
        lines = lines[1:]  # no header row
        name += "_noheader"
    write(f"{C}/ngsim/{name}", "".join(lines).encode())

# CommonRoad: real scenarios, cut small (every lanelet, the planning problem, 3 obstacles x 8 states).
for name in ["USA_US101-4_1_T-1", "USA_US101-11_1_T-1", "USA_US101-26_1_T-1"]:
    tree = ET.parse(f"data/ngsim/{name}.xml")
    root = tree.getroot()
    obstacles = root.findall("dynamicObstacle")
    for o in obstacles[3:]:
        root.remove(o)
    for o in obstacles[:3]:
        traj = o.find("trajectory")
        if traj is not None:
            for s in traj.findall("state")[8:]:
                traj.remove(s)
    for e in root.iter():  # no indentation: smaller seeds
        if e.text is not None and not e.text.strip():
            e.text = None
        e.tail = None
    write(f"{C}/commonroad/{name}", b'<?xml version="1.0" ?>\n' + ET.tostring(root))

# Configs: selector byte (fuzz_config.cpp) + the real file.
sel = {"planner": 0, "rule_based": 1, "curbd": 2, "train": 3, "grid": 4, "network": 5}
for f, s in [("planner.yaml", 0), ("rule_based.yaml", 1), ("curbd.yaml", 2), ("train.yaml", 3), ("train_ci.yaml", 3)]:
    write(f"{C}/config/{f}", bytes([s]) + open(f"config/{f}", "rb").read())
grid = ("rows: 32\ncols: 128\nresolution_m: 0.5\nvs_scale_mps: 30\nvd_scale_mps: 5\nroad_edge_value: 1\n"
        "divider_value: 0.5\nnum_slices: 11\nslice_dt_s: 0.5\nmax_extrapolation_s: 0.5\n")
write(f"{C}/config/grid.yaml", bytes([4]) + grid.encode())
write(f"{C}/config/grid_flow.yaml", bytes([4]) + b"{rows: 16, cols: 64, resolution_m: 1.0}\n")
for src, out in [("models/default/model.yaml", "network_default.yaml"), (f"{F}/data/small_model/model.yaml", "network_small.yaml")]:
    text = open(src, encoding="utf-8").read()
    # The three architecture entries (flow or block style) at the root of model.yaml.
    keep, on = [], False
    for line in text.splitlines(True):
        if re.match(r"^(vae|classifier|dense):", line):
            on = True
        elif re.match(r"^\S", line):
            on = False
        if on:
            keep.append(line)
    write(f"{C}/config/{out}", bytes([5]) + "".join(keep).encode())

# model.yaml.
write(f"{C}/model_metadata/default_model.yaml", open("models/default/model.yaml", "rb").read())
write(f"{C}/model_metadata/small_model.yaml", open(f"{F}/data/small_model/model.yaml", "rb").read())

# Dictionaries.
def esc(s):
    out = []
    for b in s.encode():
        if b in (0x22, 0x5c) or b < 0x20 or b >= 0x7f:
            out.append("\\x%02x" % b)
        else:
            out.append(chr(b))
    return '"' + "".join(out) + '"'

def keys(paths):
    ks = set()
    for p in paths:
        for m in re.finditer(r"(?m)^[ -]*([A-Za-z_][A-Za-z0-9_]*):", open(p, encoding="utf-8").read()):
            ks.add(m.group(1))
        for m in re.finditer(r"[{,]\s*([A-Za-z_][A-Za-z0-9_]*):", open(p, encoding="utf-8").read()):
            ks.add(m.group(1))
    return sorted(ks)

yaml_tokens = ["---", "...", ": ", "- ", "{", "}", "[", "]", ", ", "#", "&a ", "*a", "<<: ", "!!str ", "!!int ",
               "!!map", "? ", "|", ">", "~", "null", "true", "false", ".inf", "-.inf", ".nan", "1e308", "-1e308",
               "0x7fffffff", "2147483648", "-2147483649", "1e-320", "\"\\u0000\"", "'", "%YAML 1.2\n", "\t"]

def write_dict(name, entries):
    seen, lines = set(), []
    for e in entries:
        if e not in seen:
            seen.add(e)
            lines.append(esc(e))
    open(f"{F}/dict/{name}.dict", "w").write("\n".join(lines) + "\n")

configs = [f"config/{f}" for f in ["planner.yaml", "rule_based.yaml", "curbd.yaml", "train.yaml", "train_ci.yaml"]]
arch_keys = ["in_channels", "rows", "cols", "patch", "channels", "latent_dim", "score_centre_weight", "score_sigma_rows",
             "score_sigma_cols", "hidden", "context_layers", "full_channels", "vs_bins_mps", "vd_bins_mps"]
grid_keys = ["rows", "cols", "resolution_m", "vs_scale_mps", "vd_scale_mps", "road_edge_value", "divider_value",
             "num_slices", "slice_dt_s", "max_extrapolation_s"]
write_dict("config", [k + ": " for k in keys(configs) + arch_keys + grid_keys + ["vae", "classifier", "dense"]]
           + ["rule_based", "learned", "learned_dense", "debug", "info", "warning", "error"] + yaml_tokens)
md_keys = keys(["models/default/model.yaml", f"{F}/data/small_model/model.yaml"]) + ["recalibration", "consistent_only", "demos"]
write_dict("model_metadata", [k + ": " for k in md_keys] + ["vae.pt", "g.pt", "dense.pt", "distilled.pt", "format_version: 3", "format_version: 2"]
           + yaml_tokens)
write_dict("model_dir", [k + ": " for k in md_keys] + ["vae.pt", "g.pt", "dense.pt", "distilled.pt"]
           + ["PK\x03\x04", "PK\x01\x02", "PK\x05\x06", "PK\x06\x06", "archive/data.pkl", "archive/version", "data.pkl",
              "constants.pkl", "\x80\x02", "\x80\x04", ".", "FloatStorage", "torch._utils", "_rebuild_tensor_v2", "3\n"]
           + yaml_tokens)
ngsim_cols = ["Vehicle_ID", "Frame_ID", "Total_Frames", "Global_Time", "Local_X", "Local_Y", "Global_X", "Global_Y",
              "v_Length", "v_Width", "v_Class", "v_Vel", "v_Acc", "Lane_ID", "Preceding", "Following", "Space_Headway",
              "Time_Headway"]
write_dict("ngsim", ngsim_cols + [",", " ", "\t", "\r\n", "\n\n", "-", ".", "e+", "1e308", "-1e308", "nan", "inf", "-inf",
                                  "0x10", "2147483648", "9223372036854775808", "\xef\xbb\xbf", "100", "1000000"])
tags, attrs = set(), set()
for name in ["USA_US101-4_1_T-1", "USA_US101-11_1_T-1"]:
    text = open(f"data/ngsim/{name}.xml", encoding="utf-8").read()
    tags.update(re.findall(r"<([A-Za-z][A-Za-z0-9_]*)", text))
    attrs.update(re.findall(r"\s([A-Za-z][A-Za-z0-9_]*)=\"", text))
write_dict("commonroad", [f"<{t}>" for t in sorted(tags)] + [f"</{t}>" for t in sorted(tags)] + [f" {a}=\"" for a in sorted(attrs)]
           + ["<![CDATA[", "]]>", "<!--", "-->", "&amp;", "&#x41;", "&#65;", "<?xml version=\"1.0\" ?>", "/>",
              "2020a", "2018b", "nan", "inf", "-1e308", "1e308", "same", "opposite", "dashed", "solid", "car", "truck",
              "pedestrian", "rectangle", "circle", "exact", "intervalStart", "intervalEnd"])
write_dict("dds", ["\x00\x01\x00\x00", "\x00\x00\x00\x00", "\x00\x07\x00\x00", "\xff\xff\xff\xff", "\x00\x00\x00\x80",
                   "\xff\xff\xff\x7f", "\x00\x00\x10\x00", "\x01\x00\x00\x00", "\x04\x00\x00\x00map\x00",
                   "\x00\x00\x00\x00\x00\x00\xf8\x7f", "\x00\x00\x00\x00\x00\x00\xf0\x7f", "\x00\x00\x00\x00\x00\x00\xf0\xff",
                   "\xff\xff\xff\xff\xff\xff\xef\x7f", "\x01\x00\x00\x00\x00\x00\x00\x00", "\x00\xca\x9a\x3b"])
EOF
du -sh "$F/corpus" "$F/corpus"/* "$F/data" "$F/dict"
find "$F/corpus" -type f | wc -l
