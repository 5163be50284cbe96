"""pvpython xdmf_open.py OUT: ParaView's XDMF reader on the last snapshot of OUT; point and cell
counts per block and the contact/bond arrays, against the HDF5 file (h5py)."""
import glob, os, sys, time
import h5py
from paraview import servermanager
from paraview.simple import XDMFReader
out = sys.argv[1]
snap = sorted(glob.glob(os.path.join(out, "snap_*.h5")))[-1]
t0 = time.time()
reader = XDMFReader(FileNames=[os.path.join(out, "snapshots.xmf")])
reader.UpdatePipelineInformation()
t = list(reader.TimestepValues)[-1]
reader.UpdatePipeline(t)
data = servermanager.Fetch(reader)
blocks = {data.GetMetaData(i).Get(data.NAME()): data.GetBlock(i) for i in range(data.GetNumberOfBlocks())}
ok = True
with h5py.File(snap, "r") as h5:
    for name, group in (("bodies", "bodies"), ("contacts", "contacts"), ("bonds", "bonds")):
        g = blocks.get(name)
        rows = h5[f"{group}/lo" if name != "bodies" else "bodies/id"].shape[0] if group in h5 else 0
        cells = g.GetNumberOfCells() if g is not None else 0
        arrays = sorted(g.GetCellData().GetArrayName(k) for k in range(g.GetCellData().GetNumberOfArrays())) if g is not None and name != "bodies" else []
        good = cells == rows
        ok &= good
        print(f"{'PASS' if good else 'FAIL'} {name}: {cells} cells in ParaView, {rows} rows in {os.path.basename(snap)}; arrays {arrays}")
print(f"XDMF reader: {time.time() - t0:.1f} s")
sys.exit(0 if ok else 1)
