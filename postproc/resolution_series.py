#!/usr/bin/python3
"""Resolution series of the reduced glued box at two stiffness readings (issue 19; docs/accuracy-vs-speed.md,
"Resolution at constant stone-pair stiffness").

usage: resolution_series.py run OUT [--pebbles 5,10,20,40] [--seeds 1,2,3] [--jobs J] [--np P] [--cycles C]
                                    [--case glue48] [--time-safety F]
       resolution_series.py report OUT

For every pebble count N and bed seed S, `run` prepares the reduced box of accuracy_vs_speed.py
(the README demo's quarter box) with N pebbles per stone (OUT/beds/nNsS), measures its M, the
touching pebble contacts per touching stone pair at rest (from the bed's checkpoint), and runs the
load case twice from that bed (OUT/runs/nNsS_pebble, OUT/runs/nNsS_pair):
  pebble  k_n and k_s per pebble contact (the paper's reading): a stone pair that touches at M
          pebbles is M times as stiff as -contact_kn, and M grows with N;
  pair    -contact_pebbles_per_stone_contact M: the stone pair's stiffness held at -contact_kn
          whatever N (the bond stiffness comes from the glue and is not changed).
Both runs start from the same bed, so the two readings differ in the contact stiffness only. A
finished run (its case.txt) or bed (its bed.opts) is not made again: re-run to continue.

`report` writes OUT/resolution_series.csv (one row per run), OUT/resolution_series.md (per reading
and N: mean ± standard deviation over the seeds of M, µs/step, steps per cycle, settlement at the
end of the last cycle, the four energy shares of the last cycle and the peak forces; z: the distance
of each mean from the finest N's mean of the same reading in standard errors) and
OUT/resolution_series.png.

Environment: BUILD (default build), MPIRUN, as for scripts/prepare_bed.sh and scripts/run_case.sh.
"""
import argparse
import csv
import math
import os
import shutil
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import accuracy_vs_speed as avs  # noqa: E402  (the reduced box, its bed recipe and run summary)

READINGS = ("pebble", "pair")
READING_LABEL = {"pebble": "k per pebble contact", "pair": "k per stone pair (÷ M)"}
PEBBLE_ID_STRIDE = 1024  # a pebble's contact key is its stone's index × 1024 + the pebble's (checkpoint.cpp)
KEYS = ("M", "us_per_step", "steps_per_cycle", "settlement_um", *avs.SHARES, "max_force_sb", "max_force_bb",
        "bonds_per_bonded_pair")


def contacts_per_stone_pair(lo, hi):
    """Touching pebble contacts per touching stone pair: M of a bed, from the contact keys of its
    checkpoint (walls have negative keys; two pebbles of one stone never touch)."""
    lo, hi = np.asarray(lo), np.asarray(hi)
    pair = (lo >= 0) & (hi >= 0)
    stones = np.stack([lo[pair] // PEBBLE_ID_STRIDE, hi[pair] // PEBBLE_ID_STRIDE], axis=1)
    stones = stones[stones[:, 0] != stones[:, 1]]
    if len(stones) == 0:
        raise ValueError("no touching stone pair in the bed")
    return len(stones) / len(np.unique(np.sort(stones, axis=1), axis=0))


def bed_m(bed):
    import h5py

    with h5py.File(os.path.join(bed, "bed.h5"), "r") as f:
        return contacts_per_stone_pair(f["contacts/lo"][...], f["contacts/hi"][...])


def run_name(n, seed, reading):
    return f"n{n}s{seed}_{reading}"


def run_one(out, n, seed, reading, args):
    d = avs.run_dir(out, run_name(n, seed, reading))
    if os.path.exists(os.path.join(d, "case.txt")):
        return
    bed = avs.bed_dir(out, f"{n}s{seed}")
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(os.path.dirname(d), exist_ok=True)
    extra = [*avs.CASE_OPTIONS, "-time_safety", str(args.time_safety)]
    if reading == "pair":
        extra += ["-contact_pebbles_per_stone_contact", f"{bed_m(bed):.6g}"]
    avs.sh(["bash", "scripts/run_case.sh", args.case, bed, d, "--np", str(args.np), "--cycles", str(args.cycles),
            "--scale", avs.LOAD_SCALE, "--", *extra], d + ".log")


def cmd_run(args):
    out = os.path.abspath(args.out)
    pebbles = [int(x) for x in args.pebbles.split(",")]
    seeds = [int(x) for x in args.seeds.split(",")]
    # Seed by seed, so that a series cut short has every resolution on the same beds.
    beds = [(n, s) for s in seeds for n in sorted(pebbles)]

    def bed_and_runs(b):
        avs.prepare(out, f"{b[0]}s{b[1]}", args.np, None)
        for reading in READINGS:
            run_one(out, *b, reading, args)

    with ThreadPoolExecutor(args.jobs) as pool:
        list(pool.map(bed_and_runs, beds))
    cmd_report(args)


def read_runs(out):
    """One summary per finished run: N, seed, reading and the quantities of KEYS."""
    rows = []
    runs = os.path.join(out, "runs")
    for name in sorted(os.listdir(runs)) if os.path.isdir(runs) else []:
        head, _, reading = name.partition("_")
        if reading not in READINGS or not os.path.exists(os.path.join(runs, name, "case.txt")):
            continue
        n, _, seed = head[1:].partition("s")
        r = avs.summarise(out, name)
        r.update(N=int(n), seed=int(seed), reading=reading, M=bed_m(avs.bed_dir(out, f"{n}s{seed}")))
        rows.append(r)
    return rows


def ensemble(rows):
    """Mean, standard deviation and count over the seeds per (reading, N), with z of each mean
    against the finest N's mean of the same reading (|z| > 2: more than the beds' spread explains)."""
    table = []
    for reading in READINGS:
        groups = {}
        for r in rows:
            if r["reading"] == reading:
                groups.setdefault(r["N"], []).append(r)
        stats = {}
        for n, g in groups.items():
            stats[n] = {k: (float(np.mean([r[k] for r in g])),
                            float(np.std([r[k] for r in g], ddof=1)) if len(g) > 1 else math.nan, len(g)) for k in KEYS}
        if not stats:
            continue
        finest = max(stats)
        for n in sorted(stats):
            row = {"reading": reading, "N": n, "beds": stats[n]["M"][2], **stats[n]}
            for k in KEYS:
                (m, sd, c), (m0, sd0, c0) = stats[n][k], stats[finest][k]
                se = math.sqrt(sd * sd / c + sd0 * sd0 / c0) if c > 1 and c0 > 1 else math.nan
                row[f"z_{k}"] = (m - m0) / se if n != finest and se > 0 else math.nan
            table.append(row)
    return table


COLUMNS = (("M", "M (contacts per stone pair)", ".3f"), ("us_per_step", "µs/step", ".0f"),
           ("steps_per_cycle", "steps/cycle", ".0f"), ("settlement_um", "settlement [µm]", ".2f"),
           ("share_elastic", "elastic %", ".1f"), ("share_viscous", "viscous %", ".1f"),
           ("share_friction", "friction %", ".1f"), ("share_damping", "damping %", ".2f"),
           ("max_force_sb", "max force S-B [N]", ".0f"), ("max_force_bb", "max force B-B [N]", ".0f"),
           ("bonds_per_bonded_pair", "bonds per bonded stone pair", ".2f"))


def cell(stat, z, spec):
    m, sd, _ = stat
    text = f"{m:{spec}}" + ("" if math.isnan(sd) else f" ± {sd:{spec}}")
    return text + ("" if math.isnan(z) else f" (z {z:+.1f})")


def write_report(rows, table, out):
    keys = ["reading", "N", "seed", *KEYS, "cycles", "steps", "wall_s", "residual"]
    with open(os.path.join(out, "resolution_series.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        w.writerows(sorted(rows, key=lambda r: (r["reading"], r["N"], r["seed"])))
    cycles = sorted({r["cycles"] for r in rows})
    with open(os.path.join(out, "resolution_series.md"), "w") as f:
        f.write(f"# Resolution series: reduced box, {len(rows)} runs, {'/'.join(map(str, cycles))} cycles\n\n"
                "Mean ± standard deviation over the bed seeds; z: distance of the mean from the finest "
                "resolution's mean of the same reading, in standard errors.\n\n")
        f.write("| stiffness | pebbles | beds | " + " | ".join(c[1] for c in COLUMNS) + " |\n")
        f.write("|---|---:|---:|" + "---:|" * len(COLUMNS) + "\n")
        for r in table:
            cells = [cell(r[k], r[f"z_{k}"] if k not in ("us_per_step", "M") else math.nan, spec) for k, _, spec in COLUMNS]
            f.write(f"| {READING_LABEL[r['reading']]} | {r['N']} | {r['beds']} | " + " | ".join(cells) + " |\n")
    plot(table, out)


def plot(table, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (("settlement_um", "settlement, end of last cycle [µm]"), ("share_elastic", "elastic share [%]"),
              ("share_viscous", "viscous (bond) share [%]"), ("share_friction", "friction share [%]"),
              ("max_force_sb", "max sleeper-ballast force [N]"), ("M", "M: contacts per touching stone pair"))
    fig, axes = plt.subplots(2, 3, figsize=(14, 7.5))
    for ax, (key, title) in zip(axes.flat, panels):
        for k, reading in enumerate(READINGS):
            rs = [r for r in table if r["reading"] == reading]
            if not rs:
                continue
            x = np.array([r["N"] for r in rs]) * (1.0 + 0.03 * (k - 0.5))  # the readings side by side
            ax.errorbar(x, [r[key][0] for r in rs], yerr=[0 if math.isnan(r[key][1]) else r[key][1] for r in rs],
                        fmt="o-", capsize=3, label=READING_LABEL[reading])
        ax.set_xscale("log")
        ns = sorted({r["N"] for r in table})
        ax.set_xticks(ns)
        ax.set_xticklabels([str(n) for n in ns])
        ax.set_xlabel("pebbles per stone")
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=8)
    fig.suptitle("reduced glued box: resolution at two stiffness readings (mean ± sd over bed seeds)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "resolution_series.png"), dpi=110)


def cmd_report(args):
    out = os.path.abspath(args.out)
    rows = read_runs(out)
    if not rows:
        sys.exit(f"resolution_series.py: no finished run under {out}/runs")
    write_report(rows, ensemble(rows), out)
    print(open(os.path.join(out, "resolution_series.md")).read())


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("out")
    r.add_argument("--pebbles", default="5,10,20,40")
    r.add_argument("--seeds", default="1,2,3")
    r.add_argument("--jobs", type=int, default=1)
    r.add_argument("--np", type=int, default=1)
    r.add_argument("--cycles", type=int, default=3)
    r.add_argument("--case", default="glue48")
    r.add_argument("--time-safety", type=float, default=0.4)
    q = sub.add_parser("report")
    q.add_argument("out")
    args = p.parse_args(argv)
    {"run": cmd_run, "report": cmd_report}[args.cmd](args)


if __name__ == "__main__":
    main(sys.argv[1:])
