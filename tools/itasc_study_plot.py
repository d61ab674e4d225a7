#!/usr/bin/env python3
"""The figure of an `itasc study`: success rate against prior scale, one line per estimator.

Usage:  /usr/bin/python3 tools/itasc_study_plot.py DIR

Reads DIR/study.json and writes DIR/study_<task name>.png (printing its path): success rate
(solid) and runs ended held (dotted, same colour) against the prior scale K, one line per
estimator configuration; the title names the task, the geometry and the number of runs per
point. Only matplotlib (Agg) is used. Exit status: 0 on success, 2 when study.json is missing
or unreadable.
"""

import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    path = os.path.join(argv[1], "study.json")
    try:
        with open(path, encoding="utf-8") as f:
            study = json.load(f)
    except (OSError, ValueError) as e:
        print(f"itasc_study_plot: {path}: {e}", file=sys.stderr)
        return 2
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=110)
    for i, name in enumerate(study["estimators"]):
        rows = sorted((r for r in study["rows"] if r["estimator"] == name), key=lambda r: r["prior_scale"])
        k = [r["prior_scale"] for r in rows]
        colour = f"C{i % 10}"
        ax.plot(k, [100 * r["success_rate"] for r in rows], "o-", color=colour, label=f"{name}: success")
        ax.plot(k, [100 * r["ended_held_rate"] for r in rows], "x:", color=colour, label=f"{name}: ended held")
    ax.set_xlabel("prior scale K (initial estimate drawn from N(truth, (K sigma)^2))")
    ax.set_ylabel("% of runs")
    ax.set_ylim(-3, 103)
    ax.grid(True, alpha=0.3)
    ax.set_title(f"{study['task_name']}: geometry {study['geometry']}, {study['runs']} runs per point "
                 f"(seeds {study['seeds'][0]}..{study['seeds'][1]})", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    out = os.path.join(argv[1], f"study_{study['task_name']}.png")
    fig.savefig(out)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
