#!/usr/bin/env bash
# The held-out study of carrying affordances over (docs/new-objects.md):
# the paper's seven learned for 30 simulated minutes (seed 0) are the
# familiar objects; each object of docs/objects/held-out.toml is
# learned from scratch and with --prior, over --repeat runs with the same
# seeds, and its predictions are printed; then the summary, its table and
# its plot are written. (88 minutes on two cores at the default 30 runs.)
# Usage: bash docs/studies/held-out.sh   (OUT=dir REPEAT=n to change;
# CONDITIONS=with-prior reruns only the runs with the prior, which is all a
# change to the predictions changes: the runs from scratch use none;
# NAMES="a b" runs only those objects of the file)
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-docs/results/held-out}
REPEAT=${REPEAT:-30}
CONDITIONS=${CONDITIONS:-scratch with-prior}
OBJECTS=docs/objects/held-out.toml
cargo build --release -q -p babbler --bin babbler --example held_out_study
B=target/release/babbler
mkdir -p "$OUT/predict"
"$B" learn --object all --seed 0 --out "$OUT/familiar" > /dev/null
names=${NAMES:-$(grep '^name = ' "$OBJECTS" | sed 's/name = "\(.*\)"/\1/')}
for o in $names; do
    "$B" --objects "$OBJECTS" predict --object "$o" --prior "$OUT/familiar" --json > "$OUT/predict/$o.json"
done
# Two learners at a time (one per core), each object's runs in turn; a
# learner that fails stops the study (exit 255 stops xargs), its log kept.
for o in $names; do
    for c in $CONDITIONS; do
        echo "$o $c"
    done
done | xargs -P 2 -L 1 bash -c '
    object=$4 condition=$5
    log="$1/$condition-$object.log"
    extra=()
    if [ "$condition" = with-prior ]; then extra=(--prior "$1/familiar"); fi
    "$2" --objects "$3" learn --object "$object" --repeat "$0" --seed 0 \
        --out "$1/$condition/$object" "${extra[@]}" > "$log" 2>&1 \
        || { echo "  $object ($condition) failed: see $log" >&2; exit 255; }
    rm -f "$log"
    echo "  $object ($condition): done" >&2
' "$REPEAT" "$OUT" "$B" "$OBJECTS"
target/release/examples/held_out_study "$OUT"
