#!/usr/bin/env bash
# Runs a deployment across two "hosts" on this machine: two network namespaces joined by a veth
# pair (10.77.0.1 and 10.77.0.2), each with its own /dev/shm and iceoryx2 directory (its own
# shared memory, as a real host has) and the second with CLOCK_MONOTONIC 1000 s ahead (a time
# namespace: the link must estimate the clock offset). Root only.
#
#   scripts/two-hosts.sh [CONFIG] [SECONDS]     (default: config/door-opening-two-hosts.toml, 20)
#
# Prints each host's `tandem up --json` report to runs/two-hosts-<host>.json.
set -euo pipefail
cd "$(dirname "$0")/.."
cfg=${1:-config/door-opening-two-hosts.toml}
secs=${2:-20}
[ "$(id -u)" = 0 ] || { echo "two-hosts: needs root (network namespaces)" >&2; exit 2; }
bin=${TANDEM_BIN:-target/release}
[ -x "$bin/tandem" ] || cargo build --release --bins
mkdir -p runs
tag=$$
a=tdm-$tag-a b=tdm-$tag-b
cleanup() { ip netns del "$a" 2>/dev/null || true; ip netns del "$b" 2>/dev/null || true; }
trap cleanup EXIT
ip netns add "$a"; ip netns add "$b"
ip link add "tdma$tag" type veth peer name "tdmb$tag"
ip link set "tdma$tag" netns "$a"; ip link set "tdmb$tag" netns "$b"
ip -n "$a" addr add 10.77.0.1/30 dev "tdma$tag"; ip -n "$b" addr add 10.77.0.2/30 dev "tdmb$tag"
for n in "$a" "$b"; do ip -n "$n" link set lo up; done
ip -n "$a" link set "tdma$tag" up; ip -n "$b" link set "tdmb$tag" up
dir=$(dirname "$cfg")
[ -f "$dir/link.key" ] || { head -c 24 /dev/urandom | base64 > "$dir/link.key"; chmod 600 "$dir/link.key"; }
host() { # netns, host name, extra unshare args
    ip netns exec "$1" unshare --mount --fork $3 sh -c "
        mount -t tmpfs tmpfs /dev/shm && mkdir -p /tmp/iceoryx2 && mount -t tmpfs tmpfs /tmp/iceoryx2 &&
        exec $bin/tandem up $cfg --host $2 --duration $secs --json" > "runs/two-hosts-$2.json"
}
host "$a" operators "" & pa=$!
host "$b" robot "--time --monotonic 1000" & pb=$!
rc=0; wait $pa || rc=$?; wait $pb || rc=$?
echo "reports: runs/two-hosts-operators.json runs/two-hosts-robot.json (exit $rc)"
exit $rc
