#!/usr/bin/env python3
"""The 1,000-cycle check (issue 19): the measured permanent settlement of the long run against the
laws fitted to its first 100 cycles (report/laws/conventional_seed1/settlement_laws.csv).

    compare_laws.py CYCLES_CSV LAWS_CSV [EXTRAPOLATION_CSV]  > vs_100_cycle_laws.md
"""
import csv
import math
import sys

LAWS = {
    "shenton": ("log (Shenton)", lambda p, n: p[0] + p[1] * math.log(n)),
    "power": ("power", lambda p, n: p[0] * n ** p[1]),
    "exp_lin": ("exp + linear", lambda p, n: p[0] * (1 - math.exp(-n / p[1])) + p[2] * n),
}


def main(argv):
    cycles = {int(r["cycle"]): 1e3 * float(r["settlement"]) for r in csv.DictReader(open(argv[1]))}
    laws = {r["law"]: [float(v) for v in r["params"].split()] for r in csv.DictReader(open(argv[2]))}
    last = max(cycles)
    marks = [c for c in (1, 10, 100, 200, 300, 400, 500, 600, 700, 800, 900, 1000) if c <= last]
    if last not in marks:
        marks.append(last)
    print("| cycle | measured [mm] | " + " | ".join(LAWS[k][0] for k in LAWS) + " |")
    print("|---:|---:|" + "---:|" * len(LAWS))
    for c in marks:
        cells = []
        for k, (_, f) in LAWS.items():
            v = f(laws[k], c)
            cells.append(f"{v:.2f} ({100 * (v / cycles[c] - 1):+.0f} %)")
        print(f"| {c} | {cycles[c]:.3f} | " + " | ".join(cells) + " |")
    if len(argv) > 3:
        band = {(r["law"], int(float(r["cycles"]))): r for r in csv.DictReader(open(argv[3]))}
        print()
        print(f"95 % bands of the 100-cycle fits at cycle 1000 (bootstrap over cycles), measured {cycles.get(1000, math.nan):.3f} mm:")
        print()
        for k in LAWS:
            r = band.get((k, 1000))
            if r:
                inside = float(r["p2.5_mm"]) <= cycles.get(1000, math.nan) <= float(r["p97.5_mm"])
                print(f"- {LAWS[k][0]}: {float(r['p50_mm']):.1f} mm [{float(r['p2.5_mm']):.1f}, {float(r['p97.5_mm']):.1f}]"
                      f" — measured {'inside' if inside else 'outside'}")
    # The increment per cycle (mean of the ten cycles up to the mark; cycle 701, split across the
    # fresh machine, keeps its increment from cycle 700's settlement).
    print()
    print("| cycles | mean increment per cycle [mm] |")
    print("|---|---:|")
    for c in marks:
        if c >= 10:
            print(f"| {c - 9}–{c} | {(cycles[c] - cycles.get(c - 10, 0.0)) / 10:.4f} |")


if __name__ == "__main__":
    main(sys.argv)
