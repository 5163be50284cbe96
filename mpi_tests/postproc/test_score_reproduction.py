#!/usr/bin/python3
"""postproc/score_reproduction.py on a fabricated pair of runs (two bed seeds) per case (issue 19).

The series are written by hand: 3 cycles per case, energies growing linearly within each cycle.
In seed 1 every ordering of the paper holds; in seed 2 the glue-48 case dissipates more friction
than the glue-33 one, so "friction: conventional > 33 > 48" must fail (holds in 1 of 2), while the
settlement ordering holds in both seeds and must match, and the damping ordering (by construction:
the damping ratios are inputs) must be listed apart, not counted. Also checks the mean ± sd of a
numeric row. Prints one PASS/FAIL line per check; exit 1 on any failure.
"""
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SCORE = os.path.join(HERE, "..", "..", "postproc", "score_reproduction.py")
failed = 0


def check(name, ok, detail=""):
    global failed
    print(f"{'PASS' if ok else 'FAIL'} {name} {detail}")
    failed += 0 if ok else 1


def fabricate(path, friction, damping, settlement, bond=0.0, force=1000.0):
    """A series.h5 of 3 cycles (10 rows each) and one row before them."""
    os.makedirs(path, exist_ok=True)
    rows_per_cycle, cycles = 10, 3
    n = 1 + rows_per_cycle * cycles + 1
    t = np.arange(n) * 0.01
    cyc = np.concatenate([[-1.0], np.repeat(np.arange(cycles, dtype=float), rows_per_cycle), [cycles]])
    ramp = np.concatenate([[0.0], np.linspace(0, cycles, n - 1)])  # cycles elapsed, 0 at the first cycle row
    cols = {
        "time": t, "train_cycle": cyc, "kinetic": np.full(n, 0.01), "strain": 2.0 + 0.1 * np.sin(ramp * 2 * np.pi),
        "bond_strain": bond * (1.0 + 0.2 * np.sin(ramp * 2 * np.pi)), "slip": friction * ramp, "dashpot": damping * ramp,
        "local_damping": np.zeros(n), "release": np.zeros(n), "bond_break": np.zeros(n),
        "max_contact_force": np.full(n, force), "settlement": np.where(cyc >= 0, settlement * ramp, np.nan),
        "contacts_ballast_ballast": np.full(n, 100.0), "stone_pairs_in_contact": np.full(n, 50.0),
        "contacts_sleeper_ballast": np.full(n, 10.0), "max_force_ballast_ballast": np.full(n, 0.9 * force),
        "max_force_sleeper_ballast": np.full(n, force),
    }
    cols["body_work"] = cols["slip"] + cols["dashpot"] + cols["strain"] - cols["strain"][0] + cols["bond_strain"] - cols["bond_strain"][0]
    cols["boundary_work"] = np.zeros(n)
    for face, share in (("left", 0.2), ("bottom", 0.6), ("right", 0.2)):
        cols[f"sleeper_{face}_slip"] = share * cols["slip"]
        cols[f"sleeper_{face}_dashpot"] = share * cols["dashpot"]
        cols[f"sleeper_{face}_contacts"] = np.full(n, 3.0)
    with h5py.File(os.path.join(path, "series.h5"), "w") as f:
        for k, v in cols.items():
            f[k] = v


with tempfile.TemporaryDirectory() as d:
    runs = os.path.join(d, "runs")
    # seed: case -> (friction per cycle, damping per cycle, settlement per cycle [m], bond level, force)
    plan = {
        "seed1": {"conventional": (10.0, 0.1, 2e-3, 0.0, 2000.0), "glue33": (3.0, 0.2, 1e-3, 0.5, 1000.0),
                  "glue48": (2.0, 0.3, 0.5e-3, 0.3, 900.0)},
        "seed2": {"conventional": (12.0, 0.1, 2.5e-3, 0.0, 2100.0), "glue33": (3.0, 0.2, 1.2e-3, 0.5, 1100.0),
                  "glue48": (4.0, 0.3, 0.6e-3, 0.3, 950.0)},
    }
    for seed, cases in plan.items():
        for case, (fr, da, se, bo, fo) in cases.items():
            fabricate(os.path.join(runs, case, seed), fr, da, se, bo, fo)
    out = os.path.join(d, "report")
    p = subprocess.run([sys.executable, SCORE, runs, "--out", out], capture_output=True, text=True)
    check("score_runs", p.returncode == 0, p.stderr[-400:])
    md = open(os.path.join(out, "score.md")).read() if p.returncode == 0 else ""
    rows = {}
    for line in md.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) >= 6 and cells[0] and not cells[0].startswith("-"):
            rows.setdefault((cells[0], cells[1]), cells)
    fr = rows.get(("friction: conventional > 33 > 48 (Fig 14)", "all"))
    check("friction_ordering_fails_in_one_seed", fr is not None and fr[4] == "1 of 2" and fr[5] == "no", str(fr))
    st = rows.get(("settlement: conventional largest, 48 smallest (Fig 31)", "all"))
    check("settlement_ordering_holds_in_both", st is not None and st[4] == "2 of 2" and st[5] == "yes", str(st))
    # glue33's cumulative friction relative to conventional: seed 1 30 %, seed 2 25 % -> 27.5 ± 3.5
    rf = rows.get(("cumulative friction energy, % of conventional (Fig 14)", "glue33"))
    check("mean_and_sd_over_seeds", rf is not None and rf[2].startswith("27.5 ± 3.5"), str(rf))
    # A case's name is not a number: "glue33" stays "glue33" (the row of forces without cycle 1
    # read "glue33 ± 0 1835 ± ..." before, issue 20).
    sys.path.insert(0, os.path.dirname(SCORE))
    import score_reproduction
    found = score_reproduction.NUMBER.findall("conventional 2369 / 1920 N; glue33 1835 / 1.2e+03 N; x^-1 -4.5")
    check("case_names_not_averaged", found == ["2369", "1920", "1835", "1.2e+03", "-4.5"], str(found))
    by_construction = md.split("Rows that hold by construction")[1] if "Rows that hold by construction" in md else ""
    counted = md.split("Rows that hold by construction")[0]
    check("damping_ordering_listed_apart", "damping: 48 > 33 > conventional" in by_construction and
          "damping: 48 > 33 > conventional" not in counted)
    # A run on its way (an engine log without "cycles done") is not scored, unless --cycles N asks
    # for no more cycles than its series has (3 whole cycles here).
    way = os.path.join(runs, "glue33", "seed2")
    with open(os.path.join(way, "run.log"), "w") as f:
        f.write("step time ...\n")
    check("unfinished_run_left_out", score_reproduction.finished(way) is False and "seed2" not in score_reproduction.seeds_of(runs))
    check("unfinished_run_scored_at_its_cycles", score_reproduction.finished(way, 3) and not score_reproduction.finished(way, 4)
          and "seed2" in score_reproduction.seeds_of(runs, 3))
print(f"{failed} failed")
sys.exit(1 if failed else 0)
