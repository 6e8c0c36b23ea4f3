#!/usr/bin/env python3
"""`ferro bench accuracy`'s results as JSON lines for docs/data/ (scripts/doc_tables.py makes
docs/accuracy.md's table from them): one line per accuracy.csv row, with the run's command,
backend, device, commit and particles from its accuracy.md header.

  python3 scripts/accuracy_jsonl.py RUN_DIR > docs/data/accuracy_*.jsonl (accuracy_<case>_<card>_<commit>)
"""
import csv
import json
import os
import re
import sys


def header(md):
    info = {}
    for line in open(md):
        m = re.match(r"- (command|backend|commit|particles|simulated time per run): (.*)", line)
        if m:
            info[m.group(1).replace(" ", "_")] = m.group(2).strip().strip("`")
    if "backend" in info:  # "cpu, device: ..."
        b, _, d = info["backend"].partition(", device: ")
        info["backend"], info["device"] = b, d
    return info


def main():
    run = sys.argv[1]
    info = header(os.path.join(run, "accuracy.md"))
    with open(os.path.join(run, "accuracy.csv")) as f:
        for r in csv.DictReader(f):
            print(json.dumps({**r, **info}))


if __name__ == "__main__":
    main()
