#!/usr/bin/env bash
# Installs the build tree to a temporary prefix, builds client/examples/standalone against it with
# find_package(curb) + target_link_libraries(planner PRIVATE curb::client), and runs the planner
# against the installed curbd on loopback (config/fastdds_loopback.xml, domain $3). The installed
# curbd runs from an unrelated working directory without --config: it must find the installed
# config, model and profiles under <prefix>/share/curb and serve the shipped backend
# (learned_distilled, models/default). `systemd-analyze verify` accepts the installed unit without a
# warning, and the installed `curb health` exits 0 while curbd serves and 1 after it stopped.
# usage: install_test.sh SOURCE_DIR BINARY_DIR DOMAIN
set -euo pipefail
src="$1"; bin="$2"; domain="$3"
tmp="$(mktemp -d)"
curbd_pid=""
cleanup() {
  if [ -n "$curbd_pid" ] && kill -0 "$curbd_pid" 2>/dev/null; then kill -TERM "$curbd_pid"; wait "$curbd_pid" || true; fi
  rm -rf "$tmp"
}
trap cleanup EXIT

cmake --install "$bin" --prefix "$tmp/prefix" > "$tmp/install.log"
test -f "$tmp/prefix/lib/cmake/curb/curbConfig.cmake"
test -f "$tmp/prefix/include/curb/client/client.hpp"
# No DDS or generated type in the installed headers.
if grep -rnE "#include *[<\"](fastdds|fastrtps|fastcdr|curb_msgs|nav_msgs|std_msgs)|dds_::" "$tmp/prefix/include/curb"; then
  echo "install_test: installed headers mention DDS types" >&2; exit 1
fi

cmake -S "$src/client/examples/standalone" -B "$tmp/build" -DCMAKE_PREFIX_PATH="$tmp/prefix" \
      -DCMAKE_BUILD_TYPE=Release > "$tmp/configure.log"
cmake --build "$tmp/build" -j2 > "$tmp/build.log"

unit="$tmp/prefix/lib/systemd/system/curbd.service"
test -f "$unit"
test -f "$tmp/prefix/share/curb/models/default/model.yaml"
if command -v systemd-analyze > /dev/null; then
  verify="$(systemd-analyze verify "$unit" 2>&1)" || { echo "$verify" >&2; exit 1; }
  if [ -n "$verify" ]; then echo "install_test: systemd-analyze verify warned: $verify" >&2; exit 1; fi
else
  echo "install_test: systemd-analyze not installed: the unit was not verified" >&2; exit 1
fi

profile="$tmp/prefix/share/curb/config/fastdds_loopback.xml"
config_flag=()
if [ -e /etc/curb/curbd.yaml ]; then  # this machine has a system config: do not read it
  config_flag=(--config "$tmp/prefix/share/curb/config/curbd.yaml")
fi
mkdir -p "$tmp/elsewhere"
cd "$tmp/elsewhere"
env -u CURB_DATA_DIR "$tmp/prefix/bin/curbd" "${config_flag[@]}" --domain "$domain" --profile "$profile" \
    2> "$tmp/curbd.log" &
curbd_pid=$!
out="$("$tmp/build/planner" --domain "$domain" --profile "$profile")" || { cat "$tmp/curbd.log" >&2; exit 1; }
echo "$out"
echo "$out" | grep -qE "^curbd allowed [0-9]+ of 91 candidates"
grep -q "backend learned_distilled (model $tmp/prefix/share/curb/models/default)" "$tmp/curbd.log" \
  || { echo "install_test: curbd did not serve the installed model:" >&2; cat "$tmp/curbd.log" >&2; exit 1; }
health="$(env -u CURB_DATA_DIR "$tmp/prefix/bin/curb" health "${config_flag[@]}" --domain "$domain" --profile "$profile")"
echo "$health"
echo "$health" | grep -q "^curbd SERVING backend learned_distilled"
kill -TERM "$curbd_pid"
wait "$curbd_pid"
curbd_pid=""
if env -u CURB_DATA_DIR "$tmp/prefix/bin/curb" health "${config_flag[@]}" --domain "$domain" --profile "$profile" \
     --wait 2 > "$tmp/health_after.log" 2>&1; then
  echo "install_test: curb health exited 0 after curbd stopped" >&2; cat "$tmp/health_after.log" >&2; exit 1
fi
echo "install_test: OK"
