#!/usr/bin/env bash
# The scale table: one site serving 1, 4 and 16 simulated Phantoms on the wall clock, each device
# its own shim process (tests/tests/all/scale.rs, which also asserts the ratios). Prints the
# table in the README's form. Build profile: the tests' (dev; the workspace sets opt-level 1/2).
#
#   scripts/scale.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace --test all -- scale:: --nocapture 2>&1 | grep -a '^|'
