#!/usr/bin/env bash
# RT baseline: runs the default deployment for DURATION s (`tandem up --duration … --json`) and
# cyclictest at the same time, with the same policy and priority as the deployment's [rt], then
# prints every process's p99.9 period error next to cyclictest's p99.9 wake-up latency and their
# ratio. Not part of CI (it needs 30 s of a quiet machine, root for SCHED_FIFO).
#
#   scripts/rt-baseline.sh [CONFIG] [DURATION]     (defaults: config/door-opening-delay.toml, 30)
#
# Installs rt-tests (cyclictest) with apt-get when it is missing. The period error is tandem's
# wake-up lateness (actual wake-up minus absolute deadline), the same quantity cyclictest measures.
set -euo pipefail
cd "$(dirname "$0")/.."
CONFIG=${1:-config/door-opening-delay.toml}
DURATION=${2:-30}
OUT=${TMPDIR:-/tmp}/tandem-rt-baseline.$$
mkdir -p "$OUT"

if ! command -v cyclictest >/dev/null; then
    echo "cyclictest missing: installing rt-tests" >&2
    apt-get update -qq >/dev/null && apt-get install -y -qq rt-tests >/dev/null
fi

# the deployment's [rt] (first match in the file: priority, mode)
PRIO=$(awk -F= '/^\[rt\]/{rt=1;next} /^\[/{rt=0} rt && $1~/priority/{gsub(/[ "]/,"",$2); print $2; exit}' "$CONFIG")
MODE=$(awk -F= '/^\[rt\]/{rt=1;next} /^\[/{rt=0} rt && $1~/mode/{split($2,a,"#"); gsub(/[ "]/,"",a[1]); print a[1]; exit}' "$CONFIG")
PRIO=${PRIO:-80}
MODE=${MODE:-off}
if [ "$MODE" = "off" ]; then
    echo "[rt] mode = off in $CONFIG: cyclictest runs SCHED_OTHER too" >&2
    POLICY=(--policy=other)
else
    POLICY=(--policy=fifo -p "$PRIO")
fi

# NO_BUILD=1: use the binaries already in $CARGO_TARGET_DIR/release (default target/release)
BIN=${CARGO_TARGET_DIR:-target}/release
[ -n "${NO_BUILD:-}" ] || cargo build --release --workspace --bins -q
# cyclictest: one thread, 1 ms interval (the loop rate), memory locked, histogram in us
cyclictest -m -t 1 -i 1000 "${POLICY[@]}" -D "$DURATION" -q -h 20000 >"$OUT/cyclictest.txt" &
CT=$!
"$BIN/tandem" up "$CONFIG" --duration "$DURATION" --json >"$OUT/up.json"
wait "$CT"

python3 - "$OUT/up.json" "$OUT/cyclictest.txt" "$MODE" "$PRIO" <<'PY'
import json, sys
up = json.load(open(sys.argv[1]))
hist, overflow = [], 0
for line in open(sys.argv[2]):
    if line.startswith("#"):
        if "Histogram Overflows" in line:
            overflow = int(line.split(":")[1].split()[0])
        continue
    parts = line.split()
    if len(parts) >= 2 and parts[0].isdigit():
        hist.append((int(parts[0]), int(parts[1])))
total = sum(c for _, c in hist) + overflow
need, seen, ct_p999_us = 0.999 * total, 0, None
for us, c in hist:
    seen += c
    if seen >= need:
        ct_p999_us = us
        break
if ct_p999_us is None:
    ct_p999_us = float(hist[-1][0]) if hist else float("nan")
print(f"rt mode {sys.argv[3]}, priority {sys.argv[4]}; cyclictest: {total} samples, p99.9 {ct_p999_us} us")
print(f"{'process':24} {'cycles':>8} {'overruns':>8} {'p99 us':>8} {'p99.9 us':>9} {'cyclictest p99.9 us':>20} {'ratio':>6}")
for p in up["processes"]:
    s = p.get("summary") or {}
    pe = s.get("period_error_ns", {})
    p999 = pe.get("p999_ns", 0) / 1000
    ratio = p999 / ct_p999_us if ct_p999_us else float("nan")
    print(f"{p['name']:24} {s.get('cycles', 0):>8} {s.get('overruns', 0):>8} {pe.get('p99_ns', 0)/1000:>8.1f} {p999:>9.1f} {ct_p999_us:>20} {ratio:>6.2f}")
PY
echo "raw output: $OUT" >&2
