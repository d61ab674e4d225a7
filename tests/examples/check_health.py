#!/usr/bin/env python3
"""Checks a run's per-feature health from its log.csv alone (docs/design.md "When a loop breaks").

  check_health.py RUN_DIR [--never-held] [--max-held-s S] [--feature F --reacquire-within S
                  --path-coord C --constraint K] [--nominal DIR --plane-constraints xa,ya
                  --rms-within 0.10] [--max-qdot-step V] [--expect-lost F] [--expect-served F]

--never-held            the `held` column is 0 in every cycle
--max-held-s S          the longest span held lasts at most S seconds
--feature F ...         each span in which feature F was not served ends at most S seconds after
                        its desired path came back in view: the first time after the loss at
                        which |yd_K| (constraint K on coordinate C of F), having gone beyond |C|
                        of the true spot at the last cycle it existed before the loss (the
                        silhouette as it was met), is again below it, on the same side
--nominal DIR ...       the true-spot RMS after 1 s of the listed constraints (yd against the
                        true spot's surface coordinate) lies within the fraction --rms-within, or
                        within --rms-abs metres, of the same in the nominal run's log DIR/log.csv
--max-qdot-step V       no joint's qdot changes by more than V (rad/s) from one cycle to the next
                        (from --qdot-step-after T s on)
--estimate-held T0:T1:U1,U2 the estimates of U1, U2 keep their value from T0 to T1 (a sensor
                        occluded: no reading, no update) to 1e-12, and their sigma does not shrink
--expect-lost F         feature F was not served in at least one cycle
--expect-served F       feature F was served (ok or degraded) in every cycle
"""
import argparse
import csv
import math
import sys

SERVED = ("ok", "degraded")


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head = rows[0]
    return head, rows[1:]


def column(head, rows, name, conv=float):
    if name not in head:
        sys.exit(f"check_health: {name}: no such column")
    i = head.index(name)
    out = []
    for r in rows:
        v = r[i]
        out.append(conv(v) if v != "" else (math.nan if conv is float else v))
    return out


def spans(flags, t):
    """[(i0, i1)] index ranges where flags is true (i1 exclusive)."""
    out, start = [], None
    for i, f in enumerate(flags):
        if f and start is None:
            start = i
        elif not f and start is not None:
            out.append((start, i))
            start = None
    if start is not None:
        out.append((start, len(flags)))
    return out


def rms_after(head, rows, constraint, feature, coord, after=1.0):
    t = column(head, rows, "t")
    yd = column(head, rows, "yd_" + constraint)
    s = column(head, rows, f"spotsurf_{feature}_{coord}")
    e = [(a - b) ** 2 for ti, a, b in zip(t, yd, s) if ti >= after and math.isfinite(b)]
    return math.sqrt(sum(e) / len(e)) if e else math.nan


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run")
    ap.add_argument("--never-held", action="store_true")
    ap.add_argument("--max-held-s", type=float)
    ap.add_argument("--feature")
    ap.add_argument("--reacquire-within", type=float)
    ap.add_argument("--path-coord")
    ap.add_argument("--constraint")
    ap.add_argument("--nominal")
    ap.add_argument("--plane-constraints", default="")
    ap.add_argument("--plane-feature", default="a")
    ap.add_argument("--rms-within", type=float, default=0.10)
    ap.add_argument("--rms-abs", type=float, default=0.0)
    ap.add_argument("--max-qdot-step", type=float)
    ap.add_argument("--qdot-step-after", type=float, default=0.0)
    ap.add_argument("--expect-lost", action="append", default=[])
    ap.add_argument("--estimate-held")
    ap.add_argument("--expect-served", action="append", default=[])
    a = ap.parse_args()
    head, rows = read(a.run + "/log.csv")
    t = column(head, rows, "t")
    dt = t[1] - t[0]
    bad = []

    held = column(head, rows, "held")
    held_spans = spans([h != 0 for h in held], t)
    if a.never_held and held_spans:
        bad.append(f"the robot held in {sum(j - i for i, j in held_spans)} cycles, first at t = {t[held_spans[0][0]]:.3f} s")
    if a.max_held_s is not None:
        longest = max([(j - i) * dt for i, j in held_spans], default=0.0)
        if longest > a.max_held_s + 1e-9:
            bad.append(f"the longest hold lasts {longest:.3f} s > {a.max_held_s} s")
        print(f"check_health: longest hold {longest:.3f} s ({len(held_spans)} holds)")

    for f in a.expect_lost:
        h = column(head, rows, "health_" + f, str)
        if all(x in SERVED for x in h):
            bad.append(f"feature {f} was never lost")
    for f in a.expect_served:
        h = column(head, rows, "health_" + f, str)
        n = sum(x not in SERVED for x in h)
        if n:
            bad.append(f"feature {f} was not served in {n} cycles")

    if a.feature:
        f, c, k = a.feature, a.path_coord, a.constraint
        h = column(head, rows, "health_" + f, str)
        yd = column(head, rows, "yd_" + k)
        s = column(head, rows, f"spotsurf_{f}_{c}")
        lost = spans([x not in SERVED for x in h], t)
        worst = 0.0
        for i0, i1 in lost:
            # The silhouette as it was met: the true spot at the last cycle it existed before the loss.
            edge = next((s[i] for i in range(i0 - 1, -1, -1) if math.isfinite(s[i])), math.nan)
            if not math.isfinite(edge):
                bad.append(f"feature {f}: lost at t = {t[i0]:.3f} s with no true spot before")
                continue
            # The path goes on beyond the silhouette, then comes back within it.
            out = next((i for i in range(i0, len(t)) if abs(yd[i]) >= abs(edge) and yd[i] * edge >= 0), i0)
            back = next((i for i in range(out, len(t)) if abs(yd[i]) < abs(edge) and yd[i] * edge >= 0), None)
            if back is None:  # the path never came back in view before the run ended
                continue
            late = (i1 - back) * dt if i1 > back else 0.0
            worst = max(worst, late)
            if i1 == len(t) and late > 0:
                bad.append(f"feature {f}: lost at t = {t[i0]:.3f} s, path back in view at {t[back]:.3f} s, never re-acquired")
            elif late > a.reacquire_within + 1e-9:
                bad.append(f"feature {f}: lost at t = {t[i0]:.3f} s, path back in view at {t[back]:.3f} s, "
                           f"re-acquired {late:.3f} s later (> {a.reacquire_within} s)")
        print(f"check_health: feature {f} lost {len(lost)} times; latest re-acquisition "
              f"{worst:.3f} s after its path came back in view")
        if not lost:
            bad.append(f"feature {f} was never lost: the scenario does not test re-acquisition")

    if a.nominal:
        nh, nr = read(a.nominal + "/log.csv")
        for k in a.plane_constraints.split(","):
            coord = {"xa": "x", "ya": "y"}.get(k, k[:-1])
            got = rms_after(head, rows, k, a.plane_feature, coord)
            ref = rms_after(nh, nr, k, a.plane_feature, coord)
            print(f"check_health: {k} true-spot RMS after 1 s {got:.3e} m (nominal {ref:.3e} m)")
            if not (got <= ref * (1 + a.rms_within) or got <= ref + a.rms_abs):
                bad.append(f"{k}: true-spot RMS {got:.3e} m exceeds the nominal {ref:.3e} m by more than "
                           f"{a.rms_within:.0%} and by more than {a.rms_abs:.1e} m")

    if a.max_qdot_step is not None:
        qd = [n for n in head if n.startswith("qdot_")]
        cols = [column(head, rows, n) for n in qd]
        worst, where = 0.0, None
        for c, name in zip(cols, qd):
            for i in range(1, len(c)):
                if t[i] < a.qdot_step_after:
                    continue
                d = abs(c[i] - c[i - 1])
                if d > worst:
                    worst, where = d, (name, t[i])
        print(f"check_health: largest qdot step {worst:.4f} rad/s per cycle ({where[0]} at t = {where[1]:.3f} s)")
        if worst > a.max_qdot_step:
            bad.append(f"qdot step {worst:.4f} rad/s per cycle > {a.max_qdot_step} ({where[0]} at t = {where[1]:.3f} s)")

    if a.estimate_held:
        t0, t1, names = a.estimate_held.split(":")
        idx = [i for i, ti in enumerate(t) if float(t0) <= ti <= float(t1)]
        for u in names.split(","):
            est = column(head, rows, "est_" + u)
            sig = column(head, rows, "sigma_" + u)
            drift = max(abs(est[i] - est[idx[0]]) for i in idx)
            shrink = max(sig[i - 1] - sig[i] for i in idx[1:])
            print(f"check_health: {u} from {t0} to {t1} s: estimate moved {drift:.3e}, sigma {sig[idx[0]]:.3e} -> {sig[idx[-1]]:.3e}")
            if drift > 1e-12:
                bad.append(f"{u}: the estimate moved by {drift:.3e} while its readings were missing")
            if shrink > 0:
                bad.append(f"{u}: sigma shrank by {shrink:.3e} while its readings were missing")

    for b in bad:
        print("check_health: FAIL:", b)
    if bad:
        sys.exit(1)
    print("check_health: ok")


if __name__ == "__main__":
    main()
