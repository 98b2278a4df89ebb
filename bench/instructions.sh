#!/usr/bin/env bash
# Instructions per physics step, counted by valgrind (Debian: apt install
# valgrind), for the arm idle and holding the stick and the dumbbell: the
# world's held_steps example is run with 0 and with N steps after its set-up,
# and the difference is divided by N. Unlike a timing, the count does not
# depend on what else the machine is doing, so two builds can be compared on
# a noisy machine: give each build's held_steps binary with --bin.
#
#   bench/instructions.sh                      # builds held_steps (release)
#   bench/instructions.sh --steps 2000         # N (default 4000)
#   bench/instructions.sh --bin OLD --bin NEW  # one column per binary, and
#                                              # the ratio NEW/OLD
#
# CARGO_TARGET_DIR is honoured. About 10 s a case and binary.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
steps=4000
bins=()
while [ $# -gt 0 ]; do
    case "$1" in
        --steps)
            steps="${2:-}"
            shift 2 || { echo "--steps needs a count" >&2; exit 2; }
            ;;
        --bin)
            [ -f "${2:-}" ] && [ -x "${2:-}" ] || { echo "--bin needs an executable held_steps binary: got '${2:-}'" >&2; exit 2; }
            bins+=("$(cd "$(dirname "$2")" && pwd)/$(basename "$2")")
            shift 2
            ;;
        *) echo "unknown argument: $1 (usage: bench/instructions.sh [--steps N] [--bin PATH]...)" >&2; exit 2 ;;
    esac
done
case "$steps" in
    ''|*[!0-9]*|0*) echo "--steps must be a whole number from 1 to 10000000, without leading zeros: got '$steps'" >&2; exit 2 ;;
esac
[ "${#steps}" -le 8 ] && [ "$steps" -le 10000000 ] || { echo "--steps must be at most 10000000: got '$steps'" >&2; exit 2; }
cd "$root"
[ "${#bins[@]}" -le 2 ] || { echo "at most two --bin" >&2; exit 2; }
command -v valgrind >/dev/null || { echo "valgrind is not installed (Debian: apt install valgrind)" >&2; exit 1; }
if [ "${#bins[@]}" -eq 0 ]; then
    echo "building the world's held_steps example (release)..." >&2
    cargo build --release --quiet -p affordance-world --example held_steps
    bins=("${CARGO_TARGET_DIR:-$root/target}/release/examples/held_steps")
fi

# Instructions a run of `bin case n` executes; a run that fails (a panic, a
# dropped object) stops the script with what it said.
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
count() {
    if ! valgrind --tool=callgrind --callgrind-out-file=/dev/null "$1" "$2" "$3" >/dev/null 2>"$log"; then
        echo "$1 $2 $3 failed:" >&2
        grep -v '^==' "$log" >&2 || true
        exit 1
    fi
    sed -n 's/.*Collected : *\([0-9]*\).*/\1/p' "$log"
}

header="case"
for b in "${bins[@]}"; do header="$header | $b"; done
[ "${#bins[@]}" -eq 2 ] && header="$header | ratio (2nd / 1st)"
echo "instructions per physics step, over $steps steps"
echo
echo "| $header |"
echo "|$(printf -- '---|%.0s' $(seq 1 $(( ${#bins[@]} + 1 + (${#bins[@]} == 2 ? 1 : 0) ))))"
for case in idle stick dumbbell; do
    row="$case"
    per=()
    for b in "${bins[@]}"; do
        base=$(count "$b" "$case" 0)
        long=$(count "$b" "$case" "$steps")
        [ -n "$base" ] && [ -n "$long" ] || { echo "valgrind did not count $b $case" >&2; exit 1; }
        [ "$long" -gt "$base" ] || { echo "$b $case: no instructions counted for the steps" >&2; exit 1; }
        p=$(( (long - base) / steps ))
        per+=("$p")
        row="$row | $p"
    done
    if [ "${#bins[@]}" -eq 2 ]; then
        row="$row | $(awk -v a="${per[0]}" -v b="${per[1]}" 'BEGIN { printf "%.3f", b / a }')"
    fi
    echo "| $row |"
done
