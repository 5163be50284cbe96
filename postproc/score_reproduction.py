#!/usr/bin/python3
"""The reproduction scored over bed seeds, in a way that cannot flatter (issue 19).

usage: score_reproduction.py RUNS_DIR [--out DIR] [--cycles N]

RUNS_DIR holds one folder per case with one folder per bed seed: RUNS_DIR/<case>/seed<S>/ (the
layout of scripts/campaign.sh; each a scripts/run_case.sh output). The paper's three cases
(conventional, glue33, glue48) must be there; a seed counts when all three have it (finished,
or with --cycles N at least N whole cycles: a long run on its way is scored at its first N).

For every row of spec §10 (postproc/compare_cases.py's score) and every seed the row is scored
on that seed's three runs; the table gives the numbers as mean ± sd over the seeds, and a row
matches only if it holds in every seed (else the fraction is given). Rows that hold by the model's
construction (bonded gaps counted as contacts, damping ratios as inputs) are marked apart and not
counted. --cycles N scores every run at its first N cycles (e.g. 10, the cycles all seeds have);
default: the cycles all runs of a seed have.

Forces as distributions, not one maximum: per case and seed, over every snapshot in the scored
cycles, the sleeper-ballast and ballast-ballast contact forces |F| = |F_n n + F_s| (bond forces
added per pair) give max, p99 and p95, and the share of the sleeper's total normal force carried by
the single stone that carries most (its contacts and bonds); medians over the snapshots, mean ± sd
over seeds. Snapshots fall at whatever phase of the load their step hits: the distribution is over
the load cycle, not at its peak.

Writes DIR/score.md, DIR/score.csv and DIR/forces.csv (DIR defaults to RUNS_DIR/../report).
"""
import argparse
import csv
import glob
import math
import os
import re
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import compare_cases  # noqa: E402
import cycle_analysis  # noqa: E402

NUMBER = re.compile(r"(?<![A-Za-z_\d.])(?<!\^)(?<!\^-)[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def finished(run_dir, cycles=None):
    """A run with a series whose engine log (if it has one) says its cycles are done: a run still
    going, or stopped on its way, is not scored (its few cycles would cut every seed's). With
    `cycles` (--cycles N) a run on its way counts once its series has N whole cycles: it is scored
    at its first N as every other run."""
    if not os.path.isfile(os.path.join(run_dir, "series.h5")):
        return False
    log = os.path.join(run_dir, "run.log")
    if not os.path.isfile(log):
        return True  # a folder of series only (copied, or made by a test)
    with open(log, errors="replace") as f:
        if any(re.match(r"train load: \d+ cycles done", line) for line in f):
            return True
    if cycles is None:
        return False
    return len(cycle_analysis.cycle_bounds(cycle_analysis.read_series(run_dir))) - 1 >= cycles


def seeds_of(runs_dir, cycles=None):
    """{seed name: {case: dir}} for the seeds every paper case has a finished run of (or, with
    `cycles`, a run of at least that many whole cycles)."""
    per_case = {}
    for case in compare_cases.CASES:
        d = os.path.join(runs_dir, case)
        per_case[case] = {os.path.basename(p): p for p in sorted(glob.glob(os.path.join(d, "seed*"))) if finished(p, cycles)}
    common = set.intersection(*(set(v) for v in per_case.values())) if per_case else set()
    return {s: {c: per_case[c][s] for c in compare_cases.CASES} for s in sorted(common, key=lambda x: int(re.sub(r"\D", "", x) or 0))}


def summarise(case_dir, cycles):
    """compare_cases.summarise, on the series cut after its first `cycles` cycles (None: all)."""
    s = cycle_analysis.read_series(case_dir)
    starts = cycle_analysis.cycle_bounds(s)
    if cycles is not None and len(starts) - 1 > cycles:
        end = starts[cycles] + 1
        s = {k: v[:end] for k, v in s.items()}
    return compare_cases.summarise(case_dir, s)


def snapshot_forces(case_dir, t_first, t_last, sleeper_wall=6):
    """Per snapshot in [t_first, t_last]: (max, p99, p95) of sleeper-ballast and ballast-ballast
    pair forces and the top stone's share of the sleeper's normal force."""
    out = []
    for p in sorted(glob.glob(os.path.join(case_dir, "snap_*.h5"))):
        with h5py.File(p, "r") as f:
            t = float(f.attrs["time"])
            if not (t_first <= t <= t_last) or "contacts" not in f:
                continue
            pairs = {}

            def add(lo, hi, fn, fvec, normal_mag):
                for k in range(len(lo)):
                    key = (int(lo[k]), int(hi[k]))
                    v, nm = pairs.get(key, (np.zeros(3), 0.0))
                    pairs[key] = (v + fvec[k], nm + normal_mag[k])

            g = f["contacts"]
            if "normal_force" not in g or "shear_force" not in g:
                continue
            n, fn, fs = g["normal"][...], g["normal_force"][...], g["shear_force"][...]
            add(g["lo"][...], g["hi"][...], fn, fn[:, None] * n + fs, np.abs(fn))
            if "bonds" in f and "normal_force" in f["bonds"]:
                b = f["bonds"]
                bn, bfn, bfs = b["normal"][...], b["normal_force"][...], b["shear_force"][...]
                add(b["lo"][...], b["hi"][...], bfn, -bfn[:, None] * bn + bfs, np.abs(bfn))
        sb = [(key[0], np.linalg.norm(v), nm) for key, (v, nm) in pairs.items() if key[1] == -(sleeper_wall + 1)]
        bb = [np.linalg.norm(v) for key, (v, nm) in pairs.items() if key[1] >= 0]
        if not sb or not bb:
            continue
        sbf = np.array([x[1] for x in sb])
        per_stone = {}
        for stone, _, nm in sb:
            per_stone[stone] = per_stone.get(stone, 0.0) + nm
        total = sum(per_stone.values())
        out.append({"sb_max": float(sbf.max()), "sb_p99": float(np.percentile(sbf, 99)), "sb_p95": float(np.percentile(sbf, 95)),
                    "bb_max": float(np.max(bb)), "bb_p99": float(np.percentile(bb, 99)), "bb_p95": float(np.percentile(bb, 95)),
                    "top_stone_share": max(per_stone.values()) / total if total > 0 else math.nan})
    return out


def mean_sd(values):
    v = np.array([x for x in values if np.isfinite(x)], dtype=float)
    if len(v) == 0:
        return "-"
    if len(v) == 1:
        return f"{v[0]:.4g}"
    return f"{v.mean():.4g} ± {v.std(ddof=1):.2g}"


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs_dir")
    ap.add_argument("--out", default=None)
    ap.add_argument("--cycles", type=int, default=None)
    a = ap.parse_args(argv[1:])
    out = a.out or os.path.join(os.path.dirname(os.path.normpath(a.runs_dir)), "report")
    os.makedirs(out, exist_ok=True)
    seeds = seeds_of(a.runs_dir, a.cycles)
    if not seeds:
        sys.exit(f"score_reproduction.py: no seed in {a.runs_dir} has all of {', '.join(compare_cases.CASES)} (folders <case>/seed<S>/ with series.h5)")
    per_seed, force_rows, cycles_used = {}, [], {}
    for seed, dirs in seeds.items():
        c = {case: summarise(d, a.cycles) for case, d in dirs.items()}
        rows, n = compare_cases.score(c)
        per_seed[seed] = rows
        cycles_used[seed] = n
        for case, d in dirs.items():
            x = c[case]
            t0 = float(x["rows"][0]["t_start"])
            t1 = float(x["rows"][-1]["t_start"]) + (float(x["rows"][-1]["t_start"]) - t0) / max(1, len(x["rows"]) - 1)
            snaps = snapshot_forces(d, t0, t1)
            row = {"case": case, "seed": seed, "snapshots": len(snaps)}
            for k in ("sb_max", "sb_p99", "sb_p95", "bb_max", "bb_p99", "bb_p95", "top_stone_share"):
                row[k] = float(np.median([s[k] for s in snaps])) if snaps else math.nan
            row["series_max_sb"] = float(np.max([r["max_force_sleeper_ballast"] for r in x["rows"]]))
            force_rows.append(row)

    keys = [(r["quantity"], r["case"]) for r in next(iter(per_seed.values()))]
    table = []
    for qi, key in enumerate(keys):
        entries = []
        for seed, rows in per_seed.items():
            hit = [r for r in rows if (r["quantity"], r["case"]) == key]
            if hit:
                entries.append((seed, hit[0]))
        nums = [[float(v) for v in NUMBER.findall(r["ours"])] for _, r in entries]
        width = min(len(v) for v in nums) if nums else 0
        cols = [mean_sd([v[j] for v in nums]) for j in range(width)]
        held = sum(r["match"] == "yes" for _, r in entries)
        template = NUMBER.sub("{}", entries[0][1]["ours"], count=width) if width else entries[0][1]["ours"]
        if width and template.count("{}") == width:
            ours = template.format(*cols)
        else:  # a verdict without numbers: each seed's
            ours = ", ".join(f"{seed}: {r['ours']}" for seed, r in entries)
        table.append({"quantity": key[0], "case": key[1], "ours (mean ± sd over seeds)": ours, "paper": entries[0][1]["paper"],
                      "holds in": f"{held} of {len(entries)}", "match": "yes" if held == len(entries) else "no",
                      "by_construction": entries[0][1]["by_construction"]})
    with open(os.path.join(out, "score.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0].keys()))
        w.writeheader()
        w.writerows(table)
    with open(os.path.join(out, "forces.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(force_rows[0].keys()))
        w.writeheader()
        w.writerows(force_rows)
    scored = [r for r in table if not r["by_construction"]]
    with open(os.path.join(out, "score.md"), "w") as f:
        f.write(f"# Reproduction scored over {len(seeds)} bed seed(s): {', '.join(seeds)}\n\n")
        f.write("Cycles scored per seed: " + ", ".join(f"{s} {n}" for s, n in cycles_used.items()) +
                ". A row matches only if it holds in every seed.\n\n")
        f.write("| quantity | case | ours (mean ± sd over seeds) | paper | holds in | match |\n|---|---|---|---|---|---|\n")
        for r in scored:
            f.write(f"| {r['quantity']} | {r['case']} | {r['ours (mean ± sd over seeds)']} | {r['paper']} | {r['holds in']} | {r['match']} |\n")
        f.write(f"\n**{sum(r['match'] == 'yes' for r in scored)} of {len(scored)} rows match in every seed.**\n\n")
        f.write("Rows that hold by construction (not counted):\n\n| quantity | case | ours | holds in | why |\n|---|---|---|---|---|\n")
        for r in table:
            if r["by_construction"]:
                f.write(f"| {r['quantity']} | {r['case']} | {r['ours (mean ± sd over seeds)']} | {r['holds in']} | {r['by_construction']} |\n")
        f.write("\n## Contact forces as distributions (median over snapshots; mean ± sd over seeds)\n\n")
        f.write("| case | snapshots | sleeper-ballast max / p99 / p95 [N] | ballast-ballast max / p99 / p95 [N] | top stone's share of the sleeper force | series max, sleeper-ballast [N] |\n")
        f.write("|---|---:|---|---|---:|---:|\n")
        for case in compare_cases.CASES:
            rs = [r for r in force_rows if r["case"] == case]
            f.write(f"| {case} | {sum(r['snapshots'] for r in rs)} | "
                    + " / ".join(mean_sd([r[k] for r in rs]) for k in ("sb_max", "sb_p99", "sb_p95")) + " | "
                    + " / ".join(mean_sd([r[k] for r in rs]) for k in ("bb_max", "bb_p99", "bb_p95")) + " | "
                    + mean_sd([r["top_stone_share"] for r in rs]) + " | " + mean_sd([r["series_max_sb"] for r in rs]) + " |\n")
    sys.stdout.write(open(os.path.join(out, "score.md")).read())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
