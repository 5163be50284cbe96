#!/usr/bin/python3
"""Check that HDF5 files describe themselves (issue 20 item 4, docs/output.md "Self-describing").

  h5_described.py FILE.h5 [FILE.h5 ...]

Every group, the root included, must carry a non-empty `description` attribute; every dataset a
non-empty `units` attribute whose entries are known unit strings, one entry for the whole dataset
or one per column (comma-separated) for a table whose columns differ. Prints one line per file
("PASS <file>: G groups, D datasets" or the objects that fail) and exits 1 if any file fails.
"""
import sys

import h5py

# The spellings the writers use (UDUNITS; "1" a dimensionless number, "none" an id, index or code).
KNOWN_UNITS = {"m", "m/s", "rad/s", "N", "N m", "J", "kg", "kg m^2", "kg m^2/s", "1/kg", "1/(kg m^2)", "m^2", "m^3",
               "m^4", "Pa/m", "s", "1", "none"}


def text(attr):
    return attr.decode() if isinstance(attr, bytes) else str(attr)


def problems_of(path):
    bad, counts = [], {"groups": 0, "datasets": 0}

    def visit(name, obj):
        where = "/" + name if name else "/"
        if isinstance(obj, h5py.Group):
            counts["groups"] += 1
            if not text(obj.attrs.get("description", "")).strip():
                bad.append(f"group {where}: no description")
            return
        counts["datasets"] += 1
        units = text(obj.attrs.get("units", "")).strip()
        if not units:
            bad.append(f"dataset {where}: no units")
            return
        entries = units.split(",")
        unknown = sorted(set(entries) - KNOWN_UNITS)
        if unknown:
            bad.append(f"dataset {where}: unknown units {unknown}")
        columns = obj.shape[1] if len(obj.shape) == 2 else 1
        if len(entries) not in (1, columns):
            bad.append(f"dataset {where}: {len(entries)} units for {columns} columns")

    with h5py.File(path, "r") as f:
        visit("", f)
        f.visititems(visit)
    return bad, counts


def main(argv):
    if len(argv) < 2 or argv[1] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if len(argv) >= 2 else 2
    failed = 0
    for path in argv[1:]:
        bad, counts = problems_of(path)
        if bad:
            failed += 1
            print(f"FAIL {path}: " + "; ".join(bad[:12]) + (f" (+{len(bad) - 12} more)" if len(bad) > 12 else ""))
        else:
            print(f"PASS {path}: {counts['groups']} groups, {counts['datasets']} datasets")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
