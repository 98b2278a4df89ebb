#!/usr/bin/env bash
# The default affordance maps: touch-object swept over the main axis of each
# of the paper's seven objects (-15..15 cm, step 1), then close-gripper and
# lift-arm(+20), and then open-gripper and lift-arm(+20), 5 tries at every
# offset from h0 and fresh placements (seed 0); a JSON and a plot per map.
# Usage: bash docs/studies/maps.sh   (OUT=dir TRIES=n to change)
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-docs/results/maps}
TRIES=${TRIES:-5}
CARGO_TARGET_DIR=/work/target-rel cargo build --release -q -p babbler --bin babbler
B=/work/target-rel/release/babbler
mkdir -p "$OUT"
# Two maps at a time (one per core); a map that fails stops the study.
for o in stick spindle mallet dumbbell beam h-frame pi-frame; do
    echo "$o close close-gripper"
    echo "$o open open-gripper"
done | xargs -P 2 -L 1 bash -c '
    "$2" map --object "$3" --sweep "touch-object(-15..15 step 1)" --then "$5 lift-arm(+20)" \
        --tries "$0" --json --plot "$1/$3-$4.png" > "$1/.$3-$4.json" \
        || { echo "  $3 ($4) failed" >&2; rm -f "$1/.$3-$4.json"; exit 255; }
    mv "$1/.$3-$4.json" "$1/$3-$4.json"
    echo "  $3 ($4): done" >&2
' "$TRIES" "$OUT" "$B"
