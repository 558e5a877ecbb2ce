#!/usr/bin/env bash
# A fleet on several "hosts" of this machine: network namespaces joined by veth pairs to a bridge
# (its own namespace too), addresses from 198.18.0.0/24 (RFC 2544's benchmarking range), multicast
# off on every interface. Two Fast DDS Discovery Servers (`fastdds discovery`, ids 0 and 1), curbd
# replicas with config/fastdds_discovery_client.xml (ROS_DISCOVERY_SERVER names both servers) in
# partitions fleet_a and fleet_b, and clients (`curb health`, `curb check`) on hosts of their own.
# Checks:
#   - clients discover curbd through the servers alone (no multicast, no initial peer reaches
#     another host: a client without ROS_DISCOVERY_SERVER finds nothing) and each is answered by
#     its partition's replica only (health counters);
#   - with the first discovery server killed, a new client still discovers and is served;
#   - a second replica of fleet_a joins, the first is SIGKILLed: fleet_a's clients are served by
#     the second within 10 s (the time is printed; the lease is 1 s);
#   - both replicas give the same verdicts for the same scene;
#   - ROS_DISCOVERY_SERVER may name the servers by host name (fleet_b's replica resolves them
#     through /etc/netns/<namespace>/hosts, which `ip netns exec` mounts over /etc/hosts), as the
#     compose file and the Kubernetes manifests do.
# Exit 0 pass, 1 fail, 77 skipped (no root or no `ip netns`: ctest's SKIP_RETURN_CODE).
# Everything it made (namespaces, processes) is removed on exit, also on SIGINT/SIGTERM.
# usage: fleet_netns_test.sh SOURCE_DIR BINARY_DIR DOMAIN
set -uo pipefail
src="$1"; bin="$2"; domain="$3"
tag="cf$$"  # namespace prefix, unique per run
hosts=(sw ds1 ds2 a1 a2 b1 c1 c2 c3)
declare -A addr=([ds1]=198.18.0.1 [ds2]=198.18.0.2 [a1]=198.18.0.11 [a2]=198.18.0.12 [b1]=198.18.0.21
                 [c1]=198.18.0.101 [c2]=198.18.0.102 [c3]=198.18.0.103)
pids=()
tmp="$(mktemp -d)"
made=()

cleanup() {
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null; done
  for h in "${made[@]}"; do ip netns del "$tag$h" 2>/dev/null; rm -rf "/etc/netns/$tag$h"; done
  rm -rf "$tmp"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

skip() { echo "fleet_netns_test: SKIPPED: $*"; exit 77; }
fail() { echo "fleet_netns_test: FAILED: $*" >&2; for f in "$tmp"/*.log; do echo "== $f" >&2; tail -20 "$f" >&2; done; exit 1; }

[ "$(id -u)" -eq 0 ] || skip "needs root to make network namespaces"
command -v ip > /dev/null || skip "no ip command (iproute2)"
command -v fastdds > /dev/null || skip "no fastdds tool (fastdds-tools)"
ip netns add "${tag}probe" 2> /dev/null || skip "ip netns add refused (no CAP_SYS_ADMIN?)"
ip netns del "${tag}probe"

for h in "${hosts[@]}"; do
  ip netns add "$tag$h" || fail "ip netns add $tag$h"
  made+=("$h")
  ip -n "$tag$h" link set lo up
done
ip -n "${tag}sw" link add br0 type bridge
ip -n "${tag}sw" link set br0 multicast off
ip -n "${tag}sw" link set br0 up
i=0
for h in "${hosts[@]}"; do
  [ "$h" = sw ] && continue
  i=$((i + 1))
  ip link add eth0 netns "$tag$h" type veth peer name "p$i" netns "${tag}sw" || fail "veth for $h"
  ip -n "${tag}sw" link set "p$i" master br0
  ip -n "${tag}sw" link set "p$i" multicast off
  ip -n "${tag}sw" link set "p$i" up
  ip -n "$tag$h" addr add "${addr[$h]}/24" dev eth0
  ip -n "$tag$h" link set eth0 multicast off
  ip -n "$tag$h" link set eth0 up
done

export ROS_DISCOVERY_SERVER="${addr[ds1]}:11811;${addr[ds2]}:11811"
profile="$src/config/fastdds_discovery_client.xml"
run() {  # run HOST LOG CMD...: in the background, in the host's namespace
  local h="$1" log="$2"; shift 2
  ip netns exec "$tag$h" "$@" > "$tmp/$log.log" 2>&1 &
  pids+=($!)
}
run ds1 ds1 fastdds discovery -i 0 -l "${addr[ds1]}" -p 11811
run ds2 ds2 fastdds discovery -i 1 -l "${addr[ds2]}" -p 11811
ds1_pid="${pids[0]}"

config() {  # config PARTITION QUEUE_CAPACITY: a rule-based curbd config
  sed -e "s/^backend: .*/backend: rule_based/" -e "s/^partition: .*/partition: $1/" \
      -e "s/^queue_capacity: .*/queue_capacity: $2/" "$src/config/curbd.yaml" > "$tmp/curbd_$1.yaml"
  echo "$tmp/curbd_$1.yaml"
}
cd "$src"
run a1 curbd_a1 "$bin/bin/curbd" --config "$(config fleet_a 11)" --profile "$profile" --domain "$domain"
mkdir -p "/etc/netns/${tag}b1"
printf '%s ds1.curb.test\n%s ds2.curb.test\n' "${addr[ds1]}" "${addr[ds2]}" > "/etc/netns/${tag}b1/hosts"
ROS_DISCOVERY_SERVER="ds1.curb.test:11811;ds2.curb.test:11811" \
  run b1 curbd_b1 "$bin/bin/curbd" --config "$(config fleet_b 21)" --profile "$profile" --domain "$domain"

health() {  # health HOST PARTITION: curb health's line, through the discovery servers
  ip netns exec "$tag$1" "$bin/bin/curb" health --partition "$2" --profile "$profile" --domain "$domain" --wait 20
}
# Without the servers' addresses a client finds nothing: discovery does not happen by itself.
if ip netns exec "${tag}c1" env -u ROS_DISCOVERY_SERVER "$bin/bin/curb" health --partition fleet_a \
     --profile "$profile" --domain "$domain" --wait 2 > "$tmp/no_server.log" 2>&1; then
  fail "a client without ROS_DISCOVERY_SERVER found curbd"
fi
h_a="$(health c1 fleet_a)" || fail "client of fleet_a: $h_a"
echo "fleet_a: $h_a"
echo "$h_a" | grep -q "queue 0/11;" || fail "fleet_a's client was not answered by fleet_a's replica: $h_a"
h_b="$(health c2 fleet_b)" || fail "client of fleet_b: $h_b"
echo "fleet_b: $h_b"
echo "$h_b" | grep -q "queue 0/21;" || fail "fleet_b's client was not answered by fleet_b's replica: $h_b"

scene=(--data data/ngsim/us101_crwin_02.csv --vehicle 493 --frame 5)
check() {  # check HOST PARTITION [WAIT_S]: the verdict table of curb check, without the timing line
  ip netns exec "$tag$1" "$bin/bin/curb" check "${scene[@]}" --partition "$2" --profile "$profile" \
     --domain "$domain" --wait "${3:-20}" > "$tmp/check_$2.out" 2> "$tmp/check_$2.log" || return 1
  grep -q " of 91 candidates allowed" "$tmp/check_$2.out" || return 1
  grep -v "candidates allowed" "$tmp/check_$2.out" > "$tmp/verdicts_$2.txt"
}
check c1 fleet_a || fail "curb check through fleet_a"
check c2 fleet_b || fail "curb check through fleet_b"
cmp -s "$tmp/verdicts_fleet_a.txt" "$tmp/verdicts_fleet_b.txt" || fail "the replicas' verdicts differ"
grep "candidates allowed" "$tmp/check_fleet_a.out"
sleep 1.5  # a health period after the checks
h_a="$(health c3 fleet_a)" || fail "health of fleet_a after the checks"
h_b="$(health c3 fleet_b)" || fail "health of fleet_b after the checks"
echo "$h_a" | grep -q "requests 1 ok 0 failed" || fail "fleet_a's replica did not answer exactly its client's check: $h_a"
echo "$h_b" | grep -q "requests 1 ok 0 failed" || fail "fleet_b's replica did not answer exactly its client's check: $h_b"

# The first discovery server dies: a new participant still discovers curbd through the second.
kill -KILL "$ds1_pid"
wait "$ds1_pid" 2> /dev/null
sleep 0.5
h_a="$(health c3 fleet_a)" || fail "after losing discovery server 0, a new client found no curbd: $h_a"
echo "without discovery server 0: $h_a"
check c3 fleet_a || fail "after losing discovery server 0, curb check failed"

# fleet_a gets a second replica; the first dies: its partition is served by the second.
run a2 curbd_a2 "$bin/bin/curbd" --config "$(config fleet_a 12)" --profile "$profile" --domain "$domain"
a2_pid="${pids[-1]}"
for _ in $(seq 1 300); do grep -q "active on domain" "$tmp/curbd_a2.log" && break; sleep 0.1; done
grep -q "active on domain" "$tmp/curbd_a2.log" || fail "fleet_a's second replica did not start"
a1_pid="${pids[2]}"
kill -KILL "$a1_pid"
wait "$a1_pid" 2> /dev/null
killed_ms=$(( $(date +%s%N) / 1000000 ))
served_ms=""
while [ $(( $(date +%s%N) / 1000000 - killed_ms )) -lt 10000 ]; do
  if check c1 fleet_a 3; then served_ms=$(( $(date +%s%N) / 1000000 )); break; fi
done
[ -n "$served_ms" ] || fail "fleet_a was not served within 10 s of its replica's SIGKILL"
h_a="$(health c1 fleet_a)" || fail "health of fleet_a after the failover"
echo "$h_a" | grep -q "queue 0/12;" || fail "fleet_a's client is not served by the second replica: $h_a"
echo "failover: fleet_a served by its second replica $((served_ms - killed_ms)) ms after the first was SIGKILLed"
kill -0 "$a2_pid" || fail "the second replica died"
echo "fleet_netns_test: OK"
