#!/usr/bin/env python3
"""CTest of the CLI's messages and its run directory (found by a new user's trial).

Usage: check_cli_outputs.py ITASC SOURCE_DIR WORK_DIR {wrong_file|counts|held_spans|stale_outputs}

wrong_file:    `describe` of a task file and `check` of a URDF: exit 2, and which command reads
               the file; no such hint for a missing file or a real URDF error; an XML error
               without a place has no line:column of 0:0.
counts:        `batch --jobs 0`, `--jobs -1`, `--runs 0`, `--runs x`, `--runs 3000000000`,
               `study --runs 0`: exit 1, "must be an integer from 1 to 2147483647".
held_spans:    fault_unreachable with `on_loss: hold` on feature a: the robot holds from 4.819 s
               to the end; the warnings and summary.json end the open spans at the last row
               (16.000 s, not 16.001), and feature b, held with the robot, says robot_held.
settings:      `check` prints the settings a user sets that it used to leave out: on_loss,
               on_timeout, runtime's required and times, the estimator's monitors and start-up
               batch, and simulation.faults (with units).
stale_outputs: a directory that holds no run is not touched; in one that holds an earlier run,
               its view files and figures that this run does not write are removed (a note
               each, none with --quiet), a directory of such a name and other files stay; the
               CLI's list of figures is tools/itasc_plot.py's; --view with --no-view-data is
               refused.
"""

import json
import os
import shutil
import sys


sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cli_util import fail, run  # noqa: E402


def expect(rc_text, rc, *needles):
    got_rc, text = rc_text
    print(text)
    if got_rc != rc:
        fail(f"exit {got_rc}, expected {rc}")
    for n in needles:
        if n not in text:
            fail(f"'{n}' not in the output")


def wrong_file(itasc, src, work):
    task = os.path.join(src, "examples/laser_tracing_known.yaml")
    urdf = os.path.join(src, "models/puma560.urdf")
    expect(run([itasc, "describe", task]), 2, f"{task}: a task file (YAML), not a URDF",
           f"for a task file use itasc check {task}")
    expect(run([itasc, "check", urdf]), 2, f"{urdf}: a URDF (XML), not a task file", f"for a URDF use itasc describe {urdf}")
    # No hint where the file is missing or is what the command reads, with an error of its own.
    os.makedirs(work, exist_ok=True)
    for args in (["describe", os.path.join(work, "missing.yaml")], ["check", os.path.join(work, "missing.urdf")],
                 ["describe", os.path.join(src, "tests/data/bad_malformed_xml.urdf")]):
        rc, text = run([itasc] + args)
        expect((rc, text), 2)
        if "itasc check" in text or "itasc describe" in text:
            fail(f"{args}: a hint where none applies")
    blank = os.path.join(work, "comment_only.urdf")
    with open(blank, "w") as f:
        f.write("<!-- no element -->\n")
    rc, text = run([itasc, "describe", blank])
    expect((rc, text), 2, "no XML element")
    if ":0:0" in text:
        fail("a line:column of 0:0")


def counts(itasc, src, work):
    task = os.path.join(src, "examples/fig3_plane_barrel.yaml")
    out = os.path.join(work, "batch")
    shutil.rmtree(out, ignore_errors=True)
    for opt in (["--jobs", "0"], ["--jobs", "-1"], ["--runs", "0"], ["--runs", "x"], ["--runs", "3000000000"]):
        args = [itasc, "batch", task, "--runs", "2", "--out", out] + opt
        expect(run(args), 1, "must be an integer from 1 to 2147483647", opt[0])
    expect(run([itasc, "study", task, "--estimators", "ekf", "--prior-scale", "1", "--runs", "0", "--out", out]), 1,
           "--runs: must be an integer from 1 to 2147483647")
    if os.path.exists(out):
        fail("--out written")


def held_spans(itasc, src, work):
    os.makedirs(work, exist_ok=True)
    with open(os.path.join(src, "examples/fault_unreachable.yaml")) as f:
        text = f.read()
    a = "initial: {x: 0.6, y: 0.0, phi: 3.14159, z: 0.3}}"
    if text.count(a) != 1 or text.count("urdf: ../models/puma560.urdf") != 1:
        fail("fault_unreachable.yaml changed: update this test")
    text = text.replace(a, a[:-1] + ", on_loss: hold}")
    text = text.replace("urdf: ../models/puma560.urdf", "urdf: " + os.path.join(src, "models/puma560.urdf"))
    task = os.path.join(work, "fault_unreachable_hold.yaml")
    with open(task, "w") as f:
        f.write(text)
    out = os.path.join(work, "held")
    shutil.rmtree(out, ignore_errors=True)
    expect(run([itasc, "run", task, "--out", out, "--no-view-data"]), 4,
           "feature 'a' was not served", "4.819-16.000 s (loop no_solution, to the end)",
           "4.819-16.000 s (robot_held, to the end)", "the robot held in 69.9% of the cycles: 4.819-16.000 s (to the end)")
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    if s["held_spans_s"] != [[4.819, 16.0]]:
        fail(f"held_spans_s {s['held_spans_s']}")
    for name, cause in (("a", "loop no_solution"), ("b", "robot_held")):
        spans = s["features"][name]["lost_spans"]
        if len(spans) != 1 or spans[0]["cause"] != cause or spans[0]["to_s"] != 16.0 or not spans[0]["open"]:
            fail(f"feature {name}: {spans}")


def settings(itasc, src, work):
    os.makedirs(work, exist_ok=True)
    with open(os.path.join(src, "examples/fig3_plane_barrel.yaml")) as f:
        text = f.read()
    edits = [
        ("urdf: ../models/", "urdf: " + os.path.join(src, "models") + "/"),
        ("{name: z2, of: b.z, sigma: 0.0005, min_range: 0.05, max_range: 2.0}",
         "{name: z2, of: b.z, sigma: 0.0005, min_range: 0.05, max_range: 2.0, on_timeout: hold}"),
        ("estimator: {type: smoother, window: 50, iterations: 2, divergence_window: 1000}",
         "estimator: {type: ekf, divergence_window: 700, divergence_probability: 0.001,\n"
         "            observability_window: 2.5}\n"
         "runtime: {required: [b], transition_time: 0.3, reacquire_time: 0.2, rejoin_time: 2, rejoin_speed: 0.1}"),
        ("simulation: {dt: 0.001, duration: 16, seed: 1}",
         "simulation: {dt: 0.001, duration: 16, seed: 1, faults: [{type: dropout, measurement: z2, from: 4, to: 6}]}"),
    ]
    for a, b in edits:
        if text.count(a) != 1:
            fail(f"fig3_plane_barrel.yaml changed ({a!r}): update this test")
        text = text.replace(a, b)
    text = text.replace("laser_on_plane, o1: plane, o2: laser_a,", "laser_on_plane, on_loss: hold, o1: plane, o2: laser_a,")
    if "on_loss: hold" not in text:
        fail("fig3_plane_barrel.yaml changed (feature a): update this test")
    task = os.path.join(work, "fig3_settings.yaml")
    with open(task, "w") as f:
        f.write(text)
    expect(run([itasc, "check", task]), 0,
           "o2 = laser_a, on_loss hold", "o2 = laser_b, radius 0.285, on_loss drop", "on_timeout hold",
           "on_timeout drop_measurement", "required [b], transition_time 0.3 s, reacquire_time 0.2 s, rejoin_time 2 s, "
           "rejoin_speed 0.1 m/s", "observability_window 2.5 s", "divergence_window 700 cycles, divergence_probability 0.001",
           "startup_batch 0 cycles (off)", "fault dropout: measurement z2 from 4 s to 6 s")
    expect(run([itasc, "check", os.path.join(src, "examples/fault_wrong_estimate.yaml")]), 0,
           "fault estimate_offset: xu_b + 0.02 m at 8 s", "fault estimate_offset: alpha_a + 0.0349066 rad at 8 s")
    expect(run([itasc, "check", os.path.join(src, "examples/faults.yaml")]), 0,
           "fault outlier: measurement z1 from 7 s to 7.02 s, magnitude 0.05 m", "fault stop: measurement z1 from 14 s on")


def stale_outputs(itasc, src, work):
    task = os.path.join(src, "examples/laser_tracing_known.yaml")
    short = ["--duration", "0.5"]
    stale = ["view.html", "view_frames.csv", "view_scene.json", "estimates.png", "joints.png"]

    def plant(out, names):
        shutil.rmtree(out, ignore_errors=True)
        os.makedirs(out)
        for name in names:
            with open(os.path.join(out, name), "w") as f:
                f.write("an earlier run's\n")

    # A directory that holds no run: nothing in it is touched.
    out = os.path.join(work, "not_a_run")
    plant(out, stale + ["notes.txt"])
    expect(run([itasc, "run", task, "--out", out, "--no-view-data"] + short), 0)
    for name in stale + ["notes.txt"]:
        with open(os.path.join(out, name)) as f:
            if f.read() != "an earlier run's\n":
                fail(f"{name}, not a run's output, was touched")
    # An earlier run (its log.csv): its outputs this run does not write go, each with a note; a
    # directory of such a name and other files stay.
    out = os.path.join(work, "reused")
    plant(out, stale + ["log.csv", "notes.txt"])
    os.makedirs(os.path.join(out, "top_view.png", "inner"))
    rc_text = run([itasc, "run", task, "--out", out, "--no-view-data"] + short)
    expect(rc_text, 0, *["removed " + os.path.join(out, n) + ", an earlier run's" for n in stale])
    left = sorted(os.listdir(out))
    if any(n in left for n in stale) or "notes.txt" not in left or "top_view.png" not in left:
        fail(f"after the run: {left}")
    # With --plot the figures are drawn again (no note for them); this log has none for estimates.
    plant(out, stale + ["log.csv"])
    rc_text = run([itasc, "run", task, "--out", out, "--plot", "--quiet"] + short)
    expect(rc_text, 0)
    if "removed" in rc_text[1]:
        fail("a note with --quiet")
    left = sorted(os.listdir(out))
    for name in ("log.csv", "summary.json", "joints.png", "paths.png", "view_frames.csv", "view_scene.json"):
        if name not in left:
            fail(f"{name} not written: {left}")
    with open(os.path.join(out, "view_frames.csv")) as f:
        if f.read(1) != "t":
            fail("view_frames.csv not this run's")
    if "estimates.png" in left or "view.html" in left:
        fail(f"an earlier run's files left: {left}")
    # A run without --plot removes the figures of the run before.
    expect(run([itasc, "run", task, "--out", out] + short), 0, "removed " + os.path.join(out, "joints.png"))
    if any(n.endswith(".png") for n in os.listdir(out)):
        fail(f"an earlier run's figures left: {sorted(os.listdir(out))}")
    # The CLI's list of figures is the plotting script's.
    with open(os.path.join(src, "tools/itasc_plot.py")) as f:
        script = f.read()
    with open(os.path.join(src, "apps/itasc/commands.cpp")) as f:
        cli = f.read()
    figures = script[script.index("FIGURES = ("):].split(")")[0]
    names = [w.strip(' "\n,') for w in figures.split("(")[1].split(",") if w.strip(' "\n')]
    if len(names) != 7 or any(f'"{n}"' not in cli for n in names):
        fail(f"the figures {names} are not all in apps/itasc/commands.cpp's list")
    expect(run([itasc, "run", task, "--out", out + "_x", "--view", "--no-view-data"]), 1, "excludes")
    if os.path.exists(out + "_x"):
        fail("--out written")


def main():
    itasc, src, work, what = sys.argv[1:5]
    {"wrong_file": wrong_file, "counts": counts, "held_spans": held_spans, "settings": settings,
     "stale_outputs": stale_outputs}[what](
        itasc, src, work)
    print("ok:", what)


if __name__ == "__main__":
    main()
