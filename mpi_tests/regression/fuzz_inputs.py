"""Fuzz harness of ballast_dem's inputs (issue 21): random mutations of a valid options file, particle
file, stone file and checkpoint, each run by the real executable under mpirun (1 rank; a few cases
on 2). Every case must end with exit 0, or exit 1 with an error message, and never with a signal, a
hang, an MPI abort or another exit code; and it must never change the output folder of an earlier
run that it is pointed at (a run refused at start-up leaves it byte for byte as it was; a run that
goes ahead, even if it stops later, keeps the earlier files' contents, e.g. as
series.previous-1.csv, or resumes their series if it restarts that run).

  fuzz_inputs.py BALLAST_DEM WORK_DIR [--cases N] [--seed S] [--jobs J]

Mutations of the text files: a line deleted, duplicated or swapped with another; two fields of a
line swapped; a number replaced by NaN, inf, -inf, 1e308, -1e308, 0, -1, 2^63 or garbage; the file
cut at a random byte, emptied, or given random bytes. Of the checkpoint: cut, random bytes
overwritten, a dataset value set to NaN/inf/huge, an attribute deleted or set to NaN/-1/huge, a
dataset deleted or shortened. The case folders of failures are kept with a reproduction command.
Prints one line per failure and a summary; exit 0 if every case passed.
"""
import argparse
import concurrent.futures
import hashlib
import os
import random
import re
import shutil
import subprocess
import sys
import time

import h5py
import numpy as np

STEPS = 20  # steps of a run, on the command line (PETSc: the command line wins over an options file)
TIMEOUT = 90  # [s] a case running longer counts as a hang
SPECIALS = ["nan", "NaN", "inf", "-inf", "1e308", "-1e308", "0", "-1", "9223372036854775808", "1e-320", "abc", "",
            "0x1p3", "1,2", "--"]

SCENE_OPTS = """# fuzz base: 64 spheres rain onto the floor of a 5 cm box
-input_generate lattice
-input_lattice 4,4,4
-input_spacing 0.0101
-input_origin 0.00505,0.00505,0.0051
-input_radius_min 0.004
-input_radius_max 0.005
-input_jitter 0.0002
-input_seed 7
-box_lo 0,0,0
-box_hi 0.0404,0.0404,0.06
-contact_kn 5e4
-contact_ks 3.3e4
-contact_damping_ratio 0.2
-time_gravity 0,0,-9.81
-time_dt 1e-5
-output_series_every 5
-output_snapshots false
"""

PARTICLES = """# id x y z r vx vy vz
1 -0.02 -0.02 0.02 0.01 0 0 0
2 0.02 -0.02 0.02 0.01 0 0 0
3 -0.02 0.02 0.02 0.01 0 0 -0.1
4 0.02 0.02 0.02 0.01 0 0 0
5 -0.02 -0.02 0.05 0.01 0.1 0 0
6 0.02 -0.02 0.05 0.01 0 0 0
7 -0.02 0.02 0.05 0.01 0 0.2 0
8 0.02 0.02 0.05 0.01 0 0 0
"""
BOX = ["-box_lo", "-0.05,-0.05,0", "-box_hi", "0.05,0.05,0.1", "-time_dt", "1e-5"]

# The hand-written two-pebble template regression.bad_input uses as well.
with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "pair.tmpl")) as _f:
    TEMPLATE = _f.read()
STONES = """ballastdem-stones 1
template pair.tmpl
density 2650
stones 2
1 0 0.03 0 0 0.03 1 0 0 0
2 0 0.03 0 0 0.07 0.7071067811865476 0 0.7071067811865476 0
"""

NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def mutate_text(text, rng):
    """One random mutation of a text file; returns (new text, description)."""
    lines = text.split("\n")
    kind = rng.choice(["delete", "duplicate", "swap_lines", "swap_fields", "number", "number", "number", "cut",
                       "empty", "bytes"])
    if kind == "delete":
        k = rng.randrange(len(lines))
        return "\n".join(lines[:k] + lines[k + 1:]), "line %d deleted" % (k + 1)
    if kind == "duplicate":
        k = rng.randrange(len(lines))
        return "\n".join(lines[:k + 1] + lines[k:]), "line %d duplicated" % (k + 1)
    if kind == "swap_lines":
        a, b = rng.randrange(len(lines)), rng.randrange(len(lines))
        lines[a], lines[b] = lines[b], lines[a]
        return "\n".join(lines), "lines %d and %d swapped" % (a + 1, b + 1)
    if kind == "swap_fields":
        k = rng.randrange(len(lines))
        f = lines[k].split()
        if len(f) >= 2:
            a, b = rng.sample(range(len(f)), 2)
            f[a], f[b] = f[b], f[a]
            lines[k] = " ".join(f)
        return "\n".join(lines), "fields of line %d swapped" % (k + 1)
    if kind == "number":
        spans = [(i, m.start(), m.end()) for i, l in enumerate(lines) for m in NUMBER.finditer(l)]
        if not spans:
            return text + "\n", "no number: newline added"
        i, a, b = rng.choice(spans)
        value = rng.choice(SPECIALS)
        lines[i] = lines[i][:a] + value + lines[i][b:]
        return "\n".join(lines), "line %d: '%s' -> '%s'" % (i + 1, text.split("\n")[i][a:b], value)
    if kind == "cut":
        k = rng.randrange(len(text) + 1)
        return text[:k], "cut at byte %d" % k
    if kind == "empty":
        return "", "emptied"
    k = rng.randrange(len(text) + 1)
    junk = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 12))).decode("latin-1")
    return text[:k] + junk + text[k:], "%d random bytes at %d" % (len(junk), k)


def mutate_checkpoint(src, dst, rng):
    """One random mutation of a checkpoint file into dst; returns its description."""
    shutil.copy(src, dst)
    kind = rng.choice(["cut", "bytes", "dataset_value", "dataset_value", "attribute", "attribute", "delete_dataset",
                       "shorten"])
    size = os.path.getsize(dst)
    if kind == "cut":
        k = rng.randrange(size)
        with open(dst, "r+b") as f:
            f.truncate(k)
        return "cut at byte %d of %d" % (k, size)
    if kind == "bytes":
        k, n = rng.randrange(size), rng.randrange(1, 64)
        with open(dst, "r+b") as f:
            f.seek(k)
            f.write(bytes(rng.randrange(256) for _ in range(n)))
        return "%d random bytes at %d of %d" % (n, k, size)
    with h5py.File(dst, "r+") as f:
        datasets = []
        f.visititems(lambda name, obj: datasets.append(name) if isinstance(obj, h5py.Dataset) and obj.size else None)
        if kind == "dataset_value" and datasets:
            name = rng.choice(datasets)
            d = f[name]
            a = d[...]
            value = rng.choice([np.nan, np.inf, -np.inf, 1e308, -1.0, 0.0, 2.0 ** 62])
            flat = a.reshape(-1)
            k = rng.randrange(flat.size)
            if np.issubdtype(a.dtype, np.integer):
                value = rng.choice([-1, 0, 2 ** 62, -(2 ** 62), 7])
            flat[k] = value
            d[...] = a
            return "%s[%d] = %s" % (name, k, value)
        if kind == "attribute":
            owners = [f] + [f[n] for n in ("rank_dependent",) if n in f]
            owner = rng.choice(owners)
            names = [n for n in owner.attrs if not n.startswith("provenance")]
            name = rng.choice(names)
            action = rng.choice(["delete", "nan", "negative", "huge"])
            old = owner.attrs[name]
            if action == "delete":
                del owner.attrs[name]
            else:
                v = np.array(old).astype(float) if np.issubdtype(np.array(old).dtype, np.floating) else np.array(old)
                v = np.full_like(v, {"nan": np.nan, "negative": -1, "huge": 1e300}[action]
                                 if np.issubdtype(v.dtype, np.floating) else {"nan": 0, "negative": -1, "huge": 2 ** 62}[action])
                owner.attrs[name] = v
            return "attribute %s%s: %s" % (owner.name.rstrip("/") + "/", name, action)
        if kind == "delete_dataset" and datasets:
            name = rng.choice(datasets)
            del f[name]
            return "dataset %s deleted" % name
        if datasets:
            name = rng.choice(datasets)
            a = f[name][...]
            del f[name]
            f.create_dataset(name, data=a[: max(0, len(a) - 1 - rng.randrange(len(a)))])
            return "dataset %s shortened" % name
    return "unchanged"


def tree_digest(folder):
    """{relative path: sha1} of every file under folder."""
    out = {}
    for root, _, files in os.walk(folder):
        for name in files:
            p = os.path.join(root, name)
            with open(p, "rb") as f:
                out[os.path.relpath(p, folder)] = hashlib.sha1(f.read()).hexdigest()
    return out


class Fuzzer:
    def __init__(self, binary, work, seed):
        self.binary = os.path.abspath(binary)
        self.work = os.path.abspath(work)
        self.seed = seed
        self.mpirun = os.environ.get("MPIEXEC", "mpirun")

    def command(self, np_, args, out):
        extra = ["--oversubscribe"] if np_ > 1 else ["--mca", "odls_base_sigkill_timeout", "0"]
        return [self.mpirun, "-np", str(np_)] + extra + [self.binary, "-time_steps", str(STEPS)] + args + ["-output_dir", out]

    def run(self, np_, args, out, cwd):
        t0 = time.time()
        try:
            p = subprocess.run(self.command(np_, args, out), cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               timeout=TIMEOUT)
            return p.returncode, p.stdout.decode("utf-8", "replace"), time.time() - t0
        except subprocess.TimeoutExpired as e:
            return None, (e.stdout or b"").decode("utf-8", "replace"), time.time() - t0

    def prepare(self):
        """The valid inputs, an earlier run's output folder and a valid checkpoint."""
        base = os.path.join(self.work, "base")
        shutil.rmtree(base, ignore_errors=True)
        os.makedirs(base)
        restart = "\n".join(l for l in SCENE_OPTS.split("\n") if not l.startswith("-input_")) + "\n"
        for name, text in (("scene.opts", SCENE_OPTS), ("restart.opts", restart), ("particles.txt", PARTICLES),
                           ("pair.tmpl", TEMPLATE), ("stones.txt", STONES)):
            with open(os.path.join(base, name), "w") as f:
                f.write(text)
        checks = [("scene", ["-options_file", "scene.opts"]),
                  ("particles", ["-input_file", "particles.txt"] + BOX),
                  ("stones", ["-input_stones", "stones.txt"] + BOX)]
        for name, args in checks:
            rc, out, _ = self.run(1, args + ["-checkpoint_at_end", "true", "-checkpoint_file", "ck_%s.h5" % name],
                                  os.path.join(base, "run_" + name), base)
            if rc != 0:
                sys.exit("fuzz_inputs: the valid %s input fails (rc %s):\n%s" % (name, rc, out[-3000:]))
        # The earlier run every case is pointed at.
        shutil.copytree(os.path.join(base, "run_scene"), os.path.join(base, "earlier"))
        return base

    def make_case(self, k, base):
        """(name, np, args, setup description) of case k, its inputs written into its folder."""
        rng = random.Random("%d-%d" % (self.seed, k))
        target = ["options", "particles", "stones", "checkpoint"][k % 4]
        folder = os.path.join(self.work, "case%03d_%s" % (k, target))
        shutil.rmtree(folder, ignore_errors=True)
        os.makedirs(folder)
        for name in ("scene.opts", "restart.opts", "particles.txt", "pair.tmpl", "stones.txt"):
            shutil.copy(os.path.join(base, name), folder)
        np_ = 2 if k % 25 == 24 else 1
        if target == "options":
            with open(os.path.join(base, "scene.opts")) as f:
                text, what = mutate_text(f.read(), rng)
            with open(os.path.join(folder, "scene.opts"), "w", encoding="latin-1") as f:
                f.write(text)
            args = ["-options_file", "scene.opts"]
        elif target == "particles":
            with open(os.path.join(base, "particles.txt")) as f:
                text, what = mutate_text(f.read(), rng)
            with open(os.path.join(folder, "particles.txt"), "w", encoding="latin-1") as f:
                f.write(text)
            args = ["-input_file", "particles.txt"] + BOX
        elif target == "stones":
            which = "pair.tmpl" if rng.random() < 0.3 else "stones.txt"
            with open(os.path.join(base, which)) as f:
                text, what = mutate_text(f.read(), rng)
            with open(os.path.join(folder, which), "w", encoding="latin-1") as f:
                f.write(text)
            what = which + ": " + what
            args = ["-input_stones", "stones.txt"] + BOX
        else:
            src = rng.choice(["scene", "particles", "stones"])
            what = "ck_%s.h5: " % src + mutate_checkpoint(os.path.join(base, "ck_%s.h5" % src), os.path.join(folder, "ck.h5"), rng)
            args = {"scene": ["-options_file", "restart.opts"], "particles": BOX, "stones": BOX}[src]
            args = args + ["-checkpoint_restart", "ck.h5", "-time_steps", str(STEPS + 20)]
        shutil.copytree(os.path.join(base, "earlier"), os.path.join(folder, "out"))
        return folder, np_, args, what

    def judge(self, folder, rc, output, before, restart):
        """Why the case failed, or ''."""
        why = []
        if rc is None:
            why.append("hang (> %d s)" % TIMEOUT)
        elif rc not in (0, 1):
            why.append("exit code %d" % rc)
        if re.search(r"MPI_ABORT|exited on signal|Segmentation|core dumped|terminate called|Aborted", output):
            why.append("abort or signal in the output")
        if rc == 1 and not re.search(r"ERROR|[Ee]rror", output):
            why.append("exit 1 without a message")
        after = tree_digest(os.path.join(folder, "out"))
        # A run refused at start-up leaves the folder as it was; one that started (and may have
        # stopped later, e.g. at a body that left the domain) moved the earlier series aside or
        # resumed it, and must have lost nothing of it.
        started = restart or "held another run's series: moved" in output
        if rc == 1 and not started and after != before:
            why.append("a refused run changed the earlier output folder")
        if rc == 0 or (rc == 1 and started):
            lost = [p for p, h in before.items() if h not in after.values()]
            if restart and "series.csv" in lost and self.rows_kept(folder):
                # A restart resumes the series of its folder: the earlier rows up to its checkpoint
                # stay, later ones go to series.dropped-K.csv (series.h5 is rebuilt from the csv).
                lost = [p for p in lost if p not in ("series.csv", "series.h5")]
            if lost:
                why.append("the earlier run's %s lost" % ", ".join(sorted(lost)))
        return "; ".join(why)

    def rows_kept(self, folder):
        """Is every row of the earlier run's series.csv in out/series.csv or a series.dropped-K.csv?"""
        with open(os.path.join(self.work, "base", "earlier", "series.csv")) as f:
            earlier = f.read().splitlines()[1:]
        now = set()
        for name in os.listdir(os.path.join(folder, "out")):
            if name == "series.csv" or (name.startswith("series.dropped-") and name.endswith(".csv")):
                with open(os.path.join(folder, "out", name)) as f:
                    now.update(f.read().splitlines()[1:])
        return all(row in now for row in earlier)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("binary")
    ap.add_argument("work")
    ap.add_argument("--cases", type=int, default=200)
    ap.add_argument("--seed", type=int, default=int(os.environ.get("DEM_FUZZ_SEED", "21")))
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    os.environ.setdefault("OMPI_MCA_rmaps_base_oversubscribe", "1")
    fz = Fuzzer(a.binary, a.work, a.seed)
    t0 = time.time()
    base = fz.prepare()
    before = tree_digest(os.path.join(base, "earlier"))

    def one(k):
        folder, np_, args, what = fz.make_case(k, base)
        rc, output, seconds = fz.run(np_, args, os.path.join(folder, "out"), folder)
        with open(os.path.join(folder, "output.txt"), "w") as f:
            f.write(output)
        why = fz.judge(folder, rc, output, before, "-checkpoint_restart" in args)
        if not why:
            shutil.rmtree(folder, ignore_errors=True)
        return k, np_, what, rc, seconds, why, " ".join(fz.command(np_, args, os.path.join(folder, "out")))

    results = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        for r in pool.map(one, range(a.cases)):
            results.append(r)
    failed = [r for r in results if r[5]]
    codes = {}
    for r in results:
        codes[r[3]] = codes.get(r[3], 0) + 1
    for k, np_, what, rc, seconds, why, cmd in failed:
        print("FAIL case %d (np %d, %s): %s\n    in %s/case%03d_*: %s" % (k, np_, what, why, a.work, k, cmd))
    print("fuzz: %d cases (seed %d) in %.0f s: exit codes %s; %d failed" %
          (len(results), a.seed, time.time() - t0, ", ".join("%s: %d" % (c, n) for c, n in sorted(codes.items(), key=str)),
           len(failed)))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
