#!/usr/bin/python3
"""Pictures of stone templates (docs/stones.md): for every <name>.tmpl in a folder written by
ballast_templates, the true surface (<name>.stl, translucent) and the spheres that stand for it in
the simulation, side by side, in one PNG.

    python3 postproc/plot_templates.py <template_dir> [out.png]
"""
import glob
import os
import struct
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from mpl_toolkits.mplot3d.art3d import Poly3DCollection


def read_template(path):
    spheres, meta = [], {}
    with open(path) as f:
        lines = [l.strip() for l in f if l.strip() and not l.startswith("#")]
    if not lines[0].startswith("ballastdem-stone-template"):
        sys.exit(f"{path}: not a ballastdem stone template")
    k = 1
    while k < len(lines):
        key, _, rest = lines[k].partition(" ")
        if key == "spheres":
            n = int(rest)
            spheres = [list(map(float, lines[k + 1 + j].split())) for j in range(n)]
            k += n + 1
            continue
        meta[key] = rest
        k += 1
    return meta, np.array(spheres)


def read_stl_binary(path):
    with open(path, "rb") as f:
        data = f.read()
    n = struct.unpack("<I", data[80:84])[0]
    tri = np.frombuffer(data[84:84 + 50 * n], dtype=np.dtype([("n", "<3f4"), ("v", "<9f4"), ("a", "<u2")]))
    return tri["v"].reshape(n, 3, 3)


def main():
    if len(sys.argv) > 1 and sys.argv[1] in ("-h", "--help"):
        print(__doc__)
        return 0
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    folder = sys.argv[1]
    out = sys.argv[2] if len(sys.argv) > 2 else os.path.join(folder, "templates.png")
    paths = sorted(glob.glob(os.path.join(folder, "*.tmpl")))
    if not paths:
        sys.exit(f"{folder}: no .tmpl files")
    fig = plt.figure(figsize=(2.6 * len(paths), 5.2))
    u, v = np.mgrid[0:2 * np.pi:16j, 0:np.pi:9j]
    for col, path in enumerate(paths):
        meta, sph = read_template(path)
        stl = path[:-5] + ".stl"
        tris = read_stl_binary(stl) if os.path.exists(stl) else None
        for row in range(2):
            ax = fig.add_subplot(2, len(paths), row * len(paths) + col + 1, projection="3d")
            if tris is not None:
                ax.add_collection3d(Poly3DCollection(tris, alpha=0.25 if row else 0.8, facecolor="0.6",
                                                     edgecolor="0.3", linewidth=0.3))
            if row == 1:
                for x, y, z, r in sph:
                    ax.plot_surface(x + r * np.cos(u) * np.sin(v), y + r * np.sin(u) * np.sin(v), z + r * np.cos(v),
                                    color="tab:orange", alpha=0.6, linewidth=0)
            lim = 0.5 * float(meta.get("dimensions", "1 1 1").split()[0])
            ax.set_xlim(-lim, lim); ax.set_ylim(-lim, lim); ax.set_zlim(-lim, lim)
            ax.set_box_aspect((1, 1, 1))
            ax.set_axis_off()
            if row == 0:
                ax.set_title(f"{meta.get('name', '?')} ({meta.get('class', '?')})\npsi = {float(meta['sphericity']):.3f}",
                             fontsize=9)
            else:
                ax.set_title(f"{len(sph)} spheres", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    sys.exit(main())
