#!/usr/bin/python3
"""Table of the glue-density series (issue 19, item 4): one row per run folder given.

usage: make_table.py RUN [RUN ...]   (each a scripts/run_case.sh output with analysis/cycles.csv
from postproc/cycle_analysis.py; the glue line of its run.log gives rho_g and D)
"""
import csv
import re
import sys

print("| run | rho_g [kg/m³] | D [mm] | bonds | settlement after 10 cycles [µm] | shares in cycle 10, e / v / f / d [%] "
      "| max force sleeper–ballast / ballast–ballast, mean of cycles 1–10 [N] |")
print("|---|---:|---:|---:|---:|---|---|")
for run in sys.argv[1:]:
    log = open(f"{run}/run.log", errors="replace").read()
    m = re.search(r"density ([\d.]+) kg/m\^3\): layer t_g = [\d.e+-]+ m, critical size D = ([\d.e+-]+) m", log)
    bonds = re.findall(r"^\s+\d+ .* (\d+)\s*$", log, re.M)
    rows = list(csv.DictReader(open(f"{run}/analysis/cycles.csv")))
    last = rows[9] if len(rows) >= 10 else rows[-1]
    sb = sum(float(r["max_force_sleeper_ballast"]) for r in rows[:10]) / min(10, len(rows))
    bb = sum(float(r["max_force_ballast_ballast"]) for r in rows[:10]) / min(10, len(rows))
    shares = " / ".join(f"{float(last[k]):.1f}" for k in ("share_elastic", "share_viscous", "share_friction", "share_damping"))
    name = run.rstrip("/").split("/")[-1]
    print(f"| {name} | {float(m.group(1)):.0f} | {1e3 * float(m.group(2)):.3f} | {bonds[-1] if bonds else '?'} | "
          f"{1e6 * float(last['settlement']):.2f} | {shares} | {sb:.0f} / {bb:.0f} |")
