#!/usr/bin/python3
"""Settlement laws fitted to the permanent settlement per cycle, with bootstrap bands (issue 19).

usage: settlement_laws.py RUN [RUN ...] [--out DIR] [--label NAME] [--targets 1e3,1e4,1e5,1e6]
                          [--boot 400] [--seed 1] [--holdout 3] [--no-plots]

Each RUN is a case folder with analysis/cycles.csv (postproc/cycle_analysis.py), a cycles.csv, or
a two-column CSV (cycle, settlement [m]); several RUNs are seeds (beds) of the same case. The
permanent settlement s_N is the sleeper's settlement at the end of cycle N (N = 1, 2, ...),
measured from the start of the cycles (docs/load_cases.md).

Laws (s in mm, N the cycle number):
  shenton   s = a + b ln N                  (logarithmic; Shenton-type, Indraratna et al.)
  power     s = a N^b
  sato_log  s = s1 (1 + c ln N)             (the same curve as shenton: s1 = a, c = b / a; kept for
                                             its parameters, which railway codes quote)
  exp_lin   s = g (1 - exp(-N / n0)) + r N  (Sato 1995: a saturating part and a linear creep)

For each law: least squares on the mean over seeds, AICc (model selection; equal for the two
logarithmic forms), a hold-out test (fit cycles 1..N_max/H, predict the rest, report the RMS and the
error at the last measured cycle), bootstrap bands at the target cycle counts over cycles
(moving-block bootstrap of the residuals: settlements of neighbouring cycles are correlated) and
over seeds (seeds resampled with replacement, then blocks), as 2.5/50/97.5 percentiles. An
extrapolation beyond 10 x the last measured cycle is marked "not supported by the data": the bands
only say what the model's form allows given these cycles, not that the form holds there.

Writes DIR/settlement_laws.md, DIR/settlement_laws.csv (parameters, AICc, hold-out), DIR/
extrapolation.csv and DIR/settlement_laws.png (data, fits, bands, log N axis). DIR defaults to
./settlement_laws.
"""
import argparse
import csv
import math
import os
import sys

import numpy as np
from scipy.optimize import least_squares

SUPPORT_FACTOR = 10.0  # extrapolations beyond this multiple of the data's last cycle are flagged


def _shenton(p, n):
    return p[0] + p[1] * np.log(n)


def _power(p, n):
    return p[0] * np.power(n, p[1])


def _sato_log(p, n):
    return p[0] * (1.0 + p[1] * np.log(n))


def _exp_lin(p, n):
    return p[0] * (1.0 - np.exp(-n / p[1])) + p[2] * n


def _guess_shenton(n, s):
    b = np.polyfit(np.log(n), s, 1)
    return [b[1], b[0]], None


def _guess_power(n, s):
    pos = s > 0
    if pos.sum() >= 2:
        b = np.polyfit(np.log(n[pos]), np.log(s[pos]), 1)
        return [math.exp(b[1]), b[0]], ([0.0, -5.0], [np.inf, 5.0])
    return [max(float(np.mean(s)), 1e-9), 0.1], ([0.0, -5.0], [np.inf, 5.0])


def _guess_sato_log(n, s):
    (a, b), _ = _guess_shenton(n, s)
    a = a if abs(a) > 1e-12 else 1e-12
    return [a, b / a], None


def _guess_exp_lin(n, s):
    n_max = float(n[-1])
    r = max((s[-1] - s[len(s) // 2]) / max(n_max - n[len(n) // 2], 1.0), 0.0)
    g = max(float(s[-1] - r * n_max), 1e-9)
    # n0 is bounded to the data's span: a saturation slower than the data cannot be told from the
    # linear part.
    return [g, max(n_max / 10.0, 0.5)], ([-np.inf, 1e-3, -np.inf], [np.inf, 10.0 * n_max, np.inf])


LAWS = {
    "shenton": (_shenton, _guess_shenton, ("a [mm]", "b [mm]"), "s = a + b ln N"),
    "power": (_power, _guess_power, ("a [mm]", "b [-]"), "s = a N^b"),
    "sato_log": (_sato_log, _guess_sato_log, ("s1 [mm]", "c [-]"), "s = s1 (1 + c ln N)"),
    "exp_lin": (_exp_lin, _guess_exp_lin, ("g [mm]", "n0 [cycles]", "r [mm/cycle]"), "s = g (1 - exp(-N/n0)) + r N"),
}


def fit(law, n, s):
    """Least-squares parameters of `law` on (n, s); returns (params, rss)."""
    f, guess, _, _ = LAWS[law]
    p0, bounds = guess(n, s)
    if law == "exp_lin":
        p0 = [p0[0], p0[1], max((s[-1] - s[0]) / max(n[-1] - n[0], 1.0), 0.0) * 0.5]
    kw = {"bounds": bounds} if bounds else {}
    if bounds:
        lo, hi = bounds
        p0 = [min(max(v, l + 1e-12 if np.isfinite(l) else v), h - 1e-12 if np.isfinite(h) else v) for v, l, h in zip(p0, lo, hi)]
    r = least_squares(lambda p: f(p, n) - s, p0, x_scale="jac", max_nfev=5000, **kw)
    rss = float(np.sum(r.fun ** 2))
    return np.asarray(r.x, dtype=float), rss


def aicc(rss, n_points, k):
    rss = max(rss, 1e-300)
    a = n_points * math.log(rss / n_points) + 2 * k
    if n_points - k - 1 > 0:
        a += 2 * k * (k + 1) / (n_points - k - 1)
    return a


def block_resample(res, rng, block):
    """A moving-block bootstrap sample of residuals `res` (same length)."""
    m = len(res)
    out = np.empty(m)
    k = 0
    while k < m:
        start = rng.integers(0, max(m - block + 1, 1))
        take = min(block, m - k)
        out[k:k + take] = res[start:start + take]
        k += take
    return out


def read_run(path):
    """(cycles, permanent settlement [mm]) of one run."""
    cand = [path]
    if os.path.isdir(path):
        cand = [os.path.join(path, "analysis", "cycles.csv"), os.path.join(path, "cycles.csv")]
    for c in cand:
        if os.path.isfile(c):
            with open(c, newline="") as f:
                rows = list(csv.DictReader(f))
            if not rows:
                sys.exit(f"settlement_laws.py: {c} holds no cycle")
            key = "settlement" if "settlement" in rows[0] else list(rows[0].keys())[1]
            n = np.array([float(r["cycle"]) for r in rows])
            s = np.array([1e3 * float(r[key]) for r in rows])
            ok = np.isfinite(s)
            return n[ok], s[ok]
    sys.exit(f"settlement_laws.py: no cycles.csv in or at '{path}' (run postproc/cycle_analysis.py first)")


def common_cycles(runs):
    """The cycles every run has, and the (runs x cycles) settlement matrix."""
    n_common = None
    for n, _ in runs:
        n_common = set(n.tolist()) if n_common is None else n_common & set(n.tolist())
    n_common = np.array(sorted(n_common))
    if len(n_common) < 4:
        sys.exit(f"settlement_laws.py: the runs share only {len(n_common)} cycles; at least 4 are needed")
    mat = np.array([[s[np.searchsorted(n, c)] for c in n_common] for n, s in runs])
    return n_common, mat


def analyse(runs, targets, boot=400, seed=1, holdout=3):
    """Every law's fit, AICc, hold-out test and bands. Returns a dict per law."""
    n, mat = common_cycles(runs)
    s = mat.mean(axis=0)
    rng = np.random.default_rng(seed)
    block = max(2, int(round(math.sqrt(len(n)))))
    out = {}
    for law, (f, _, names, formula) in LAWS.items():
        p, rss = fit(law, n, s)
        k = len(p)
        res = s - f(p, n)
        # hold-out: the first third predicts the rest
        m_fit = min(max(k + 2, int(len(n) // holdout)), len(n))  # too few cycles: no hold-out (NaN)
        hold = {"fit_cycles": int(n[m_fit - 1]), "rms": math.nan, "error_last": math.nan, "error_last_rel": math.nan}
        if m_fit < len(n):
            ph, _ = fit(law, n[:m_fit], s[:m_fit])
            pred = f(ph, n[m_fit:])
            hold["rms"] = float(np.sqrt(np.mean((pred - s[m_fit:]) ** 2)))
            hold["error_last"] = float(pred[-1] - s[-1])
            hold["error_last_rel"] = float((pred[-1] - s[-1]) / s[-1]) if s[-1] != 0 else math.nan
        t = np.asarray(targets, dtype=float)
        bands = {}
        for mode in ("cycles", "seeds"):
            if mode == "seeds" and mat.shape[0] < 2:
                continue
            preds, params = [], []
            for _ in range(boot):
                if mode == "seeds":
                    pick = rng.integers(0, mat.shape[0], mat.shape[0])
                    sb = mat[pick].mean(axis=0)
                    pb0, _ = fit(law, n, sb)
                    sb = f(pb0, n) + block_resample(sb - f(pb0, n), rng, block)
                else:
                    sb = f(p, n) + block_resample(res, rng, block)
                try:
                    pb, _ = fit(law, n, sb)
                except (ValueError, FloatingPointError):
                    continue
                with np.errstate(over="ignore", invalid="ignore"):
                    preds.append(f(pb, t))
                params.append(pb)
            preds, params = np.array(preds), np.array(params)
            bands[mode] = {
                "pred": np.nanpercentile(preds, [2.5, 50, 97.5], axis=0),
                "param": np.nanpercentile(params, [2.5, 97.5], axis=0),
                "n_boot": len(preds),
            }
        out[law] = {"formula": formula, "names": names, "params": p, "rss": rss, "k": k, "aicc": aicc(rss, len(n), k),
                    "holdout": hold, "bands": bands, "pred": f(p, t)}
    best = min(out, key=lambda l: out[l]["aicc"])
    for law in out:
        out[law]["delta_aicc"] = out[law]["aicc"] - out[best]["aicc"]
    return {"n": n, "mean": s, "mat": mat, "laws": out, "best": best, "targets": list(targets),
            "n_runs": mat.shape[0], "last": float(n[-1])}


def band_text(b, j):
    return f"{b['pred'][1][j]:.3f} [{b['pred'][0][j]:.3f}, {b['pred'][2][j]:.3f}]"


def write_report(a, out, label):
    laws, targets = a["laws"], a["targets"]
    with open(os.path.join(out, "settlement_laws.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["law", "formula", "params", "rss_mm2", "aicc", "delta_aicc", "holdout_fit_cycles", "holdout_rms_mm",
                    "holdout_error_last_mm", "holdout_error_last_rel"])
        for law, r in laws.items():
            h = r["holdout"]
            w.writerow([law, r["formula"], " ".join(f"{v:.6g}" for v in r["params"]), f"{r['rss']:.6g}", f"{r['aicc']:.4f}",
                        f"{r['delta_aicc']:.4f}", h["fit_cycles"], f"{h['rms']:.6g}", f"{h['error_last']:.6g}",
                        f"{h['error_last_rel']:.6g}"])
    with open(os.path.join(out, "extrapolation.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["law", "cycles", "fit_mm", "band", "p2.5_mm", "p50_mm", "p97.5_mm", "supported"])
        for law, r in laws.items():
            for j, t in enumerate(targets):
                for mode, b in r["bands"].items():
                    w.writerow([law, int(t), f"{r['pred'][j]:.6g}", mode, f"{b['pred'][0][j]:.6g}", f"{b['pred'][1][j]:.6g}",
                                f"{b['pred'][2][j]:.6g}", int(t <= SUPPORT_FACTOR * a["last"])])
    with open(os.path.join(out, "settlement_laws.md"), "w") as f:
        f.write(f"# {label}: settlement laws\n\n")
        f.write(f"{a['n_runs']} run(s) (seeds), cycles {int(a['n'][0])}-{int(a['n'][-1])} in common; fitted to the mean "
                f"permanent settlement; last measured: {a['mean'][-1]:.4f} mm at cycle {int(a['n'][-1])}. "
                f"Best by AICc: **{a['best']}**.\n\n")
        f.write("| law | formula | parameters | RSS [mm²] | ΔAICc | hold-out: fit cycles | RMS [mm] | error at last cycle [mm] (rel.) |\n")
        f.write("|---|---|---|---:|---:|---:|---:|---:|\n")
        for law, r in laws.items():
            h = r["holdout"]
            par = ", ".join(f"{nm} = {v:.4g}" for nm, v in zip(r["names"], r["params"]))
            b = r["bands"].get("cycles")
            if b is not None:
                par += " (95 %: " + ", ".join(f"[{lo:.3g}, {hi:.3g}]" for lo, hi in zip(b["param"][0], b["param"][1])) + ")"
            f.write(f"| {law} | {r['formula']} | {par} | {r['rss']:.3g} | {r['delta_aicc']:.2f} | {h['fit_cycles']} | "
                    f"{h['rms']:.3g} | {h['error_last']:+.3g} ({100 * h['error_last_rel']:+.1f} %) |\n")
        f.write("\nExtrapolated settlement [mm]: median [2.5 %, 97.5 %] of the bootstrap over cycles"
                + (" / over seeds" if a["n_runs"] > 1 else "") + ".\n\n")
        f.write("| law | " + " | ".join(f"N = {int(t):,}" for t in targets) + " |\n")
        f.write("|---|" + "---:|" * len(targets) + "\n")
        for law, r in laws.items():
            cells = []
            for j in range(len(targets)):
                c = " / ".join(band_text(b, j) for b in r["bands"].values())
                cells.append(c)
            f.write(f"| {law} | " + " | ".join(cells) + " |\n")
        unsupported = [int(t) for t in targets if t > SUPPORT_FACTOR * a["last"]]
        if unsupported:
            f.write(f"\n**Not supported by the data:** N = {', '.join(f'{t:,}' for t in unsupported)} lie beyond "
                    f"{SUPPORT_FACTOR:g} x the last measured cycle ({int(a['last'])}). The bands there are the spread the "
                    "model's form allows given these cycles, not evidence that the form holds; where the laws' medians "
                    "disagree by more than their bands, the choice of law, not the data, decides the number.\n")


def plot(a, out, label):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5))
    for row in a["mat"]:
        ax.plot(a["n"], row, color="0.75", lw=0.8)
    ax.plot(a["n"], a["mean"], "ko", ms=3, label="measured (mean over seeds)" if a["n_runs"] > 1 else "measured")
    grid = np.unique(np.concatenate([np.geomspace(1, max(a["targets"]), 200), a["n"]]))
    for law, r in a["laws"].items():
        f = LAWS[law][0]
        (line,) = ax.plot(grid, f(r["params"], grid), lw=1.2, label=f"{law} (ΔAICc {r['delta_aicc']:.1f})")
        b = r["bands"].get("seeds", r["bands"].get("cycles"))
        if b is not None:
            ax.errorbar(a["targets"], b["pred"][1], yerr=[b["pred"][1] - b["pred"][0], b["pred"][2] - b["pred"][1]], fmt="none",
                        ecolor=line.get_color(), capsize=3, alpha=0.7)
    ax.axvspan(SUPPORT_FACTOR * a["last"], max(a["targets"]) * 1.5, color="red", alpha=0.06, label="not supported by the data")
    ax.set_xscale("log")
    positive = a["mean"][a["mean"] > 0]
    if len(positive) == len(a["mean"]):
        # Laws that grow without bound (power, creep) reach 10^3-10^4 x the data at 10^6 cycles: on
        # a linear axis the measured cycles would be a flat line at zero.
        ax.set_yscale("log")
        ax.set_ylim(bottom=0.5 * positive.min())
    ax.set_xlabel("cycles N")
    ax.set_ylabel("permanent settlement [mm]" + (" (log)" if ax.get_yscale() == "log" else ""))
    ax.set_title(f"{label}: settlement laws, 95 % bootstrap bands at the targets", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "settlement_laws.png"), dpi=110)
    plt.close(fig)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--out", default="settlement_laws")
    ap.add_argument("--label", default=None)
    ap.add_argument("--targets", default="1e3,1e4,1e5,1e6")
    ap.add_argument("--boot", type=int, default=400)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--holdout", type=float, default=3.0, help="fit the first 1/H of the cycles for the hold-out test")
    ap.add_argument("--no-plots", action="store_true")
    o = ap.parse_args(argv[1:])
    targets = [float(t) for t in o.targets.split(",")]
    runs = [read_run(r) for r in o.runs]
    a = analyse(runs, targets, boot=o.boot, seed=o.seed, holdout=o.holdout)
    os.makedirs(o.out, exist_ok=True)
    label = o.label or os.path.basename(os.path.normpath(o.runs[0]))
    write_report(a, o.out, label)
    if not o.no_plots:
        plot(a, o.out, label)
    sys.stdout.write(open(os.path.join(o.out, "settlement_laws.md")).read())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
