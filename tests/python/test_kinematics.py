"""Python FK and Jacobian against the C++ library called directly and against KDL (PyKDL)."""
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import PyKDL as kdl  # Debian python3-pykdl (scripts/install-deps.sh)
import pytest

import itasc

ROBOTS = [("models/puma560.urdf", "base_link", "flange"), ("models/iiwa7.urdf", "", "")]


def random_configurations(robot, count=100, seed=1):
    rng = np.random.default_rng(seed)
    lo = np.maximum(robot.lower_limits, -np.pi)
    hi = np.minimum(robot.upper_limits, np.pi)
    return lo + (hi - lo) * rng.random((count, robot.num_joints))


@pytest.mark.parametrize("urdf,base,tip", ROBOTS)
def test_equal_to_cpp(urdf, base, tip, source, kinematics_reference):
    robot = itasc.Robot.from_urdf(str(source / urdf), base=base, tip=tip)
    qs = random_configurations(robot)
    text = "\n".join(" ".join(repr(float(v)) for v in q) for q in qs) + "\n"
    out = subprocess.run([kinematics_reference, str(source / urdf), robot.base_link, robot.tip_link], input=text,
                         capture_output=True, text=True, check=True).stdout.split("\n")
    n = robot.num_joints
    for q, line in zip(qs, out):
        v = np.array([float(x) for x in line.split()])
        X_ref, J_ref = v[:16].reshape(4, 4), v[16:].reshape(6, n)
        # The same code behind the binding: equal to the last bit.
        assert np.array_equal(robot.forward_kinematics(q), X_ref)
        assert np.array_equal(robot.jacobian(q), J_ref)
    assert len([l for l in out if l]) == len(qs)


def kdl_chain(path, base, tip):
    """A KDL chain built here from the URDF (origins, axes), as kdl_parser does, without ROS."""
    root = ET.parse(path).getroot()
    by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
    links, link = [], tip
    while link != base:
        j = by_child[link]
        links.append(j)
        link = j.find("parent").get("link")
    chain = kdl.Chain()
    for j in reversed(links):
        o = j.find("origin")
        xyz = [float(x) for x in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
        rpy = [float(x) for x in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
        F = kdl.Frame(kdl.Rotation.RPY(*rpy), kdl.Vector(*xyz))
        if j.get("type") in ("revolute", "continuous"):
            a = [float(x) for x in j.find("axis").get("xyz").split()]
            joint = kdl.Joint(j.get("name"), F.p, F.M * kdl.Vector(*a), kdl.Joint.RotAxis)
        else:
            assert j.get("type") == "fixed", j.get("type")
            joint = kdl.Joint(j.get("name"), kdl.Joint.Fixed)
        chain.addSegment(kdl.Segment(j.find("child").get("link"), joint, F))
    return chain


@pytest.mark.parametrize("urdf,base,tip", ROBOTS)
def test_equal_to_kdl(urdf, base, tip, source):
    robot = itasc.Robot.from_urdf(str(source / urdf), base=base, tip=tip)
    chain = kdl_chain(str(source / urdf), robot.base_link, robot.tip_link)
    assert chain.getNrOfJoints() == robot.num_joints
    fk = kdl.ChainFkSolverPos_recursive(chain)
    jac = kdl.ChainJntToJacSolver(chain)
    n = robot.num_joints
    for q in random_configurations(robot, seed=2):
        qk = kdl.JntArray(n)
        for i in range(n):
            qk[i] = q[i]
        F = kdl.Frame()
        fk.JntToCart(qk, F)
        X_kdl = np.array([[F.M[r, c] for c in range(3)] + [F.p[r]] for r in range(3)] + [[0, 0, 0, 1]])
        Jk = kdl.Jacobian(n)
        jac.JntToJac(qk, Jk)
        J_kdl = np.array([[Jk[r, c] for c in range(n)] for r in range(6)])
        np.testing.assert_allclose(robot.forward_kinematics(q), X_kdl, rtol=0, atol=1e-12)
        np.testing.assert_allclose(robot.jacobian(q), J_kdl, rtol=0, atol=1e-12)


def test_jacobian_reference_point_and_link(source):
    """jacobian(point=p) moves the reference point: v_p = v_o + w x (p - o)."""
    robot = itasc.Robot.from_urdf(str(source / "models/puma560.urdf"), base="base_link", tip="flange")
    q = random_configurations(robot, 1, seed=3)[0]
    J = robot.jacobian(q)
    o = robot.forward_kinematics(q)[:3, 3]
    p = o + np.array([0.1, -0.2, 0.05])
    Jp = robot.jacobian(q, point=p)
    np.testing.assert_allclose(Jp[:3], J[:3] + np.cross(J[3:].T, (p - o)).T, atol=1e-14)
    np.testing.assert_array_equal(Jp[3:], J[3:])
    assert robot.forward_kinematics(q, link="base_link").tolist() == np.eye(4).tolist()
    with pytest.raises(ValueError, match="nope"):
        robot.forward_kinematics(q, link="nope")
