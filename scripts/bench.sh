#!/usr/bin/env bash
# Runs the workspace's criterion benches (every `*/benches/*.rs`), or only the ones named:
#
#   scripts/bench.sh               all benches
#   scripts/bench.sh transport     tandem vs raw iceoryx2 publish → receive (runtime/benches)
#   scripts/bench.sh laws link     any bench names
#
# Extra criterion arguments go after `--` (e.g. `scripts/bench.sh transport -- --quick`).
# The console output is kept in target/bench-<UTC time>.log, criterion's in target/criterion/.
set -euo pipefail
cd "$(dirname "$0")/.."

names=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do names+=("$1"); shift; done
[ "${1:-}" = "--" ] && shift
if [ ${#names[@]} -eq 0 ]; then
    for f in */benches/*.rs; do names+=("$(basename "$f" .rs)"); done
fi

args=()
for n in "${names[@]}"; do args+=(--bench "$n"); done
target=${CARGO_TARGET_DIR:-target}
mkdir -p "$target"
log="$target/bench-$(date -u +%Y%m%dT%H%M%SZ).log"

cargo bench --workspace "${args[@]}" -- "$@" 2>&1 | tee "$log"

echo
echo "console output: $log"
echo "criterion data: $target/criterion/<group>/<function>/new/estimates.json"
