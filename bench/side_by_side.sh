#!/usr/bin/env bash
# Physics steps/s and grasp spread of this project's world (rapier3d) and of
# the same scene in MuJoCo (bench/mujoco_scene.py), one after the other, as
# one table. MuJoCo runs the scene twice: with the arm stiff, as the world
# models it (like for like), and with a dynamic arm of position servos (a
# second row). See bench/README.md.
#
#   bench/side_by_side.sh              # from anywhere in the repository
#   bench/side_by_side.sh --rounds 5   # 5 rounds, rapier then MuJoCo in each:
#                                      # every round's table, then the ratios
#                                      # over the rounds and their median
#   bench/side_by_side.sh --api        # also through the API in each round,
#                                      # after MuJoCo: a sim-server process
#                                      # driven over loopback gRPC by one
#                                      # client (sim-server's load example,
#                                      # the stick cycle), a Step a behavior
#                                      # and then a StepSequence a cycle,
#                                      # against MuJoCo's grasping steps/s of
#                                      # the same round
#
# The Rust example is built in release (CARGO_TARGET_DIR is honoured).
# MuJoCo: python3 is used if it imports mujoco and numpy; otherwise the venv
# .venv-bench at the repository root (created with pip from PyPI if absent).
set -euo pipefail

rounds=1
api=0
windows=5
window_s=2
while [ $# -gt 0 ]; do
    case "$1" in
        --api)
            api=1
            shift
            ;;
        --rounds)
            rounds="${2:-}"
            shift 2 || { echo "--rounds needs a count" >&2; exit 2; }
            ;;
        *) echo "unknown argument: $1 (usage: bench/side_by_side.sh [--rounds N] [--api])" >&2; exit 2 ;;
    esac
done
case "$rounds" in
    ''|*[!0-9]*|0) echo "--rounds must be a whole number from 1: got '$rounds'" >&2; exit 2 ;;
esac

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
venv="$root/.venv-bench"

# --- Python with mujoco --------------------------------------------------------
if python3 -c 'import mujoco, numpy' 2>/dev/null; then
    py=python3
elif [ -x "$venv/bin/python" ] && "$venv/bin/python" -c 'import mujoco, numpy' 2>/dev/null; then
    py="$venv/bin/python"
else
    echo "mujoco is not importable; installing it into $venv (from PyPI)..." >&2
    if ! { python3 -m venv "$venv" && "$venv/bin/pip" install -q mujoco numpy; }; then
        cat >&2 <<EOF
Could not install mujoco. Install it by hand, then rerun:
    python3 -m venv $venv && $venv/bin/pip install mujoco numpy
(or: pip install mujoco numpy, into the python3 on your PATH)
EOF
        exit 1
    fi
    py="$venv/bin/python"
fi

# The median of a[1..n], for the awk programs below.
median_awk='
    function median(a, n,    i, j, t) {
        for (i = 2; i <= n; i++) for (j = i; j > 1 && a[j - 1] > a[j]; j--) { t = a[j]; a[j] = a[j - 1]; a[j - 1] = t }
        return (n % 2) ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
    }'

# Every round's table, in the order the rounds ran.
tables() { for r in $(seq 1 "$rounds"); do cat "$tmp/table-$r.txt"; done; }

# --- Run both, one after the other (never at once: they would share cores) ----
echo "building the world's steps example (release)..." >&2
cargo build --release --quiet -p affordance-world --example steps
if [ "$api" = 1 ]; then
    echo "building sim-server and its load example (release)..." >&2
    cargo build --release --quiet -p sim-server --bin sim-server --example load
fi
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for round in $(seq 1 "$rounds"); do
[ "$rounds" -gt 1 ] && echo "=== round $round of $rounds ===" && echo
echo "running rapier (world/examples/steps.rs)..." >&2
cargo run --release --quiet -p affordance-world --example steps >"$tmp/rapier.txt"
echo "running MuJoCo (bench/mujoco_scene.py)..." >&2
if [ "$api" = 1 ]; then
    # MuJoCo holding the stick also timed over windows as long as the API's.
    "$py" bench/mujoco_scene.py --windows "$windows" --window-s "$window_s" >"$tmp/mujoco.txt"
else
    "$py" bench/mujoco_scene.py >"$tmp/mujoco.txt"
fi
if [ "$api" = 1 ]; then
    # One server process, one client, $windows windows of $window_s s each
    # (a fresh session per window): the median window, as the engines'
    # figures are medians of their timed loops.
    echo "running sim-server through the API (sim-server/examples/load.rs)..." >&2
    clients="$(printf '1%.0s,' $(seq 1 "$windows"))"
    cargo run --release --quiet -p sim-server --example load -- \
        --clients "${clients%,}" --seconds "$window_s" >"$tmp/api-step.txt"
    cargo run --release --quiet -p sim-server --example load -- \
        --clients "${clients%,}" --seconds "$window_s" --sequence >"$tmp/api-sequence.txt"
fi

echo
echo "--- rapier (world/examples/steps.rs) ---"
cat "$tmp/rapier.txt"
echo "--- MuJoCo (bench/mujoco_scene.py) ---"
cat "$tmp/mujoco.txt"
if [ "$api" = 1 ]; then
    echo "--- through the API (sim-server/examples/load.rs, one client), a Step a behavior ---"
    cat "$tmp/api-step.txt"
    echo "--- through the API, a StepSequence a cycle (--sequence) ---"
    cat "$tmp/api-sequence.txt"
fi
echo

# --- The table -----------------------------------------------------------------
# Each output is `key: value` lines; MuJoCo's are in [default] and [elliptic]
# sections. Rows: engine, steps/s idle, steps/s holding the stick, worst
# hand-frame spread over the wrist and arm behaviors, whether it still held.
awk '
    function val(line) { sub(/^[^:]*: */, "", line); return line }
    FNR == 1 { file++; section = (file == 1) ? "rapier" : "" }
    /^engine:/ { engine[file] = val($0) }
    file == 1 && /^settings:/ { ours = val($0); sub(/,.*/, "", ours) }
    /^\[/ { section = substr($0, 2, length($0) - 2); order[++n] = section; eng[section] = engine[file] }
    file == 1 && FNR == 1 { order[++n] = "rapier" }
    /^steps_per_s_idle:/ { idle[section] = val($0) }
    /^steps_per_s_grasping:/ { grasp[section] = val($0) }
    /^grasp_spread_cm:/ { spread[section] = val($0) }
    /^hold_held:/ { hold[section] = val($0) }
    /^grasp_held:/ { held[section] = val($0) }
    END {
        eng["rapier"] = engine[1]
        name["rapier"] = "ours (" ours ")"
        name["stiff default"] = "stiff arm, pyramidal, impratio 1"
        name["stiff elliptic"] = "stiff arm, elliptic, impratio 10"
        name["dynamic default"] = "dynamic arm, pyramidal, impratio 1"
        name["dynamic elliptic"] = "dynamic arm, elliptic, impratio 10"
        fmt = "%-15s %-36s %14s %18s %18s %14s\n"
        printf fmt, "engine", "settings", "steps/s idle", "steps/s grasping", "grasp spread (cm)", "held (hold/shake)"
        for (i = 1; i <= n; i++) {
            s = order[i]
            h = (s in hold) ? hold[s] "/" held[s] : "-/" held[s]
            printf fmt, eng[s], name[s], idle[s], grasp[s], spread[s], h
        }
        print ""
        for (i = 1; i <= n; i++) {
            s = order[i]
            if (s == "rapier") continue
            printf "ours/MuJoCo %-36s idle %.2f   grasping %.2f\n", name[s] ":", idle["rapier"] / idle[s], grasp["rapier"] / grasp[s]
        }
    }
' "$tmp/rapier.txt" "$tmp/mujoco.txt" | tee "$tmp/table-$round.txt"
if [ "$api" = 1 ]; then
    # The load rows: clients, behaviors/s, sim s/wall s, held %, ...; a
    # physics step is 0.005 s of simulated time (docs/world.md).
    for mode in step sequence; do
    awk -v windows="$windows" -v window_s="$window_s" -v mode="$mode" "$median_awk"'
        FNR == 1 { file++ }
        file == 1 && /^steps_per_s_cycle:/ { cycle = $2 }
        file == 2 && /^\[/ { section = $0 }
        file == 2 && section == "[stiff elliptic]" && /^steps_per_s_grasping:/ { stiff = $2 }
        file == 2 && section == "[dynamic elliptic]" && /^steps_per_s_grasping:/ { mj = $2 }
        file == 2 && section == "[dynamic elliptic]" && /^steps_per_s_grasping_windows:/ { mjw = $2 }
        file == 2 && section == "[dynamic elliptic]" && /^windows_held:/ { mjw_held = $2 }
        file == 3 && $1 == "1" && NF >= 8 { sim[++n] = $3; held[n] = $4; if ($NF != "0") errors++ }
        END {
            if (n != windows || mj == "" || mjw == "" || stiff == "" || cycle == "") { print "through the API: the load run gave " n " of " windows " windows" > "/dev/stderr"; exit 1 }
            if (errors) { print "through the API: " errors " windows had errors" > "/dev/stderr"; exit 1 }
            if (mjw_held != "yes") { print "MuJoCo dropped the stick during its timed windows: its windowed figure is of another workload" > "/dev/stderr"; exit 1 }
            steps = median(sim, n) / 0.005
            how = (mode == "step") ? "a Step a behavior" : "a StepSequence a cycle"
            printf "through the API, %s (one client, %d windows of %g s, median): %.0f steps/s, held %s %% of the simulated time\n", how, n, window_s, steps, median(held, n)
            printf "through the API, %s/the same cycle in process (%.0f steps/s): %.2f\n", how, cycle, steps / cycle
            printf "through the API, %s/MuJoCo stiff arm, elliptic, impratio 10: grasping %.2f\n", how, steps / stiff
            printf "through the API, %s/MuJoCo dynamic arm, elliptic, impratio 10: grasping %.2f\n", how, steps / mj
            printf "through the API, %s/MuJoCo dynamic arm, elliptic, impratio 10, timed over the same windows (%.0f steps/s): grasping %.2f\n", how, mjw, steps / mjw
        }
    ' "$tmp/rapier.txt" "$tmp/mujoco.txt" "$tmp/api-$mode.txt" | tee -a "$tmp/table-$round.txt"
    done
fi
echo
done

# --- Over the rounds -------------------------------------------------------------
if [ "$rounds" -gt 1 ]; then
    for arm in stiff dynamic; do
    tables | grep "^ours/MuJoCo $arm arm, elliptic" | awk -v arm="$arm" "$median_awk"'
        { idle[NR] = $(NF - 2); grasp[NR] = $NF }
        END {
            printf "ours/MuJoCo %s arm, elliptic over %d rounds, grasping:", arm, NR
            for (i = 1; i <= NR; i++) printf " %s", grasp[i]
            printf "   median %.2f\n", median(grasp, NR)
            printf "ours/MuJoCo %s arm, elliptic over %d rounds, idle:    ", arm, NR
            for (i = 1; i <= NR; i++) printf " %s", idle[i]
            printf "   median %.2f\n", median(idle, NR)
        }'
    done
    if [ "$api" = 1 ]; then
        for what in "a Step a behavior/MuJoCo stiff arm, elliptic, impratio 10:" "a Step a behavior/MuJoCo dynamic arm, elliptic, impratio 10:" \
            "a Step a behavior/MuJoCo dynamic arm, elliptic, impratio 10, timed" \
            "a StepSequence a cycle/MuJoCo stiff arm, elliptic, impratio 10:" "a StepSequence a cycle/MuJoCo dynamic arm, elliptic, impratio 10:" \
            "a StepSequence a cycle/MuJoCo dynamic arm, elliptic, impratio 10, timed"; do
        how="${what%:}"
        how="${how/, timed/, timed over the same windows}"
        tables | grep -F "through the API, $what" | awk -v how="$how" "$median_awk"'
            { r[NR] = $NF }
            END {
                printf "through the API, %s, over %d rounds, grasping:", how, NR
                for (i = 1; i <= NR; i++) printf " %s", r[i]
                printf "   median %.2f\n", median(r, NR)
            }'
        done
    fi
fi
