#!/usr/bin/python3
"""Per-cycle analysis of a load case (issue 5; paper Figs 13-19, 31, 33; spec §10, A15).

usage: cycle_analysis.py CASE_DIR [--out DIR] [--label NAME]

Reads CASE_DIR/series.h5 (docs/output.md) of a run with the train load. The engine writes a
series row at the first step of every cycle and restarts its energy budget when the cycles start
(-train_reset), so a cycle N (1-based) spans the rows from the boundary row of cycle N to the
boundary row of cycle N + 1, and every accumulated column counts from the cycles' start.

Per cycle (A15): the stored terms (elastic = `strain`, viscous = `bond_strain`) are their peak in
the cycle, the dissipated terms (friction = `slip`, damping = `dashpot`) their increment in it;
the shares are these four over their sum, in %. Also: the kinetic energy's peak, the largest
contact force, the sleeper's settlement at the cycle's end (permanent) and its increment, its peak in the cycle
and the resilient part (peak minus end of cycle), the contacts on the
sleeper's faces, and the energy balance of the cycle (work in minus stored change and
dissipation, relative to the work in).

Writes DIR/cycles.csv, DIR/cycles.md (the table at cycles 1, 5, 10, 25, 50, 100 and the last), and
the figures DIR/energy_series.png (Figs 13-16, 33: each energy form over time), DIR/shares.png
(Figs 17-19), DIR/contacts.png (Figs 20-22: the paper's contact counts and peak forces, A29),
DIR/settlement.png (Fig 31). DIR defaults to CASE_DIR/analysis.
"""
import argparse
import csv
import math
import os
import sys

import h5py
import numpy as np

REPORT_CYCLES = (1, 5, 10, 25, 50, 100)


def read_series(case_dir):
    with h5py.File(os.path.join(case_dir, "series.h5"), "r") as f:
        return {k: f[k][...] for k in f.keys()}


def cycle_bounds(s):
    """Row index of the first row of every cycle, and of the first row after the last one."""
    cyc = s["train_cycle"]
    starts = [k for k in range(len(cyc)) if cyc[k] >= 0 and (k == 0 or cyc[k] != cyc[k - 1])]
    return starts


def analyse(s):
    """One dict per complete cycle."""
    starts = cycle_bounds(s)
    rows = []
    for c in range(len(starts) - 1):
        a, b = starts[c], starts[c + 1]
        win = slice(a, b + 1)

        def inc(name):
            return float(s[name][b] - s[name][a])

        elastic = float(np.max(s["strain"][win]))
        viscous = float(np.max(s["bond_strain"][win]))
        friction, damping = inc("slip"), inc("dashpot")
        total = elastic + viscous + friction + damping
        stored = lambda k: s["kinetic"][k] + s["strain"][k] + s["bond_strain"][k]  # noqa: E731
        dissipated = lambda k: sum(s[n][k] for n in ("slip", "dashpot", "local_damping", "release", "bond_break"))  # noqa: E731
        work = inc("body_work") + inc("boundary_work")
        # The peak settlement of the cycle: tracked every step by the engine (the boundary row's
        # settlement_previous_cycle_peak), else the largest of the cycle's rows.
        if "settlement_previous_cycle_peak" in s and np.isfinite(s["settlement_previous_cycle_peak"][b]):
            peak = float(s["settlement_previous_cycle_peak"][b])
        else:
            peak = float(np.nanmax(s["settlement"][win]))
        mismatch = work - (stored(b) - stored(a) + dissipated(b) - dissipated(a))
        row = {
            "cycle": c + 1,
            "t_start": float(s["time"][a]),
            "elastic_peak": elastic,
            "viscous_peak": viscous,
            "friction": friction,
            "damping": damping,
            "share_elastic": 100 * elastic / total if total > 0 else math.nan,
            "share_viscous": 100 * viscous / total if total > 0 else math.nan,
            "share_friction": 100 * friction / total if total > 0 else math.nan,
            "share_damping": 100 * damping / total if total > 0 else math.nan,
            "kinetic_peak": float(np.max(s["kinetic"][win])),
            "max_contact_force": float(np.max(s["max_contact_force"][win])),
            "settlement": float(s["settlement"][b]),
            "settlement_increment": float(s["settlement"][b] - s["settlement"][a]),
            "settlement_peak": peak,
            # permanent = what stays at the cycle's end (`settlement`); resilient = what the
            # sleeper gives back after its peak in the cycle
            "resilient_settlement": peak - float(s["settlement"][b]),
            "work_in": work,
            "balance_mismatch": abs(mismatch) / abs(work) if work != 0 else math.nan,
        }
        # The paper's census (A29): contacts touching or bonded, forces with the bond's (Figs 20-22).
        for key in ("contacts_ballast_ballast", "stone_pairs_in_contact", "contacts_sleeper_ballast"):
            if key in s:
                row[f"{key}_mean"] = float(np.mean(s[key][win]))
        for key in ("max_force_ballast_ballast", "max_force_sleeper_ballast"):
            if key in s:
                row[key] = float(np.max(s[key][win]))
        for face in ("left", "bottom", "right"):
            key = f"sleeper_{face}_contacts"
            if key in s:
                row[f"{face}_contacts_mean"] = float(np.mean(s[key][win]))
            for term in ("slip", "dashpot"):
                key = f"sleeper_{face}_{term}"
                if key in s:
                    row[f"{face}_{term}"] = inc(key)
        rows.append(row)
    return rows


def report_rows(rows):
    """The cycles the table and the shares figure show: REPORT_CYCLES, and the last cycle always."""
    pick = [r for r in rows if r["cycle"] in REPORT_CYCLES]
    if rows and rows[-1] not in pick:
        pick.append(rows[-1])
    return pick


def write_tables(rows, out, label):
    with open(os.path.join(out, "cycles.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    pick = report_rows(rows)
    with open(os.path.join(out, "cycles.md"), "w") as f:
        f.write(f"# {label}: per-cycle energy shares (A15) and settlement\n\n")
        f.write("| cycle | elastic % | viscous % | friction % | damping % | elastic peak [J] | friction [J] | damping [J] "
                "| max force sleeper-ballast / ballast-ballast [N] | contacts sleeper-ballast / ballast-ballast | permanent settlement [mm] "
                "| increment [mm] | resilient [mm] | balance mismatch |\n")
        f.write("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n")
        for r in pick:
            forces = (f"{r['max_force_sleeper_ballast']:.4g} / {r['max_force_ballast_ballast']:.4g}"
                      if "max_force_sleeper_ballast" in r else f"{r['max_contact_force']:.4g}")
            counts = (f"{r['contacts_sleeper_ballast_mean']:.1f} / {r['contacts_ballast_ballast_mean']:.1f}"
                      if "contacts_sleeper_ballast_mean" in r else "-")
            f.write(f"| {r['cycle']} | {r['share_elastic']:.2f} | {r['share_viscous']:.2f} | {r['share_friction']:.2f} | "
                    f"{r['share_damping']:.2f} | {r['elastic_peak']:.4g} | {r['friction']:.4g} | {r['damping']:.4g} | "
                    f"{forces} | {counts} | {1e3 * r['settlement']:.4f} | {1e3 * r['settlement_increment']:.4f} | "
                    f"{1e3 * r['resilient_settlement']:.4f} | "
                    f"{r['balance_mismatch']:.1e} |\n")


def plot(s, rows, out, label):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    k0 = cycle_bounds(s)[0]
    t = s["time"][k0:] - s["time"][k0]
    fig, axes = plt.subplots(5, 1, figsize=(8, 11), sharex=True)
    for ax, (name, title) in zip(axes, (("strain", "elastic strain energy (Fig 13)"), ("slip", "friction energy (Fig 14)"),
                                        ("bond_strain", "viscous (bond) strain energy (Fig 15)"),
                                        ("dashpot", "damping energy (Fig 16)"), ("kinetic", "kinetic energy (Fig 33)"))):
        ax.plot(t, s[name][k0:], lw=0.8)
        ax.set_ylabel("[J]")
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time since the cycles started [s]")
    fig.suptitle(label)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "energy_series.png"), dpi=110)
    plt.close(fig)

    pick = report_rows(rows)
    fig, ax = plt.subplots(figsize=(7, 4))
    x = np.arange(len(pick))
    bottom = np.zeros(len(pick))
    for key, name in (("share_elastic", "elastic"), ("share_viscous", "viscous"), ("share_friction", "friction"),
                      ("share_damping", "damping")):
        v = np.array([r[key] for r in pick])
        ax.bar(x, v, bottom=bottom, label=name)
        bottom += v
    ax.set_xticks(x, [str(r["cycle"]) for r in pick])
    ax.set_xlabel("cycle")
    ax.set_ylabel("share [%]")
    ax.set_title(f"{label}: energy shares per cycle (Figs 17-19, A15)", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "shares.png"), dpi=110)
    plt.close(fig)

    if "contacts_sleeper_ballast_mean" in rows[0]:
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
        c = [r["cycle"] for r in rows]
        def lines(ax, curves, ylabel):
            for key, marker, name in curves:
                ax.plot(c, [r[key] for r in rows], marker, ms=3, label=name)
            ax.set_ylabel(ylabel)
            ax.legend(fontsize=8)
            ax.grid(alpha=0.3)

        lines(a1, (("contacts_sleeper_ballast_mean", "o-", "sleeper-ballast (Fig 20)"),
                   ("contacts_ballast_ballast_mean", "s-", "ballast-ballast, pebble pairs (Fig 21)"),
                   ("stone_pairs_in_contact_mean", "^-", "ballast-ballast, stone pairs")), "contacts (mean in cycle)")
        a1.set_yscale("log")
        lines(a2, (("max_force_sleeper_ballast", "o-", "sleeper-ballast"), ("max_force_ballast_ballast", "s-", "ballast-ballast")),
              "max contact force in cycle [N] (Fig 22)")
        a2.set_xlabel("cycle")
        fig.suptitle(f"{label}: contacts and peak forces (A29)", fontsize=9)
        fig.tight_layout()
        fig.savefig(os.path.join(out, "contacts.png"), dpi=110)
        plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    c = [r["cycle"] for r in rows]
    ax.plot(c, [1e3 * r["settlement"] for r in rows], "o-", ms=3, label="settlement")
    ax.plot(c, [1e3 * r["settlement_increment"] for r in rows], "s-", ms=3, label="increment per cycle")
    ax.plot(c, [1e3 * r["resilient_settlement"] for r in rows], "^-", ms=3, label="resilient (peak - end of cycle)")
    ax.set_xlabel("cycle")
    ax.set_ylabel("[mm]")
    ax.set_title(f"{label}: sleeper settlement (Fig 31)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "settlement.png"), dpi=110)
    plt.close(fig)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("case_dir")
    ap.add_argument("--out", default=None)
    ap.add_argument("--label", default=None)
    ap.add_argument("--no-plots", action="store_true")
    a = ap.parse_args(argv[1:])
    out = a.out or os.path.join(a.case_dir, "analysis")
    label = a.label or os.path.basename(os.path.normpath(a.case_dir))
    os.makedirs(out, exist_ok=True)
    s = read_series(a.case_dir)
    if "train_cycle" not in s:
        sys.exit(f"cycle_analysis.py: {a.case_dir}/series.h5 has no train_cycle column (a run with -sleeper_enable and -train_load)")
    rows = analyse(s)
    if not rows:
        sys.exit(f"cycle_analysis.py: {a.case_dir}/series.h5 holds no complete train cycle")
    write_tables(rows, out, label)
    if not a.no_plots:
        plot(s, rows, out, label)
    sys.stdout.write(open(os.path.join(out, "cycles.md")).read())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
