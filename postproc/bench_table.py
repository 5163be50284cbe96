#!/usr/bin/python3
"""Markdown tables of a benchmark run (scripts/bench_compare.sh): median wall time, throughput
(million particle-steps per second), and ballastdem's speed relative to each peer, measured in
the same run of the machine.

usage: bench_table.py RUNS_CSV [MAX_OTHER_FRAC]

Runs during which other processes used more than MAX_OTHER_FRAC (default 0.05) of the run's wall
time in CPU are left out, as ../shared/bench/tools.py does.
"""
import csv
import statistics
import sys


def main(argv):
    if len(argv) > 1 and argv[1] in ("-h", "--help"):
        print(__doc__)
        return 0
    if len(argv) < 2:
        sys.stderr.write(__doc__)
        return 2
    frac = float(argv[2]) if len(argv) > 2 else 0.05
    rows = list(csv.DictReader(open(argv[1])))
    kept = [r for r in rows if not (r["other_cpu_s"] and float(r["other_cpu_s"]) > frac * float(r["wall_s"]))]
    left = sorted(set(rows_id(r) for r in rows) - set(rows_id(r) for r in kept))
    groups = {}
    for r in kept:
        groups.setdefault((r["scene"], r["code"], int(r["np"])), []).append(r)
    print("| scene | code | ranks | runs | wall s median [min-max] | Mps/s median | Mps/s per core | peak RSS/rank MB |")
    print("|---|---|---|---|---|---|---|---|")
    med = {}
    for (scene, code, np_), rs in sorted(groups.items()):
        w = [float(r["wall_s"]) for r in rs]
        n, st = int(rs[0]["N"]), int(rs[0]["steps"])
        wm = statistics.median(w)
        med[(scene, code, np_)] = wm
        rss = statistics.median(float(r["maxrss_kb"]) for r in rs) / 1024.0
        print("| %s | %s | %d | %d | %.1f [%.1f-%.1f] | %.2f | %.2f | %.0f |" % (
            scene, code, np_, len(rs), wm, min(w), max(w), n * st / wm / 1e6, n * st / wm / 1e6 / np_, rss))
    print()
    peers = sorted({k[1] for k in med} - {"ballastdem", "ballastdem_notrack"})
    print("| scene | ranks | " + " | ".join("ballastdem vs %s" % p for p in peers) + " | tracking off vs on |")
    print("|---|---|" + "---|" * (len(peers) + 1))
    for scene in sorted({k[0] for k in med}):
        for np_ in sorted({k[2] for k in med}):
            ours = med.get((scene, "ballastdem", np_))
            if ours is None:
                continue
            cells = ["%.2fx" % (med[(scene, p, np_)] / ours) if (scene, p, np_) in med else "-" for p in peers]
            off = med.get((scene, "ballastdem_notrack", np_))
            cells.append("%.2fx" % (ours / off) if off else "-")
            print("| %s | %d | %s |" % (scene, np_, " | ".join(cells)))
    print()
    print("Ratios are peer wall time / ballastdem wall time (> 1: ballastdem faster), medians of the runs kept.")
    if left:
        print("Left out (other processes' CPU > %g of wall): %s" % (frac, ", ".join(left)))
    return 0


def rows_id(r):
    return "%s_%s_np%s_r%s" % (r["scene"], r["code"], r["np"], r["rep"])


if __name__ == "__main__":
    sys.exit(main(sys.argv))
