#!/usr/bin/env python3
"""Runs `itasc batch` and asserts values of its aggregate.json (check_summary.py's conditions:
KEY<=VALUE, KEY>=VALUE, KEY==VALUE, dotted paths).

usage: check_batch.py ITASC TASK OUT [batch options ...] -- KEY>=VALUE ...
"""
import json
import os
import shutil
import subprocess
import sys

import check_summary  # beside this script


def main():
    if "--" not in sys.argv:
        print(__doc__)
        return 2
    split = sys.argv.index("--")
    itasc, task, out = sys.argv[1:4]
    options, conditions = sys.argv[4:split], sys.argv[split + 1:]
    shutil.rmtree(out, ignore_errors=True)
    cmd = [itasc, "batch", task, "--out", out] + options
    print(" ".join(cmd), flush=True)
    rc = subprocess.run(cmd).returncode
    if rc != 0:
        print("FAIL: itasc batch exited %d" % rc)
        return 1
    return check_summary.check(json.load(open(os.path.join(out, "aggregate.json"))), conditions)


if __name__ == "__main__":
    sys.exit(main())
