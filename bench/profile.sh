#!/usr/bin/env bash
# Where a physics step's time goes: `perf record` (Debian's linux-perf) over
# the world's steps example (idle, then holding the stick and the dumbbell),
# then the functions by their own share of the samples, and the shares summed
# by area (the multibody, the contact and joint solver, collision detection,
# this project's code).
#
#   bench/profile.sh             # writes perf.data into a temporary folder
#   bench/profile.sh --keep DIR  # keeps perf.data in DIR (for `perf report -i`)
#
# The release profile keeps debug line tables (`debug = 1` in Cargo.toml),
# so the symbols are named. CARGO_TARGET_DIR is honoured.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
command -v perf >/dev/null || { echo "perf is not installed (Debian: apt install linux-perf)" >&2; exit 1; }
out="$(mktemp -d)"
if [ "${1:-}" = "--keep" ]; then
    out="${2:?--keep needs a folder}"
    mkdir -p "$out"
else
    trap 'rm -rf "$out"' EXIT
fi

cargo build --release --quiet -p affordance-world --example steps
bin="${CARGO_TARGET_DIR:-$root/target}/release/examples/steps"
perf record -F 999 -g -o "$out/perf.data" "$bin" >"$out/steps.txt" 2>"$out/perf.log"
cat "$out/steps.txt"
echo
perf report -i "$out/perf.data" --no-children --sort symbol --stdio -g none 2>/dev/null \
    | grep -E '^ +[0-9.]+%' >"$out/self.txt" || true
echo "--- functions by self time (top 25) ---"
sed -n 1,25p "$out/self.txt" | sed -E 's/ +- +- +$//'
echo
echo "--- by area ---"
awk '
    {
        share = $1; sub(/%/, "", share)
        area = "other"
        if ($0 ~ /multibody|quadform|LU<|lu::/) area = "multibody (mass matrix, LU, kinematics)"
        else if ($0 ~ /solver|constraint|island/) area = "contact and joint solver"
        else if ($0 ~ /narrow_phase|broad_phase|parry|contact_manifold|query/) area = "collision detection"
        else if ($0 ~ /affordance_world/) area = "this project (motors, sensing, sampling)"
        else if ($0 ~ /libm|memcpy|memmove|malloc|free/) area = "libc and libm"
        sum[area] += share
    }
    END { for (a in sum) printf "%6.1f%%  %s\n", sum[a], a }' "$out/self.txt" | sort -rn
