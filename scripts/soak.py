#!/usr/bin/python3
"""Soak benchmark (issue 21): run ballast_dem for a long wall time at production output cadence and
watch it: resident memory and CPU time of every rank, steps per second and bytes written, sampled
every few seconds; at the end a SIGTERM stops the run cleanly (checkpoint) and the report gives the growth
per hour of each against the targets (RSS < 1 % per hour, rate drift < 5 %).

  scripts/soak.py OUT --minutes 30 [--np 2] [--every 10] [--warmup 5] [--build build] -- OPTIONS...
  scripts/soak.py OUT --report            (the report again, from OUT/samples.csv)

OPTIONS are ballast_dem's (e.g. the glued box case of docs/load_cases.md); -output_dir is OUT/run.
Writes OUT/samples.csv (t_s, step, rss_kb_rank0.., output_bytes) and OUT/soak.md. A benchmark, not a
test: timings on a shared machine are noisy, so run it alone.
"""
import argparse
import csv
import os
import re
import signal
import subprocess
import sys
import time

PROGRESS = re.compile(r"^\s*(\d+)\s+[-+0-9.]")  # a progress-table row starts with its step

def rss_kb(pid):
    try:
        with open("/proc/%d/status" % pid) as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def cpu_seconds(pid):
    """User + system CPU time of a process [s] (/proc/<pid>/stat fields 14 and 15)."""
    try:
        with open("/proc/%d/stat" % pid) as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


def folder_bytes(folder):
    total = 0
    for root, _, files in os.walk(folder):
        for name in files:
            try:
                total += os.path.getsize(os.path.join(root, name))
            except OSError:
                pass
    return total


def last_step(log):
    step = None
    try:
        with open(log, errors="replace") as f:
            for line in f:
                m = PROGRESS.match(line)
                if m:
                    step = int(m.group(1))
    except OSError:
        pass
    return step


def progress_times(log):
    """(step, wall seconds since the run started) of every progress row of the log: the table's
    wall_s column, or, in logs of older builds, (step - first step) / the since-start rate of
    "step N ... R steps/s" lines (first step = last step - the steps of the "done:" line)."""
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "postproc"))
    from progress_log import read_progress
    rows = [(int(r["step"]), r["wall_s"]) for r in read_progress(log) if isinstance(r.get("wall_s"), float)]
    if rows:
        return rows
    old, done, last = [], None, None
    for line in open(log, errors="replace"):
        m = re.match(r"step (\d+) .* ([0-9.]+) steps/s", line)
        if m:
            old.append((int(m.group(1)), float(m.group(2))))
        m = re.match(r"done: (\d+) steps", line)
        if m:
            done = int(m.group(1))
        m = re.search(r"at step (\d+): writing checkpoint", line)
        if m:
            last = int(m.group(1))
    if not old or done is None:
        return []
    first = (last if last is not None else old[-1][0]) - done
    return [(n, (n - first) / r) for n, r in old if r > 0]


def fit_slope(xs, ys):
    """Least-squares slope and mean of ys over xs."""
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    return (sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx > 0 else 0.0), my


def median(v):
    v = sorted(v)
    return v[len(v) // 2] if v else float("nan")


def report(out, warmup_min):
    rows = list(csv.DictReader(open(os.path.join(out, "samples.csv"))))
    rows = [r for r in rows if r["step"] != ""]
    t = [float(r["t_s"]) for r in rows]
    ranks = sorted(k for k in rows[0] if k.startswith("rss_kb_rank"))
    keep = [i for i, x in enumerate(t) if x >= 60.0 * warmup_min]
    lines = ["# Soak benchmark", "", "Command: `%s`" % open(os.path.join(out, "command.txt")).read().strip(), "",
             "Samples: %d over %.1f min (the first %g min are warm-up and not fitted)." % (len(rows), t[-1] / 60, warmup_min), ""]
    if len(keep) < 4:
        lines.append("Too few samples after the warm-up to fit.")
        open(os.path.join(out, "soak.md"), "w").write("\n".join(lines) + "\n")
        print("\n".join(lines))
        return
    th = [t[i] / 3600.0 for i in keep]
    lines += ["| quantity | mean | growth per hour | relative growth per hour | target |", "|---|---:|---:|---:|---|"]
    ok = True
    half = len(keep) // 2
    for k in ranks:
        v = [float(rows[i][k]) for i in keep if rows[i][k] != ""]
        slope, mean = fit_slope(th[: len(v)], v)
        late, _ = fit_slope(th[half: len(v)], v[half:])
        rel = 100.0 * slope / mean
        ok &= rel < 1.0
        lines.append("| RSS %s (fit over the second half: %+.3f %%/h; first -> last %.1f -> %.1f MB) | %.1f MB | %+.2f MB | %+.3f %% | < 1 %% |" %
                     (k.replace("rss_kb_", ""), 100.0 * late / mean, v[0] / 1024, v[-1] / 1024, mean / 1024, slope / 1024, rel))
    # Rates between the run's own progress rows (their wall times are exact, the samples' are not);
    # drift = median of the last third against the first third.
    times = progress_times(os.path.join(out, "run.log"))
    t_first = times[0][1] if times else 0.0
    times = [(n, w) for n, w in times if w - t_first >= 60.0 * warmup_min]
    rates = [(w1 / 3600.0, (n1 - n0) / (w1 - w0)) for (n0, w0), (n1, w1) in zip(times, times[1:]) if w1 > w0]
    if len(rates) < 3:
        lines.append("Too few progress rows after the warm-up for a rate drift.")
        open(os.path.join(out, "soak.md"), "w").write("\n".join(lines) + "\n")
        print("\n".join(lines))
        return
    third = max(1, len(rates) // 3)
    first, last = median([r for _, r in rates[:third]]), median([r for _, r in rates[-third:]])
    drift = 100.0 * (last - first) / first
    # Steps per CPU second of a rank: the code's own throughput. On a shared machine the wall-clock
    # rate follows the machine's load (other jobs, builds); when the samples have the ranks' CPU
    # times, the drift target applies to this one.
    cpu_cols = sorted(k for k in rows[0] if k.startswith("cpu_s_rank"))
    cpu_rates = []
    windows = keep[::6]  # about a minute each: a sample's step is that of the last progress row
    for i, j in zip(windows, windows[1:]):
        try:
            cpu = sum(float(rows[j][k]) - float(rows[i][k]) for k in cpu_cols) / len(cpu_cols)
            steps = int(rows[j]["step"]) - int(rows[i]["step"])
        except (ValueError, ZeroDivisionError):
            continue
        if cpu > 0 and steps > 0:
            cpu_rates.append(steps / cpu)
    if len(cpu_rates) >= 6:
        third_c = len(cpu_rates) // 3
        cf, cl = median(cpu_rates[:third_c]), median(cpu_rates[-third_c:])
        cpu_drift = 100.0 * (cl - cf) / cf
        ok &= abs(cpu_drift) < 5.0
        lines.append("| steps/s (median, first third -> last third; wall clock: follows the machine's load) | %.1f -> %.1f | | %+.2f %% over %.2f h | |" %
                     (first, last, drift, th[-1] - th[0]))
        lines.append("| steps per CPU second of a rank (median, first third -> last third) | %.1f -> %.1f | | %+.2f %% | drift < 5 %% |" %
                     (cf, cl, cpu_drift))
    else:
        ok &= abs(drift) < 5.0
        lines.append("| steps/s (median, first third -> last third) | %.1f -> %.1f | | %+.2f %% over %.2f h | drift < 5 %% |" %
                     (first, last, drift, th[-1] - th[0]))
    ob = [float(rows[i]["output_bytes"]) for i in keep]
    slope, mean = fit_slope(th, ob)
    lines.append("| bytes written (folder size) | %.1f MB | %+.1f MB | | grows with the output cadence |" % (mean / 1e6, slope / 1e6))
    lines += ["", "Verdict: %s." % ("within the targets" if ok else "OUTSIDE a target")]
    open(os.path.join(out, "soak.md"), "w").write("\n".join(lines) + "\n")
    print("\n".join(lines))


def main():
    argv = sys.argv[1:]
    opts = []
    if "--" in argv:
        k = argv.index("--")
        argv, opts = argv[:k], argv[k + 1:]
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--np", type=int, default=2)
    ap.add_argument("--every", type=float, default=10.0, help="seconds between samples")
    ap.add_argument("--warmup", type=float, default=5.0, help="minutes not fitted")
    ap.add_argument("--build", default=os.environ.get("BUILD", "build"))
    ap.add_argument("--report", action="store_true")
    a = ap.parse_args(argv)
    if a.report:
        report(a.out, a.warmup)
        return
    os.makedirs(a.out, exist_ok=True)
    run = os.path.join(a.out, "run")
    log = os.path.join(a.out, "run.log")
    cmd = ["mpirun", "-np", str(a.np), os.path.join(a.build, "ballast_dem")] + opts + ["-output_dir", run]
    open(os.path.join(a.out, "command.txt"), "w").write(" ".join(cmd) + "\n")
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    job = subprocess.Popen(cmd, stdout=open(log, "w"), stderr=subprocess.STDOUT, env=env, start_new_session=True)
    t0 = time.time()
    ranks = []
    with open(os.path.join(a.out, "samples.csv"), "w", newline="") as f:
        w = None
        while job.poll() is None:
            time.sleep(a.every)
            if not ranks:
                ranks = [int(p) for p in subprocess.run(["pgrep", "-P", str(job.pid)], capture_output=True, text=True).stdout.split()]
                if not ranks:
                    continue
                w = csv.writer(f)
                w.writerow(["t_s", "step"] + ["rss_kb_rank%d" % k for k in range(len(ranks))] + ["output_bytes"] +
                           ["cpu_s_rank%d" % k for k in range(len(ranks))])
            now = time.time() - t0
            step = last_step(log)
            w.writerow(["%.1f" % now, "" if step is None else step] + [rss_kb(p) or "" for p in ranks] + [folder_bytes(run)] +
                       ["" if cpu_seconds(p) is None else "%.2f" % cpu_seconds(p) for p in ranks])
            f.flush()
            if now > 60.0 * a.minutes:
                for p in ranks:  # the ranks, not mpirun: a clean stop with a checkpoint
                    try:
                        os.kill(p, signal.SIGTERM)
                    except OSError:
                        pass
                break
    rc = job.wait()
    print("soak: run ended with exit code %d after %.1f min (%s)" % (rc, (time.time() - t0) / 60, log))
    report(a.out, a.warmup)


if __name__ == "__main__":
    main()
