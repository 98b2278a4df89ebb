#!/usr/bin/env bash
# The exploration study: the three strategies (random, the paper's walk;
# prerequisite; progress) over the seven objects, 10 runs each of 30
# simulated minutes, seed 0 (run r has the seed of `learn --repeat`'s run r,
# so random's runs are docs/results/repeat-paper's); study.json, study.md,
# plots/ and every run's table into docs/results/study (the repository keeps
# the progress runs' tables; random's and prerequisite's are those of
# repeat-paper and repeat-prerequisite). About 17 minutes on
# 2 cores. Then the continuous-parameter runs: the seven, --repeat 10, into
# docs/results/repeat-continuous (about 6 minutes).
# Usage: bash docs/studies/strategies.sh   (OUT=dir REPEAT=n to change)
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-docs/results}
REPEAT=${REPEAT:-10}
CARGO_TARGET_DIR=/work/target-rel cargo build --release -q -p babbler --bin babbler
B=/work/target-rel/release/babbler
"$B" study --object all --strategies random,prerequisite,progress \
    --repeat "$REPEAT" --seed 0 --out "$OUT/study" > /dev/null
"$B" learn --object all --parameters continuous --repeat "$REPEAT" --seed 0 \
    --out "$OUT/repeat-continuous" > /dev/null
echo "written: $OUT/study/study.md, $OUT/repeat-continuous/report.md" >&2
