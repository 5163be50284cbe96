#!/usr/bin/python3
"""postproc/accuracy_vs_speed.py replot on the report kept in docs/accuracy-vs-speed.md: the table
parses into every row of the page (28 rows, the 3 plotted errors of the base run against its
time-step reference as the page gives them), and a picture of the three panels is written.
Prints one PASS/FAIL line per check; exit 1 on any failure.
"""
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.dont_write_bytecode = True  # no __pycache__ in the source tree (regression.tools_help watches it)
sys.path.insert(0, os.path.join(ROOT, "postproc"))
import accuracy_vs_speed  # noqa: E402

failed = 0


def check(name, ok, detail=""):
    global failed
    print(f"{'PASS' if ok else 'FAIL'} {name} {detail}")
    failed += 0 if ok else 1


report = os.path.join(ROOT, "docs", "accuracy-vs-speed.md")
rows = accuracy_vs_speed.table_from_report(report)
check("every_row_parsed", len(rows) == 28, f"{len(rows)} rows")
base_dt = [r for r in rows if r["axis"] == "time step" and r["variant"] == "f = 0.2 (base)"]
check("base_against_dt_reference", len(base_dt) == 1 and base_dt[0]["reference"] == "dt_f0.1"
      and (base_dt[0]["err_settlement_pct"], base_dt[0]["err_force_sb_pct"], base_dt[0]["err_shares_points"]) == (2.21, 0.58, 1.51),
      f"{base_dt}")
with tempfile.TemporaryDirectory() as out:
    r = subprocess.run([sys.executable, os.path.join(ROOT, "postproc", "accuracy_vs_speed.py"), "replot", report, out],
                       capture_output=True, text=True)
    png = os.path.join(out, "pareto.png")
    check("replot_exits_0", r.returncode == 0, r.stderr[-300:])
    check("picture_written", os.path.exists(png) and os.path.getsize(png) > 20000,
          f"{os.path.getsize(png) if os.path.exists(png) else 0} bytes")
sys.exit(1 if failed else 0)
