#!/usr/bin/env bash
# The baselines of docs/results/rl/, scored by the benchmark's protocol
# (docs/benchmark.md): the random agent, tabular Q-learning and the
# babbler's three strategies over 30 runs per object at the paper's 30
# simulated minutes; Stable-Baselines3 PPO and DQN (MlpPolicy, default
# hyperparameters) over 5 seeds at 30 and at 300 simulated minutes; the
# learning curves. Needs the rl extra in the Python used:
#   pip install './py-client[rl]'
# Usage: bash docs/studies/rl.sh [PYTHON] [OUT] [JOBS]
set -euo pipefail
cd "$(dirname "$0")/../.."
PY=${1:-.venv/bin/python}
OUT=${2:-docs/results/rl}
JOBS=${3:-2}
OBJECTS=(stick spindle mallet dumbbell beam h-frame pi-frame)

jobs_list() {
  for agent in random q-learning babbler-random babbler-prerequisite babbler-progress; do
    for obj in "${OBJECTS[@]}"; do
      echo "--agent $agent --objects $obj --runs 30 --out $OUT/30-min --curves"
    done
  done
  for agent in ppo dqn; do
    for obj in "${OBJECTS[@]}"; do
      echo "--agent $agent --objects $obj --runs 5 --out $OUT/30-min --curves"
      echo "--agent $agent --objects $obj --runs 5 --budget-minutes 300 --out $OUT/300-min --curves"
    done
  done
}

# One process per (agent, object), JOBS at a time; each writes its own
# <out>/<agent>/<object>.json.
jobs_list | xargs -P "$JOBS" -L 1 "$PY" -m binding_affordances.benchmark
for budget in 30-min 300-min; do
  "$PY" -m binding_affordances.benchmark --report "$OUT/$budget"
  "$PY" py-client/bench/plot_curves.py "$OUT/$budget"
done
