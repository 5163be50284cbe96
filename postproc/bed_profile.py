#!/usr/bin/python3
"""Porosity profile and picture of a prepared bed (docs/stones.md), from a ballast_dem checkpoint.

  postproc/bed_profile.py BED.h5 [--box X,Y,Z] [--inset M] [--spacing M] [--png FILE] [--slices N]

Rebuilds every stone's pebbles from the checkpoint (position, orientation as x,y,z,w, scale, the
templates in /shapes), then counts a regular grid of points (spacing, default 2.5 mm) that fall
inside a pebble, in horizontal slices of the box footprint inset by --inset (default one mean stone
size, 2 x the mean bounding radius) from the side walls and kept --inset away from the sleeper's
faces (the last wall, if it is a box). Prints the porosity per slice and of the slices that lie
--inset above the floor and below the surface, the bed's interior. The solid is the pebble union
(the shape the contacts see). --png draws the bed seen from the side (x-z) and from above, pebbles
as discs coloured by height, the sleeper as a rectangle.
"""
import argparse
import sys

import h5py
import numpy as np


def rotation(q):
    """Rotation matrices of checkpoint quaternions, stored x, y, z, w (Eigen's coefficient order)."""
    x, y, z, w = q.T
    R = np.empty((len(q), 3, 3))
    R[:, 0, 0] = 1 - 2 * (y * y + z * z); R[:, 0, 1] = 2 * (x * y - w * z); R[:, 0, 2] = 2 * (x * z + w * y)
    R[:, 1, 0] = 2 * (x * y + w * z); R[:, 1, 1] = 1 - 2 * (x * x + z * z); R[:, 1, 2] = 2 * (y * z - w * x)
    R[:, 2, 0] = 2 * (x * z - w * y); R[:, 2, 1] = 2 * (y * z + w * x); R[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def pebbles(f):
    b = f["bodies"]
    x, q, scale, shape = b["position"][...], b["orientation"][...], b["scale"][...], b["shape"][...]
    props, peb = f["shapes/properties"][...], f["shapes/pebbles"][...]
    first = np.concatenate([[0], np.cumsum(props[:, 0].astype(int))])
    R = rotation(q)
    centres, radii, owner = [], [], []
    for i in range(len(x)):
        if shape[i] < 0:
            centres.append(x[i][None]); radii.append(b["radius"][i:i + 1]); owner.append([i])
            continue
        p = peb[first[shape[i]]:first[shape[i] + 1]]
        centres.append(x[i] + scale[i] * p[:, :3] @ R[i].T)
        radii.append(scale[i] * p[:, 3])
        owner.append([i] * len(p))
    return np.concatenate(centres), np.concatenate(radii), np.concatenate(owner), b["radius"][...]


def sleeper_box(f):
    w = f["walls/state"][...]
    if len(w) != 7:
        return None
    return w[6, 0:3]  # centre; extents come from the options (--sleeper-size)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bed")
    ap.add_argument("--box", default="0.6,0.35,0.5", help="box interior x,y,z [m] (z: only for the picture)")
    ap.add_argument("--sleeper-size", default="0.3,0.35,0.2", help="sleeper extents, if the bed has one [m]")
    ap.add_argument("--inset", type=float, default=0.0, help="distance kept from walls, floor, surface and sleeper [m]")
    ap.add_argument("--spacing", type=float, default=2.5e-3, help="grid spacing [m]")
    ap.add_argument("--slices", type=int, default=12)
    ap.add_argument("--png", default="")
    a = ap.parse_args()
    box = np.array([float(v) for v in a.box.split(",")])
    with h5py.File(a.bed, "r") as f:
        c, r, owner, body_r = pebbles(f)
        sc = sleeper_box(f)
    half = 0.5 * np.array([float(v) for v in a.sleeper_size.split(",")]) if sc is not None else None
    inset = a.inset if a.inset > 0 else 2.0 * body_r.mean()
    # Surface: mean over columns of edge inset of the highest pebble top, columns under the sleeper left out.
    nx, ny = max(1, int(box[0] / inset)), max(1, int(box[1] / inset))
    top = np.full((nx, ny), -np.inf)
    ix = np.clip((c[:, 0] / box[0] * nx).astype(int), 0, nx - 1)
    iy = np.clip((c[:, 1] / box[1] * ny).astype(int), 0, ny - 1)
    np.maximum.at(top, (ix, iy), c[:, 2] + r)
    px = (np.arange(nx) + 0.5) * box[0] / nx
    keep = np.isfinite(top)
    if sc is not None:
        keep &= ~((px[:, None] > sc[0] - half[0]) & (px[:, None] < sc[0] + half[0]))
    surface = top[keep].mean()
    h = a.spacing
    xs = np.arange(inset + h / 2, box[0] - inset, h)
    ys = np.arange(inset + h / 2, box[1] - inset, h)
    zs = np.arange(inset + h / 2, surface - inset, h)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    X, Y = X.ravel(), Y.ravel()
    order = np.argsort(c[:, 2])
    cz = c[order, 2]
    rmax = r.max()
    solid = np.zeros(len(zs)); total = np.zeros(len(zs))
    for k, z in enumerate(zs):
        ok = np.ones(len(X), bool)
        if sc is not None:  # keep inset from the sleeper
            ok &= ~((np.abs(X - sc[0]) < half[0] + inset) & (np.abs(Y - sc[1]) < half[1] + inset) & (abs(z - sc[2]) < half[2] + inset))
        lo, hi = np.searchsorted(cz, [z - rmax, z + rmax])
        sel = order[lo:hi]
        sel = sel[np.abs(c[sel, 2] - z) < r[sel]]
        inside = np.zeros(len(X), bool)
        for j in sel:
            rr = r[j] ** 2 - (z - c[j, 2]) ** 2
            inside |= (X - c[j, 0]) ** 2 + (Y - c[j, 1]) ** 2 < rr
        solid[k] = (inside & ok).sum(); total[k] = ok.sum()
    edges = np.linspace(0, len(zs), a.slices + 1).astype(int)
    print(f"surface at z = {surface:.4f} m; inset {inset * 1e3:.1f} mm; grid {h * 1e3:.2f} mm")
    print("| z from [m] | z to [m] | porosity |\n|---:|---:|---:|")
    for s in range(a.slices):
        i0, i1 = edges[s], edges[s + 1]
        if i1 > i0 and total[i0:i1].sum() > 0:
            print(f"| {zs[i0] - h / 2:.3f} | {zs[i1 - 1] + h / 2:.3f} | {1 - solid[i0:i1].sum() / total[i0:i1].sum():.4f} |")
    print(f"interior porosity {1 - solid.sum() / max(1, total.sum()):.4f} "
          f"(z {zs[0] - h / 2:.3f}-{zs[-1] + h / 2:.3f} m, {total.sum() * h ** 3:.5f} m^3)")
    if a.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.patches import Circle, Rectangle
        fig, ax = plt.subplots(1, 2, figsize=(12, 5.2), gridspec_kw={"width_ratios": [box[0], box[0]]})
        cmap = plt.get_cmap("viridis")
        zn = (c[:, 2] - c[:, 2].min()) / max(1e-9, np.ptp(c[:, 2]))
        for view, (u, v, title) in enumerate([(0, 2, "side (x-z), front stones drawn last"), (0, 1, "top (x-y)")]):
            depth = c[:, 1] if view == 0 else c[:, 2]
            idx = np.argsort(-depth if view == 0 else depth)
            for j in idx:
                ax[view].add_patch(Circle((c[j, u], c[j, v]), r[j], color=cmap(zn[j]), ec="k", lw=0.1))
            if sc is not None:
                ax[view].add_patch(Rectangle((sc[u] - half[u], sc[v] - half[v]), 2 * half[u], 2 * half[v], fill=False, ec="r", lw=1.5))
            ax[view].set_xlim(0, box[0]); ax[view].set_ylim(0, max(box[v], (c[:, v] + r).max()) if view == 0 else box[1])
            ax[view].set_aspect("equal"); ax[view].set_title(title); ax[view].set_xlabel("x [m]")
            ax[view].set_ylabel("z [m]" if view == 0 else "y [m]")
        ax[0].axhline(surface, color="r", ls="--", lw=0.8)
        fig.tight_layout()
        fig.savefig(a.png, dpi=110)
        print(f"wrote {a.png}")


if __name__ == "__main__":
    sys.exit(main())
