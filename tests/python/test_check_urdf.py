"""tools/check_urdf.py, the user's check that itasc reads a robot right (KDL on a chain built from
the XML, mimic couplings applied by hand), on the shipped models and the URDF corpus."""
import os
import subprocess
import sys

import pytest

CASES = [
    ("models/iiwa7.urdf", []),
    ("models/puma560.urdf", ["--base", "base_link", "--tip", "flange"]),
    ("models/iiwa7_narrow_joints35.urdf", []),
    # three mimic joints on the chain (a mimic of a mimic, a prismatic one), two off it
    ("tests/data/good_mimic.urdf", ["--base", "base", "--tip", "tool"]),
    ("tests/data/good_continuous_no_limits.urdf", []),
    ("tests/data/good_package_meshes.urdf", []),
    # <transmission>, <gazebo>, a xacro namespace: renamed by the checker, ignored by itasc
    ("tests/data/good_transmission_gazebo.urdf", []),
    ("tests/data/good_zero_range.urdf", []),
    ("tests/data/good_tree.urdf", ["--tip", "tip_b"]),
    ("tests/data/good_velocity_zero.urdf", ["--tip", "tool"]),
    ("tests/data/good_floating_off_chain.urdf", ["--base", "base_link", "--tip", "tool"]),
    ("tests/data/good_planar_above_base.urdf", ["--base", "arm_base", "--tip", "tool"]),
]


def run(source, *args):
    env = dict(os.environ)
    return subprocess.run([sys.executable, str(source / "tools" / "check_urdf.py"), *args], capture_output=True,
                          text=True, env=env, cwd=source)


@pytest.mark.parametrize("urdf,extra", CASES)
def test_itasc_equals_kdl(source, urdf, extra):
    p = run(source, urdf, *extra, "--samples", "100")
    assert p.returncode == 0, p.stdout + p.stderr
    assert p.stdout.strip().endswith(": ok"), p.stdout


def test_mimic_joints_are_counted(source):
    p = run(source, "tests/data/good_mimic.urdf", "--base", "base", "--tip", "tool", "--samples", "20")
    assert "3 joint coordinates, 3 mimic joints on the chain" in p.stdout, p.stdout


def test_a_file_itasc_refuses_is_reported(source):
    p = run(source, "tests/data/bad_mimic_master_off_chain.urdf", "--samples", "5")
    assert p.returncode == 2, p.stdout + p.stderr
    assert "bad_mimic_master_off_chain.urdf:" in p.stderr and "mimic" in p.stderr, p.stderr
