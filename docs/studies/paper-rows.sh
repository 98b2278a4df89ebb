#!/usr/bin/env bash
# The paper's nine printed rows (its dumbbell, pi-frame and beam tables),
# each replayed from h0 on PLACEMENTS held-out placements (seeds 1001...),
# with whether its last behavior bound the object and its I1 in both frames.
#
#   docs/studies/paper-rows.sh [BABBLER] [PLACEMENTS]
#
# BABBLER defaults to target/release/babbler (build it first); PLACEMENTS
# to 5. Prints one line a row and placement, then a line a row: bound in
# how many placements.
set -euo pipefail
babbler="${1:-target/release/babbler}"
placements="${2:-5}"
[ -x "$babbler" ] || { echo "no babbler at $babbler: cargo build --release -p babbler" >&2; exit 2; }
case "$placements" in ''|*[!0-9]*|0) echo "PLACEMENTS must be a whole number from 1" >&2; exit 2 ;; esac
rows=(
    "dumbbell|touch-object(0) close-gripper rotate-arm(+20)"
    "dumbbell|touch-object(0) open-gripper close-gripper lift-arm(+20)"
    "dumbbell|touch-object(0) pitch-wrist(-20) close-gripper rotate-arm(+20)"
    "dumbbell|pitch-wrist(-20) touch-object(0) lower-arm(0) rotate-arm(-20)"
    "pi-frame|touch-object(-10) open-gripper rotate-arm(-20)"
    "pi-frame|touch-object(-10) pitch-wrist(+20) open-gripper rotate-arm(+20)"
    "pi-frame|touch-object(-10) rotate-wrist(-20) open-gripper rotate-arm(-20)"
    "beam|open-gripper touch-object(0) rotate-arm(-20)"
    "beam|close-gripper touch-object(0) rotate-arm(+20)"
)
summary=()
for row in "${rows[@]}"; do
    object="${row%%|*}"
    sequence="${row#*|}"
    bound=0
    for p in $(seq 1 "$placements"); do
        seed=$((1000 + p))
        line="$("$babbler" run --object "$object" --seed "$seed" --json "$sequence" 2>/dev/null |
            python3 -c 'import json, sys
last = json.load(sys.stdin)["steps"][-1]
i = last["invariant_cm"]
print(("bound" if last["bound"] else "not-bound"), i["arm"], i["wrist"], last["outcome"])')"
        echo "$object | $sequence | seed $seed | $line"
        [ "${line%% *}" = bound ] && bound=$((bound + 1))
    done
    summary+=("$object | $sequence | bound in $bound of $placements")
done
echo
printf '%s\n' "${summary[@]}"
