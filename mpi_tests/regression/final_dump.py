"""Helpers of the regression scripts' h5py/numpy checks (imported from their heredocs)."""


def read_dump(path):
    """id -> {column: value} of a final dump (-output_final_dump: LAMMPS text, ITEM: ATOMS id radius x y z vx vy vz ...)."""
    lines = open(path).read().split("\n")
    k = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    names = lines[k].split()[2:]
    return {int(line.split()[0]): dict(zip(names[1:], map(float, line.split()[1:]))) for line in lines[k + 1:] if line.strip()}


class Checks:
    """PASS/FAIL lines as the shell scripts print them; `ok` is False after any failure."""

    def __init__(self):
        self.ok = True

    def __call__(self, name, cond, detail=""):
        print(("PASS " if cond else "FAIL ") + name + ("" if cond else ": " + str(detail)))
        self.ok = self.ok and bool(cond)
