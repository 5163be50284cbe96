#!/usr/bin/python3
"""postproc/settlement_laws.py on synthetic series with known laws and noise (issue 19).

Each case draws 3 "seeds" of 100 cycles from a known law plus AR(1)-correlated noise (neighbouring
cycles' settlements are correlated, as in a run), fits every law and checks: the true law wins the
AICc selection (the two logarithmic forms tie), the true parameters lie within the fit's own 95 %
bootstrap bands, the true settlement at 1,000 cycles lies within the 95 % band over seeds, the
hold-out prediction of the true law on noise-free data is exact, and an extrapolation beyond 10x the
data is flagged. Prints one PASS/FAIL line per check; exit 1 on any failure.
"""
import math
import os
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "postproc"))
import settlement_laws as sl  # noqa: E402

failed = 0


def check(name, ok, detail=""):
    global failed
    print(f"{'PASS' if ok else 'FAIL'} {name} {detail}")
    failed += 0 if ok else 1


def noisy(truth, sigma, rng, phi=0.6):
    n = np.arange(1, 101, dtype=float)
    e = np.zeros(len(n))
    for k in range(1, len(n)):
        e[k] = phi * e[k - 1] + math.sqrt(1 - phi * phi) * sigma * rng.standard_normal()
    return n, truth(n) + e


cases = {
    "shenton": ([2.0, 0.5], 0.03, {"shenton", "sato_log"}),
    "power": ([1.5, 0.3], 0.03, {"power"}),
    "exp_lin": ([3.0, 8.0, 0.01], 0.02, {"exp_lin"}),
}
rng = np.random.default_rng(7)
for law, (p_true, sigma, winners) in cases.items():
    f = sl.LAWS[law][0]
    truth = lambda n, f=f, p=p_true: f(np.asarray(p), n)  # noqa: E731
    runs = [noisy(truth, sigma, rng) for _ in range(3)]
    a = sl.analyse(runs, [1e3, 1e6], boot=300, seed=3)
    check(f"{law}_selected_by_aicc", a["best"] in winners, f"(best {a['best']}, dAICc " +
          ", ".join(f"{k} {v['delta_aicc']:.1f}" for k, v in a["laws"].items()) + ")")
    r = a["laws"][law]
    lo, hi = r["bands"]["cycles"]["param"]
    inside = all(l <= t <= h for t, l, h in zip(p_true, lo, hi))
    check(f"{law}_parameters_within_own_band", inside,
          "(" + ", ".join(f"{t:g} in [{l:.4g}, {h:.4g}]" for t, l, h in zip(p_true, lo, hi)) + ")")
    b = r["bands"]["seeds"]["pred"]
    s1000 = float(truth(np.array([1e3]))[0])
    check(f"{law}_true_s1000_within_seed_band", b[0][0] <= s1000 <= b[2][0], f"({s1000:.4f} in [{b[0][0]:.4f}, {b[2][0]:.4f}])")
    # hold-out on the noise-free law: fitting cycles 1-33 predicts 34-100 (to the fit's tolerance)
    n = np.arange(1, 101, dtype=float)
    clean = sl.analyse([(n, truth(n))], [1e3], boot=20, seed=1)
    err = abs(clean["laws"][law]["holdout"]["error_last"])
    check(f"{law}_holdout_exact_on_clean_data", err < 1e-4 * abs(truth(np.array([100.0]))[0]), f"(error {err:.2e} mm)")

# a wrong law must not pass as the true one: a power law's data are poorly fitted by exp_lin's
# hold-out beyond a bound the true law meets
n, s = noisy(lambda n: 1.5 * n ** 0.3, 0.0, rng)
a = sl.analyse([(n, s)], [1e3], boot=20, seed=1)
check("wrong_law_has_larger_holdout_error", abs(a["laws"]["shenton"]["holdout"]["rms"]) > 10 * abs(a["laws"]["power"]["holdout"]["rms"]) + 1e-9,
      f"(shenton {a['laws']['shenton']['holdout']['rms']:.3g} mm vs power {a['laws']['power']['holdout']['rms']:.3g} mm)")

with tempfile.TemporaryDirectory() as d:
    for k, (n, s) in enumerate(runs):
        with open(os.path.join(d, f"seed{k}.csv"), "w") as f:
            f.write("cycle,settlement\n" + "".join(f"{int(c)},{v / 1e3!r}\n" for c, v in zip(n, s)))
    rc = sl.main(["settlement_laws.py", *[os.path.join(d, f"seed{k}.csv") for k in range(3)], "--out", os.path.join(d, "out"),
                  "--boot", "50"])
    md = open(os.path.join(d, "out", "settlement_laws.md")).read()
    check("report_written", rc == 0 and os.path.getsize(os.path.join(d, "out", "settlement_laws.png")) > 0)
    check("unsupported_extrapolation_flagged", "Not supported by the data" in md and "1,000,000" in md.split("Not supported")[1])
print(f"{failed} failed")
sys.exit(1 if failed else 0)
