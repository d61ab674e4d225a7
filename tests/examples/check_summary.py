#!/usr/bin/env python3
"""Asserts values of a run's summary.json: check_summary.py DIR KEY<=VALUE KEY>=VALUE KEY==VALUE ...
KEY is a dotted path into the JSON (e.g. tracking.xa.rms_after_transient, status_counts.failed)."""
import json
import sys


def get(d, path):
    for k in path.split("."):
        d = d[k]
    return d


def check(doc, conditions):
    """Prints and checks each KEY<op>VALUE of `conditions` on the JSON `doc`: 0 if all hold,
    1 if one fails, 2 for a malformed condition."""
    ok = True
    for cond in conditions:
        for op in ("<=", ">=", "=="):
            if op in cond:
                key, ref = cond.split(op)
                v = get(doc, key)
                r = float(ref)
                good = v is not None and {"<=": v <= r, ">=": v >= r, "==": v == r}[op]
                print("%-60s %s %s: %s" % (key, op, ref, "ok (%.6g)" % v if good else "FAIL (%s)" % v))
                ok &= bool(good)
                break
        else:
            print("check_summary: bad condition " + cond)
            return 2
    return 0 if ok else 1


def main():
    return check(json.load(open(sys.argv[1] + "/summary.json")), sys.argv[2:])


if __name__ == "__main__":
    sys.exit(main())
