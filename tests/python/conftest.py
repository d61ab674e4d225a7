"""Shared by the pytest suite of the Python module (run by CTest: `ctest -L python`).

CTest sets PYTHONPATH to build/python and names the command line tool and the C++ kinematics
reference (ITASC_CLI, ITASC_KINEMATICS_REFERENCE); by hand:
    PYTHONPATH=build/python /usr/bin/python3 -m pytest tests/python
"""
import os
import pathlib

import pytest

SOURCE = pathlib.Path(os.environ.get("ITASC_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BUILD = SOURCE / "build"


def _tool(env, default):
    p = os.environ.get(env, str(default))
    if not pathlib.Path(p).exists():
        pytest.fail(f"{p} not built (build it, or set {env})")
    return p


@pytest.fixture(scope="session")
def source():
    return SOURCE


@pytest.fixture(scope="session")
def cli():
    return _tool("ITASC_CLI", BUILD / "bin" / "itasc")


@pytest.fixture(scope="session")
def kinematics_reference():
    return _tool("ITASC_KINEMATICS_REFERENCE", BUILD / "bin" / "itasc_kinematics_reference")
