#!/usr/bin/python3
"""Plot the energy time series of a run (series.h5) to a PNG.

usage: plot_energy.py SERIES_H5 OUT_PNG

The series file holds one dataset per column (docs/output.md): stored terms (kinetic, strain,
bond_strain) and accumulated terms (slip, dashpot, local_damping, release, bond_break,
body_work, boundary_work) since the start of tracking, and the balance residual.
"""
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(argv):
    if len(argv) > 1 and argv[1] in ("-h", "--help"):
        print(__doc__)
        return 0
    if len(argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    with h5py.File(argv[1], "r") as f:
        t = f["time"][:]
        cols = {k: f[k][:] for k in f.keys()}
    fig, (ax, axr) = plt.subplots(2, 1, figsize=(8, 7), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    for name in ("kinetic", "strain", "bond_strain", "slip", "dashpot", "local_damping", "release", "body_work",
                 "boundary_work"):
        if name in cols and abs(cols[name]).max() > 0:
            ax.plot(t, cols[name], label=name)
    ax.set_ylabel("energy [J]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    # Floor at round-off so the first row (residual exactly 0 at t0) does not squash the axis.
    axr.semilogy(t, [max(abs(r), 1e-16) for r in cols["relative_residual"]], color="k")
    axr.set_ylabel("|residual| / work")
    axr.set_xlabel("time [s]")
    axr.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(argv[2], dpi=120)
    print("wrote", argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
