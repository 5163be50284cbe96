#!/usr/bin/python3
"""The reproduction table: the three box-test cases against the paper (spec §10, issue 5).

usage: compare_cases.py CASE [CASE ...] [--out DIR]
       CASE = DIR or NAME=DIR; three bare DIRs are conventional, glue33, glue48 in this order

Each DIR is the output of scripts/run_case.sh (series.h5, snapshots). Per case it runs the
per-cycle analysis of cycle_analysis.py. Any number of cases gets the overview table (cycles,
settlement, last cycle's shares, cumulative friction and damping, forces) and the figures. When the
paper's three cases are among them (names conventional, glue33, glue48) it also forms every number
of spec §10 that the output determines, ours beside the paper's, and marks each by the §10
criterion: the same ordering and direction of every trend, values within +-30 %, shares within +-5
percentage points. Numbers that need more cycles than were run are taken at the last complete cycle
and say so. postproc/score_reproduction.py scores the same rows over several bed seeds.

Writes DIR/summary.md and DIR/summary.csv (DIR defaults to the parent of the first case), and the
comparison figures DIR/compare_energy.png (Figs 13-16 of the three cases side by side),
DIR/compare_contacts.png (Figs 20-22), DIR/compare_settlement.png (Fig 31).
"""
import argparse
import csv
import glob
import os
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cycle_analysis  # noqa: E402
import plot_style  # noqa: E402

CASES = ("conventional", "glue33", "glue48")
PAPER_FORCE_CYCLES = (1, 5, 10, 25, 50, 100)


def last_snapshot(case_dir):
    snaps = sorted(glob.glob(os.path.join(case_dir, "snap_*.h5")), key=lambda p: int(p.split("_")[-1].split(".")[0]))
    return snaps[-1] if snaps else None


def face_density(case_dir):
    """Contacts per m^2 (A29 count) on the sleeper's bottom and its two sides, from the last snapshot."""
    p = last_snapshot(case_dir)
    if p is None:
        return None
    with h5py.File(p, "r") as f:
        if "sleeper_faces" not in f:
            return None
        g = f["sleeper_faces"]
        h = g.attrs["half_extents"]
        n = g["contacts_a29"][...]
    bottom = n[2] / (4 * h[0] * h[1])
    sides = (n[0] + n[1]) / (2 * 4 * h[2] * h[1])
    return bottom, sides


def summarise(case_dir, series=None):
    """The case's numbers from its series.h5, or from `series` (e.g. cut to fewer cycles)."""
    s = cycle_analysis.read_series(case_dir) if series is None else series
    rows = cycle_analysis.analyse(s)
    if not rows:
        sys.exit(f"compare_cases.py: {case_dir} holds no complete cycle")
    last = rows[-1]
    pick = [r for r in rows if r["cycle"] in PAPER_FORCE_CYCLES] or rows
    k0 = cycle_analysis.cycle_bounds(s)[0]
    win = slice(k0, None)
    return {
        "rows": rows,
        "series": s,
        "cycles": last["cycle"],
        "friction_cum": float(s["slip"][cycle_analysis.cycle_bounds(s)[-1]]),
        "damping_cum": float(s["dashpot"][cycle_analysis.cycle_bounds(s)[-1]]),
        "first": rows[0],
        "last": last,
        "force_sb": float(np.mean([r["max_force_sleeper_ballast"] for r in pick])),
        "force_sb_later": float(np.mean([r["max_force_sleeper_ballast"] for r in pick[1:]])) if len(pick) > 1 else float("nan"),
        "force_bb_later": float(np.mean([r["max_force_ballast_ballast"] for r in pick[1:]])) if len(pick) > 1 else float("nan"),
        "force_bb": float(np.mean([r["max_force_ballast_ballast"] for r in pick])),
        "force_cycles": [r["cycle"] for r in pick],
        "density": face_density(case_dir),
        "elastic_mean": float(np.mean(s["strain"][win])),
        "elastic_std": float(np.std(s["strain"][win])),
        "bond_mean": float(np.mean(s["bond_strain"][win])),
        "bond_amp": float(np.mean([r["viscous_peak"] for r in rows])) - float(np.min(s["bond_strain"][win])),
        "kinetic_mean": float(np.mean(s["kinetic"][win])),
        "settlement": float(last["settlement"]),
        "settlement_increment_last": float(last["settlement_increment"]),
        "sb_contacts": [r["contacts_sleeper_ballast_mean"] for r in rows],
        "bb_contacts": [r["contacts_ballast_ballast_mean"] for r in rows],
        "friction_faces": {f: last.get(f"{f}_slip", float("nan")) for f in ("left", "bottom", "right")},
        "damping_faces": sum(last.get(f"{f}_dashpot", 0.0) for f in ("left", "bottom", "right")),
    }


def within(ours, paper, tol=0.30):
    return abs(ours - paper) <= tol * abs(paper)


# Rows whose verdict the model's definitions or inputs decide, not the bed's response (issue 19):
# bonded gaps below D count as contacts (A29), so glue raises every contact count; the damping
# ratios are inputs (0.01 < 0.10 < 0.15, Table 2); a conventional bed has no bonds.
BY_CONSTRUCTION = {
    "contact counts: conventional fewest, 48 most (Figs 20-21)": "bonded gaps count as contacts (A29)",
    "contact density relative to conventional, bottom / sides (Fig 26)": "bonded gaps count as contacts (A29)",
    "damping: 48 > 33 > conventional (Fig 16)": "the damping ratios are inputs (Table 2)",
}


def score(c):
    """The §10 rows for the three paper cases in `c` (name -> summarise()). Returns (rows, cycles)."""
    conv, g33, g48 = c["conventional"], c["glue33"], c["glue48"]
    n = min(x["cycles"] for x in c.values())
    rows = []

    def add(quantity, case, ours, paper, match, note=""):
        rows.append({"quantity": quantity, "case": case, "ours": ours, "paper": paper, "match": "yes" if match else "no", "note": note})

    note_n = f"after {n} cycles (paper: 100)" if n < 100 else ""
    # Fig 14, 16: cumulative friction and damping relative to the conventional case.
    for name, paper_f, paper_d in (("glue33", 22.8, 1.9), ("glue48", 17.0, 2.9)):
        rf = 100 * c[name]["friction_cum"] / conv["friction_cum"]
        rd = c[name]["damping_cum"] / conv["damping_cum"]
        add("cumulative friction energy, % of conventional (Fig 14)", name, f"{rf:.1f} %", f"{paper_f} %", within(rf, paper_f), note_n)
        add("cumulative damping energy, x conventional (Fig 16)", name, f"{rd:.2f}x", f"{paper_d}x", within(rd, paper_d), note_n)
    trend = g48["friction_cum"] < g33["friction_cum"] < conv["friction_cum"]
    add("friction: conventional > 33 > 48 (Fig 14)", "all", "yes" if trend else "no", "yes", trend)
    trend = g48["damping_cum"] > g33["damping_cum"] > conv["damping_cum"]
    add("damping: 48 > 33 > conventional (Fig 16)", "all", "yes" if trend else "no", "yes", trend)
    # Figs 17-19: shares in cycle 1 and in the last cycle.
    f1 = conv["first"]
    ok = all(abs(x - y) <= 5 for x, y in ((f1["share_elastic"], 42.9), (f1["share_friction"], 56.3), (f1["share_damping"], 0.8)))
    add("shares in cycle 1, elastic / friction / damping (Fig 17)", "conventional",
        f"{f1['share_elastic']:.1f} / {f1['share_friction']:.1f} / {f1['share_damping']:.1f} %", "42.9 / 56.3 / 0.8 %", ok)
    r1 = g33["first"]
    ok = r1["share_friction"] > r1["share_viscous"]
    add("cycle 1: friction above viscous (Fig 18)", "glue33", f"friction {r1['share_friction']:.1f} %, viscous {r1['share_viscous']:.1f} %",
        "friction 2nd, above viscous", ok)
    ok = all(r["share_viscous"] > r["share_friction"] for r in g48["rows"])
    add("viscous > friction in every cycle (Fig 19)", "glue48",
        f"{sum(r['share_viscous'] > r['share_friction'] for r in g48['rows'])} of {len(g48['rows'])} cycles", "throughout", ok)
    paper_last = {"conventional": (76.87, 0.0, 22.96, 0.17), "glue33": (71.1, 14.2, 13.9, 0.8), "glue48": (66.2, 20.5, 11.8, 1.5)}
    for name, p in paper_last.items():
        r = c[name]["last"]
        ours = (r["share_elastic"], r["share_viscous"], r["share_friction"], r["share_damping"])
        ok = all(abs(x - y) <= 5 for x, y in zip(ours, p))
        add(f"shares in the last cycle, elastic / viscous / friction / damping (Figs 17-19)", name,
            " / ".join(f"{x:.1f}" for x in ours) + " %", " / ".join(f"{x}" for x in p) + " % (cycle 100)", ok,
            f"cycle {r['cycle']}")
    # Fig 22: mean of the maximum contact forces.
    paper_force = {"conventional": (2199.5, 1950.3), "glue33": (1061.5, 785.9), "glue48": (966.6, 721.4)}
    for name, (psb, pbb) in paper_force.items():
        x = c[name]
        ok = within(x["force_sb"], psb) and within(x["force_bb"], pbb)
        add("mean max contact force, sleeper-ballast / ballast-ballast (Fig 22)", name, f"{x['force_sb']:.0f} / {x['force_bb']:.0f} N",
            f"{psb} / {pbb} N", ok, "cycles " + ",".join(map(str, x["force_cycles"])))
    trend = conv["force_sb"] > g33["force_sb"] > g48["force_sb"] and conv["force_bb"] > g33["force_bb"] > g48["force_bb"]
    add("max contact forces: conventional > 33 > 48 (Fig 22)", "all", "yes" if trend else "no", "yes", trend)
    # The same without cycle 1: the conventional case's first cycle can carry a collapse alone.
    later = {k: (x["force_sb_later"], x["force_bb_later"]) for k, x in c.items() if k in CASES}
    if all(np.isfinite(v[0]) for v in later.values()):
        trend = (later["conventional"][0] > later["glue33"][0] > later["glue48"][0]
                 and later["conventional"][1] > later["glue33"][1] > later["glue48"][1])
        add("max contact forces without cycle 1: conventional > 33 > 48 (Fig 22)", "all",
            "; ".join(f"{k} {v[0]:.0f} / {v[1]:.0f} N" for k, v in later.items()), "yes", trend,
            "cycles " + ",".join(map(str, conv["force_cycles"][1:])))
    # Fig 26: contact density on the sleeper.
    if all(x["density"] for x in c.values()):
        b0, s0 = conv["density"]
        add("contact density on the sleeper, bottom / sides (Fig 26)", "conventional", f"{b0:.0f} / {s0:.0f} m^-2", "720 / 419 m^-2",
            within(b0, 720) and within(s0, 419))
        for name, (pb, ps) in (("glue33", (1.8, 2.4)), ("glue48", (2.1, 2.7))):
            b, s_ = c[name]["density"]
            add("contact density relative to conventional, bottom / sides (Fig 26)", name, f"x{b / b0:.2f} / x{s_ / s0:.2f}",
                f"x{pb} / x{ps}", within(b / b0, pb) and within(s_ / s0, ps))
    # Figs 13, 15, 20-21, 28, 30, 31, 33: trends.
    trend = conv["elastic_mean"] > g33["elastic_mean"] > g48["elastic_mean"]
    add("elastic strain energy level: conventional > 33 > 48 (Fig 13)", "all",
        " > ".join(f"{c[k]['elastic_mean']:.3g}" for k in CASES) + " J (mean)", "highest > lower > lowest", trend)
    trend = g33["bond_mean"] > g48["bond_mean"] and g48["bond_amp"] > g33["bond_amp"] and conv["bond_mean"] == 0.0
    add("viscous strain energy: 33 higher level, 48 larger amplitude (Fig 15)", "all",
        f"mean {g33['bond_mean']:.3g} / {g48['bond_mean']:.3g} J, amplitude {g33['bond_amp']:.3g} / {g48['bond_amp']:.3g} J",
        "33 higher level; 48 larger amplitude", trend)
    cs = [np.mean(c[k]["sb_contacts"]) for k in CASES]
    cb = [np.mean(c[k]["bb_contacts"]) for k in CASES]
    trend = cs[0] < cs[1] < cs[2] and cb[0] < cb[1] < cb[2]
    add("contact counts: conventional fewest, 48 most (Figs 20-21)", "all",
        "sleeper " + " < ".join(f"{v:.0f}" for v in cs) + "; ballast " + " < ".join(f"{v:.0f}" for v in cb), "fewest < more < most", trend)
    rising = len(conv["sb_contacts"]) > 1 and conv["sb_contacts"][-1] > conv["sb_contacts"][0]
    add("conventional sleeper contacts rise with the cycles (Fig 20)", "conventional",
        f"{conv['sb_contacts'][0]:.1f} -> {conv['sb_contacts'][-1]:.1f}", "rising", rising,
        "" if len(conv["sb_contacts"]) > 1 else "one cycle: no trend")
    ff = conv["friction_faces"]
    ok = ff["bottom"] > ff["left"] + ff["right"]
    add("friction energy at the sleeper bottom, sides smaller (Fig 28)", "conventional",
        f"bottom {ff['bottom']:.3g} J, sides {ff['left'] + ff['right']:.3g} J (last cycle)", "bottom; sides 10x smaller", ok)
    for name in ("glue33", "glue48"):
        fg = c[name]["friction_faces"]
        share_sides = (fg["left"] + fg["right"]) / max(1e-300, fg["left"] + fg["right"] + fg["bottom"])
        share_conv = (ff["left"] + ff["right"]) / max(1e-300, ff["left"] + ff["right"] + ff["bottom"])
        add("friction shifts to the sleeper's sides (Fig 28)", name, f"sides {100 * share_sides:.0f} % (conventional {100 * share_conv:.0f} %)",
            "shifts to the sides" if name == "glue33" else "mainly at the sides", share_sides > share_conv)
    rd = [c[k]["damping_faces"] for k in CASES]
    ok = rd[1] > 3 * rd[0] and rd[2] > rd[1]
    add("damping energy at sleeper contacts, x conventional (Fig 30)", "glue33 / glue48",
        f"x{rd[1] / max(rd[0], 1e-300):.1f} / x{rd[2] / max(rd[0], 1e-300):.1f} (last cycle)", "about x10 / larger still", ok)
    st = [c[k]["settlement"] for k in CASES]
    trend = st[0] > st[1] > st[2]
    add("settlement: conventional largest, 48 smallest (Fig 31)", "all", " > ".join(f"{1e3 * v:.4f}" for v in st) + " mm",
        "large > small > smallest", trend, note_n)
    ke = [c[k]["kinetic_mean"] for k in CASES]
    trend = ke[0] > ke[1] > ke[2]
    add("kinetic energy: conventional highest, 48 lowest (Fig 33)", "all", " > ".join(f"{v:.3g}" for v in ke) + " J (mean)",
        "highest > low > lowest", trend)
    for r in rows:
        r["by_construction"] = BY_CONSTRUCTION.get(r["quantity"], "")
    return rows, n


def overview_rows(c):
    """One row per case (any cases): what every case has, paper or not."""
    out = []
    for name, x in c.items():
        last = x["last"]
        out.append({"case": name, "cycles": x["cycles"], "settlement_mm": 1e3 * x["settlement"],
                    "resilient_last_mm": 1e3 * last.get("resilient_settlement", float("nan")),
                    "friction_J": x["friction_cum"], "damping_J": x["damping_cum"],
                    "shares_last": f"{last['share_elastic']:.1f} / {last['share_viscous']:.1f} / {last['share_friction']:.1f} / "
                                   f"{last['share_damping']:.1f}",
                    "force_sb_N": x["force_sb"], "force_bb_N": x["force_bb"]})
    return out


def parse_cases(args):
    """[(name, dir)]: NAME=DIR, or three bare DIRs = the paper's cases in order, else basenames."""
    if len(args) == 3 and not any("=" in a for a in args):
        return list(zip(CASES, args))
    named = []
    for a in args:
        name, d = a.split("=", 1) if "=" in a else (os.path.basename(os.path.normpath(a)), a)
        named.append((name, d))
    return named


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("cases", nargs="+")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv[1:])
    named = parse_cases(a.cases)
    out = a.out or os.path.dirname(os.path.normpath(named[0][1]))
    os.makedirs(out, exist_ok=True)
    c = {name: summarise(d) for name, d in named}
    over = overview_rows(c)
    rows, n = score(c) if all(k in c for k in CASES) else ([], min(x["cycles"] for x in c.values()))
    with open(os.path.join(out, "summary.csv"), "w", newline="") as f:
        if rows:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)
    with open(os.path.join(out, "summary.md"), "w") as f:
        f.write(f"# Cases compared: {', '.join(c)}\n\n")
        f.write("| case | cycles | settlement [mm] | resilient, last cycle [mm] | friction [J] | damping [J] "
                "| shares last cycle e/v/f/d [%] | mean max force sleeper / ballast [N] |\n|---|---:|---:|---:|---:|---:|---|---:|\n")
        for r in over:
            f.write(f"| {r['case']} | {r['cycles']} | {r['settlement_mm']:.4f} | {r['resilient_last_mm']:.4f} | {r['friction_J']:.4g} | "
                    f"{r['damping_J']:.4g} | {r['shares_last']} | {r['force_sb_N']:.0f} / {r['force_bb_N']:.0f} |\n")
        if rows:
            f.write(f"\n## Reproduction table (spec §10): {n} cycles\n\n")
            f.write("| quantity | case | ours | paper | match | note |\n|---|---|---|---|---|---|\n")
            for r in rows:
                note = "; ".join(x for x in (r["note"], f"by construction: {r['by_construction']}" if r["by_construction"] else "") if x)
                f.write(f"| {r['quantity']} | {r['case']} | {r['ours']} | {r['paper']} | {r['match']} | {note} |\n")
            f.write(f"\n{sum(r['match'] == 'yes' for r in rows)} of {len(rows)} match.\n")
    plot(c, out)
    sys.stdout.write(open(os.path.join(out, "summary.md")).read())
    return 0


def plot(c, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(5, 1, figsize=(8, 11), sharex=True)
    columns = ("strain", "slip", "bond_strain", "dashpot", "kinetic")
    curves = {col: [] for col in columns}
    for name in c:
        s = c[name]["series"]
        k0 = cycle_analysis.cycle_bounds(s)[0]
        t = s["time"][k0:] - s["time"][k0]
        for ax, col in zip(axes, columns):
            ax.plot(t, s[col][k0:], lw=0.8, label=name)
            curves[col].append(s[col][k0:])
    for ax, col, title in zip(axes, columns, ("elastic strain (Fig 13)", "friction (Fig 14)", "viscous strain (Fig 15)",
                                              "damping (Fig 16)", "kinetic (Fig 33)")):
        # The conventional case's friction is ~10x the glued cases': a log axis keeps them visible.
        logged = plot_style.log_if_spread(ax, curves[col])
        ax.set_title(title + (" (log scale)" if logged else ""), fontsize=9)
        ax.set_ylabel("[J]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("time since the cycles started [s]")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "compare_energy.png"), dpi=110)
    plt.close(fig)

    fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    for name in c:
        rows = c[name]["rows"]
        cyc = [r["cycle"] for r in rows]
        a1.plot(cyc, [r["contacts_sleeper_ballast_mean"] for r in rows], "o-", ms=3, label=name)
        a2.plot(cyc, [r["contacts_ballast_ballast_mean"] for r in rows], "o-", ms=3, label=name)
        a3.plot(cyc, [r["max_force_sleeper_ballast"] for r in rows], "o-", ms=3, label=f"{name} sleeper-ballast")
        a3.plot(cyc, [r["max_force_ballast_ballast"] for r in rows], "s--", ms=3, label=f"{name} ballast-ballast")
    forces = [[r[k] for r in c[name]["rows"]] for name in c for k in ("max_force_sleeper_ballast", "max_force_ballast_ballast")]
    plot_style.log_if_spread(a3, forces)  # a first-cycle collapse (~50 kN) against 2-8 kN peaks
    a1.set_ylabel("sleeper-ballast contacts (Fig 20)")
    a2.set_ylabel("ballast-ballast contacts (Fig 21)")
    a3.set_ylabel("max contact force [N] (Fig 22)")
    a3.set_xlabel("cycle")
    for ax in (a1, a2, a3):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "compare_contacts.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    for name in c:
        rows = c[name]["rows"]
        ax.plot([r["cycle"] for r in rows], [1e3 * r["settlement"] for r in rows], "o-", ms=3, label=name)
    plot_style.log_if_spread(ax, [[1e3 * r["settlement"] for r in c[name]["rows"]] for name in c])
    ax.set_xlabel("cycle")
    ax.set_ylabel("settlement [mm] (Fig 31)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "compare_settlement.png"), dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
