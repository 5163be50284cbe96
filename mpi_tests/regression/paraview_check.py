"""What ParaView's XDMF reader sees in a run's snapshots.xmf, checked against the HDF5 files.

    pvpython paraview_check.py OUT_DIR STONES PEBBLES_PER_STONE PEBBLE_RADIUS WALL_POINTS WALL_TRIANGLES

Run by test_paraview.sh (pvpython has h5py from Debian's python3-h5py). One PASS/FAIL line per
check; the exit code is the number of failures.
"""
import glob
import os
import sys

import h5py
import numpy as np
from paraview import servermanager
from paraview.simple import XDMFReader
from vtkmodules.util.numpy_support import vtk_to_numpy

out, n_stones, per_stone, r_pebble, wall_points, wall_triangles = sys.argv[1:7]
n_stones, per_stone, wall_points, wall_triangles = int(n_stones), int(per_stone), int(wall_points), int(wall_triangles)
r_pebble = float(r_pebble)
failures = 0


def check(name, cond, detail=""):
    global failures
    print(("PASS " if cond else "FAIL ") + name + ("" if cond else ": " + detail))
    failures += 0 if cond else 1


index = [l.split() for l in open(os.path.join(out, "snapshots.index")) if not l.startswith("#")]
files = sorted(glob.glob(os.path.join(out, "snap_*.h5")))
check("index_lists_every_snapshot_file", len(index) == len(files) and len(files) >= 2, f"{len(index)} entries, {len(files)} files")

reader = XDMFReader(FileNames=[os.path.join(out, "snapshots.xmf")])
reader.UpdatePipelineInformation()
times = list(reader.TimestepValues)
check("reader_sees_every_snapshot_time", len(times) == len(index), f"{len(times)} times, {len(index)} index entries")
check("reader_times_are_the_snapshots'", np.allclose(times, [float(e[1]) for e in index], rtol=1e-12, atol=0.0),
      f"{times} vs {[e[1] for e in index]}")


def blocks_at(time):
    reader.UpdatePipeline(time)
    data = servermanager.Fetch(reader)
    return {data.GetMetaData(i).Get(data.NAME()): data.GetBlock(i) for i in range(data.GetNumberOfBlocks())}


def points(grid):
    return vtk_to_numpy(grid.GetPoints().GetData())


def cell_array(grid, name):
    a = grid.GetCellData().GetArray(name)
    return None if a is None else vtk_to_numpy(a)


def point_array(grid, name):
    a = grid.GetPointData().GetArray(name)
    return None if a is None else vtk_to_numpy(a)


# Every snapshot with contacts and bonds, against its own HDF5 file.
for entry, time in zip(index, times):
    step = int(entry[0])
    tag = f"step_{step}"
    with h5py.File(os.path.join(out, f"snap_{step:09d}.h5"), "r") as h5:
        b = blocks_at(time)
        check(f"{tag}_blocks", {"bodies", "pebbles", "walls"} <= set(k for k, v in b.items() if v is not None), str(sorted(b)))
        bodies, pebbles, walls = b.get("bodies"), b.get("pebbles"), b.get("walls")
        if bodies is None or pebbles is None or walls is None:
            continue
        check(f"{tag}_bodies_one_vertex_each", bodies.GetNumberOfPoints() == n_stones and bodies.GetNumberOfCells() == n_stones,
              f"{bodies.GetNumberOfPoints()} points, {bodies.GetNumberOfCells()} cells")
        n_peb = n_stones * per_stone
        check(f"{tag}_pebbles_one_vertex_each", pebbles.GetNumberOfPoints() == n_peb and pebbles.GetNumberOfCells() == n_peb,
              f"{pebbles.GetNumberOfPoints()} points, {pebbles.GetNumberOfCells()} cells, {n_peb} expected")
        check(f"{tag}_pebble_positions_are_the_file's", np.array_equal(points(pebbles), h5["pebbles/position"][...]))
        radius = point_array(pebbles, "radius")
        check(f"{tag}_pebble_radius", radius is not None and np.allclose(radius, r_pebble, rtol=1e-12))
        owner = point_array(pebbles, "body")
        check(f"{tag}_pebbles_name_their_stone",
              owner is not None and np.array_equal(np.sort(np.bincount(owner.astype(np.int64))[1:]), np.full(n_stones, per_stone)))
        # A pebble's centre lies inside its stone's bounding sphere (stone radius = bodies' radius).
        bid = h5["bodies/id"][...]
        centre = dict(zip(bid.tolist(), h5["bodies/position"][...]))
        bound = dict(zip(bid.tolist(), h5["bodies/radius"][...]))
        dist = [np.linalg.norm(p - centre[int(o)]) - bound[int(o)] for p, o in zip(points(pebbles), owner)]
        check(f"{tag}_pebbles_inside_their_stone", max(dist) <= 1e-12, f"worst {max(dist)} m outside")
        check(f"{tag}_walls_as_triangles", walls.GetNumberOfPoints() == wall_points and walls.GetNumberOfCells() == wall_triangles
              and all(walls.GetCellType(c) == 5 for c in range(walls.GetNumberOfCells())),
              f"{walls.GetNumberOfPoints()} points, {walls.GetNumberOfCells()} cells")
        check(f"{tag}_wall_force_on_every_triangle", cell_array(walls, "force") is not None)
        for kind, fields in (("contacts", ["lo", "hi", "normal_force", "shear_force", "strain_energy", "slip_energy"]),
                             ("bonds", ["lo", "hi", "type", "normal_force", "strain_energy"])):
            n = h5[f"{kind}/lo"].shape[0] if kind in h5 else 0
            grid = b.get(kind)
            if n == 0:
                check(f"{tag}_{kind}_absent_when_none", grid is None or grid.GetNumberOfCells() == 0)
                continue
            check(f"{tag}_{kind}_one_line_each", grid is not None and grid.GetNumberOfCells() == n and grid.GetNumberOfPoints() == 2 * n
                  and all(grid.GetCellType(c) in (3, 4) for c in range(n)),  # VTK_LINE or a 2-point VTK_POLY_LINE
                  f"{n} in the file, {grid.GetNumberOfCells() if grid else None} cells")
            if grid is None:
                continue
            missing = [f for f in fields if cell_array(grid, f) is None]
            check(f"{tag}_{kind}_fields", not missing, f"missing {missing}")
            check(f"{tag}_{kind}_fields_are_the_file's", np.array_equal(cell_array(grid, "lo"), h5[f"{kind}/lo"][...].ravel())
                  and np.array_equal(cell_array(grid, "normal_force"), h5[f"{kind}/normal_force"][...].ravel()))
            # Line k joins points 2k and 2k + 1, the centres of its two pebbles (a wall's: the point on the wall).
            ends = points(grid).reshape(-1, 2, 3)
            conn = [tuple(grid.GetCell(c).GetPointId(j) for j in range(2)) for c in range(n)]
            check(f"{tag}_{kind}_line_k_joins_points_2k_2k+1", conn == [(2 * c, 2 * c + 1) for c in range(n)])
            length = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
            hi = cell_array(grid, "hi")
            pair = hi >= 0
            # Touching pebbles (or bonded across a gap below the critical size) are at most 2 r + D apart.
            check(f"{tag}_{kind}_pair_lines_join_neighbours", (length[pair] <= 2 * r_pebble + 1e-3).all() and (length[pair] > 0).all(),
                  f"lengths {length[pair].min() if pair.any() else '-'} .. {length[pair].max() if pair.any() else '-'}")
            if (~pair).any():
                check(f"{tag}_{kind}_wall_lines_end_on_the_wall", (length[~pair] <= r_pebble + 1e-3).all(),
                      f"up to {length[~pair].max()} m")

print(f"{failures} failed")
sys.exit(min(failures, 100))
