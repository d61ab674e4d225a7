#!/usr/bin/env python3
"""Plot the log of an `itasc run` in the manner of Fig. 3 and Fig. 4 of the laser tracing paper.

Usage:  /usr/bin/python3 tools/itasc_plot.py DIR

Reads DIR/log.csv (required) and DIR/summary.json (optional) and writes PNG figures into DIR,
printing the path of each figure written, one per line:

  estimates.png         estimate and true value of every estimated uncertainty coordinate,
                        with the ±2σ band (Fig. 3); convergence time from summary.json
  estimate_errors.png   estimate − true with ±2σ and the convergence tolerance, full run and
                        zoomed on the converged part; NEES below when logged
  laser_distances.png   the laser distance readings z_<m> (gaps where the beam missed)
  paths.png             the traced path on the true surface per laser feature: the plane in
                        x-y, the barrel unrolled (alpha, x); desired dashed, actual solid (Fig. 4)
  tracking_errors.png   |yd − y| per constraint, and |yd − true spot| on the true surface
  joints.png            q and qdot per joint
  top_view.png          world x-y view of the laser spots (when there is a barrel feature)

A figure is skipped when its columns are absent; a figure of that list left in DIR by an earlier
run and not written now is removed (with a note), so that every figure in DIR is of this log.
Only numpy and matplotlib (Agg) are used.
Exit status: 0 on success, 2 when DIR/log.csv is missing or unreadable, 1 when it has no rows.
"""

import argparse
import csv
import json
import math
import os
import sys
import warnings

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DPI = 110
MAX_POINTS = 4000
ANGLE_NAMES = ("alpha", "beta", "gamma", "phi", "theta", "psi", "yaw", "pitch", "roll")

warnings.filterwarnings("ignore", category=RuntimeWarning)  # all-NaN slices and the like
warnings.filterwarnings("ignore", category=UserWarning)     # e.g. log axes without data


# --------------------------------------------------------------------------------------------
# reading

def read_log(path):
    """Returns (names, dict name -> float array). Empty or non-numeric fields become NaN."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            return [], {}
        header = [h.strip() for h in header]
        ncol = len(header)
        rows = []
        for row in reader:
            if not row or all(not c.strip() for c in row):
                continue
            vals = []
            for c in row[:ncol]:
                c = c.strip()
                if not c:
                    vals.append(math.nan)
                    continue
                try:
                    vals.append(float(c))
                except ValueError:
                    vals.append(math.nan)
            if len(vals) < ncol:
                vals.extend([math.nan] * (ncol - len(vals)))
            rows.append(vals)
    data = np.array(rows, dtype=float).reshape(len(rows), ncol)
    cols = {}
    names = []
    for i, h in enumerate(header):
        if h in cols:  # duplicate header: keep the first
            continue
        cols[h] = data[:, i]
        names.append(h)
    return names, cols


def read_summary(path):
    if not os.path.exists(path):
        return {}
    try:
        with open(path) as f:
            s = json.load(f)
        return s if isinstance(s, dict) else {}
    except (OSError, ValueError) as e:
        print(f"itasc_plot: warning: cannot read {path}: {e}; continuing without it", file=sys.stderr)
        return {}


def dget(d, *keys, default=None):
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return default
        d = d[k]
    return d


def finite_float(v):
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


# --------------------------------------------------------------------------------------------
# column layout

class Layout:
    def __init__(self, names, cols, summary):
        self.names = names
        self.cols = cols
        self.summary = summary
        self.n = len(next(iter(cols.values()))) if cols else 0

        def suffixes(prefix, exclude=()):
            return [c[len(prefix):] for c in names
                    if c.startswith(prefix) and len(c) > len(prefix)
                    and not any(c.startswith(e) for e in exclude)]

        self.joints = list(dict.fromkeys(suffixes("q_") + suffixes("qdot_")))
        self.constraints = list(dict.fromkeys(suffixes("y_") + suffixes("yd_")))
        self.measurements = suffixes("z_")
        self.uncertainty = list(dict.fromkeys(suffixes("est_") + suffixes("sigma_") + suffixes("true_")))

        # laser features: spot_<f>_x|y|z and spotsurf_<f>_<c1>|<c2>
        self.spot_features = []
        for c in names:
            if c.startswith("spot_") and c[-2:] in ("_x", "_y", "_z") and len(c) > 7:
                f = c[5:-2]
                if f not in self.spot_features:
                    self.spot_features.append(f)
        self.surf = {}  # feature -> [c1, c2]
        for c in names:
            if not c.startswith("spotsurf_"):
                continue
            rest = c[len("spotsurf_"):]
            f = None
            for sf in sorted(self.spot_features, key=len, reverse=True):
                if rest.startswith(sf + "_") and len(rest) > len(sf) + 1:
                    f = sf
                    break
            if f is None:
                if "_" not in rest:
                    continue
                f = rest.rsplit("_", 1)[0]
            coord = rest[len(f) + 1:]
            self.surf.setdefault(f, [])
            if coord not in self.surf[f]:
                self.surf[f].append(coord)
        self.outputs = self._constraint_outputs()

    def col(self, name):
        return self.cols.get(name)

    def has_data(self, name):
        a = self.cols.get(name)
        return a is not None and np.isfinite(a).any()

    def feature_kind(self, f):
        cs = self.surf.get(f, [])
        if "alpha" in cs:
            return "cylinder"
        if "x" in cs and "y" in cs:
            return "plane"
        return "other"

    def _constraint_outputs(self):
        """constraint -> (feature, coordinate), from summary.json, else from the chif_ columns
        (y_<k> equals one chif_<f>_<c> column), else from the names (e.g. xa -> a.x)."""
        out = {}
        tracking = dget(self.summary, "tracking", default={})
        for k in self.constraints:
            o = dget(tracking, k, "output")
            if isinstance(o, str) and "." in o:
                f, c = o.rsplit(".", 1)
                out[k] = (f, c)
        missing = [k for k in self.constraints if k not in out]
        if not missing:
            return out
        chif = [c for c in self.names if c.startswith("chif_")]
        feats = sorted(set(self.spot_features) | set(self.surf), key=len, reverse=True)

        def split_chif(c):
            rest = c[len("chif_"):]
            for f in feats:
                if rest.startswith(f + "_") and len(rest) > len(f) + 1:
                    return f, rest[len(f) + 1:]
            return tuple(rest.rsplit("_", 1)) if "_" in rest else (rest, "")

        for k in missing:
            y = self.cols.get("y_" + k)
            if y is not None and np.isfinite(y).any():
                for c in chif:
                    v = self.cols[c]
                    m = np.isfinite(y) & np.isfinite(v)
                    if m.sum() == np.isfinite(y).sum() and m.any():
                        scale = max(1.0, float(np.nanmax(np.abs(y[m]))))
                        if float(np.max(np.abs(y[m] - v[m]))) <= 1e-9 * scale:
                            out[k] = split_chif(c)
                            break
            if k in out:
                continue
            for f in feats:  # name heuristics: xa, x_a, a_x, ax
                for c in ("x", "y", "alpha", "z", "phi", "theta", "psi"):
                    if k in (c + f, c + "_" + f, f + "_" + c, f + c):
                        out[k] = (f, c)
        return out


def is_angle_name(name):
    n = name.lower()
    return any(n.startswith(a) for a in ANGLE_NAMES)


def coord_is_angle(coord):
    return coord.lower() in ANGLE_NAMES or is_angle_name(coord)


# --------------------------------------------------------------------------------------------
# downsampling (keeps NaN gaps)

def envelope(t, y, max_points=MAX_POINTS):
    """Min/max decimation: per bucket its minimum and maximum in time order, and a NaN when
    the bucket holds missing samples, so spikes and gaps survive. At most ~max_points."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    n = len(y)
    if n <= max_points:
        return t, y
    nbuckets = max(1, max_points // 3)
    k = int(math.ceil(n / nbuckets))
    nb = int(math.ceil(n / k))
    pad = nb * k - n
    Y = np.concatenate([y, np.full(pad, np.nan)]).reshape(nb, k)
    T = np.concatenate([t, np.full(pad, t[-1])]).reshape(nb, k)
    valid = np.concatenate([np.ones(n, bool), np.zeros(pad, bool)]).reshape(nb, k)
    fin = np.isfinite(Y)
    anyfin = fin.any(axis=1)
    gap = (~fin & valid).any(axis=1)
    imin = np.argmin(np.where(fin, Y, np.inf), axis=1)
    imax = np.argmax(np.where(fin, Y, -np.inf), axis=1)
    i1 = np.minimum(imin, imax)
    i2 = np.maximum(imin, imax)
    r = np.arange(nb)
    tt = np.stack([T[r, i1], T[r, i2], T[r, i2]], axis=1)
    yy = np.stack([Y[r, i1], Y[r, i2], np.full(nb, np.nan)], axis=1)
    keep = np.stack([np.ones(nb, bool), anyfin, anyfin & gap], axis=1)
    tt[~anyfin, 0] = T[~anyfin, 0]
    yy[~anyfin, 0] = np.nan
    return tt[keep], yy[keep]


def stride(n, max_points=MAX_POINTS):
    """Bucket size for jointly decimating several series (paths, bands)."""
    return max(1, int(math.ceil(n / max_points)))


def take(a, k):
    """Every k-th sample; NaN for a bucket that holds a NaN (keeps gaps)."""
    a = np.asarray(a, float)
    if k <= 1:
        return a
    n = len(a)
    nb = int(math.ceil(n / k))
    pad = nb * k - n
    A = np.concatenate([a, np.full(pad, a[-1] if n else np.nan)]).reshape(nb, k)
    out = A[:, 0].copy()
    out[~np.isfinite(A).all(axis=1)] = np.nan
    return out


# --------------------------------------------------------------------------------------------
# helpers

def nanrange(*arrays):
    vals = [np.asarray(a, float)[np.isfinite(a)] for a in arrays if a is not None]
    vals = [v for v in vals if v.size]
    if not vals:
        return None
    v = np.concatenate(vals)
    return float(v.min()), float(v.max())


def padded_limits(lo, hi, min_span, frac=0.12):
    span = hi - lo
    if span < min_span:
        mid = 0.5 * (lo + hi)
        lo, hi = mid - 0.5 * min_span, mid + 0.5 * min_span
        span = min_span
    return lo - frac * span, hi + frac * span


def plot_series(ax, t, y, **kw):
    """Line plot with envelope decimation; markers when there are only a few samples."""
    tt, yy = envelope(t, y)
    nfin = int(np.isfinite(y).sum())
    if nfin < 50:
        kw.setdefault("marker", "o")
        kw.setdefault("markersize", 3)
    return ax.plot(tt, yy, **kw)


def finish(fig, path, written):
    try:
        fig.tight_layout()
    except Exception:  # noqa: BLE001 - tight layout is cosmetic
        pass
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    written.append(path)


def legend(ax, **kw):
    h, l = ax.get_legend_handles_labels()
    if h:
        ax.legend(fontsize="small", **kw)


def set_log_if_positive(ax, arrays):
    if any(np.any(np.asarray(a)[np.isfinite(a)] > 0) for a in arrays):
        ax.set_yscale("log")
        return True
    return False


def health_spans(ax, t, health, label=True):
    """Shades the periods with health 1 (degraded, orange) and 2 (failed, red)."""
    if health is None or not np.isfinite(health).any() or np.nanmax(health) < 1:
        return
    for level, color, name in ((1, "orange", "degraded"), (2, "red", "failed")):
        m = np.nan_to_num(health, nan=0.0) == level
        if not m.any():
            continue
        d = np.diff(np.concatenate([[0], m.astype(int), [0]]))
        starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1
        if len(starts) > 200:  # too many to draw one by one: merge over short holes
            keep_s, keep_e = [starts[0]], []
            dtt = (t[-1] - t[0]) / 400.0 if len(t) > 1 else 0.0
            for s, e_prev in zip(starts[1:], ends[:-1]):
                if t[s] - t[e_prev] > dtt:
                    keep_e.append(e_prev)
                    keep_s.append(s)
            keep_e.append(ends[-1])
            starts, ends = np.array(keep_s), np.array(keep_e)
        first = True
        for s, e in zip(starts, ends):
            ax.axvspan(t[s], t[e] if e > s else t[s] + 1e-9, color=color, alpha=0.15, lw=0,
                       label=f"health {name}" if (label and first) else None)
            first = False


# --------------------------------------------------------------------------------------------
# figures

def estimated_coordinates(L):
    est = []
    for u in L.uncertainty:
        s = L.col("sigma_" + u)
        if s is not None and np.any(np.nan_to_num(s, nan=0.0) > 0) and L.col("est_" + u) is not None:
            est.append(u)
    listed = dget(L.summary, "estimation", default={})
    if isinstance(listed, dict):
        for u in listed:
            if u not in est and L.has_data("est_" + u) and L.col("sigma_" + u) is not None:
                print(f"itasc_plot: note: summary.json lists '{u}' as estimated but sigma_{u} is never > 0",
                      file=sys.stderr)
    return est


def unit_of(L, u):
    unit = dget(L.summary, "estimation", u, "unit")
    if unit in ("rad", "m"):
        return unit
    return "rad" if is_angle_name(u) else "m"


def fig_estimates(L, t, outdir, written):
    us = estimated_coordinates(L)
    if not us:
        return
    n = len(us)
    ncols = 1 if n <= 3 else 2
    nrows = int(math.ceil(n / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(7.0 * ncols, 2.6 * nrows + 0.6), squeeze=False,
                             sharex=True)
    k = stride(L.n)
    tk = take(t, k)
    for i, u in enumerate(us):
        ax = axes[i // ncols][i % ncols]
        unit = unit_of(L, u)
        scale, ulabel, min_span = (180.0 / math.pi, "deg", 0.2) if unit == "rad" else (1.0, "m", 2e-3)
        est = L.col("est_" + u) * scale
        sig = L.col("sigma_" + u) * scale
        tru = L.col("true_" + u)
        tru = tru * scale if tru is not None else None
        ek, sk = take(est, k), take(sig, k)
        if not np.isfinite(est).any():
            ax.text(0.5, 0.5, f"est_{u}: no values logged", transform=ax.transAxes, ha="center", color="C3")
        ax.fill_between(tk, ek - 2 * sk, ek + 2 * sk, color="C0", alpha=0.2, lw=0, label="estimate ± 2σ")
        plot_series(ax, t, est, color="C0", lw=1.2, label="estimate")
        if tru is not None and np.isfinite(tru).any():
            plot_series(ax, t, tru, color="k", lw=1.0, ls="--", label="true")
        rng = nanrange(est, tru)
        clipped = False
        if rng is not None:
            lo, hi = padded_limits(rng[0], rng[1], min_span, frac=0.25)
            ax.set_ylim(lo, hi)
            band_lo, band_hi = nanrange(est - 2 * sig), nanrange(est + 2 * sig)
            clipped = bool(band_lo and band_hi and (band_lo[0] < lo or band_hi[1] > hi))
        conv = finite_float(dget(L.summary, "estimation", u, "converged_at_s"))
        if conv is not None:
            ax.axvline(conv, color="C3", ls="--", lw=1.0, label=f"converged at {conv:.3g} s")
        elif isinstance(dget(L.summary, "estimation", u), dict):
            ax.plot([], [], " ", label="not converged (summary.json)")
        ax.set_title(u + ("  (initial 2σ band clipped)" if clipped else ""))
        ax.set_ylabel(f"{u} [{ulabel}]")
        ax.grid(True, alpha=0.4)
        legend(ax, loc="best")
    for j in range(n, nrows * ncols):
        axes[j // ncols][j % ncols].set_visible(False)
    for j in range(ncols):
        col_axes = [axes[r][j] for r in range(nrows) if axes[r][j].get_visible()]
        if col_axes:
            col_axes[-1].set_xlabel("t [s]")
            col_axes[-1].xaxis.set_tick_params(labelbottom=True)
    fig.suptitle("Estimates of the uncertainty coordinates (true value dashed, ±2σ shaded)")
    finish(fig, os.path.join(outdir, "estimates.png"), written)


def fig_estimate_errors(L, t, outdir, written):
    us = [u for u in estimated_coordinates(L) if L.has_data("true_" + u)]
    nees = L.col("nees")
    has_nees = nees is not None and np.isfinite(nees).any()
    if not us:
        return
    nrows = len(us) + (1 if has_nees else 0)
    fig, axes = plt.subplots(nrows, 2, figsize=(13.0, 2.4 * nrows + 0.6), squeeze=False)
    t_full = nanrange(t)
    zooms = []
    k = stride(L.n)
    tk = take(t, k)
    t_end = float(np.nanmax(t)) if np.isfinite(t).any() else 0.0
    for i, u in enumerate(us):
        unit = unit_of(L, u)
        scale, ulabel = (180.0 / math.pi, "deg") if unit == "rad" else (1000.0, "mm")
        err = (L.col("est_" + u) - L.col("true_" + u)) * scale
        sig = L.col("sigma_" + u) * scale
        tol = finite_float(dget(L.summary, "estimation", u, "tolerance"))
        tol = tol * scale if tol is not None else None
        conv = finite_float(dget(L.summary, "estimation", u, "converged_at_s"))
        sk = take(sig, k)
        if not np.isfinite(err).any():
            axes[i][0].text(0.5, 0.5, f"est_{u} − true_{u}: no values", transform=axes[i][0].transAxes,
                            ha="center", color="C3")
        # zoom window: after convergence if known, else the second half of the run
        t0 = t_full[0] if t_full is not None else 0.0
        t_zoom = conv if (conv is not None and t0 <= conv < t_end) else t0 + 0.5 * (t_end - t0)
        zooms.append(t_zoom)
        late = t >= t_zoom
        for j, ax in enumerate(axes[i]):
            ax.fill_between(tk, -2 * sk, 2 * sk, color="C0", alpha=0.2, lw=0, label="± 2σ")
            plot_series(ax, t, err, color="C0", lw=1.0, label="estimate − true")
            ax.axhline(0.0, color="k", lw=0.6)
            if tol is not None:
                ax.axhline(tol, color="C2", ls=":", lw=1.0, label=f"tolerance ±{tol:.3g} {ulabel}")
                ax.axhline(-tol, color="C2", ls=":", lw=1.0)
            if conv is not None:
                ax.axvline(conv, color="C3", ls="--", lw=1.0, label=f"converged at {conv:.3g} s")
            if j == 0:
                r = nanrange(err)
                lim = max(abs(r[0]), abs(r[1])) if r else 1.0
                ax.set_title(f"{u}: error, whole run")
                if t_full is not None and t_full[1] > t_full[0]:
                    ax.set_xlim(*t_full)
            else:
                r = nanrange(err[late], 2 * sig[late], -2 * sig[late]) if late.any() else None
                lim = max(abs(r[0]), abs(r[1])) if r else 1.0
                if tol is not None:
                    lim = max(lim, 1.5 * tol)
                ax.set_title(f"{u}: error, zoom (t ≥ {t_zoom:.3g} s)")
                if late.any():
                    ax.set_xlim(t_zoom, t_end if t_end > t_zoom else t_zoom + 1e-3)
            if not (lim > 0 and math.isfinite(lim)):
                lim = tol if tol else 1.0
            ax.set_ylim(-1.15 * lim, 1.15 * lim)
            ax.set_ylabel(f"Δ{u} [{ulabel}]")
            ax.grid(True, alpha=0.4)
            legend(ax, loc="best")
    if has_nees:
        dim = finite_float(dget(L.summary, "nees", "dimension"))
        for j, ax in enumerate(axes[-1]):
            plot_series(ax, t, nees, color="C4", lw=0.8, label="NEES")
            if j == 0 and t_full is not None and t_full[1] > t_full[0]:
                ax.set_xlim(*t_full)
            if j == 1 and zooms:
                tz = max(zooms)
                ax.set_xlim(tz, t_end if t_end > tz else tz + 1e-3)
            if dim is not None:
                ax.axhline(dim, color="k", ls="--", lw=1.0, label=f"expected mean = {dim:g}")
            set_log_if_positive(ax, [nees])
            ax.set_ylabel("NEES [-]")
            ax.set_title("normalised estimation error squared" + (f" (t ≥ {max(zooms):.3g} s)" if j else ""))
            ax.grid(True, which="both", alpha=0.4)
            legend(ax, loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle("Estimation errors (estimate − true) with ±2σ")
    finish(fig, os.path.join(outdir, "estimate_errors.png"), written)


def fig_laser_distances(L, t, outdir, written):
    ms = [m for m in L.measurements]
    if not ms:
        return
    fig, ax = plt.subplots(figsize=(10, 4.2))
    for i, m in enumerate(ms):
        z = L.col("z_" + m)
        nfin = int(np.isfinite(z).sum())
        miss = 100.0 * (1 - nfin / len(z)) if len(z) else 0.0
        label = f"z_{m} ({miss:.1f}% missed)" if nfin else f"z_{m} (no readings)"
        if nfin:
            plot_series(ax, t, z, color=f"C{i % 10}", lw=0.7, label=label)
        else:
            ax.plot([], [], color=f"C{i % 10}", label=label)
    health_spans(ax, t, L.col("health"))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("laser distance [m]")
    ax.set_title("Laser distance readings (gaps: beam missed)")
    ax.grid(True, alpha=0.4)
    legend(ax, loc="best")
    finish(fig, os.path.join(outdir, "laser_distances.png"), written)


def desired_for(L, f, c):
    for k, (ff, cc) in L.outputs.items():
        if ff == f and cc == c and L.has_data("yd_" + k):
            return L.col("yd_" + k), k
    return None, None


def fit_cylinder(L, f):
    """Fits p = c + x a + cos(alpha) u + sin(alpha) v to the logged true spot (world p, surface
    x, alpha): linear in c, a, u, v. Returns dict(R, centre, axis) or None if ill-posed."""
    names = ["spot_%s_x" % f, "spot_%s_y" % f, "spot_%s_z" % f, "spotsurf_%s_x" % f, "spotsurf_%s_alpha" % f]
    if not all(L.col(n) is not None for n in names):
        return None
    P = np.stack([L.col(n) for n in names[:3]], axis=1)
    x, al = L.col(names[3]), L.col(names[4])
    m = np.isfinite(P).all(axis=1) & np.isfinite(x) & np.isfinite(al)
    if m.sum() < 20:
        return None
    idx = np.flatnonzero(m)
    if len(idx) > 4000:
        idx = idx[:: int(math.ceil(len(idx) / 4000))]
    P, x, al = P[idx], x[idx], al[idx]
    A = np.stack([np.ones_like(x), x, np.cos(al), np.sin(al)], axis=1)
    try:
        sol, _, rank, sv = np.linalg.lstsq(A, P, rcond=None)
    except np.linalg.LinAlgError:
        return None
    if rank < 4 or sv[-1] < 1e-9 * sv[0]:
        return None
    c, a, u, v = sol
    res = P - A @ sol
    R = 0.5 * (np.linalg.norm(u) + np.linalg.norm(v))
    if not (R > 0) or np.sqrt(np.mean(np.sum(res ** 2, axis=1))) > 1e-4 + 1e-3 * R:
        return None
    if abs(np.linalg.norm(u) - np.linalg.norm(v)) > 1e-2 * R or abs(np.dot(u, v)) > 1e-2 * R * R \
            or abs(np.linalg.norm(a) - 1) > 1e-2:
        return None
    return {"R": float(R), "centre": c, "axis": a / np.linalg.norm(a)}


def fig_paths(L, t, outdir, written, cyl_fits):
    feats = [f for f in L.surf if len(L.surf[f]) >= 2]
    if not feats:
        return
    n = len(feats)
    fig, axes = plt.subplots(1, n, figsize=(6.0 * n, 5.4), squeeze=False)
    k = stride(L.n)
    for i, f in enumerate(feats):
        ax = axes[0][i]
        kind = L.feature_kind(f)
        if kind == "cylinder":
            c1, c2 = "alpha", "x"   # horizontal: alpha [deg], vertical: x along the axis [m]
            sh, sv = 180.0 / math.pi, 1.0
            xlabel, ylabel = "α (around the axis) [deg]", "x (along the axis) [m]"
        elif kind == "plane":
            c1, c2 = "x", "y"
            sh, sv = 1.0, 1.0
            xlabel, ylabel = "x [m]", "y [m]"
        else:
            c1, c2 = L.surf[f][0], L.surf[f][1]
            sh = 180.0 / math.pi if coord_is_angle(c1) else 1.0
            sv = 180.0 / math.pi if coord_is_angle(c2) else 1.0
            xlabel = f"{c1} [{'deg' if sh != 1 else 'm'}]"
            ylabel = f"{c2} [{'deg' if sv != 1 else 'm'}]"
        h = L.col(f"spotsurf_{f}_{c1}") * sh
        v = L.col(f"spotsurf_{f}_{c2}") * sv
        dh, kh = desired_for(L, f, c1)
        dv, kv = desired_for(L, f, c2)
        if dh is not None and dv is not None:
            ax.plot(take(dh * sh, k), take(dv * sv, k), color="C1", ls="--", lw=1.3, zorder=3,
                    label=f"desired (yd_{kh}, yd_{kv})")
        hk, vk = take(h, k), take(v, k)
        ax.plot(hk, vk, color="C0", lw=1.0, label="actual true spot")
        fin = np.flatnonzero(np.isfinite(h) & np.isfinite(v))
        if fin.size:
            ax.plot(h[fin[0]], v[fin[0]], "o", color="C2", ms=7, label=f"start (t = {t[fin[0]]:.3g} s)")
            ax.plot(h[fin[-1]], v[fin[-1]], "s", color="C3", ms=6, mfc="none",
                    label=f"end (t = {t[fin[-1]]:.3g} s)")
        else:
            ax.text(0.5, 0.5, "no valid spot samples", transform=ax.transAxes, ha="center")
        if kind == "plane":
            ax.set_aspect("equal", adjustable="datalim")
            title = f"feature {f}: path on the plane"
        elif kind == "cylinder":
            title = f"feature {f}: path on the barrel (unrolled)"
            fit = cyl_fits.get(f)
            if fit is not None:
                R = fit["R"]
                sec = ax.secondary_xaxis("top", functions=(lambda a, R=R: a * math.pi / 180 * R * 1000,
                                                           lambda s, R=R: s / 1000 / R * 180 / math.pi))
                sec.set_xlabel(f"arc length R·α [mm]  (R = {R:.4g} m, fitted to the logged spot)")
        else:
            title = f"feature {f}: path ({c1}, {c2})"
        ax.set_title(title)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.4)
        legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
    fig.suptitle("Laser spot paths on the true surfaces (desired dashed, actual solid)")
    finish(fig, os.path.join(outdir, "paths.png"), written)


def fig_tracking_errors(L, t, outdir, written):
    ks = [k for k in L.constraints if L.col("y_" + k) is not None and L.col("yd_" + k) is not None]
    if not ks:
        return

    def is_ang(k):
        o = L.outputs.get(k)
        return coord_is_angle(o[1]) if o else is_angle_name(k)

    groups = [("length", [k for k in ks if not is_ang(k)], 1000.0, "mm"),
              ("angle", [k for k in ks if is_ang(k)], 1000.0, "mrad")]
    groups = [g for g in groups if g[1]]
    spot_rows = []
    for k in ks:
        o = L.outputs.get(k)
        if o and L.col(f"spotsurf_{o[0]}_{o[1]}") is not None:
            spot_rows.append(k)
    nrows = 2 if spot_rows else 1
    ncols = len(groups)
    fig, axes = plt.subplots(nrows, ncols, figsize=(7.0 * ncols, 3.6 * nrows + 0.4), squeeze=False,
                             sharex=True)
    transient = finite_float(dget(L.summary, "transient_s"))
    tr = nanrange(t)
    if transient is not None and (tr is None or not tr[0] < transient < tr[1]):
        transient = None  # outside the logged time: nothing to mark
    health = L.col("health")
    for j, (kind, members, scale, unit) in enumerate(groups):
        ax = axes[0][j]
        arrays = []
        for i, k in enumerate(members):
            e = np.abs(L.col("yd_" + k) - L.col("y_" + k)) * scale
            e[e == 0] = np.nan
            arrays.append(e)
            o = L.outputs.get(k)
            plot_series(ax, t, e, color=f"C{ks.index(k) % 10}", lw=0.8,
                        label=f"{k}" + (f" ({o[0]}.{o[1]})" if o else ""))
        ax.set_title(f"|yd − y| per constraint ({kind}s, model feature coordinates)")
        ax.set_ylabel(f"|error| [{unit}]")
        if not set_log_if_positive(ax, arrays):
            ax.text(0.5, 0.5, "no nonzero error", transform=ax.transAxes, ha="center")
        if nrows == 1:
            ax.set_xlabel("t [s]")
        if transient is not None:
            ax.axvline(transient, color="0.4", ls=":", lw=1.0, label=f"end of transient ({transient:g} s)")
        health_spans(ax, t, health)
        ax.grid(True, which="both", alpha=0.3)
        legend(ax, loc="best")
        if nrows == 2:
            ax = axes[1][j]
            arrays = []
            for k in members:
                if k not in spot_rows:
                    continue
                f, c = L.outputs[k]
                e = np.abs(L.col("yd_" + k) - L.col(f"spotsurf_{f}_{c}")) * scale
                e[e == 0] = np.nan
                arrays.append(e)
                plot_series(ax, t, e, color=f"C{ks.index(k) % 10}", lw=0.8, label=f"{k} (true {f}.{c})")
            ax.set_title(f"|yd − true spot| on the true surface ({kind}s)")
            ax.set_ylabel(f"|error| [{unit}]")
            ax.set_xlabel("t [s]")
            if not arrays:
                ax.text(0.5, 0.5, "no true-spot columns for these constraints", transform=ax.transAxes,
                        ha="center")
            elif not set_log_if_positive(ax, arrays):
                ax.text(0.5, 0.5, "no nonzero error", transform=ax.transAxes, ha="center")
            if transient is not None:
                ax.axvline(transient, color="0.4", ls=":", lw=1.0, label=f"end of transient ({transient:g} s)")
            health_spans(ax, t, health, label=False)
            ax.grid(True, which="both", alpha=0.3)
            legend(ax, loc="best")
    fig.suptitle("Tracking errors (log scale)")
    finish(fig, os.path.join(outdir, "tracking_errors.png"), written)


def fig_joints(L, t, outdir, written):
    js = L.joints
    if not js:
        return
    fig, axes = plt.subplots(2, 1, figsize=(10, 6.4), sharex=True)
    for i, j in enumerate(js):
        q, qd = L.col("q_" + j), L.col("qdot_" + j)
        if q is not None:
            plot_series(axes[0], t, q, color=f"C{i % 10}", lw=1.0, label=j)
        if qd is not None:
            plot_series(axes[1], t, qd, color=f"C{i % 10}", lw=0.8, label=j)
    axes[0].set_title("Joint positions q")
    axes[0].set_ylabel("q [rad] (m for prismatic)")
    axes[1].set_title("Joint velocities q̇")
    axes[1].set_ylabel("q̇ [rad/s] (m/s for prismatic)")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.4)
        legend(ax, loc="upper right", ncol=min(len(js), 4))
    finish(fig, os.path.join(outdir, "joints.png"), written)


def fig_top_view(L, t, outdir, written, cyl_fits):
    cyl = [f for f in L.surf if L.feature_kind(f) == "cylinder"]
    if not cyl:
        return
    feats = [f for f in L.spot_features if L.col(f"spot_{f}_x") is not None and L.col(f"spot_{f}_y") is not None]
    if not any(f in feats for f in cyl):
        return
    fig, ax = plt.subplots(figsize=(7.5, 6.5))
    k = stride(L.n)
    for i, f in enumerate(feats):
        x, y = L.col(f"spot_{f}_x"), L.col(f"spot_{f}_y")
        kind = L.feature_kind(f)
        fin = np.flatnonzero(np.isfinite(x) & np.isfinite(y))
        ax.plot(take(x, k), take(y, k), color=f"C{i % 10}", lw=1.0,
                label=f"spot {f} ({kind})" if fin.size else f"spot {f} ({kind}, no data)")
        if fin.size:
            ax.plot(x[fin[0]], y[fin[0]], "o", color=f"C{i % 10}", ms=6, mec="k",
                    label=f"start of {f}")
        fit = cyl_fits.get(f)
        if fit is not None and abs(fit["axis"][2]) > 0.999:  # vertical axis: a circle seen from above
            R, c = fit["R"], fit["centre"]
            ph = np.linspace(0, 2 * np.pi, 361)
            ax.plot(c[0] + R * np.cos(ph), c[1] + R * np.sin(ph), color="0.5", lw=1.0, ls="-.",
                    label=f"barrel {f}: true surface fitted to the spot (R = {R:.4g} m)")
            ax.plot(c[0], c[1], "+", color="0.5", ms=10, label=f"barrel {f} axis at ({c[0]:.4f}, {c[1]:.4f}) m")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("world x [m]")
    ax.set_ylabel("world y [m]")
    ax.set_title("Top view of the laser spots (world x-y)")
    ax.grid(True, alpha=0.4)
    legend(ax, loc="best")
    finish(fig, os.path.join(outdir, "top_view.png"), written)


# --------------------------------------------------------------------------------------------

# Every figure this script writes (the docstring's list).
FIGURES = ("estimates.png", "estimate_errors.png", "laser_distances.png", "paths.png", "tracking_errors.png",
           "joints.png", "top_view.png")


def main(argv=None):
    ap = argparse.ArgumentParser(description="Plot an `itasc run` output directory (log.csv, summary.json).")
    ap.add_argument("dir", metavar="DIR", help="directory holding log.csv and summary.json")
    args = ap.parse_args(argv)
    outdir = args.dir
    log_path = os.path.join(outdir, "log.csv")
    if not os.path.isfile(log_path):
        print(f"itasc_plot: error: {log_path} not found (run `itasc run TASK --out {outdir}` first)",
              file=sys.stderr)
        return 2
    try:
        names, cols = read_log(log_path)
    except (OSError, csv.Error, UnicodeDecodeError) as e:
        print(f"itasc_plot: error: cannot read {log_path}: {e}", file=sys.stderr)
        return 2
    if not names:
        print(f"itasc_plot: error: {log_path} is empty (no header)", file=sys.stderr)
        return 1
    nrows = len(cols[names[0]])
    if nrows == 0:
        print(f"itasc_plot: error: {log_path} has a header but no data rows", file=sys.stderr)
        return 1
    summary = read_summary(os.path.join(outdir, "summary.json"))
    L = Layout(names, cols, summary)
    if "t" in cols and np.isfinite(cols["t"]).any():
        t = cols["t"]
    else:
        dt = finite_float(summary.get("dt_s")) or 1.0
        print("itasc_plot: warning: no usable 't' column; using row index × dt", file=sys.stderr)
        t = np.arange(nrows) * dt

    cyl_fits = {}
    for f in L.surf:
        if L.feature_kind(f) == "cylinder":
            fit = fit_cylinder(L, f)
            if fit is not None:
                cyl_fits[f] = fit

    written = []
    for fn in (fig_estimates, fig_estimate_errors, fig_laser_distances):
        fn(L, t, outdir, written)
    fig_paths(L, t, outdir, written, cyl_fits)
    fig_tracking_errors(L, t, outdir, written)
    fig_joints(L, t, outdir, written)
    fig_top_view(L, t, outdir, written, cyl_fits)
    for p in written:
        print(p)
    for name in FIGURES:  # an earlier run's figure this log does not have
        p = os.path.join(outdir, name)
        if p not in written and os.path.isfile(p):
            os.remove(p)
            print(f"itasc_plot: note: removed {p}, an earlier run's (this log has no such figure)", file=sys.stderr)
    if not written:
        print("itasc_plot: note: no figure written (none of the expected columns present)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
