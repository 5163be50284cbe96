#!/usr/bin/python3
"""postproc/resolution_series.py on fabricated data (issue 19): M of a bed from contact keys whose
answer is known (walls and repeated pebble pairs included), the ensemble's means, standard
deviations and z against the finest resolution on fabricated runs with known values, and the report
(table and figure) written from them. Prints one PASS/FAIL line per check; exit 1 on any failure.
"""
import math
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.dont_write_bytecode = True  # no __pycache__ in the source tree (regression.tools_help watches it)
sys.path.insert(0, os.path.join(ROOT, "postproc"))
import resolution_series as rs  # noqa: E402

failed = 0


def check(name, ok, detail=""):
    global failed
    print(f"{'PASS' if ok else 'FAIL'} {name} {detail}")
    failed += 0 if ok else 1


S = rs.PEBBLE_ID_STRIDE
# Stones 1-2 touch at 3 pebble pairs, 2-3 at 1 (written hi-lo), 1-3 at 2; two wall contacts
# (negative key) do not count: 6 contacts over 3 stone pairs.
lo = [1 * S + 0, 1 * S + 4, 1 * S + 7, 3 * S + 2, 1 * S + 1, 1 * S + 2, 2 * S + 5, 3 * S + 0]
hi = [2 * S + 1, 2 * S + 3, 2 * S + 9, 2 * S + 0, 3 * S + 1, 3 * S + 5, -3, -7]
m = rs.contacts_per_stone_pair(lo, hi)
check("m_of_known_keys", m == 2.0, f"{m}")
try:
    rs.contacts_per_stone_pair([S], [-1])
    check("m_refuses_a_bed_without_stone_pairs", False)
except ValueError:
    check("m_refuses_a_bed_without_stone_pairs", True)


def run(n, seed, reading, settlement):
    r = {k: 1.0 for k in rs.KEYS}
    r.update(N=n, seed=seed, reading=reading, settlement_um=settlement, cycles=3, steps=1000, wall_s=1.0,
             residual=1e-9, M=1.0 + n / 40)
    return r


# pebble reading: settlement 10, 12, 14 at N = 5 (mean 12, sd 2) and 20, 21, 22 at N = 40 (mean
# 21, sd 1): z = (12 - 21) / sqrt(4/3 + 1/3) = -6.97; pair reading: the same at both N (z = 0).
rows = [run(5, s, "pebble", v) for s, v in ((1, 10), (2, 12), (3, 14))]
rows += [run(40, s, "pebble", v) for s, v in ((1, 20), (2, 21), (3, 22))]
rows += [run(n, s, "pair", 15.0 + s) for n in (5, 40) for s in (1, 2, 3)]
table = rs.ensemble(rows)
by = {(r["reading"], r["N"]): r for r in table}
check("four_groups", sorted(by) == [("pair", 5), ("pair", 40), ("pebble", 5), ("pebble", 40)], f"{sorted(by)}")
mean, sd, count = by[("pebble", 5)]["settlement_um"]
check("mean_sd_count", (mean, sd, count) == (12.0, 2.0, 3), f"{(mean, sd, count)}")
z = by[("pebble", 5)]["z_settlement_um"]
check("z_against_finest", abs(z - (12 - 21) / math.sqrt(4 / 3 + 1 / 3)) < 1e-12, f"{z}")
check("finest_has_no_z", math.isnan(by[("pebble", 40)]["z_settlement_um"]))
check("same_means_give_z_0", by[("pair", 5)]["z_settlement_um"] == 0.0, f"{by[('pair', 5)]['z_settlement_um']}")
with tempfile.TemporaryDirectory() as out:
    rs.write_report(rows, table, out)
    md = open(os.path.join(out, "resolution_series.md")).read()
    check("report_rows", md.count("| k per pebble contact |") == 2 and md.count("| k per stone pair") == 2, md[-400:])
    check("report_has_z", "12.00 ± 2.00 (z -7.0)" in md, md[-600:])
    png = os.path.join(out, "resolution_series.png")
    check("figure_written", os.path.exists(png) and os.path.getsize(png) > 20000,
          f"{os.path.getsize(png) if os.path.exists(png) else 0} bytes")
    csv_rows = open(os.path.join(out, "resolution_series.csv")).read().splitlines()
    check("csv_one_row_per_run", len(csv_rows) == 1 + len(rows), f"{len(csv_rows)}")
sys.exit(1 if failed else 0)
