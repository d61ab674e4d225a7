#!/usr/bin/env python3
"""Does itasc read this robot right? check_urdf.py URDF [--base LINK] [--tip LINK]

Compares itasc's forward kinematics and tip Jacobian (the Python module) with KDL's (PyKDL,
Debian python3-pykdl) on a chain built here from the URDF's XML on its own: every moving joint
from base to tip a KDL joint, a <mimic> joint's value set by hand (q_m = multiplier * q_master
+ offset, a mimic of a mimic followed through), and the Jacobian's columns summed through the
couplings (J = J_all C, C = d q_all / d q). The joint coordinates must be the chain's joints
without <mimic>, in chain order. Random configurations within the limits (continuous and
unbounded joints in [-pi, pi]). Prints the worst differences; exit 0 when they are at rounding
(--tol, default 1e-12 m, 1e-12 rad, relative to 1 + the largest entry), 1 otherwise, 2 for a
file or chain this checker cannot read.

    PYTHONPATH=build/python /usr/bin/python3 tools/check_urdf.py models/iiwa7.urdf
"""
import argparse
import re
import sys
import xml.etree.ElementTree as ET

import numpy as np
import PyKDL as kdl

import itasc


def read_xml(path):
    text = open(path, encoding="utf-8").read()
    # Namespaced elements and attributes (xacro:..., gazebo extensions) are not part of the
    # kinematics; ElementTree refuses an unbound prefix, so they are renamed, not interpreted.
    text = re.sub(r"<(/?)([A-Za-z_][\w.-]*):", r"<\1\2_", text)
    text = re.sub(r"\s([A-Za-z_][\w.-]*):([A-Za-z_][\w.-]*)=", r" \1_\2=", text)
    return ET.fromstring(text)


def numbers(el, attr, default):
    return [float(v) for v in (el.get(attr, default) if el is not None else default).split()]


def chain_joints(root, base, tip):
    by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
    out, link = [], tip
    while link != base:
        if link not in by_child:
            raise ValueError(f"no path from '{base}' to '{tip}'")
        j = by_child[link]
        out.append(j)
        link = j.find("parent").get("link")
    return list(reversed(out))


def build(root, base, tip):
    """The KDL chain, the moving joints' names in chain order, and their mimic rules."""
    chain, moving, mimic = kdl.Chain(), [], {}
    for j in chain_joints(root, base, tip):
        o = j.find("origin")
        F = kdl.Frame(kdl.Rotation.RPY(*numbers(o, "rpy", "0 0 0")), kdl.Vector(*numbers(o, "xyz", "0 0 0")))
        t = j.get("type")
        if t == "fixed":
            joint = kdl.Joint(j.get("name"), kdl.Joint.Fixed)
        elif t in ("revolute", "continuous", "prismatic"):
            a = np.array(numbers(j.find("axis"), "xyz", "1 0 0"))
            axis = F.M * kdl.Vector(*(a / np.linalg.norm(a)))
            joint = kdl.Joint(j.get("name"), F.p, axis, kdl.Joint.RotAxis if t != "prismatic" else kdl.Joint.TransAxis)
            moving.append(j.get("name"))
            m = j.find("mimic")
            if m is not None:
                mimic[j.get("name")] = (m.get("joint"), float(m.get("multiplier", "1")), float(m.get("offset", "0")))
        else:
            raise ValueError(f"joint '{j.get('name')}' of type {t} on the chain")
        chain.addSegment(kdl.Segment(j.find("child").get("link"), joint, F))
    return chain, moving, mimic


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("urdf")
    ap.add_argument("--base", default="")
    ap.add_argument("--tip", default="")
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--tol", type=float, default=1e-12)
    a = ap.parse_args()
    try:
        robot = itasc.Robot.from_urdf(a.urdf, base=a.base, tip=a.tip)
    except itasc.ConfigError as e:  # itasc refuses the file or the chain: its message says why
        print(f"check_urdf: {e}", file=sys.stderr)
        return 2
    try:
        chain, moving, mimic = build(read_xml(a.urdf), robot.base_link, robot.tip_link)
    except (ValueError, ET.ParseError) as e:
        print(f"check_urdf: {a.urdf}: {e}", file=sys.stderr)
        return 2
    masters = [name for name in moving if name not in mimic]
    if masters != list(robot.joint_names):
        print(f"check_urdf: joint coordinates differ: itasc {list(robot.joint_names)}, the XML's {masters}")
        return 1
    n, n_all = len(masters), len(moving)
    col = {name: i for i, name in enumerate(masters)}

    def values(q):
        """Every moving joint's value and its gradient with respect to q (C's row)."""
        val, grad = {}, {}

        def get(name, depth=0):
            if name in val:
                return
            if name in col:
                val[name], grad[name] = q[col[name]], np.eye(n)[col[name]]
                return
            if name not in mimic or depth > len(moving):
                raise ValueError(f"joint '{name}' is followed by a mimic but is not on the chain")
            master, k, off = mimic[name]
            get(master, depth + 1)
            val[name], grad[name] = k * val[master] + off, k * grad[master]

        for name in moving:
            get(name)
        return np.array([val[name] for name in moving]), np.array([grad[name] for name in moving]).reshape(n_all, n)

    rng = np.random.default_rng(a.seed)
    lo = np.maximum(robot.lower_limits, -np.pi)
    hi = np.minimum(robot.upper_limits, np.pi)
    fk, jac = kdl.ChainFkSolverPos_recursive(chain), kdl.ChainJntToJacSolver(chain)
    worst_x = worst_j = 0.0
    for _ in range(a.samples):
        q = lo + (hi - lo) * rng.random(n)
        try:
            q_all, C = values(q)
        except ValueError as e:
            print(f"check_urdf: {a.urdf}: {e}", file=sys.stderr)
            return 2
        qk = kdl.JntArray(n_all)
        for i, v in enumerate(q_all):
            qk[i] = v
        F = kdl.Frame()
        fk.JntToCart(qk, F)
        X = np.array([[F.M[r, c] for c in range(3)] + [F.p[r]] for r in range(3)] + [[0, 0, 0, 1]])
        Jk = kdl.Jacobian(n_all)
        jac.JntToJac(qk, Jk)
        J = np.array([[Jk[r, c] for c in range(n_all)] for r in range(6)]) @ C
        Xi, Ji = robot.forward_kinematics(q), robot.jacobian(q)
        worst_x = max(worst_x, np.abs(Xi - X).max() / (1.0 + np.abs(X).max()))
        worst_j = max(worst_j, np.abs(Ji - J).max() / (1.0 + np.abs(J).max()) if n else 0.0)
    ok = worst_x <= a.tol and worst_j <= a.tol
    print(f"{a.urdf} [{robot.base_link} -> {robot.tip_link}]: {n} joint coordinates, {n_all - n} mimic joints on the "
          f"chain; over {a.samples} configurations |X - X_kdl| <= {worst_x:.1e}, |J - J_kdl C| <= {worst_j:.1e}: "
          f"{'ok' if ok else 'DIFFERENT'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
