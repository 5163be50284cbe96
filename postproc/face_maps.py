#!/usr/bin/python3
"""The sleeper's faces and the stones' speeds from a load case's snapshots (paper Figs 23-30, 32).

usage: face_maps.py CASE_DIR [--out DIR] [--label NAME]

From the last snapshot of CASE_DIR (snap_*.h5, docs/output.md):
- contact_points.png (Figs 23-25): the contact points on the sleeper's left, bottom and right
  faces in the sleeper frame — touching contacts and bonds, a BS-N group of 7 as its centre
  (spec A29), bonded ones marked — with the contact density per face [1/m^2];
- face_energy.png (Figs 27-30): the friction and damping energy accumulated in the fixed bins of
  each face since the cycles started (`/sleeper_faces`), so energy of contacts that ended is kept;
- velocity.png (Fig 32): the distribution of the stones' speeds |v| in the first snapshot after
  the cycles started and in the last one.
Prints the per-face counts, densities and energies. DIR defaults to CASE_DIR/analysis.
"""
import argparse
import glob
import os
import sys

import h5py
import numpy as np

FACES = ("left", "right", "bottom")  # the binned face groups 0, 1, 2 of /sleeper_faces


def snapshots(case_dir):
    return sorted(glob.glob(os.path.join(case_dir, "snap_*.h5")), key=lambda p: int(p.rsplit("_", 1)[1].split(".")[0]))


def face_points(f):
    """Sleeper-frame points per face group: (touching contacts, bond groups, the touching contacts'
    normal forces [N])."""
    sf = f["sleeper_faces"]
    half = sf.attrs["half_extents"]
    walls = f["walls/position"][...]
    sleeper = len(walls) - 1  # the sleeper is the last wall (src/app/walls.cpp)
    centre = walls[sleeper]
    out = {g: ([], [], []) for g in FACES}

    def face_of(local):
        # The face whose plane the point is nearest to among left (-x), right (+x), bottom (-z).
        d = {"left": abs(local[0] + half[0]), "right": abs(local[0] - half[0]), "bottom": abs(local[2] + half[2])}
        return min(d, key=d.get)

    if "contacts" in f:
        hi = f["contacts/hi"][...]
        pts = f["contacts/point"][...]
        fn = f["contacts/normal_force"][...] if "normal_force" in f["contacts"] else np.full(len(hi), np.nan)
        on = hi == -(sleeper + 1)
        for p, force in zip(pts[on], fn[on]):
            local = p - centre
            out[face_of(local)][0].append(local)
            out[face_of(local)][2].append(force)
    if "bonds" in f:
        hi, sub, face = f["bonds/hi"][...], f["bonds/sub"][...], f["bonds/face"][...]
        pts = f["bonds/point"][...]
        names = {0: "left", 1: "right", 4: "bottom"}
        for p, fc in zip(pts[(hi == -(sleeper + 1)) & (sub == 0)], face[(hi == -(sleeper + 1)) & (sub == 0)]):
            if fc in names:
                out[names[fc]][1].append(p - centre)
    return out, half


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("case_dir")
    ap.add_argument("--out", default=None)
    ap.add_argument("--label", default=None)
    a = ap.parse_args(argv[1:])
    out = a.out or os.path.join(a.case_dir, "analysis")
    label = a.label or os.path.basename(os.path.normpath(a.case_dir))
    os.makedirs(out, exist_ok=True)
    snaps = snapshots(a.case_dir)
    if not snaps:
        sys.exit(f"face_maps.py: no snapshots in {a.case_dir}")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with h5py.File(snaps[-1], "r") as f:
        if "sleeper_faces" not in f:
            sys.exit(f"face_maps.py: {snaps[-1]} has no sleeper")
        pts, half = face_points(f)
        sf = f["sleeper_faces"]
        slip, dash = sf["slip_energy"][...], sf["dashpot_energy"][...]
        ue, ve = sf["u_edges"][...], sf["v_edges"][...]
        t_last = f.attrs["time"]
    # Figs 23-25: contact points in each face's (u, v) = (y, z) on the sides, (y, x) on the bottom.
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    # Touching contacts coloured by their normal force (one log colour scale for the three faces,
    # with its bar), bonds as black crosses.
    from matplotlib.colors import LogNorm
    all_f = [x for g in FACES for x in pts[g][2] if np.isfinite(x) and x > 0]
    norm = LogNorm(vmin=max(min(all_f), max(all_f) * 1e-4), vmax=max(all_f)) if len(all_f) > 1 and max(all_f) > min(all_f) else None
    mappable = None
    for ax, g in zip(axes, FACES):
        touching, bonded, forces = pts[g]
        area = 4 * half[1] * (half[0] if g == "bottom" else half[2])
        v_axis = 0 if g == "bottom" else 2
        if touching:
            arr = np.array(touching)
            fv = np.clip(np.array(forces, dtype=float), norm.vmin if norm else 0, None)
            mappable = ax.scatter(arr[:, 1], arr[:, v_axis], c=fv if norm else None, norm=norm, cmap="inferno_r", s=22,
                                  edgecolors="0.3", linewidths=0.3, label=f"touching: {len(touching)}")
        if bonded:
            arr = np.array(bonded)
            ax.plot(arr[:, 1], arr[:, v_axis], "x", color="black", ms=5, label=f"bonded (BS-N group once): {len(bonded)}")
        n_a29 = len(touching) + len(bonded)  # approximate: a bonded pair that touches appears twice here
        ax.set_xlim(-half[1], half[1])
        ax.set_ylim(-(half[0] if g == "bottom" else half[2]), half[0] if g == "bottom" else half[2])
        ax.set_title(f"{g}: {n_a29 / area:.0f} points/m^2", fontsize=9)
        ax.set_xlabel("y along the sleeper [m]")
        ax.set_ylabel("x [m]" if g == "bottom" else "z [m]")
        ax.legend(fontsize=7)
        ax.set_aspect("equal")
        print(f"{g}: {len(touching)} touching contacts, {len(bonded)} bond groups, {n_a29 / area:.1f} points per m^2")
    fig.suptitle(f"{label}: contact points on the sleeper at t = {t_last:.4f} s (Figs 23-26)", fontsize=10)
    fig.tight_layout()
    if mappable is not None and norm is not None:
        fig.colorbar(mappable, ax=list(axes), label="normal force of a touching contact [N]", shrink=0.85)
    fig.savefig(os.path.join(out, "contact_points.png"), dpi=110)
    plt.close(fig)

    # Figs 27-30: accumulated energy per bin.
    fig, axes = plt.subplots(2, 3, figsize=(12, 6))
    for row, (data, name) in enumerate(((slip, "friction"), (dash, "damping"))):
        for col, g in enumerate(FACES):
            ax = axes[row][col]
            m = ax.pcolormesh(ue[col], ve[col], data[col].T, shading="flat")
            fig.colorbar(m, ax=ax, label="[J]")
            ax.set_title(f"{name} on {g}: {data[col].sum():.3g} J", fontsize=9)
            ax.set_xlabel("y [m]")
            ax.set_ylabel("x [m]" if g == "bottom" else "z [m]")
            print(f"{name} energy on {g}: {data[col].sum():.6g} J")
    fig.suptitle(f"{label}: energy dissipated on the sleeper's faces since the cycles started (Figs 27-30)", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "face_energy.png"), dpi=110)
    plt.close(fig)

    # Fig 32: speed distribution, first snapshot after the cycles started and the last.
    import h5py as _h5

    with _h5.File(os.path.join(a.case_dir, "series.h5"), "r") as s:
        t_cycles = s["time"][np.argmax(s["train_cycle"][...] >= 0)]
    chosen = [p for p in snaps if _h5.File(p, "r").attrs["time"] >= t_cycles]
    chosen = [chosen[0], chosen[-1]] if len(chosen) > 1 else chosen
    fig, ax = plt.subplots(figsize=(7, 4))
    for p in chosen:
        with _h5.File(p, "r") as f:
            v = np.linalg.norm(f["bodies/velocity"][...], axis=1)
            t = f.attrs["time"]
        ax.hist(v, bins=40, histtype="step", label=f"t = {t - t_cycles:.3f} s into the cycles (max {v.max():.3g} m/s)")
        print(f"speeds at {t - t_cycles:.4f} s into the cycles: mean {v.mean():.4g} m/s, max {v.max():.4g} m/s")
    ax.set_xlabel("|v| of the stones [m/s]")
    ax.set_ylabel("stones")
    ax.set_yscale("log")
    ax.legend(fontsize=8)
    ax.set_title(f"{label}: velocity distribution (Fig 32)", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "velocity.png"), dpi=110)
    plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
