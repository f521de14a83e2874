#!/usr/bin/python3
"""Malformed-input report (docs/robustness.md): for every reader, generates N malformed files from seed
files the tools write, runs the release `tetcast` on each under a memory limit and a timeout,
and tabulates how each run ended.

    bench/hostile/run_malformed.py --tool build/tools/tetcast/tetcast [--count 150]
        [--out /tmp/tetcast_malformed] [--markdown docs/robustness-table.md]

Outcomes: clean (exit 1..127, one stderr line naming the file, no output left), accepted
(exit 0), unclear (a clean exit whose message is not one line naming the file), stale (a
failure that left an output or temp file), crash (a signal), hang (past --timeout), memory
(bad_alloc or an abort under the --memory-mb address-space limit). Only the standard library.
"""
import argparse
import json
import os
import random
import re
import shutil
import struct
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

SPECIAL = ["nan", "-1", "abc", "1e400", "-1e400", "1e300", "0", "2147483647", "-2147483648",
           "4294967297", "9223372036854775807", "-9223372036854775808", "1e12", "99999999999",
           "inf", "-0", "1.5", ""]
BINARY = [b"\xff\xff\xff\xff", b"\xff\xff\xff\x7f", b"\x00\x00\x00\x80", b"\x00\x00\x00\x00",
          b"\xff\xff\xff\xff\xff\xff\xff\xff", b"\xff\xff\xff\xff\xff\xff\xff\x7f",
          struct.pack("<d", float("nan")), struct.pack("<d", float("inf")), struct.pack("<d", 0.0),
          struct.pack("<d", 1e300)]


def mutate_text(seed: bytes, rng: random.Random) -> bytes:
    text = seed.decode("latin-1")
    kind = rng.randrange(6)
    if kind == 0:  # truncate
        return seed[: rng.randrange(len(seed))]
    numbers = list(re.finditer(r"-?\d+(\.\d+)?([eE][-+]?\d+)?", text))
    if kind in (1, 2) and numbers:  # one or a few numbers replaced by special tokens
        for _ in range(1 if kind == 1 else rng.randrange(2, 6)):
            m = rng.choice(numbers)
            text = text[: m.start()] + rng.choice(SPECIAL) + text[m.end():]
            numbers = list(re.finditer(r"-?\d+(\.\d+)?([eE][-+]?\d+)?", text))
            if not numbers:
                break
        return text.encode("latin-1")
    lines = text.split("\n")
    if kind == 3 and len(lines) > 1:  # a line deleted or duplicated
        i = rng.randrange(len(lines))
        if rng.random() < 0.5:
            del lines[i]
        else:
            lines.insert(i, lines[i])
        return "\n".join(lines).encode("latin-1")
    if kind == 4:  # a word replaced by another of the file's, or by junk
        words = list(re.finditer(r"[A-Za-z_]+", text))
        if words:
            m = rng.choice(words)
            repl = rng.choice([w.group(0) for w in words] + ["BINARY", "end_header", "x" * 300])
            return (text[: m.start()] + repl + text[m.end():]).encode("latin-1")
    return mutate_binary(seed, rng)


def mutate_binary(seed: bytes, rng: random.Random) -> bytes:
    data = bytearray(seed)
    kind = rng.randrange(4)
    if kind == 0 or len(data) < 16:
        return bytes(data[: rng.randrange(max(1, len(data)))])
    for _ in range(1 if kind == 1 else rng.randrange(2, 8)):
        v = rng.choice(BINARY) if kind != 3 else bytes(rng.randrange(256) for _ in range(4))
        at = rng.randrange(0, max(1, len(data) - len(v)))
        data[at:at + len(v)] = v
    return bytes(data)


class Runner:
    def __init__(self, args):
        self.a = args
        self.tool = os.path.abspath(args.tool)

    def run(self, cmd, cwd):
        """Runs under the limits; returns (rc, stderr, peak_kb, timed_out)."""
        limit = self.a.memory_mb * 1024
        shell = (f"ulimit -v {limit}; exec /usr/bin/time -f '@@peak %M' "
                 f"timeout -s KILL {self.a.timeout} " + " ".join(cmd))
        p = subprocess.run(["bash", "-c", shell], cwd=cwd, capture_output=True)
        err = p.stderr.decode("utf-8", "replace")
        peak = 0
        m = re.search(r"@@peak (\d+)", err)
        if m:
            peak = int(m.group(1))
            err = err[: m.start()] + err[m.end():]
        err = "\n".join(l for l in err.split("\n") if l and not l.startswith("Command "))
        rc = p.returncode
        return rc, err, peak, rc in (124, 137) or "Command terminated by signal 9" in p.stderr.decode("utf-8", "replace")

    def classify(self, rc, err, name, timed_out, leftovers, signalled):
        if timed_out:
            return "hang"
        if signalled or rc > 128 or rc < 0:
            return "memory" if ("bad_alloc" in err or "out of memory" in err.lower()) else "crash"
        if "bad_alloc" in err or "cannot allocate" in err.lower():
            return "memory"
        if rc == 0:
            return "accepted"
        if leftovers:
            return "stale"
        lines = [l for l in err.split("\n") if l.strip()]
        names = [name] + ([name.replace(".node", ".ele")] if name.endswith(".node") else [])
        if len(lines) == 1 and any(n in lines[0] for n in names):
            return "clean"
        # A sequence reports each failed frame on its line (naming the mesh), then a summary.
        if len(lines) > 1 and all(l.startswith("tetcast: frame ") for l in lines[:-1]) and \
                "frames failed" in lines[-1]:
            return "clean"
        return "unclear"


def seeds(r: Runner, d):
    """Seed files written by the tools (and by hand for the surface formats)."""
    t = r.tool
    os.makedirs(d, exist_ok=True)
    off = "OFF\n8 12 0\n" + "".join(f"{x} {y} {z}\n" for z in (0, 1) for y in (0, 1) for x in (0, 1))
    faces = [(0, 2, 1), (1, 2, 3), (4, 5, 6), (5, 7, 6), (0, 1, 4), (1, 5, 4),
             (2, 6, 3), (3, 6, 7), (0, 4, 2), (2, 4, 6), (1, 3, 5), (3, 7, 5)]
    off += "".join(f"3 {a} {b} {c}\n" for a, b, c in faces)
    verts = [(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)]
    open(f"{d}/seed.off", "w").write(off)
    head = ("ply\nformat {}\nelement vertex 8\nproperty float x\nproperty float y\n"
            "property float z\nelement face 12\nproperty list uchar int vertex_indices\nend_header\n")
    open(f"{d}/seed_ascii.ply", "w").write(head.format("ascii 1.0") + "".join(
        f"{x} {y} {z}\n" for x, y, z in verts) + "".join(f"3 {a} {b} {c}\n" for a, b, c in faces))
    body = b"".join(struct.pack("<fff", *v) for v in verts) + b"".join(
        struct.pack("<Biii", 3, *f) for f in faces)
    open(f"{d}/seed_binary.ply", "wb").write(head.format("binary_little_endian 1.0").encode() + body)
    open(f"{d}/seed.obj", "w").write("".join(f"v {x} {y} {z}\n" for x, y, z in verts) + "".join(
        f"f {a+1} {b+1} {c+1}\n" for a, b, c in faces))
    stl = b"\0" * 80 + struct.pack("<I", 12)
    for f in faces:
        stl += struct.pack("<fff", 0, 0, 0) + b"".join(struct.pack("<fff", *verts[i]) for i in f) + b"\0\0"
    open(f"{d}/seed.stl", "wb").write(stl)
    def must(cmd):
        p = subprocess.run(cmd, cwd=d, capture_output=True)
        if p.returncode != 0:
            sys.exit(f"seed command failed: {' '.join(cmd)}\n{p.stderr.decode()}")
    must([t, "mesh2tet", "seed.off", "seed.vtu", "--quiet", "--analytic", "radial"])
    must([t, "mesh2tet", "seed.off", "seed.vtk", "--quiet", "--analytic", "radial"])
    must([t, "mesh2tet", "seed.off", "seed.node", "--quiet", "--analytic", "radial"])
    must([t, "example-vdb", "seed.vdb", "--kind", "sphere", "--radius", "1", "--voxel-size", "0.25"])
    scene = {"mesh": "seed.vtu", "field": "radial",
             "camera": {"eye": [3, 2, 1.5], "target": [0.5, 0.5, 0.5], "up": [0, 0, 1], "fov_y": 40},
             "image": {"width": 16, "height": 12},
             "transfer_function": {"points": [[0, 0, 0, 0, 0], [1, 1, 0.5, 0.2, 4]]},
             "frames": {"orbit": {"center": [0.5, 0.5, 0.5], "radius": 3, "count": 2}},
             "first_frame": 1, "render": {"threads": 1, "slots": 16}}
    open(f"{d}/seed.json", "w").write(json.dumps(scene, indent=1))
    still = dict(scene)
    del still["frames"]
    open(f"{d}/still.json", "w").write(json.dumps(still))
    must([t, "render", "still.json", "-o", "seed.exr", "--quiet"])


READERS = {
    # name: (seed file, text?, command builder(path) -> argv, expected output names)
    "vtu": ("seed.vtu", True, lambda t, p: [t, "info", p], []),
    "vtk": ("seed.vtk", True, lambda t, p: [t, "info", p], []),
    "node/ele": ("seed.node", True, lambda t, p: [t, "info", p], []),
    "off": ("seed.off", True, lambda t, p: [t, "mesh2tet", p, "out.vtu", "--quiet"], ["out.vtu"]),
    "ply ascii": ("seed_ascii.ply", True, lambda t, p: [t, "mesh2tet", p, "out.vtu", "--quiet"], ["out.vtu"]),
    "ply binary": ("seed_binary.ply", False, lambda t, p: [t, "mesh2tet", p, "out.vtu", "--quiet"], ["out.vtu"]),
    "obj": ("seed.obj", True, lambda t, p: [t, "mesh2tet", p, "out.vtu", "--quiet"], ["out.vtu"]),
    "stl": ("seed.stl", False, lambda t, p: [t, "mesh2tet", p, "out.vtu", "--quiet"], ["out.vtu"]),
    "scene": ("seed.json", True, lambda t, p: [t, "render", p, "-o", "out.####.exr", "--quiet"], []),
    "vdb": ("seed.vdb", False, lambda t, p: [t, "vdb2tet", p, "out.vtu", "--mode", "voxels", "--quiet"], ["out.vtu"]),
    "exr (--resume)": ("seed.exr", False, None, []),
}


def one_case(r: Runner, seedDir, root, reader, k):
    seed, text, build, outs = READERS[reader]
    rng = random.Random(f"{reader}:{k}")
    data = open(f"{seedDir}/{seed}", "rb").read()
    bad = mutate_text(data, rng) if text else mutate_binary(data, rng)
    d = f"{root}/{reader.split()[0].replace('/', '_')}_{k:04d}"
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    ext = os.path.splitext(seed)[1]
    if reader == "node/ele":
        # Mutate the .node or the .ele.
        shutil.copy(f"{seedDir}/seed.node", f"{d}/case.node")
        shutil.copy(f"{seedDir}/seed.ele", f"{d}/case.ele")
        which = "node" if k % 2 == 0 else "ele"
        src = open(f"{seedDir}/seed.{which}", "rb").read()
        open(f"{d}/case.{which}", "wb").write(mutate_text(src, rng))
        name = "case.node"
    elif reader == "exr (--resume)":
        shutil.copy(f"{seedDir}/seed.vtu", d)
        shutil.copy(f"{seedDir}/still.json", d)
        open(f"{d}/out.exr", "wb").write(bad)
        name = "out.exr"
    else:
        if reader == "scene":
            shutil.copy(f"{seedDir}/seed.vtu", d)
        name = "case" + ext
        open(f"{d}/{name}", "wb").write(bad)
    before = set(os.listdir(d))
    if reader == "exr (--resume)":
        cmd = [r.tool, "render", "still.json", "-o", "out.exr", "--resume", "--quiet"]
    else:
        cmd = build(r.tool, name)
    rc, err, peak, timed_out = r.run(cmd, d)
    after = set(os.listdir(d))
    new = sorted(after - before)
    leftovers = [f for f in new] if rc != 0 else []
    if reader == "exr (--resume)":
        leftovers = [f for f in after if ".tmp." in f]
    signalled = rc < 0 or rc > 128
    outcome = r.classify(rc, err, name, timed_out, leftovers, signalled)
    if reader == "exr (--resume)" and outcome == "accepted":
        outcome = "resumed"
    if peak > 2 * 1024 * 1024:
        outcome = "memory"
    if not (r.a.keep and outcome in ("crash", "hang", "memory")):
        shutil.rmtree(d, ignore_errors=True)
    return reader, outcome, peak, err.split("\n")[0][:160] if err else "", k


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tool", default="build/tools/tetcast/tetcast")
    ap.add_argument("--count", type=int, default=150)
    ap.add_argument("--timeout", type=int, default=30)
    ap.add_argument("--memory-mb", type=int, default=2048)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default="/tmp/tetcast_malformed")
    ap.add_argument("--readers", default=",".join(READERS))
    ap.add_argument("--markdown", help="also write the table to this file")
    ap.add_argument("--keep", action="store_true",
                    help="keep the folders of the cases that crashed, hung or ran out of memory")
    a = ap.parse_args()
    r = Runner(a)
    seedDir = f"{a.out}/seeds"
    seeds(r, seedDir)
    readers = [x for x in a.readers.split(",") if x]
    jobs = [(x, k) for x in readers for k in range(a.count)]
    results = []
    with ThreadPoolExecutor(a.jobs) as ex:
        for res in ex.map(lambda j: one_case(r, seedDir, a.out, *j), jobs):
            results.append(res)
    kinds = ["clean", "accepted", "resumed", "unclear", "stale", "crash", "hang", "memory"]
    rows = ["| reader | cases | " + " | ".join(kinds) + " | peak RSS max (MB) |",
            "|---" * (len(kinds) + 3) + "|"]
    bad_examples = []
    for x in readers:
        mine = [res for res in results if res[0] == x]
        counts = {k: sum(1 for res in mine if res[1] == k) for k in kinds}
        peak = max(res[2] for res in mine) / 1024 if mine else 0
        rows.append(f"| {x} | {len(mine)} | " + " | ".join(str(counts[k]) for k in kinds) +
                    f" | {peak:.0f} |")
        for res in mine:
            if res[1] in ("unclear", "stale", "crash", "hang", "memory") and len(bad_examples) < 40:
                bad_examples.append(f"- {x} case {res[4]}: {res[1]}: {res[3]}")
    table = "\n".join(rows)
    print(table)
    if bad_examples:
        print("\nExamples of the non-clean outcomes:\n" + "\n".join(bad_examples))
    if a.markdown:
        open(a.markdown, "w").write(table + "\n" + ("\n" + "\n".join(bad_examples) + "\n" if bad_examples else ""))
    return 1 if any(res[1] in ("crash", "hang", "memory") for res in results) else 0


if __name__ == "__main__":
    sys.exit(main())
