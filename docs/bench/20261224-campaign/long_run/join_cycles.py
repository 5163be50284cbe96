#!/usr/bin/env python3
"""The 1,000-cycle run's cycle table, joined across the fresh machine (issue 19).

The run's cycles 1-700 were analysed on the machine that ran them (../long_run_partial/cycles.csv,
postproc/cycle_analysis.py on the whole series). The seventh session continued it on a fresh machine
from the checkpoint kept in ../long_run_resume/, taken part way through cycle 701, into a new
folder: its series starts there. postproc/cycle_analysis.py numbers the cycles of a series from its
first row, so here they are numbered by the engine's own `train_cycle` (0-based) + 1, and cycle 701,
split between the two series, keeps only what a state at its end gives (the settlement, its increment
from cycle 700 and the cycle's peak settlement, which the engine tracks across the restart); its energy
integrals, of which the first series' part is lost with that machine, are left empty.

    join_cycles.py PARTIAL_CYCLES_CSV CASE_DIR OUT_DIR
writes OUT_DIR/cycles.csv (cycles 1 to the last complete one) and prints the rows it joined.
"""
import csv
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "..", "postproc"))
import cycle_analysis  # noqa: E402


def main(argv):
    partial_csv, case_dir, out = argv[1:4]
    with open(partial_csv) as f:
        before = list(csv.DictReader(f))
    last = int(before[-1]["cycle"])
    s = cycle_analysis.read_series(case_dir)
    starts = cycle_analysis.cycle_bounds(s)
    rows = cycle_analysis.analyse(s)
    # analyse() gives one row per segment between consecutive starts: renumber by the engine's cycle.
    for row, a in zip(rows, starts):
        row["cycle"] = int(s["train_cycle"][a]) + 1
    assert rows and rows[0]["cycle"] == last + 1, f"the series continues cycle {rows[0]['cycle']}, the table ends at {last}"
    split = rows[0]
    keep = {"cycle", "t_start", "settlement", "settlement_peak"}
    for k in split:
        if k not in keep:
            split[k] = math.nan
    split["t_start"] = math.nan  # the cycle started in the first series
    split["settlement_increment"] = split["settlement"] - float(before[-1]["settlement"])
    split["resilient_settlement"] = split["settlement_peak"] - split["settlement"]
    fields = list(before[0].keys())
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "cycles.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(before)
        for r in rows:
            w.writerow({k: r.get(k, math.nan) for k in fields})
    print(f"cycles 1-{last} from {partial_csv}, {rows[0]['cycle']}-{rows[-1]['cycle']} from {case_dir} "
          f"(cycle {split['cycle']} split: settlement {1e3 * split['settlement']:.4f} mm only)")


if __name__ == "__main__":
    main(sys.argv)
