#!/usr/bin/env python3
"""itasc view on bad input, and itasc run --log-rate (tests/viewer/tests.cmake).

Usage: check_view_inputs.py ITASC TASK WORKDIR [--viewer-off]

From a short run of TASK: `itasc view` on a folder without a log, on a log cut short (mid-row
and at a row boundary), on a run without view data, gives exit code 2, a message that says
what is wrong, and writes nothing. With --viewer-off (a build without the viewer) it also
checks the message on a good run. Then --log-rate: one row per period in log.csv, the summary
over every cycle.
"""
import json
import os
import shutil
import subprocess
import sys

itasc, task, work = sys.argv[1:4]
viewer_off = "--viewer-off" in sys.argv
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def view(d):
    p = subprocess.run([itasc, "view", d], capture_output=True, text=True)
    return p.returncode, p.stderr.strip()


shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
good = os.path.join(work, "good")
subprocess.run([itasc, "run", task, "--out", good, "--duration", "2", "--quiet"], check=True)


def copy(name):
    d = os.path.join(work, name)
    shutil.copytree(good, d)
    return d


def expect_error(d, words, what):
    rc, err = view(d)
    written = [f for f in ("view.html", "view.html.partial") if os.path.exists(os.path.join(d, f))]
    check(rc == 2 and all(w in err for w in words) and not written,
          f"{what}: exit {rc}, '{err}', files written: {written or 'none'}")


empty = os.path.join(work, "empty")
os.makedirs(empty)
expect_error(empty, ["log.csv: no such file"], "a folder without a log")
expect_error(os.path.join(work, "absent"), ["no such directory"], "no folder")

d = copy("cut_mid_row")
with open(os.path.join(d, "log.csv"), "rb+") as f:
    f.truncate(os.path.getsize(os.path.join(d, "log.csv")) - 25)
expect_error(d, ["cut short"], "a log cut in the middle of a row")

d = copy("cut_at_row")
with open(os.path.join(d, "log.csv")) as f:
    lines = f.readlines()
with open(os.path.join(d, "log.csv"), "w") as f:
    f.writelines(lines[: len(lines) // 2])
expect_error(d, ["cut short", "no row at t ="], "a log cut at a row boundary")

d = copy("no_view_data")
os.remove(os.path.join(d, "view_frames.csv"))
expect_error(d, ["view_frames.csv: no such file", "no view data"], "a run without view data")

d = copy("cut_frames")
with open(os.path.join(d, "view_frames.csv"), "rb+") as f:
    f.truncate(os.path.getsize(os.path.join(d, "view_frames.csv")) - 7)
expect_error(d, ["cut short"], "view data cut short")

if viewer_off:
    expect_error(copy("viewer_off"), ["the viewer is not built", "ITASC_BUILD_VIEWER"], "a build without the viewer")
    out = os.path.join(work, "run_view_off")
    p = subprocess.run([itasc, "run", task, "--out", out, "--duration", "0.1", "--view"], capture_output=True, text=True)
    check(p.returncode == 2 and "the viewer is not built" in p.stderr and not os.path.exists(out),
          f"itasc run --view without the viewer: exit {p.returncode}, '{p.stderr.strip()}', nothing run or written")

# --log-rate: one row per period; the summary still over every cycle.
lr = os.path.join(work, "log_rate")
subprocess.run([itasc, "run", task, "--out", lr, "--duration", "2", "--log-rate", "50", "--quiet"], check=True)
with open(os.path.join(lr, "log.csv")) as f:
    rows = f.read().splitlines()[1:]
with open(os.path.join(lr, "summary.json")) as f:
    s = json.load(f)
ts = [float(r.split(",", 1)[0]) for r in rows]
check(len(rows) == 101 and s["cycles"] == 2001 and abs(ts[1] - 0.02) < 1e-12,
      f"--log-rate 50 over 2 s at dt 1 ms: {len(rows)} rows (101), summary over {s['cycles']} cycles (2001), t[1] = {ts[1]}")
with open(os.path.join(good, "summary.json")) as f:
    full = json.load(f)
check(s["tracking"] == full["tracking"] and s["estimation"] == full["estimation"],
      "the summary of the decimated run equals the full run's (tracking, estimation)")
with open(os.path.join(lr, "view_frames.csv")) as f:
    fr = [r.split(",", 1)[0] for r in f.read().splitlines()[1:]]
check(set(fr) <= set(r.split(",", 1)[0] for r in rows) and len(fr) == 101,
      f"view data at 50 Hz: every log row ({len(fr)} frames, all rows of log.csv)")
rc = subprocess.run([itasc, "run", task, "--out", os.path.join(work, "bad_rate"), "--log-rate", "0"],
                    capture_output=True, text=True)
check(rc.returncode == 2 and "--log-rate" in rc.stderr and not os.path.exists(os.path.join(work, "bad_rate")),
      f"--log-rate 0 refused: exit {rc.returncode}, '{rc.stderr.strip()}'")

if not viewer_off:
    # The view of a decimated log.
    rc, err = view(lr)
    check(rc == 0 and os.path.exists(os.path.join(lr, "view.html")), f"itasc view of the --log-rate 50 run: exit {rc} {err}")

    # Per-feature health columns (the loop-failure issue's health_<feature>) are read where present.
    import base64
    import re
    import struct
    d = copy("health_columns")
    with open(os.path.join(d, "log.csv")) as f:
        lines = f.read().splitlines()
    states = ["ok", "degraded", "dropped", "re-acquiring", "held"]
    out = [lines[0] + ",health_a,health_b"]
    for k, line in enumerate(lines[1:]):
        out.append(line + "," + states[k % 5] + "," + states[(k // 7) % 5])
    with open(os.path.join(d, "log.csv"), "w") as f:
        f.write("\n".join(out) + "\n")
    rc, err = view(d)
    with open(os.path.join(d, "view.html")) as f:
        html = f.read()
    data = json.loads(re.search(r'id="itasc-data">(.*?)</script>', html, re.S).group(1))
    h = data["channels"]["health"]
    codes = struct.unpack("<%df" % (data["frames"] * 2), base64.b64decode(h["data"]))
    t = struct.unpack("<%dd" % data["frames"], base64.b64decode(data["channels"]["t"]["data"]))
    rows = {float(line.split(",", 1)[0]): k for k, line in enumerate(lines[1:])}
    want = []
    for ti in t:
        k = rows[ti]
        want += [k % 5, (k // 7) % 5]
    check(rc == 0 and data["health_source"] == "log" and list(codes) == want,
          f"health_<feature> columns read: source {data['health_source']}, {data['frames']} frames, codes as logged: {list(codes) == want}")
    with open(os.path.join(d, "log.csv"), "w") as f:
        f.write("\n".join([out[0]] + [out[1].rsplit(",", 1)[0] + ",broken"] + out[2:]) + "\n")
    os.remove(os.path.join(d, "view.html"))
    expect_error(d, ["health_b = 'broken'", "expected ok, degraded, dropped, re-acquiring or held"], "a health column with an unknown state")

print("check_view_inputs: " + ("FAILED" if failures else "passed"))
sys.exit(1 if failures else 0)
