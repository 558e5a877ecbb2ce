#!/usr/bin/env bash
# Installs the build tree to a temporary prefix, builds client/examples/standalone against it with
# find_package(curb) + target_link_libraries(planner PRIVATE curb::client), and runs the planner
# against the installed curbd on loopback (config/fastdds_loopback.xml, domain $3).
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

profile="$tmp/prefix/share/curb/config/fastdds_loopback.xml"
cd "$src"
"$tmp/prefix/bin/curbd" --config "$tmp/prefix/share/curb/config/curbd.yaml" --domain "$domain" \
    --profile "$profile" 2> "$tmp/curbd.log" &
curbd_pid=$!
out="$("$tmp/build/planner" --domain "$domain" --profile "$profile")"
echo "$out"
echo "$out" | grep -qE "^curbd allowed [0-9]+ of 91 candidates"
kill -TERM "$curbd_pid"
wait "$curbd_pid"
curbd_pid=""
echo "install_test: OK"
