#!/usr/bin/python3
"""Accuracy against speed on the reduced glued box (issue 6; docs/accuracy-vs-speed.md).

usage: accuracy_vs_speed.py run OUT [--jobs J] [--np P] [--cycles C] [--case CASE] [--only NAME,...]
                                   [--bed DIR] [--scale S] [--case-options "..."]
       accuracy_vs_speed.py report OUT
       accuracy_vs_speed.py replot REPORT.md OUT

`run` prepares the reduced box of the README demo (quarter box, 0.15 m of ballast under a sleeper
of half the paper's width and height) at each resolution the study needs, then runs the load case
(default glue48, load x 0.25, C cycles after a 20 ms ramp and a 30 ms hold) once per variant below,
J runs at a time on P ranks each. Every variant changes one setting of the default run ("base");
a finished run (OUT/runs/NAME/case.txt) is not run again. --bed uses a prepared bed (a folder of
scripts/prepare_bed.sh, or any folder with bed.h5 and bed.opts) for the default resolution instead
of preparing one; --scale and --case-options replace the load scale and the options given to every
run after the case's (by default the reduced box's: ramp 20 ms, hold 30 ms, a series row every 100
steps, and f = 0.2, the study's base; without -time_safety there a run takes the box cases' 0.4 of
inputs/box/load_case.opts).

`report` reads every run, and writes OUT/accuracy_vs_speed.csv, OUT/accuracy_vs_speed.md and
OUT/pareto.png: per variant the cost (wall time of the whole run, time per step, steps) and the
model it makes (pebble contacts per touching stone pair, bonds per bonded stone pair), and its
error against the reference of its axis (the finest setting of a numerical parameter, the default
for a choice of model or bookkeeping) in the settlement at the end of the last cycle, the energy
shares of the last cycle (A15) and the largest sleeper-ballast and ballast-ballast forces over
the cycles. Whether a variant's trajectory is bitwise that of its reference is checked on the
sampled settlement and peak forces.

`replot` draws OUT/pareto.png again from the "One bed per setting" table of a report kept in the
docs (docs/accuracy-vs-speed.md) when the runs themselves are gone: the same figure, with the
settings' descriptions as labels.

Environment: BUILD (default build), MPIRUN, as for scripts/prepare_bed.sh and scripts/run_case.sh.
"""
import argparse
import csv
import math
import os
import re
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cycle_analysis  # noqa: E402
import plot_style  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# The reduced box of scripts/demo_box.sh (its sleeper and seating force scaled with the load).
BED_OPTIONS = ["--box", "0.3,0.175,0.25", "--sleeper", "--sleeper-size", "0.15,0.1", "--depth-under", "0.15",
               "--sleeper-mass", "5.75", "--seat-force", "56.4"]
# f = 0.2 (the spec's default) is the study's base; the box cases run at 0.4 (inputs/box/load_case.opts).
CASE_OPTIONS = ["-train_ramp", "0.02", "-train_hold", "0.03", "-output_series_every", "100", "-time_safety", "0.2"]
LOAD_SCALE = "0.25"
DEFAULT_RESOLUTION = 10

# name, axis, setting shown in the table, bed (pebbles per stone, or "Ns<seed>" for another random
# bed of N pebbles), extra engine options
VARIANTS = [
    ("base", "default", "f = 0.2, 10 pebbles, skin 0.5 mm", 10, []),
    ("base_repeat", "timing noise", "base again", 10, []),
    ("dt_f0.1", "time step", "f = 0.1", 10, ["-time_safety", "0.1"]),
    ("dt_f0.4", "time step", "f = 0.4", 10, ["-time_safety", "0.4"]),
    ("dt_f0.7", "time step", "f = 0.7", 10, ["-time_safety", "0.7"]),
    ("res1", "pebbles per stone", "1 (spheres)", 1, []),
    ("res5", "pebbles per stone", "5", 5, []),
    ("res20", "pebbles per stone", "20", 20, []),
    ("bsn_single", "BS-N sub-bonds", "1 disk (no 7-sub-bond refinement)", 10, ["-bond_refine_bsn", "false"]),
    ("classic", "bond model", "classic parallel bond", 10, ["-bond_model", "classic"]),
    ("track_off", "energy tracking", "off", 10, ["-energy_track", "false"]),
    ("output_off", "per-contact output", "off (no snapshots)", 10, ["-output_snapshots", "false"]),
    ("output_dense", "per-contact output", "every 10 000 steps", 10, ["-output_snapshot_every", "10000"]),
    ("skin_0.25mm", "neighbour skin", "0.25 mm", 10, ["-neighbor_skin", "0.00025"]),
    ("skin_1mm", "neighbour skin", "1 mm", 10, ["-neighbor_skin", "0.001"]),
    ("skin_2mm", "neighbour skin", "2 mm", 10, ["-neighbor_skin", "0.002"]),
    # The same recipe with other seeds: how far equally valid beds differ (no setting changed), and
    # the resolution over three beds each (the ensemble table).
    ("seed2", "bed realisation", "10 pebbles, seed 2", "10s2", []),
    ("res10_seed3", "bed realisation", "10 pebbles, seed 3", "10s3", []),
    *[(f"res{n}_seed{k}", "bed realisation", f"{n} pebble{'s' if n > 1 else ''}, seed {k}", f"{n}s{k}", []) for n in (1, 5, 20) for k in (2, 3)],
    # Two settings at once, the candidates for a cheaper full box.
    ("fast_f0.4_res5", "combined", "f = 0.4 and 5 pebbles", 5, ["-time_safety", "0.4"]),
    ("fast_f0.7_res5", "combined", "f = 0.7 and 5 pebbles", 5, ["-time_safety", "0.7"]),
]
# The reference each axis is measured against: the finest setting of a numerical parameter; for a
# choice of model or of bookkeeping, the default (the paper's model; what the other choice changes).
REFERENCE = {"time step": "dt_f0.1", "pebbles per stone": "res20", "combined": "res5"}
# Another bed of N pebbles is measured against the seed-1 bed of N pebbles.
VARIANT_REFERENCE = {**{f"res{n}_seed{k}": f"res{n}" for n in (1, 5, 20) for k in (2, 3)}, "res10_seed3": "base"}
# The runs of each resolution on the beds of seeds 1, 2, 3.
ENSEMBLE = {n: [f"res{n}", f"res{n}_seed2", f"res{n}_seed3"] for n in (1, 5, 20)}
ENSEMBLE[10] = ["base", "seed2", "res10_seed3"]
BASE_ON_AXIS = {"time step": ("f = 0.2 (base)", "dt_f0.1"), "pebbles per stone": ("10 (base)", "res5")}
# Rough cost relative to base, to start the longest runs first.
COST = {"dt_f0.1": 2.0, "res20": 2.0, "res20_seed2": 2.0, "res20_seed3": 2.0, "output_dense": 1.2, "skin_0.25mm": 1.2, "res1": 0.4, "res5": 0.7,
        "dt_f0.4": 0.5, "dt_f0.7": 0.3}


SHARES = ("share_elastic", "share_viscous", "share_friction", "share_damping")


def bed_spec(bed):
    """Pebbles per stone and seed of a bed key (10, or "10s2": 10 pebbles, seed 2)."""
    n, _, seed = str(bed).partition("s")
    return int(n), int(seed or 1)


def bed_dir(out, n, given=None):
    if given and n == DEFAULT_RESOLUTION:
        return given
    return os.path.join(out, "beds", f"n{n}")


def run_dir(out, name):
    return os.path.join(out, "runs", name)


def sh(cmd, log):
    with open(log, "w") as f:
        r = subprocess.run(cmd, cwd=ROOT, stdout=f, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed (exit {r.returncode}); see {log}")


def prepare(out, bed, np_, given):
    d = bed_dir(out, bed, given)
    if os.path.exists(os.path.join(d, "bed.opts")):
        return
    os.makedirs(os.path.dirname(d), exist_ok=True)
    n, seed = bed_spec(bed)
    sh(["bash", "scripts/prepare_bed.sh", d, *BED_OPTIONS, "--spheres", str(n), "--seed", str(seed), "--np", str(np_)],
       os.path.join(out, "beds", f"prepare_n{bed}.log"))


def run_variant(out, variant, args):
    name, _, _, n, extra = variant
    d = run_dir(out, name)
    if os.path.exists(os.path.join(d, "case.txt")):
        return
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(os.path.dirname(d), exist_ok=True)
    case_options = CASE_OPTIONS if args.case_options is None else args.case_options.split()
    sh(["bash", "scripts/run_case.sh", args.case, bed_dir(out, n, args.bed), d, "--np", str(args.np),
        "--cycles", str(args.cycles), "--scale", args.scale, "--", *case_options, *extra], d + ".log")


def cmd_run(args):
    out = os.path.abspath(args.out)
    if args.bed:
        args.bed = os.path.abspath(args.bed)
    chosen = [v for v in VARIANTS if not args.only or v[0] in args.only.split(",")]
    with ThreadPoolExecutor(args.jobs) as pool:
        resolutions = sorted({v[3] for v in chosen}, key=lambda b: -bed_spec(b)[0])
        list(pool.map(lambda n: prepare(out, n, args.np, args.bed), resolutions))
        order = sorted(chosen, key=lambda v: -COST.get(v[0], 1.0))
        list(pool.map(lambda v: run_variant(out, v, args), order))
    cmd_report(args)


def engine_numbers(log):
    """Steps, engine wall time and bond census from the engine's log."""
    text = open(log).read()
    m = re.search(r"^done: (\d+) steps in ([0-9.]+) s", text, re.M)
    b = re.search(r"([0-9.e+-]+) pebble bonds per bonded stone pair", text)
    r = re.search(r"energy residual \S+ \(relative ([0-9.e+-]+)\)", text)
    return {"steps": int(m.group(1)), "wall_s": float(m.group(2)),
            "bonds_per_bonded_pair": float(b.group(1)) if b else math.nan,
            "residual": float(r.group(1)) if r else math.nan}


def summarise(out, name):
    d = run_dir(out, name)
    s = cycle_analysis.read_series(d)
    rows = cycle_analysis.analyse(s)
    last = rows[-1]
    e = engine_numbers(os.path.join(d, "run.log"))
    starts = cycle_analysis.cycle_bounds(s)
    k0 = starts[0]
    return {
        **e,
        "us_per_step": 1e6 * e["wall_s"] / e["steps"],
        "cycles": len(rows),
        "steps_per_cycle": float(s["step"][starts[-1]] - s["step"][starts[0]]) / len(rows),
        "contacts_per_stone_pair": last["contacts_ballast_ballast_mean"] / max(1.0, last["stone_pairs_in_contact_mean"]),
        "settlement_um": 1e6 * last["settlement"],
        **{k: last[k] for k in SHARES},
        "max_force_sb": max(r["max_force_sleeper_ballast"] for r in rows),
        "max_force_bb": max(r["max_force_ballast_ballast"] for r in rows),
        "balance_mismatch": max(r["balance_mismatch"] for r in rows),
        "_trajectory": np.concatenate([s["settlement"][k0:], s["max_force_sleeper_ballast"][k0:],
                                       s["max_force_ballast_ballast"][k0:], s["time"][k0:]]),
    }


def rel(a, b):
    return 100 * abs(a - b) / abs(b) if b else math.nan


def cmd_report(args):
    out = os.path.abspath(args.out)
    have = [v for v in VARIANTS if os.path.exists(os.path.join(run_dir(out, v[0]), "case.txt"))]
    res = {v[0]: summarise(out, v[0]) for v in have}
    if "base" not in res:
        sys.exit("accuracy_vs_speed.py: the base run is missing; run it first")
    base = res["base"]
    table = []
    # The default run is also the middle setting of the axes measured against a finer reference.
    rows = list(have)
    for axis, (setting, after) in BASE_ON_AXIS.items():
        if REFERENCE[axis] in res and after in res:
            at = next(i for i, v in enumerate(rows) if v[0] == after)
            rows.insert(at + 1, ("base", axis, setting, DEFAULT_RESOLUTION, []))
    for name, axis, setting, n, extra in rows:
        r = res[name]
        ref_name = VARIANT_REFERENCE.get(name, REFERENCE.get(axis, "base"))
        ref = res.get(ref_name)
        row = {"variant": name, "axis": axis, "setting": setting, "bed": n, "options": " ".join(extra),
               "reference": ref_name if ref else "-"}
        for k, v in r.items():
            if not k.startswith("_"):
                row[k] = v
        row["cost_vs_base"] = r["wall_s"] / base["wall_s"]
        row["steps_vs_base"] = r["steps"] / base["steps"]
        tracked = "-energy_track" not in extra
        if ref is not None and name != ref_name:
            row["err_settlement_pct"] = rel(r["settlement_um"], ref["settlement_um"])
            row["err_shares_points"] = max(abs(r[k] - ref[k]) for k in SHARES) if tracked else math.nan
            row["err_force_sb_pct"] = rel(r["max_force_sb"], ref["max_force_sb"])
            row["err_force_bb_pct"] = rel(r["max_force_bb"], ref["max_force_bb"])
            same = r["_trajectory"].shape == ref["_trajectory"].shape and np.array_equal(r["_trajectory"], ref["_trajectory"])
            row["bitwise_as_reference"] = "yes" if same else "no"
        else:
            for k in ("err_settlement_pct", "err_shares_points", "err_force_sb_pct", "err_force_bb_pct"):
                row[k] = 0.0 if ref is not None else math.nan
            row["bitwise_as_reference"] = "(reference)" if ref is not None else "-"
        if not tracked:
            for k in (*SHARES, "balance_mismatch", "residual"):
                row[k] = math.nan
        table.append(row)
    keys = list(table[0].keys())
    with open(os.path.join(out, "accuracy_vs_speed.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(table)
    ensemble = ensemble_table(res)
    write_markdown(table, ensemble, out, args)
    plot(table, out)
    print(open(os.path.join(out, "accuracy_vs_speed.md")).read())


ENSEMBLE_KEYS = ("us_per_step", "contacts_per_stone_pair", "settlement_um", *SHARES, "max_force_sb", "max_force_bb")


def ensemble_table(res):
    """Mean and standard deviation over the beds of each resolution, and how far each mean lies from
    the finest one's in units of the standard error of the difference (|z| > 2: a real difference)."""
    rows = []
    for n, names in sorted(ENSEMBLE.items()):
        runs = [res[x] for x in names if x in res]
        if len(runs) < 2:
            continue
        row = {"pebbles": n, "beds": len(runs)}
        for k in ENSEMBLE_KEYS:
            v = np.array([r[k] for r in runs])
            row[k] = (float(v.mean()), float(v.std(ddof=1)), len(v))
        rows.append(row)
    finest = max(rows, key=lambda r: r["pebbles"]) if rows else None
    for row in rows:
        for k in ENSEMBLE_KEYS:
            (m, sd, c), (m0, sd0, c0) = row[k], finest[k]
            se = math.sqrt(sd * sd / c + sd0 * sd0 / c0)
            row[f"z_{k}"] = (m - m0) / se if se > 0 else math.nan
    return rows


def fmt(v, spec):
    return "n/a" if isinstance(v, float) and math.isnan(v) else format(v, spec)


def write_markdown(table, ensemble, out, args):
    with open(os.path.join(out, "accuracy_vs_speed.md"), "w") as f:
        f.write(f"# Accuracy against speed: reduced box, {getattr(args, 'case', 'glue48')}, "
                f"{table[0]['cycles']} cycles\n\n")
        f.write("| axis | setting | wall [s] | cost vs base | steps vs base | µs/step | steps/cycle | contacts per stone pair (A29) "
                "| bonds per bonded stone pair | settlement [µm] | shares E/V/F/D [%] (last cycle) "
                "| max force S-B / B-B [N] | reference | error settlement [%] | error shares [points] "
                "| error force S-B / B-B [%] | bitwise as reference | energy residual (relative) |\n")
        f.write("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|---|---:|---:|---|---|---:|\n")
        for r in table:
            shares = "/".join(fmt(r[k], ".1f") for k in SHARES)
            f.write(f"| {r['axis']} | {r['setting']} | {r['wall_s']:.1f} | {r['cost_vs_base']:.2f} | "
                    f"{r['steps_vs_base']:.2f} | {r['us_per_step']:.0f} | {r['steps_per_cycle']:.0f} | {r['contacts_per_stone_pair']:.3f} | "
                    f"{fmt(r['bonds_per_bonded_pair'], '.2f')} | {r['settlement_um']:.3f} | {shares} | "
                    f"{r['max_force_sb']:.0f} / {r['max_force_bb']:.0f} | {r['reference']} | "
                    f"{fmt(r['err_settlement_pct'], '.2f')} | {fmt(r['err_shares_points'], '.2f')} | "
                    f"{fmt(r['err_force_sb_pct'], '.2f')} / {fmt(r['err_force_bb_pct'], '.2f')} | "
                    f"{r['bitwise_as_reference']} | {fmt(r['residual'], '.1e')} |\n")
        if ensemble:
            f.write("\n## Resolution over several beds (mean ± standard deviation; z: distance of the mean from the "
                    f"{max(r['pebbles'] for r in ensemble)}-pebble mean in standard errors)\n\n")
            f.write("| pebbles | beds | µs/step | contacts per stone pair | settlement [µm] | elastic % | viscous % "
                    "| friction % | damping % | max force S-B [N] | max force B-B [N] |\n")
            f.write("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n")
            for r in ensemble:
                cells = []
                for k in ENSEMBLE_KEYS:
                    m, sd, _ = r[k]
                    spec = ".0f" if k in ("us_per_step", "max_force_sb", "max_force_bb") else (".3f" if k == "contacts_per_stone_pair" else ".1f")
                    z = r[f"z_{k}"]
                    finest = r["pebbles"] == max(e["pebbles"] for e in ensemble)
                    shown_z = not (finest or k == "us_per_step" or math.isnan(z))
                    cells.append(f"{m:{spec}} ± {sd:{spec}}" + (f" (z {z:+.1f})" if shown_z else ""))
                f.write(f"| {r['pebbles']} | {r['beds']} | " + " | ".join(cells) + " |\n")


def pareto(points):
    """Indices of the points no other point beats in both cost and error."""
    keep = []
    for i, (c, e) in enumerate(points):
        if not any((c2 <= c and e2 <= e) and (c2 < c or e2 < e) for j, (c2, e2) in enumerate(points) if j != i):
            keep.append(i)
    return sorted(keep, key=lambda i: points[i][0])


def plot(table, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (("err_settlement_pct", "settlement error [%]"), ("err_force_sb_pct", "sleeper-ballast max force error [%]"),
              ("err_shares_points", "energy share error [points]"))
    fig, axes = plt.subplots(1, 3, figsize=(16, 5.5))
    traded = ("time step", "pebbles per stone", "BS-N sub-bonds", "bond model", "combined")
    ax_labels = {}
    for ax, (key, title) in zip(axes, panels):
        # Every traded setting against the reference of its axis (the default run as the middle of
        # its two axes); the Pareto front over them.
        rows = [r for r in table if r["axis"] in traded and not math.isnan(r[key])]
        pts = [(r["cost_vs_base"], r[key]) for r in rows]
        labels = []  # (x, y, text, colour), placed once the axes are final
        for r, (c, e) in zip(rows, pts):
            ax.plot(c, e, "o", color="C3" if r["variant"] == "base" else "C0")
            labels.append((c, e, r["variant"] if r["variant"] != "base" else f"base vs {r['reference']}", "black"))
        ax_labels[key] = labels
        front = pareto(pts)
        ax.plot([pts[i][0] for i in front], [pts[i][1] for i in front], "-", color="C1", lw=1, label="Pareto front")
        # Bookkeeping that leaves the trajectory bitwise unchanged costs only time.
        for r in table:
            if r["axis"] in ("energy tracking", "per-contact output") and not math.isnan(r[key]):
                ax.plot(r["cost_vs_base"], r[key], "s", color="0.6")
                labels.append((r["cost_vs_base"], r[key], r["variant"], "0.4"))
        # The floors no setting can beat: a perturbation of the trajectory (the skin changes only
        # when the time step is re-estimated) and another equally valid bed.
        for axis, style, label in (("neighbour skin", "--", "trajectory noise (skin runs, max)"),
                                   ("bed realisation", ":", "another bed (median)")):
            v = [r[key] for r in table if r["axis"] == axis and not math.isnan(r[key])]
            if v:
                ax.axhline(max(v) if axis == "neighbour skin" else float(np.median(v)), ls=style, color="0.3", lw=1,
                           label=label)
        ax.set_xscale("log")
        ax.set_yscale("symlog", linthresh=0.1)
        ax.set_ylim(bottom=0, top=3 * max([1.0] + [e for _, e, _, _ in labels]))  # room above the top point's label
        ax.margins(x=0.12)
        ax.set_xlabel("wall time relative to base")
        ax.set_ylabel(title)
        ax.grid(alpha=0.3)
        # The legend under the panel, where it hides no point.
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False)
    fig.suptitle("accuracy against speed (each variant against the reference of its axis)")
    fig.tight_layout()
    for ax, (key, _) in zip(axes, panels):
        rows = ax_labels[key]
        plot_style.place_labels(ax, [l[0] for l in rows], [l[1] for l in rows], [l[2] for l in rows],
                                fontsize=[7 if l[3] == "black" else 6 for l in rows], color=[l[3] for l in rows])
    fig.savefig(os.path.join(out, "pareto.png"), dpi=110)


def table_from_report(path):
    """The rows of the per-setting table of a markdown report (its header starts '| axis | setting')."""
    rows, header = [], None
    for line in open(path):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if header is None:
            if cells[:2] == ["axis", "setting"]:
                header = cells
            continue
        if not line.startswith("|"):
            break
        if set(cells[0]) <= set("-:"):
            continue
        r = dict(zip(header, cells))

        def number(text):
            try:
                return float(text)
            except ValueError:
                return float("nan")

        sb = r["error force S-B / B-B [%]"].split("/")[0]
        rows.append({"axis": r["axis"], "variant": "base" if r["axis"] == "default" else r["setting"],
                     "reference": r["reference"], "cost_vs_base": number(r["cost vs base"]),
                     "err_settlement_pct": number(r["error settlement [%]"]), "err_force_sb_pct": number(sb),
                     "err_shares_points": number(r["error shares [points]"])})
    if not rows:
        sys.exit(f"{path}: no table with a header '| axis | setting | ...'")
    return rows


def cmd_replot(args):
    os.makedirs(args.out, exist_ok=True)
    plot(table_from_report(args.report), args.out)
    print(f"{os.path.join(args.out, 'pareto.png')}: redrawn from {args.report}")


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("out")
    r.add_argument("--jobs", type=int, default=2)
    r.add_argument("--np", type=int, default=1)
    r.add_argument("--cycles", type=int, default=3)
    r.add_argument("--case", default="glue48")
    r.add_argument("--only", default="")
    r.add_argument("--bed", default=None)
    r.add_argument("--scale", default=LOAD_SCALE)
    r.add_argument("--case-options", default=None)
    q = sub.add_parser("report")
    q.add_argument("out")
    q.add_argument("--case", default="glue48")
    g = sub.add_parser("replot")
    g.add_argument("report")
    g.add_argument("out")
    args = p.parse_args(argv)
    {"run": cmd_run, "report": cmd_report, "replot": cmd_replot}[args.cmd](args)


if __name__ == "__main__":
    main(sys.argv[1:])
