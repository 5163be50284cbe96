#!/usr/bin/python3
"""Time of the cycle part of a load-case run from its log (scripts/bench_load_cycle.sh).

usage: load_cycle_rate.py LOG FIRST_STEP CASE RANKS MODE CYCLES TABLE_CSV
       load_cycle_rate.py --markdown TABLE_CSV       (the table as Markdown)

A progress row (postproc/progress_log.py) gives the step and the wall time since the run started.
The cycle part runs from the first progress row at or after "train cycles start at step S" to the
last progress row; its steps per second, the steps per cycle (whole cycles: from the "cycles
done" step; partial: taken from a whole-cycle row of the same case in TABLE_CSV) and the projected
100 cycles are appended to TABLE_CSV and printed.
"""
import csv
import os
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "postproc"))
from progress_log import read_progress  # noqa: E402


def markdown(table):
    print("| case | ranks | timed | steps/s in the cycles | steps per cycle | wall per cycle [s] | 100 cycles [h] |")
    print("|---|---:|---|---:|---:|---:|---:|")
    for r in csv.DictReader(open(table)):
        print(f"| {r['case']} | {r['ranks']} | {r['mode']} ({r['steps_in_cycles']} steps) | {r['steps_per_s']} | "
              f"{r['steps_per_cycle']} | {r['wall_per_cycle_s']} | {r['projected_100_cycles_h']} |")
    return 0


def main(argv):
    if len(argv) > 1 and argv[1] in ("-h", "--help"):
        print(__doc__)
        return 0
    if len(argv) != 8 and not (len(argv) == 3 and argv[1] == "--markdown"):
        sys.stderr.write(__doc__)
        return 2
    if len(argv) == 3 and argv[1] == "--markdown":
        return markdown(argv[2])
    log, first, case, ranks, mode, cycles, table = argv[1:]
    first, cycles = int(first), int(cycles)
    start = done = None
    for line in open(log):
        m = re.match(r"train cycles start at step (\d+)", line)
        if m:
            start = int(m.group(1))
        m = re.match(r"train load: \d+ cycles done at step (\d+)", line)
        if m:
            done = int(m.group(1))
    progress = [(int(r["step"]), r["wall_s"]) for r in read_progress(log) if isinstance(r.get("wall_s"), float)]
    if start is None:
        sys.exit(f"{log}: the cycles never started")
    inside = [p for p in progress if p[0] >= start]
    if len(inside) < 2:
        sys.exit(f"{log}: fewer than two progress lines in the cycles")
    (n0, t0), (n1, t1) = inside[0], inside[-1]
    rate = (n1 - n0) / (t1 - t0)
    per_cycle = (done - start) / cycles if mode == "whole" and done else float("nan")
    if mode == "partial":
        for r in csv.DictReader(open(table)):
            if r["case"] == case and r["mode"] == "whole":
                per_cycle = float(r["steps_per_cycle"])
    wall_cycle = per_cycle / rate
    with open(table, "a") as f:
        f.write(f"{case},{ranks},{mode},{n1 - n0},{t1 - t0:.1f},{rate:.1f},{per_cycle:.0f},{wall_cycle:.1f},"
                f"{100 * wall_cycle / 3600:.2f}\n")
    print(f"{case} on {ranks} ranks ({mode}): {n1 - n0} steps timed in the cycles in {t1 - t0:.1f} s, {rate:.1f} steps/s; "
          f"{per_cycle:.0f} steps per cycle, {wall_cycle:.1f} s per cycle, 100 cycles {100 * wall_cycle / 3600:.2f} h")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
