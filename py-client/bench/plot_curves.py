"""Learning curves from benchmark results: reward per behavior against simulated minutes.

Reads ``<dir>/<agent>/<object>.json`` written by ``python -m
binding_affordances.benchmark ... --curves`` and draws, per object, each
agent's mean reward per behavior in 1-minute bins with its spread over runs
(the 10th to 90th percentile band), into ``<dir>/curves.png``. Needs
matplotlib (``pip install './py-client[rl]'``).

    python py-client/bench/plot_curves.py docs/results/rl
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def load(root: Path) -> dict[str, dict[str, list[list[tuple[float, float]]]]]:
    """object -> agent label -> each run's curve."""
    out: dict[str, dict[str, list[list[tuple[float, float]]]]] = {}
    for path in sorted(root.glob("**/*.json")):
        data = json.loads(path.read_text())
        if "scores" not in data:
            continue
        label = str(path.parent.relative_to(root))
        for s in data["scores"]:
            if "curve" in s:
                out.setdefault(s["object"], {}).setdefault(label, []).append(
                    [tuple(p) for p in s["curve"]]
                )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", type=Path)
    args = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves = load(args.dir)
    if not curves:
        ap.error(f"{args.dir}: no benchmark results with curves (run the benchmark with --curves)")
    objects = sorted(curves)
    fig, axes = plt.subplots(len(objects), 1, figsize=(9, 2.6 * len(objects)), squeeze=False)
    for ax, obj in zip(axes[:, 0], objects):
        for label, runs in sorted(curves[obj].items()):
            end = max(t for run in runs for t, _ in run)
            grid = np.arange(1.0, end + 1e-9, 1.0)
            table = np.full((len(runs), len(grid)), np.nan)
            for i, run in enumerate(runs):
                by_t = dict(run)
                for j, t in enumerate(grid):
                    if t in by_t:
                        table[i, j] = by_t[t]
            mean = np.nanmean(table, axis=0)
            lo, hi = np.nanpercentile(table, 10, axis=0), np.nanpercentile(table, 90, axis=0)
            (line,) = ax.plot(grid, mean, label=f"{label} ({len(runs)} runs)")
            ax.fill_between(grid, lo, hi, color=line.get_color(), alpha=0.15)
        ax.set_title(obj)
        ax.set_xlabel("simulated minutes")
        ax.set_ylabel("reward per behavior")
        ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    path = args.dir / "curves.png"
    fig.savefig(path, dpi=110)
    print(path)


if __name__ == "__main__":
    main()
