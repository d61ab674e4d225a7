"""Helpers shared by the CLI tests of tests/cli: run a command, fail with a message."""

import subprocess
import sys


def run(args):
    """Runs args; returns (exit code, stdout + stderr)."""
    p = subprocess.run(args, capture_output=True, text=True)
    return p.returncode, p.stdout + p.stderr


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)
