#!/usr/bin/env bash
# Twins of the paper's seven (docs/objects/twins.toml: the same boxes under
# other names), learned as the paper's are in docs/results/repeat-paper
# (30 simulated minutes, --repeat 10, seed 0), and the paper's findings
# counted on them; the twins' seeds derive from their names, so the runs are
# other runs of the same objects.
# Usage: bash docs/studies/twins.sh   (OUT=dir REPEAT=n to change)
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-docs/results/twins}
REPEAT=${REPEAT:-10}
OBJECTS=docs/objects/twins.toml
CARGO_TARGET_DIR=/work/target-rel cargo build --release -q -p babbler --bin babbler --example twin_findings
B=/work/target-rel/release/babbler
names=$(grep '^name = ' "$OBJECTS" | sed 's/name = "\(.*\)"/\1/')
mkdir -p "$OUT"
# A learner that fails stops the study (exit 255 stops xargs), its log kept.
for o in $names; do echo "$o"; done | xargs -P 2 -L 1 bash -c '
    log="$1/$4.log"
    "$2" --objects "$3" learn --object "$4" --repeat "$0" --seed 0 --out "$1/$4" > "$log" 2>&1 \
        || { echo "  $4 failed: see $log" >&2; exit 255; }
    rm -f "$log"
    echo "  $4: done" >&2
' "$REPEAT" "$OUT" "$B" "$OBJECTS"
/work/target-rel/release/examples/twin_findings "$OUT" docs/results/repeat-paper/findings.json
