#!/usr/bin/env python3
"""view.html of a run: at most MAX_MB megabytes (10^6 bytes). Usage: check_size.py VIEW_HTML MAX_MB"""
import os
import sys

size = os.path.getsize(sys.argv[1]) / 1e6
ok = size <= float(sys.argv[2])
print(f"{'ok  ' if ok else 'FAIL'} {sys.argv[1]}: {size:.2f} MB (at most {sys.argv[2]} MB)")
sys.exit(0 if ok else 1)
