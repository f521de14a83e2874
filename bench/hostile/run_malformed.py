#!/usr/bin/python3
"""Malformed-input report (docs/robustness.md): for every reader, generates N malformed files from seed
files the tools write, runs the release `tetcast` on each under a memory limit and a timeout,
and tabulates how each run ended.

    bench/hostile/run_malformed.py --tool build/tools/tetcast/tetcast [--count 150]
        [--out /tmp/tetcast_malformed] [--markdown docs/robustness-table.md]

Readers: the mutated files (vtu, vtk, node/ele, off, ply ascii, ply binary, obj, stl, scene,
vdb, exr (--resume)), and two of listed values: "scene values" (one key of a valid scene set
to a hostile value: image size, first_frame, orbit count and radius, ortho_height, fov_y,
camera vectors, threads, slots, ways, tile, transfer function, field, mesh) and "options"
(every numeric option of render, vdb2tet, mesh2tet and info with hostile values). Renders
write every output they can (frames, --preview, --stats); mesh2tet and vdb2tet write .vtu or
.node/.ele pairs.

Outcomes: clean (exit 1..127, one stderr line naming the file, or for an option case the
option, no output left), accepted (exit 0), resumed (--resume exit 0, the frame left a whole
EXR of the scene's size), unclear (a clean exit whose message is not one line naming the
file), stale (a failure that left an output, or any run that left a temp file), crash (a
signal), hang (killed at --timeout), memory (bad_alloc, killed before the timeout, or a peak
RSS over 2 GB, under the --memory-mb address-space limit). Only the standard library.
"""
import argparse
import json
import os
import random
import re
import shlex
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
        shell = (f"ulimit -v {limit}; exec /usr/bin/time -f '@@peak %M %e' "
                 f"timeout -s KILL {self.a.timeout} " + " ".join(shlex.quote(c) for c in cmd))
        p = subprocess.run(["bash", "-c", shell], cwd=cwd, capture_output=True)
        err = p.stderr.decode("utf-8", "replace")
        peak, elapsed = 0, 0.0
        m = re.search(r"@@peak (\d+) ([0-9.]+)", err)
        if m:
            peak, elapsed = int(m.group(1)), float(m.group(2))
            err = err[: m.start()] + err[m.end():]
        err = "\n".join(l for l in err.split("\n") if l and not l.startswith("Command "))
        rc = p.returncode
        killed = rc == 137 or "Command terminated by signal 9" in p.stderr.decode("utf-8", "replace")
        return rc, err, peak, killed and elapsed >= self.a.timeout - 1

    def classify(self, rc, err, names, timed_out, leftovers, signalled):
        """`names`: what the one error line must name (the file; for option cases, the option)."""
        if timed_out:
            return "hang"
        if signalled or rc > 128 or rc < 0:
            # SIGKILL before the timeout: the system's out-of-memory killer.
            oom = rc == 137 or "bad_alloc" in err or "out of memory" in err.lower()
            return "memory" if oom else "crash"
        if "bad_alloc" in err or "cannot allocate" in err.lower():
            return "memory"
        if rc == 0:
            return "accepted"
        if leftovers:
            return "stale"
        lines = [l for l in err.split("\n") if l.strip()]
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


SURFACE_OUT = lambda k: "out.node" if k % 3 == 2 else "out.vtu"  # .node/.ele pairs too

READERS = {
    # name: (seed file, text?, command builder(tool, path, k) -> argv)
    "vtu": ("seed.vtu", True, lambda t, p, k: [t, "info", p]),
    "vtk": ("seed.vtk", True, lambda t, p, k: [t, "info", p]),
    "node/ele": ("seed.node", True, lambda t, p, k: [t, "info", p]),
    "off": ("seed.off", True, lambda t, p, k: [t, "mesh2tet", p, SURFACE_OUT(k), "--quiet"]),
    "ply ascii": ("seed_ascii.ply", True, lambda t, p, k: [t, "mesh2tet", p, SURFACE_OUT(k), "--quiet"]),
    "ply binary": ("seed_binary.ply", False, lambda t, p, k: [t, "mesh2tet", p, SURFACE_OUT(k), "--quiet"]),
    "obj": ("seed.obj", True, lambda t, p, k: [t, "mesh2tet", p, SURFACE_OUT(k), "--quiet"]),
    "stl": ("seed.stl", False, lambda t, p, k: [t, "mesh2tet", p, SURFACE_OUT(k), "--quiet"]),
    # Every output a render writes: the frames, their previews and the statistics.
    "scene": ("seed.json", True, lambda t, p, k: [t, "render", p, "-o", "out.####.exr", "--quiet",
                                                 "--preview", "out.####.png", "--stats", "stats.json"]),
    "vdb": ("seed.vdb", False, lambda t, p, k: [t, "vdb2tet", p, SURFACE_OUT(k), "--mode", "voxels", "--quiet"]),
    "exr (--resume)": ("seed.exr", False, None),
    "scene values": (None, None, None),
    "options": (None, None, None),
}

# Scene values (the table: image size, first_frame, orbit count, ortho_height, threads,
# ...): one key of a valid scene set to one value, written as JSON text (NaN and Infinity are
# not JSON: the reader must refuse them as text).
NUMBERS = ["0", "-1", "1.5", "1e300", "-1e300", "1e400", "NaN", "Infinity", "2147483647",
           "-2147483648", "4294967297", "9223372036854775807", "\"abc\"", "null", "true", "[]"]
SCENE_VALUES = [
    # (base scene, key path, values)
    ("still", ("image", "width"), NUMBERS + ["65537", "16384", "4294967296"]),
    ("still", ("image", "height"), NUMBERS + ["65537", "16384"]),
    ("still", ("image",), ["{\"width\": 16384, \"height\": 16384}", "{\"width\": 65536, \"height\": 65536}",
                           "{\"width\": 4294967297, \"height\": 12}", "{}", "[16, 12]"]),
    ("still", ("first_frame",), ["2147483647", "-2147483648", "2147483646", "-2147483647",
                                 "1000000001", "-1000000001", "4294967297", "1e300", "NaN", "\"1\"", "1.5"]),
    ("orbit", ("first_frame",), ["2147483647", "-2147483648", "2147483646", "2147483000",
                                 "-2147483647", "1000000000", "-1000000000", "4294967297"]),
    ("orbit", ("frames", "orbit", "count"), ["2147483647", "4294967299", "-1", "0", "1e300", "NaN",
                                             "1.5", "\"2\"", "null", "1000001", "9223372036854775807"]),
    ("orbit", ("frames", "orbit", "radius"), ["0", "-1", "1e300", "1e400", "NaN", "1e13", "\"abc\"", "1e-300"]),
    ("orbit", ("frames", "orbit", "center"), ["[1e300, 0, 0]", "[NaN, 0, 0]", "[0, 0]", "[]", "7"]),
    ("orbit", ("frames",), ["[]", "{}", "[{}]", "7",
                            "[{\"eye\": [3, 2, 1.5], \"target\": [3, 2, 1.5], \"up\": [0, 0, 1], \"fov_y\": 40}]"]),
    ("ortho", ("camera", "ortho_height"), ["1e300", "0", "-1", "NaN", "1e-300", "1e400", "1e13",
                                           "Infinity", "\"abc\"", "null"]),
    ("still", ("camera", "fov_y"), ["0", "180", "1e-7", "1e300", "-1", "NaN", "360", "\"abc\""]),
    ("still", ("camera", "eye"), ["[0.5, 0.5, 0.5]", "[1e300, 0, 0]", "[NaN, 0, 0]", "[1, 2]", "[]",
                                  "[1e13, 1e13, 1e13]"]),
    ("still", ("camera", "up"), ["[0, 0, 0]", "[-2.5, -1.5, -1]", "[NaN, 0, 1]", "[1e-300, 0, 0]"]),
    ("still", ("render", "threads"), ["100000", "2147483647", "-1", "4294967297", "1e300", "NaN", "0", "1.5"]),
    ("still", ("render", "slots"), ["0", "-1", "100000", "2147483647", "1025"]),
    ("still", ("render", "ways"), ["0", "-1", "3", "2147483647"]),
    ("still", ("render", "tile"), ["-1", "2147483647", "100000"]),
    ("still", ("render", "method"), ["\"nope\"", "7"]),
    ("still", ("render", "integrator"), ["\"nope\"", "null"]),
    ("still", ("transfer_function", "points"), ["[]", "[[0, 0, 0, 0, 0]]", "[[1, 0, 0, 0, 1], [0, 0, 0, 0, 1]]",
                                                "[[0, 0, 0, 0, 1e300], [1, 1, 1, 1, 1e300]]",
                                                "[[0, 0, 0, 0, -1], [1, 1, 1, 1, 1]]",
                                                "[[0, 0, 0, 0, NaN], [1, 1, 1, 1, 1]]",
                                                "[[NaN, 0, 0, 0, 1], [1, 1, 1, 1, 1]]"]),
    ("still", ("field",), ["\"nope\"", "7", "\"\""]),
    ("still", ("mesh",), ["\"missing.vtu\"", "\".\"", "\"\"", "\"seed.####.vtu\"", "\"case.json\""]),
    ("orbit", ("mesh",), ["\"seed.####.vtu\""]),
]


def scene_value_cases():
    return [(base, path, v) for base, path, values in SCENE_VALUES for v in values]


def scene_text(seed_scene, base, path, value):
    s = json.loads(json.dumps(seed_scene))
    if base == "still":
        del s["frames"]
    if base == "ortho":
        del s["frames"]
        del s["camera"]["fov_y"]
        s["camera"]["ortho_height"] = 2
    node = s
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = "@@VALUE@@"
    return json.dumps(s, indent=1).replace('"@@VALUE@@"', value)


# Option values: every numeric option of the subcommands, each with the hostile values.
OPTION_VALUES = ["0", "-1", "1.5", "1e300", "nan", "inf", "abc", "2147483647", "-2147483648",
                 "4294967297", "9223372036854775807", "100000"]
OPTIONS = [
    ("render", "--threads"), ("render", "--width"), ("render", "--height"), ("render", "--slots"),
    ("render", "--ways"), ("render", "--tile"), ("render", "--fov"), ("render", "--ortho-height"),
    ("render", "--eye"), ("render", "--frames"), ("vdb2tet", "--threads"), ("vdb2tet", "--max-tets"),
    ("vdb2tet", "--adaptivity"), ("vdb2tet", "--iso"), ("vdb2tet", "--cutoff"),
    ("vdb2tet", "--tolerance"), ("mesh2tet", "--threads"), ("mesh2tet", "--max-volume"),
    ("mesh2tet", "--target-tets"), ("mesh2tet", "--quality"), ("info", "--threads"),
]


def option_cases():
    return [(cmd, opt, v) for cmd, opt in OPTIONS for v in OPTION_VALUES]


def option_argv(tool, cmd, opt, v):
    if cmd == "render":
        if opt == "--eye":
            v = f"{v},{v},{v}"
        if opt == "--frames":
            return [tool, "render", "seed.json", "-o", "out.####.exr", "--quiet", "--stats",
                    "stats.json", opt, v]
        return [tool, "render", "still.json", "-o", "out.exr", "--quiet", "--preview", "out.png",
                "--stats", "stats.json", opt, v]
    if cmd == "vdb2tet":
        return [tool, "vdb2tet", "seed.vdb", "out.vtu", "--mode", "voxels", "--quiet", opt, v]
    if cmd == "mesh2tet":
        return [tool, "mesh2tet", "seed.off", "out.node", "--quiet", opt, v]
    return [tool, "info", "seed.vtu", opt, v]


def deterministic_cases(reader, count):
    """The listed cases of a value reader: all of them (--count 150 or more), or an evenly
    spaced subset of --count for a quick run."""
    cases = scene_value_cases() if reader == "scene values" else option_cases()
    if count >= min(150, len(cases)):
        return cases
    return [cases[i * len(cases) // count] for i in range(count)]


def exr_data_window(path):
    """The dataWindow (xmin, ymin, xmax, ymax) of an EXR's header, or None if unreadable."""
    try:
        data = open(path, "rb").read(1 << 16)
    except OSError:
        return None
    if data[:4] != b"\x76\x2f\x31\x01":
        return None
    at = 8
    while at < len(data) and data[at] != 0:
        name_end = data.find(b"\0", at)
        type_end = data.find(b"\0", name_end + 1)
        if name_end < 0 or type_end < 0 or type_end + 4 > len(data):
            return None
        name = data[at:name_end]
        size = struct.unpack("<i", data[type_end + 1:type_end + 5])[0]
        value = data[type_end + 5:type_end + 5 + size]
        if name == b"dataWindow" and size == 16 and len(value) == 16:
            return struct.unpack("<iiii", value)
        at = type_end + 5 + max(size, 0)
    return None


# Named cases: the table, one file each, after the mutated ones of the same reader.
TET_VTU = ('<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" '
           'byte_order="LittleEndian">\n<UnstructuredGrid><Piece NumberOfPoints="@P@" '
           'NumberOfCells="@C@">\n<PointData><DataArray type="Float64" Name="radial" '
           'format="ascii">0 1 1 1</DataArray></PointData>\n<Points><DataArray type="Float64" '
           'NumberOfComponents="3" format="ascii">0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points>\n'
           '<Cells><DataArray type="Int64" Name="connectivity" format="ascii">@IDS@</DataArray>\n'
           '<DataArray type="Int64" Name="offsets" format="ascii">@OFF@</DataArray>\n'
           '<DataArray type="UInt8" Name="types" format="ascii">10</DataArray></Cells>\n'
           '</Piece></UnstructuredGrid></VTKFile>\n')
TET_VTK = ("# vtk DataFile Version 5.1\ntet\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS @P@ double\n"
           "0 0 0 1 0 0 0 1 0 0 0 1\nCELLS @N@ 4\nOFFSETS vtktypeint64\n@OFF@\n"
           "CONNECTIVITY vtktypeint64\n@IDS@\nCELL_TYPES 1\n10\nPOINT_DATA 4\nSCALARS radial double 1\n"
           "LOOKUP_TABLE default\n0 1 1 1\n")


def fill(template, **values):
    defaults = {"P": "4", "C": "1", "N": "2", "IDS": "0 1 2 3", "OFF": "4"}
    defaults.update(values)
    for k, v in defaults.items():
        template = template.replace(f"@{k}@", v)
    return template.encode()


def tetgen_pair(first_id, ele_ids=None):
    i = int(first_id) if first_id.lstrip("-").isdigit() else 0
    node = "4 3 0 0\n" + "".join(f"{v} {x}\n" for v, x in zip(
        [first_id] + [str(i + j) for j in (1, 2, 3)], ["0 0 0", "1 0 0", "0 1 0", "0 0 1"]))
    ele = "1 4 0\n" + f"{first_id} " + (ele_ids or " ".join(str(i + j) for j in range(4))) + "\n"
    return {"case.node": node.encode(), "case.ele": ele.encode()}


def ply_head(fmt, vertex="8", face="12", extra="", end="end_header\n"):
    return ("ply\nformat " + fmt + "\nelement vertex " + vertex + "\nproperty float x\n"
            "property float y\nproperty float z\n" + extra + "element face " + face +
            "\nproperty list uchar int vertex_indices\n" + end)


def ply_cases(seed_dir, binary):
    seed = open(f"{seed_dir}/seed_{'binary' if binary else 'ascii'}.ply", "rb").read()
    fmt = "binary_little_endian 1.0" if binary else "ascii 1.0"
    body = seed[seed.index(b"end_header\n") + len(b"end_header\n"):]
    out = []
    for v in ("nan", "abc", "-1", "1e12", "4294967297"):
        out.append((f"element vertex {v}", ply_head(fmt, vertex=v).encode() + body))
    out.append(("element face 1e12", ply_head(fmt, face="1000000000000").encode() + body))
    out.append(("no end_header", ply_head(fmt, end="").encode() + body))
    out.append(("truncated 5 bytes after the header", ply_head(fmt).encode() + body[:5]))
    out.append(("extra element edge 1e12", ply_head(
        fmt, extra="element edge 1000000000000\nproperty int vertex1\nproperty int vertex2\n").encode() + body))
    return out


NAMED_READERS = ("vtu", "vtk", "node/ele", "off", "ply ascii", "ply binary", "vdb")


def named_cases(reader, seed_dir):
    """(label, {file: bytes}, the file the command reads) for each named case of `reader`."""
    rd = lambda f: open(f"{seed_dir}/{f}", "rb").read()
    if reader == "vtu":
        big, small = "9223372036854775807", "-9223372036854775808"
        cases = [("the valid tet (control)", fill(TET_VTU))]
        cases += [("offsets " + o, fill(TET_VTU, OFF=o)) for o in
                 (big, small, "2147483647", "4294967297", "-1", "0")]
        cases += [("connectivity " + i, fill(TET_VTU, IDS=i)) for i in
                  (f"0 1 2 {big}", f"{small} 1 2 3", "0 1 2 -1")]
        cases += [("NumberOfPoints " + p, fill(TET_VTU, P=p)) for p in (big, "-1", "1e12")]
        cases += [("NumberOfCells " + c, fill(TET_VTU, C=c)) for c in (big, "-1")]
        return [(l, {"case.vtu": b}, "case.vtu") for l, b in cases]
    if reader == "vtk":
        big, small = "9223372036854775807", "-9223372036854775808"
        cases = [("the valid tet (control)", fill(TET_VTK, OFF="0 4"))]
        cases += [("OFFSETS " + o, fill(TET_VTK, OFF=o)) for o in
                 (f"0 {big}", f"{small} 4", "0 2147483647", "0 -1", "4 0")]
        cases += [("CONNECTIVITY " + i, fill(TET_VTK, IDS=i)) for i in (f"0 1 2 {big}", "0 1 2 -1")]
        cases += [("POINTS " + p, fill(TET_VTK, P=p)) for p in (big, "-1", "nan")]
        cases += [("CELLS " + n, fill(TET_VTK, N=n)) for n in (big, "-1", "0")]
        return [(l, {"case.vtk": b}, "case.vtk") for l, b in cases]
    if reader == "node/ele":
        big = "9223372036854775807"
        out = [("the valid tet (control)", tetgen_pair("0"), "case.node")]
        out += [(f"first id {v}", tetgen_pair(v), "case.node") for v in
               (big, "-9223372036854775808", "9223372036854775806", "2147483647", "-1")]
        out.append(("ele id INT64_MAX", tetgen_pair("0", f"0 1 2 {big}"), "case.node"))
        out.append(("ele id INT64_MIN", tetgen_pair("1", "1 2 3 -9223372036854775808"), "case.node"))
        return out
    if reader == "off":
        seed = rd("seed.off").decode()
        last = seed.rstrip("\n").split("\n")[-1]
        cases = [("a face of -1 corners", seed.replace(last, "-1" + last[1:])),
                 ("a face of 2000000000 corners", seed.replace(last, "2000000000" + last[1:])),
                 ("OFF BINARY", "OFF BINARY\n" + "\xff" * 40),
                 ("OFF BINARY with counts", seed.replace("OFF\n", "OFF BINARY\n")),
                 ("counts nan", seed.replace("8 12 0", "nan 12 0")),
                 ("counts -1", seed.replace("8 12 0", "8 -1 0")),
                 ("counts 4000000000 faces", seed.replace("8 12 0", "8 4000000000 0")),
                 ("a comment after OFF", seed.replace("OFF\n", "OFF\n# comment\n"))]
        return [(l, {"case.off": t.encode("latin-1")}, "case.off") for l, t in cases]
    if reader in ("ply ascii", "ply binary"):
        return [(l, {"case.ply": b}, "case.ply") for l, b in ply_cases(seed_dir, reader == "ply binary")]
    if reader == "vdb":
        seed = rd("seed.vdb")
        at = seed.find(b"\x03\x00\x00\x00sdf")
        out = []
        for label, v in (("grid name length -1", b"\xff\xff\xff\xff"),
                         ("grid name length 2^31-1", b"\xff\xff\xff\x7f"),
                         ("grid name length 2^31", b"\x00\x00\x00\x80"),
                         ("grid name length 1000", struct.pack("<I", 1000))):
            out.append((label, {"case.vdb": seed[:at] + v + seed[at + 4:]}, "case.vdb"))
        out.append(("truncated at 200 bytes", {"case.vdb": seed[:200]}, "case.vdb"))
        return out
    return []


def one_case(r: Runner, seedDir, root, reader, k):
    seed, text, build = READERS[reader]
    rng = random.Random(f"{reader}:{k}")
    d = f"{root}/{reader.replace(' ', '_').replace('/', '_').replace('(', '').replace(')', '')}_{k:04d}"
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    label = ""
    if reader in NAMED_READERS and k >= r.a.count:
        label, files, name = named_cases(reader, seedDir)[k - r.a.count]
        for f, b in files.items():
            open(f"{d}/{f}", "wb").write(b)
        names = list(files)
        cmd = build(r.tool, name, k)
    elif reader == "node/ele":
        # Mutate the .node or the .ele.
        shutil.copy(f"{seedDir}/seed.node", f"{d}/case.node")
        shutil.copy(f"{seedDir}/seed.ele", f"{d}/case.ele")
        which = "node" if k % 2 == 0 else "ele"
        src = open(f"{seedDir}/seed.{which}", "rb").read()
        open(f"{d}/case.{which}", "wb").write(mutate_text(src, rng))
        names = ["case.node", "case.ele"]
        cmd = build(r.tool, "case.node", k)
    elif reader == "exr (--resume)":
        shutil.copy(f"{seedDir}/seed.vtu", d)
        shutil.copy(f"{seedDir}/still.json", d)
        open(f"{d}/out.exr", "wb").write(mutate_binary(open(f"{seedDir}/seed.exr", "rb").read(), rng))
        names = ["out.exr"]
        cmd = [r.tool, "render", "still.json", "-o", "out.exr", "--resume", "--quiet"]
    elif reader == "scene values":
        base, path, value = deterministic_cases(reader, r.a.count)[k]
        shutil.copy(f"{seedDir}/seed.vtu", d)
        seed_scene = json.load(open(f"{seedDir}/seed.json"))
        open(f"{d}/case.json", "w").write(scene_text(seed_scene, base, path, value))
        names = ["case.json"]
        cmd = READERS["scene"][2](r.tool, "case.json", k)
        label = f"{base} {'.'.join(path)} = {value}"
    elif reader == "options":
        sub, opt, value = deterministic_cases(reader, r.a.count)[k]
        for f in ("seed.vtu", "seed.json", "still.json", "seed.vdb", "seed.off"):
            shutil.copy(f"{seedDir}/{f}", d)
        # An option's error names the option, or the input it was applied to.
        names = [opt, "still.json", "seed.json", "seed.vdb", "seed.off", "seed.vtu"]
        cmd = option_argv(r.tool, sub, opt, value)
        label = f"{sub} {opt} {value}"
    else:
        data = open(f"{seedDir}/{seed}", "rb").read()
        bad = mutate_text(data, rng) if text else mutate_binary(data, rng)
        if reader == "scene":
            shutil.copy(f"{seedDir}/seed.vtu", d)
        names = ["case" + os.path.splitext(seed)[1]]
        open(f"{d}/{names[0]}", "wb").write(bad)
        cmd = build(r.tool, names[0], k)
    before = set(os.listdir(d))
    rc, err, peak, timed_out = r.run(cmd, d)
    after = set(os.listdir(d))
    # A failure leaves nothing new; no run, failed or not, leaves a temp file.
    leftovers = sorted(after - before) if rc != 0 else []
    leftovers += [f for f in after if ".tmp." in f and f not in leftovers]
    signalled = rc < 0 or rc > 128
    outcome = r.classify(rc, err, names, timed_out, leftovers, signalled)
    if reader == "exr (--resume)" and outcome == "accepted":
        # Kept or rendered again, the frame must now be a whole EXR of the scene's size.
        outcome = "resumed" if exr_data_window(f"{d}/out.exr") == (0, 0, 15, 11) else "stale"
    if peak > 2 * 1024 * 1024:
        outcome = "memory"
    if not (r.a.keep and outcome in ("crash", "hang", "memory", "stale", "unclear")):
        shutil.rmtree(d, ignore_errors=True)
    first = err.split("\n")[0][:160] if err else ""
    return reader, outcome, peak, (f"[{label}] " if label else "") + first, k, label


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tool", default="build/tools/tetcast/tetcast")
    ap.add_argument("--count", type=int, default=150,
                    help="mutated files per reader; the value readers run all their cases at 150 or more")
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
    jobs = [(x, k) for x in readers for k in range(
        len(deterministic_cases(x, a.count)) if x in ("scene values", "options")
        else a.count + len(named_cases(x, seedDir)))]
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
    # The value readers, case by case: each key or option, its values and how each ended.
    short = {"clean": "refused", "accepted": "ok"}
    for x in ("scene values", "options"):
        mine = [res for res in results if res[0] == x]
        if not mine:
            continue
        rows += ["", f"{x}: each value and how it ended (refused: one line naming the "
                 f"{'scene' if x == 'scene values' else 'option'}, exit 1..127, nothing left; ok: exit 0)", "",
                 "| case | values |", "|---|---|"]
        groups = {}
        for res in sorted(mine, key=lambda res: res[4]):
            label = res[5]
            head, value = (label.split(" = ", 1) if x == "scene values" else label.rsplit(" ", 1))
            groups.setdefault(head, []).append(f"`{value}` {short.get(res[1], res[1].upper())}")
        rows += [f"| {head} | " + ", ".join(v).replace("|", "\\|") + " |" for head, v in groups.items()]
    named = [res for res in results if res[0] not in ("scene values", "options") and res[5]]
    if named:
        rows += ["", "The named cases (the issue's table), after each reader's mutated files:", "",
                 "| reader | case: how it ended |", "|---|---|"]
        for x in readers:
            mine = sorted((res for res in named if res[0] == x), key=lambda res: res[4])
            if mine:
                rows.append(f"| {x} | " + ", ".join(
                    f"{res[5]}: {short.get(res[1], res[1].upper())}" for res in mine) + " |")
    table = "\n".join(rows)
    print(table)
    if bad_examples:
        print("\nExamples of the non-clean outcomes:\n" + "\n".join(bad_examples))
    if a.markdown:
        open(a.markdown, "w").write(table + "\n" + ("\n" + "\n".join(bad_examples) + "\n" if bad_examples else ""))
    return 1 if any(res[1] in ("crash", "hang", "memory") for res in results) else 0


if __name__ == "__main__":
    sys.exit(main())
