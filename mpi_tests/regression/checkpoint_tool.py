"""Small h5py helper of the regression scripts (run with a Python that has h5py).

  checkpoint_tool.py step FILE          print the 'step' attribute (fails if FILE is not readable HDF5)
  checkpoint_tool.py compare A B [--ignore ATTR,...] [--dropped DATASET,...]
                                        bitwise comparison of two checkpoints' states: bodies sorted by
                                        gid, contacts and bonds sorted by their keys, the walls, every
                                        root attribute but the provenance; of /rank_dependent, the
                                        energy accumulators (rank-local sums, so rounding may differ
                                        with the rank count) to a relative 1e-9, the rest printed.
                                        Differences in the --ignore'd attributes are printed but do not
                                        fail; a --dropped body dataset may be absent from one file (a
                                        field a newer format no longer stores). Exit 0 if equal.
  checkpoint_tool.py compare-snapshot A B
                                        bitwise comparison of two snapshots' contents whatever their
                                        rows' order (each rank writes its own rows, so the order follows
                                        the partition): bodies by id, pebbles by body, contacts and bonds
                                        by their keys, the sleeper-face tables and walls as they are;
                                        left out: which rank wrote a row (bodies/rank) and the XDMF
                                        vertex numbers (vertex, line), which follow the row order. Exit 0
                                        if equal.
"""
import sys

import h5py
import numpy as np

# Root attributes are compared bit for bit, all of them but the provenance, the format version and
# the file's description (what a file says about itself is not state).
# These may be absent from older checkpoints (then only a file that has them is not compared).
OPTIONAL_ATTRS = ["train_origin", "cycles_started", "settlement_reference", "dt_estimate", "settlement_peak_cycle",
                  "settlement_cycle_peak", "settlement_previous_cycle_peak"]
# Group /rank_dependent (format 5; at the root in format 4): the energy accumulators are rank-local
# floating-point sums, compared to a relative 1e-9; the rest is bookkeeping, printed when it differs.
RANK_DEPENDENT_CLOSE = ["energy_accumulators", "energy_work_scale"]
RANK_DEPENDENT_INFO = ["rebuilds", "rebuilds_since_check", "ranks"]


def state_attrs(f):
    moved = set(RANK_DEPENDENT_CLOSE + RANK_DEPENDENT_INFO)
    return {k: f.attrs[k] for k in f.attrs if not k.startswith("provenance_") and k not in ("format_version", "description") and k not in moved}


def rank_dependent_attrs(f):
    where = f["rank_dependent"].attrs if "rank_dependent" in f else f.attrs
    return {k: where[k] for k in RANK_DEPENDENT_CLOSE + RANK_DEPENDENT_INFO if k in where}


def step(path):
    with h5py.File(path, "r") as f:
        print(int(f.attrs["step"]))


def bodies(f):
    g = f["bodies"]
    order = np.argsort(g["gid"][...].reshape(-1), kind="stable")
    return {k: g[k][...][order] for k in g.keys()}


def keyed(f, group):
    if group not in f:
        return {}
    g = f[group]
    lo = g["lo"][...].reshape(-1)
    hi = g["hi"][...].reshape(-1)
    # The full key: (lo, hi) and the parts, kind and sub-bond number (several bonds of a BS-N group
    # share lo and hi).
    if len(lo) == 0:
        return {k: g[k][...] for k in g.keys()}
    extra = g["parts_kind_sub"][...].reshape(len(lo), -1) if "parts_kind_sub" in g else np.zeros((len(lo), 0))
    order = np.lexsort(tuple(extra[:, c] for c in reversed(range(extra.shape[1]))) + (hi, lo))
    return {k: g[k][...][order] for k in g.keys()}


def same_bits(a, b):
    a = np.ascontiguousarray(a)
    b = np.ascontiguousarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def dataset_differences(group, da, db):
    """What differs between two {name: rows} of one group, as printable lines."""
    if sorted(da) != sorted(db):
        return ["%s: datasets %s vs %s" % (group, sorted(da), sorted(db))]
    out = []
    for k in sorted(da):
        if same_bits(da[k], db[k]):
            continue
        if da[k].shape != db[k].shape:
            out.append("%s/%s: shape %s vs %s" % (group, k, da[k].shape, db[k].shape))
        else:
            ndiff = int(np.count_nonzero(np.any(da[k].reshape(len(da[k]), -1) != db[k].reshape(len(db[k]), -1), axis=1)))
            out.append("%s/%s: %d of %d rows differ" % (group, k, ndiff, len(da[k])))
    return out


def compare(pa, pb, ignore=(), dropped=()):
    bad = []
    ignored = []
    with h5py.File(pa, "r") as fa, h5py.File(pb, "r") as fb:
        if fa.attrs["format_version"] != fb.attrs["format_version"]:
            print("format versions %s and %s" % (fa.attrs["format_version"], fb.attrs["format_version"]))
        sa, sb = state_attrs(fa), state_attrs(fb)
        for k in sorted(set(sa) | set(sb)):
            if k not in sa or k not in sb:
                if k not in OPTIONAL_ATTRS:
                    (ignored if k in ignore else bad).append("attribute %s: in one file only" % k)
            elif not same_bits(np.asarray(sa[k]), np.asarray(sb[k])):
                (ignored if k in ignore else bad).append("attribute %s: %s vs %s" % (k, sa[k], sb[k]))
        ra, rb = rank_dependent_attrs(fa), rank_dependent_attrs(fb)
        for k in RANK_DEPENDENT_CLOSE:
            a, b = np.asarray(ra[k], float), np.asarray(rb[k], float)
            scale = max(np.max(np.abs(a)), np.max(np.abs(b)), 1e-300)
            if a.shape != b.shape or np.max(np.abs(a - b)) > 1e-9 * scale:
                bad.append("attribute %s: %s vs %s" % (k, a, b))
        for k in RANK_DEPENDENT_INFO:
            if k in ra and k in rb and ra[k] != rb[k]:
                print("rank-dependent %s: %s vs %s (not compared)" % (k, ra[k], rb[k]))
        for group in ("bodies", "contacts", "bonds", "walls"):
            if group == "bodies":
                da, db = bodies(fa), bodies(fb)
                for k in dropped:
                    if (k in da) != (k in db):
                        print("dropped dataset %s/%s: in one file only" % (group, k))
                        da.pop(k, None)
                        db.pop(k, None)
            elif group == "walls":
                da = {k: fa[group][k][...] for k in fa[group].keys()} if group in fa else {}
                db = {k: fb[group][k][...] for k in fb[group].keys()} if group in fb else {}
            else:
                da, db = keyed(fa, group), keyed(fb, group)
            bad += dataset_differences(group, da, db)
        nb, nc = len(fa["bodies/gid"]), len(fa["contacts/lo"])
        nbond = len(fa["bonds/lo"]) if "bonds" in fa else 0
    for d in ignored:
        print("ignored difference: " + d)
    if bad:
        print("checkpoints differ:\n  " + "\n  ".join(bad))
        return 1
    print("checkpoints identical: %d bodies, %d contact records, %d bond records, all body, contact, bond and wall "
          "fields bitwise" % (nb, nc, nbond))
    return 0


# Per snapshot group: the datasets whose rows sort it, and those that follow the row order only.
SNAPSHOT_KEYS = {"bodies": ("id",), "pebbles": ("body",), "contacts": ("lo", "hi", "pebble_lo", "pebble_hi"),
                 "bonds": ("lo", "hi", "pebble_lo", "pebble_hi", "sub", "type")}
SNAPSHOT_ORDER_ONLY = {"rank", "vertex", "line"}


def snapshot_group(f, group):
    g = f[group]
    data = {k: g[k][...] for k in g.keys() if k not in SNAPSHOT_ORDER_ONLY}
    keys = SNAPSHOT_KEYS.get(group)
    if not keys or not data:
        return data
    n = len(g[keys[0]])
    if "ends" in data:  # two points per row
        data["ends"] = data["ends"].reshape(n, -1)
    order = np.lexsort(tuple(g[k][...].reshape(-1) for k in reversed(keys)))  # stable: a body's pebbles keep their order
    return {k: v[order] for k, v in data.items()}


def compare_snapshot(pa, pb):
    bad = []
    with h5py.File(pa, "r") as fa, h5py.File(pb, "r") as fb:
        groups = sorted(k for k in fa.keys() if isinstance(fa[k], h5py.Group))
        if groups != sorted(k for k in fb.keys() if isinstance(fb[k], h5py.Group)):
            bad.append("groups differ")
        for group in groups:
            if group not in fb:
                continue
            bad += dataset_differences(group, snapshot_group(fa, group), snapshot_group(fb, group))
        rows = {g: len(fa[g][SNAPSHOT_KEYS[g][0]]) for g in SNAPSHOT_KEYS if g in fa}
    if bad:
        print("snapshots differ:\n  " + "\n  ".join(bad))
        return 1
    print("snapshots identical whatever the row order: " + ", ".join("%d %s" % (n, g) for g, n in rows.items()))
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "step":
        step(sys.argv[2])
    elif len(sys.argv) == 4 and sys.argv[1] == "compare-snapshot":
        sys.exit(compare_snapshot(sys.argv[2], sys.argv[3]))
    elif len(sys.argv) >= 4 and sys.argv[1] == "compare" and len(sys.argv) % 2 == 0:
        flags = dict(zip(sys.argv[4::2], sys.argv[5::2]))
        if set(flags) - {"--ignore", "--dropped"}:
            sys.exit(__doc__)
        sys.exit(compare(sys.argv[2], sys.argv[3], flags.get("--ignore", "").split(",") if "--ignore" in flags else (),
                         flags.get("--dropped", "").split(",") if "--dropped" in flags else ()))
    else:
        sys.exit(__doc__)
