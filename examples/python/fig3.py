#!/usr/bin/env python3
"""The paper's simulation (Fig. 3) from Python: run it, plot the estimates with +-2 sigma.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/fig3.py --out out/fig3_py.png

Two lasers on a PUMA 560 trace Lissajous paths on a plane and a barrel while an extended Kalman
filter estimates the plane's height h_a and tilt alpha_a, beta_a and the barrel's position
xu_b, yu_b from the laser distances. The same run as `itasc run examples/fig3_plane_barrel.yaml
--seed 7`.
"""
import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import itasc

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default=str(ROOT / "examples/fig3_plane_barrel.yaml"))
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--out", default="fig3_estimates.png", help="the figure (PNG)")
    a = ap.parse_args()

    task = itasc.load_task(a.task)
    log = itasc.Simulator(task, seed=a.seed).run()  # the GIL is released while it runs
    t = log["t"]
    names = task.estimated_names
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 1.9 * len(names)), sharex=True)
    for ax, u in zip(np.atleast_1d(axes), names):
        angle = log.summary["estimation"][u]["unit"] == "rad"
        k, unit = (180 / np.pi, "deg") if angle else (1.0, "m")
        est, sigma, true = log["est_" + u] * k, log["sigma_" + u] * k, log["true_" + u] * k
        ax.fill_between(t, est - 2 * sigma, est + 2 * sigma, color="C0", alpha=0.25, lw=0, label="±2σ")
        ax.plot(t, est, "C0", lw=1, label="estimate")
        ax.plot(t, true, "k--", lw=1, label="true")
        ax.set_ylabel(f"{u} ({unit})")
        shown = np.concatenate([est[t >= 0.5], true])  # the first half second: the prior's spread
        lo, hi = np.nanmin(shown), np.nanmax(shown)
        pad = 0.15 * (hi - lo) + 1e-6 * k
        ax.set_ylim(lo - pad, hi + pad)
    np.atleast_1d(axes)[0].legend(loc="upper right", ncol=3, fontsize=8)
    np.atleast_1d(axes)[-1].set_xlabel("t (s)")
    fig.suptitle(f"{task.name}, seed {a.seed}: estimates from the laser distances")
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    for u in names:
        e = log.summary["estimation"][u]
        print(f"{u:8s} initial {e['initial']: .5f}  final {e['final']: .5f}  true {e['true_final']: .5f}  "
              f"converged at {e['converged_at_s'] if e['converged_at_s'] is not None else 'never'} s")
    print(f"fig3.py: {len(log)} cycles, figure in {a.out}")


if __name__ == "__main__":
    main()
