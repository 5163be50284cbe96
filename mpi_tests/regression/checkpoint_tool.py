"""Small h5py helper of the regression scripts (run with a Python that has h5py).

  checkpoint_tool.py step FILE          print the 'step' attribute (fails if FILE is not readable HDF5)
  checkpoint_tool.py compare A B [--ignore ATTR,...]
                                        bitwise comparison of two checkpoints' states: bodies sorted by
                                        gid, contacts sorted by (lo, hi), the step/time/dt scalars; the
                                        energy accumulators (rank-local sums, so rounding may differ
                                        with the rank count) to a relative 1e-9. Differences in the
                                        --ignore'd attributes are printed but do not fail. Exit 0 if equal.
"""
import sys

import h5py
import numpy as np

EXACT_ATTRS = ["format_version", "step", "time", "dt", "dt_next", "n_global", "rebuilds", "grid_lo", "grid_hi", "grid_n"]
CLOSE_ATTRS = ["energy_accumulators", "energy_baseline", "energy_work_scale"]


def step(path):
    with h5py.File(path, "r") as f:
        print(int(f.attrs["step"]))


def bodies(f):
    g = f["bodies"]
    order = np.argsort(g["gid"][...].reshape(-1), kind="stable")
    return {k: g[k][...][order] for k in g.keys()}


def contacts(f):
    g = f["contacts"]
    lo = g["lo"][...].reshape(-1)
    hi = g["hi"][...].reshape(-1)
    order = np.lexsort((hi, lo))
    return {k: g[k][...][order] for k in g.keys()}


def same_bits(a, b):
    a = np.ascontiguousarray(a)
    b = np.ascontiguousarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def compare(pa, pb, ignore=()):
    bad = []
    ignored = []
    with h5py.File(pa, "r") as fa, h5py.File(pb, "r") as fb:
        for k in EXACT_ATTRS:
            if not same_bits(np.asarray(fa.attrs[k]), np.asarray(fb.attrs[k])):
                (ignored if k in ignore else bad).append("attribute %s: %s vs %s" % (k, fa.attrs[k], fb.attrs[k]))
        for k in CLOSE_ATTRS:
            a, b = np.asarray(fa.attrs[k], float), np.asarray(fb.attrs[k], float)
            scale = max(np.max(np.abs(a)), np.max(np.abs(b)), 1e-300)
            if a.shape != b.shape or np.max(np.abs(a - b)) > 1e-9 * scale:
                bad.append("attribute %s: %s vs %s" % (k, a, b))
        for group, load in (("bodies", bodies), ("contacts", contacts)):
            da, db = load(fa), load(fb)
            if sorted(da) != sorted(db):
                bad.append("%s: datasets %s vs %s" % (group, sorted(da), sorted(db)))
                continue
            for k in sorted(da):
                if not same_bits(da[k], db[k]):
                    if da[k].shape != db[k].shape:
                        bad.append("%s/%s: shape %s vs %s" % (group, k, da[k].shape, db[k].shape))
                    else:
                        ndiff = int(np.count_nonzero(np.any(da[k].reshape(len(da[k]), -1) != db[k].reshape(len(db[k]), -1), axis=1)))
                        bad.append("%s/%s: %d of %d rows differ" % (group, k, ndiff, len(da[k])))
        nb, nc = len(fa["bodies/gid"]), len(fa["contacts/lo"])
    for d in ignored:
        print("ignored difference: " + d)
    if bad:
        print("checkpoints differ:\n  " + "\n  ".join(bad))
        return 1
    print("checkpoints identical: %d bodies, %d contact records, all body and contact fields bitwise" % (nb, nc))
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "step":
        step(sys.argv[2])
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        sys.exit(compare(sys.argv[2], sys.argv[3]))
    elif len(sys.argv) == 6 and sys.argv[1] == "compare" and sys.argv[4] == "--ignore":
        sys.exit(compare(sys.argv[2], sys.argv[3], sys.argv[5].split(",")))
    else:
        sys.exit(__doc__)
