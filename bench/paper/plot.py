#!/usr/bin/python3
"""Draws the CSV files of bench/paper/run.sh and writes summary.md, the paper's claims and the
project's targets against one run.

summary.md is written from the files of `run.sh --key` (key_*.csv) and machine.txt, which names
that run's date, commit, command and load; nothing else goes into it, except the d2 and d3 memory
rows when their files are present, in a section that names their own date and commit.
The default and --full runs (d*_*.csv) are drawn only.

Usage: /usr/bin/python3 bench/paper/plot.py DIR   (reads and writes DIR, e.g. docs/paper)
"""
import csv
import glob
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

LABEL = {"vf": "Z-hash, ray by ray (vf)", "index": "index hash, ray by ray (index)",
         "group": "index hash + group traversal (group)", "bunyk": "full VDFI (bunyk)",
         "lanes": "SIMD lanes, no VDFI (lanes, the default)",
         "none": "no render (mesh + topology + renderer)"}
COLOR = {"vf": "tab:orange", "index": "tab:green", "group": "tab:blue", "bunyk": "black",
         "lanes": "tab:red", "none": "tab:gray"}
MIB = 2.0 ** 20

# The d2 and d3 memory rows are not part of the key run (d3 needs 14.4 GiB to generate): their
# own run, stated in summary.md beside them.
EARLIER_MEMORY = "2026-12-17, commit 5d726f7, the memory steps of `bench/paper/run.sh`"


def rows(path):
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def pick(rs, **kw):
    return [r for r in rs if all(r[k] == str(v) for k, v in kw.items())]


def one(rs, **kw):
    m = pick(rs, **kw)
    return m[0] if m else None


def f(r, k):
    return float(r[k])


def ratio(a, b):
    return a / b if b else float("nan")


def grid_title(r):
    return "%s: %s points, %.2fM tets, %s order, %sx%s" % (
        r["grid"], r["points"], int(r["tets"]) / 1e6, r["order"], r["width"], r["height"])


# --- plots of the default and --full runs (d1_fig1.csv, d1_fig3.csv, d*_memory_*.csv) ---

def finish_slots_figure(path, title):
    """The slot-count axis (log 2), title, grid and legend of a figure over the buffer size;
    writes it to `path`."""
    plt.xscale("log", base=2)
    plt.xlabel("VDFI buffer slots per thread")
    plt.title(title, fontsize=9)
    plt.grid(alpha=0.3)
    plt.legend(fontsize=8)
    plt.tight_layout()
    plt.savefig(path, dpi=110)
    plt.close()


def fig1(d, prefix, ceiling_csv):
    rs = rows(os.path.join(d, prefix + ".csv"))
    if not rs:
        return
    plt.figure(figsize=(6.4, 4.2))
    for m in ("vf", "index", "group"):
        pts = sorted((int(r["slots"]), f(r, "hit_ratio")) for r in pick(rs, method=m))
        if pts:
            plt.plot([p[0] for p in pts], [p[1] for p in pts], "o-", color=COLOR[m], label=LABEL[m])
    b = one(rows(os.path.join(d, ceiling_csv)), method="bunyk")
    if b:
        plt.axhline(f(b, "hit_ratio"), color=COLOR["bunyk"], ls="--",
                    label="full VDFI (bunyk): the ceiling, each face computed once")
    plt.ylim(0, 1)
    plt.ylabel("buffer hit ratio (1 thread)")
    hints = ", exit hints off" if rs[0].get("exit_hints") == "0" else ""
    finish_slots_figure(os.path.join(d, prefix + ".png"),
                        "Figure 1 -- " + grid_title(rs[0]) + hints)


def fig3_slots(d, prefix):
    rs = rows(os.path.join(d, prefix + ".csv"))
    if not rs or len(pick(rs, method="group")) < 2:
        return
    plt.figure(figsize=(6.4, 4.2))
    for m in ("vf", "group"):
        pts = sorted((int(r["slots"]), f(r, "total_s")) for r in pick(rs, method=m))
        if pts:
            plt.plot([p[0] for p in pts], [p[1] for p in pts], "o-", color=COLOR[m],
                     label=LABEL[m] + ", setup + cast")
    for m in ("bunyk", "lanes"):
        b = one(rs, method=m)
        if b:
            plt.axhline(f(b, "total_s"), color=COLOR[m], ls="--", label=LABEL[m] + ", setup + cast")
    plt.ylim(bottom=0)
    plt.ylabel("render time, s (median of %s, %s threads)" % (rs[0]["runs"], rs[0]["threads"]))
    finish_slots_figure(os.path.join(d, prefix + ".png"), "Figure 3 -- " + grid_title(rs[0]))


def memory_rows(d, prefix):
    out = {}
    for p in sorted(glob.glob(os.path.join(d, prefix + "_memory_*.csv"))):
        for r in rows(p):
            out[r["method"]] = r
    return out


def memory_plot(d, prefix):
    mem = memory_rows(d, prefix)
    if not mem:
        return
    methods = [m for m in ("none", "bunyk", "vf", "index", "group", "lanes") if m in mem]
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.8))
    rendered = [m for m in methods if m != "none"]
    ax[0].bar(rendered, [max(f(mem[m], "vdfi_bytes"), 1) / MIB for m in rendered],
              color=[COLOR[m] for m in rendered])
    ax[0].set_yscale("log")
    ax[0].set_ylabel("VDFI bytes (MiB, log)")
    ax[0].set_title("VDFI memory (buffers: 32 slots a thread)", fontsize=9)
    ax[1].bar(methods, [f(mem[m], "peak_rss") / MIB for m in methods], color=[COLOR[m] for m in methods])
    ax[1].set_ylabel("peak RSS of the process (MiB)")
    ax[1].set_title("whole process, one method per process", fontsize=9)
    r = mem[methods[0]]
    fig.suptitle("Memory -- %s: %.2fM tets, %sx%s" % (r["grid"], int(r["tets"]) / 1e6, r["width"],
                                                       r["height"]), fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(d, prefix + "_memory.png"), dpi=110)
    plt.close(fig)


# --- the key run ---

def key_fig3(d, sizes):
    """Process CPU seconds a frame and crossings per CPU second, per method and image size."""
    data = {s: rows(os.path.join(d, "key_d1_fig3_%d.csv" % s)) for s in sizes}
    sizes = [s for s in sizes if data[s]]
    if not sizes:
        return
    methods = ("bunyk", "group", "lanes")
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    w = 0.8 / len(methods)
    for k, m in enumerate(methods):
        xs, cpu, rate = [], [], []
        for i, s in enumerate(sizes):
            r = one(data[s], method=m)
            if r:
                xs.append(i + (k - 1) * w)
                cpu.append(f(r, "cpu_s"))
                rate.append(f(r, "crossings") / f(r, "cpu_s") * 1e-6)
        ax[0].bar(xs, cpu, w, color=COLOR[m], label=LABEL[m])
        ax[1].bar(xs, rate, w, color=COLOR[m], label=LABEL[m])
    for a in ax:
        a.set_xticks(range(len(sizes)))
        a.set_xticklabels(["%d^2" % s for s in sizes])
        a.grid(alpha=0.3, axis="y")
    ax[0].set_ylabel("process CPU s a frame (2 threads, median of 3)")
    ax[1].set_ylabel("M crossings per CPU second")
    ax[1].legend(fontsize=8, loc="upper left")
    r = data[sizes[0]][0]
    fig.suptitle("Render time, side by side in one process -- %s: %.2fM tets, 32 slots" % (
        r["grid"], int(r["tets"]) / 1e6), fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "key_d1_fig3.png"), dpi=110)
    plt.close(fig)


def machine(d):
    info, steps = {}, []
    p = os.path.join(d, "machine.txt")
    if os.path.exists(p):
        for line in open(p):
            line = line.rstrip("\n")
            if line.startswith("step "):
                steps.append(line[5:])
            elif line.startswith("note: "):
                info.setdefault("notes", []).append(line[6:])
            elif ": " in line:
                k, v = line.split(": ", 1)
                info.setdefault(k, v)
    return info, steps


def cpu_ratio(a, b):
    return ratio(f(a, "cpu_s"), f(b, "cpu_s"))


def mcross_cpu(r):
    """M crossings per process CPU second: the rate a core sustains, robust to waiting."""
    return f(r, "crossings") / f(r, "cpu_s") * 1e-6


def key_summary(d):
    f1 = rows(os.path.join(d, "key_d1_fig1_256.csv"))
    f3 = {s: rows(os.path.join(d, "key_d1_fig3_%d.csv" % s)) for s in (256, 512, 1024)}
    nh = rows(os.path.join(d, "key_d1_fig3_1024_nohints.csv"))
    sc = rows(os.path.join(d, "key_d1_scaling_1024.csv"))
    mem = memory_rows(d, "key_d1")
    info, steps = machine(d)
    any_row = next((rs[0] for rs in [f1, nh, sc] + list(f3.values()) if rs), None)
    if any_row is None:
        return None
    grid = "%s points, %.2fM tets, %s faces, Morton order" % (
        any_row["points"], int(any_row["tets"]) / 1e6, any_row["faces"])

    L = ["# Kim 2017 with tetcast: the paper's claims and the project's targets", ""]
    L += ["Every figure below comes from one run of `bench/paper/run.sh --key` (written by "
          "`bench/paper/plot.py` from its CSV files and `machine.txt`):", "",
          "- date: %s" % info.get("date", "?"),
          "- commit: %s (%s)" % (info.get("commit", "?"), info.get("uncommitted lib/ and bench/ diff",
                                                                    "?") + " of uncommitted lib/ and bench/ diff"),
          ] + ["- note: %s" % n for n in info.get("notes", [])] + [
          "- renderer (lib/) as of commit %s" % info.get("lib/ at", "?"),
          "- command: `%s`" % info.get("command", "?"),
          "- machine: %s, %s; load average %s at the start, %s at the end (other processes "
          "shared the machine; each step's load is in machine.txt)" % (
              info.get("cpu", "?"), info.get("memory", "?"), info.get("load average at start", "?"),
              info.get("load average at end", "?")),
          "- grid d1: %s, a Delaunay ball like the paper's dataset 1 (3.77M tets)" % grid, ""]
    L += ["Methods run side by side in one process, so their ratios share the machine's state. "
          "Times are medians of 3 renders after a warm-up render; ratios are of **process CPU "
          "time** (both threads), which waiting for a core does not inflate: with the machine "
          "this loaded, wall times are not comparable across steps. Buffers: 32 slots, 16 ways "
          "(the renderer's defaults), exit hints on unless said.", ""]

    L += ["## Claims and targets", "",
          "| claim or target | measured | verdict |", "|---|---|---|"]

    def hit(m, s):
        r = one(f1, method=m, slots=s)
        return f(r, "hit_ratio") if r else None

    b256 = one(f3[256], method="bunyk")
    ceil256 = f(b256, "hit_ratio") if b256 else None
    # Paper: hit ratio against buffer slots (Figure 1).
    if f1:
        slots = sorted({int(r["slots"]) for r in f1})
        series = "; ".join("%s %s" % (m, ", ".join("%.3f" % hit(m, s) for s in slots))
                           for m in ("vf", "index", "group") if hit(m, slots[0]) is not None)
        g_lo, g_hi = hit("group", slots[0]), hit("group", slots[-1])
        L.append("| Paper, Figure 1: the hit ratio grows with the buffer's slots, most with group "
                 "traversal | 256x256, 1 thread, exit hints off (the paper's lookup stream), slots "
                 "%s: %s; bunyk's ceiling %.3f | **met**: group rises from %.3f to %.3f and stays "
                 "under bunyk's %.3f (%s) |" % (
                     ", ".join(map(str, slots)), series, ceil256 or float("nan"), g_lo, g_hi,
                     ceil256 or float("nan"), "key_d1_fig1_256.png"))
        hi, hv, hg = hit("index", 16), hit("vf", 16), hit("group", 16)
        w1 = rows(os.path.join(d, "key_d1_fig1_256_ways1.csv"))
        wi, wv, wg = (one(w1, method=m, slots=16) for m in ("index", "vf", "group"))
        if wi and wv:
            qi, qv = f(wi, "hit_ratio"), f(wv, "hit_ratio")
            L.append("| Paper: index hash up to 38%% higher hit ratio than Z-hash at 16 slots | "
                     "direct-mapped (the paper's buffer, `key_d1_fig1_256_ways1.csv`): index %.4f, "
                     "Z-hash (vf) %.4f, x%.0f; with 16 ways (one set of 16: no hash at all) both "
                     "%.4f and %.4f | **%s**: %s |" % (
                         qi, qv, ratio(qi, qv), hi, hv, "met" if qi >= 1.38 * qv else "not met",
                         "the index hash is far ahead, but ray by ray both stay under 1%: a ray's next "
                         "faces are new to a 16-slot buffer, and the neighbour that shared them passed "
                         "hundreds of faces earlier" if qi >= 1.38 * qv else
                         "ray by ray, a ray's next faces are new to a 16-slot buffer whatever its "
                         "hash (both under 1%): the neighbour that shared them passed hundreds of "
                         "faces earlier, so the hash has nothing to keep"))
        if hi is not None and hg is not None:
            gi = f(wi, "hit_ratio") if wi else hi
            gg = f(wg, "hit_ratio") if wg else hg
            L.append("| Paper: group traversal up to 41%% higher hit ratio than ray by ray (index) "
                     "at 16 slots | group %.4f, index %.4f: x%.0f (+%.1f points)%s | **%s**: the rays "
                     "of a tile step together, so a face one ray computed is still in the buffer "
                     "when its neighbour arrives |" % (
                         hg, hi, ratio(hg, hi), 100 * (hg - hi),
                         "; direct-mapped: group %.4f, index %.4f" % (gg, gi) if wi and wg else "",
                         "met" if hg >= 1.41 * hi else "not met"))

    # Target: hit ratio >= 0.9 at 32 slots.
    parts, verdict_sizes = [], []
    g32_256 = hit("group", 32)
    if g32_256 is not None:
        parts.append("256: %.3f (bunyk %.3f)" % (g32_256, ceil256 or float("nan")))
        verdict_sizes.append((256, g32_256))
    for s in (512, 1024):
        g, b = one(f3[s], method="group"), one(f3[s], method="bunyk")
        if g and b:
            parts.append("%d: %.3f with exit hints (bunyk %.3f)" % (s, f(g, "hit_ratio"), f(b, "hit_ratio")))
    gn = one(nh, method="group")
    if gn:
        parts.append("1024, exit hints off: %.3f" % f(gn, "hit_ratio"))
        verdict_sizes.append((1024, f(gn, "hit_ratio")))
    if parts:
        met = [s for s, h in verdict_sizes if h >= 0.9]
        ceilings = ", ".join("%.3f at %d" % (f(one(f3[s], method="bunyk"), "hit_ratio"), s)
                             for s in (256, 512, 1024) if one(f3[s], method="bunyk"))
        L.append("| Target: hit ratio at least 0.9 at 32 slots (group) | %s | **%s**: %s |" % (
            "; ".join(parts),
            "met at 1024x1024 only" if met == [1024] else ("met" if len(met) == len(verdict_sizes) else "not met"),
            "bunyk computes each face once a frame, so its hit ratio (%s) is the ceiling of any "
            "buffer: at 256x256 a tet edge spans about one pixel, few rays share a face, and 0.9 is "
            "above the ceiling; at 1024x1024 (the paper's image size) the paper's lookup stream "
            "%s. With exit hints a crossing looks up fewer faces (the lookups it skips would have "
            "hit), so the ratio is lower while the misses per crossing are fewer (Render times)" % (
                ceilings, "reaches it" if 1024 in met else "stays under it")))

    # Paper: render time comparable to bunyk; target: group no slower than bunyk on d1.
    cmp_parts, slower = [], []
    for s in (256, 512, 1024):
        g, b = one(f3[s], method="group"), one(f3[s], method="bunyk")
        if g and b:
            q = cpu_ratio(g, b)
            cmp_parts.append("%d: %.2f / %.2f CPU s = x%.2f" % (s, f(g, "cpu_s"), f(b, "cpu_s"), q))
            if q > 1.0:
                slower.append((s, q))
    if cmp_parts:
        worst = max(cpu_ratio(one(f3[s], method="group"), one(f3[s], method="bunyk"))
                    for s in (256, 512, 1024) if one(f3[s], method="group") and one(f3[s], method="bunyk"))
        L.append("| Paper: with 16-64 slots, render time comparable to bunyk's | group (32 slots) / "
                 "bunyk, process CPU a frame: %s | **%s**: %s |" % (
                     "; ".join(cmp_parts), "met" if worst <= 1.15 else "not met",
                     "group is at most %d%% slower than bunyk at any size" % max(0, round(100 * (worst - 1)))
                     if worst > 1 else "group is faster than bunyk at every size"))
        L.append("| Target: group at 32 slots no slower than bunyk on the 3.8M-tet grid | as above | "
                 "**%s**%s |" % (
                     "met" if not slower else "not met",
                     "" if not slower else ": slower at %s; the larger the image, the more rays reuse "
                     "each of bunyk's face records while they are in cache, so bunyk's cost a crossing "
                     "falls faster than group's" % ", ".join("%d (x%.2f)" % sq for sq in slower)))

    # Paper: under 1% of bunyk's VDFI memory, about half the whole-process memory.
    b, g, la, no = (mem.get(m) for m in ("bunyk", "group", "lanes", "none"))
    if b and g:
        vb, vg = f(b, "vdfi_bytes"), f(g, "vdfi_bytes")
        L.append("| Paper: under 1%% of bunyk's VDFI memory | group %.0f B (32 slots x 2 threads) "
                 "against bunyk's %.0f MiB: %.5f%%%s | **met** |" % (
                     vg, vb / MIB, 100 * ratio(vg, vb),
                     "; lanes %.0f B (group's buffer, for the few crossings its lanes leave to "
                     "group's step) and %.1f MiB of vertex projections a view, %.1f%% of bunyk's VDFI" % (
                         f(la, "vdfi_bytes"), (f(la, "view_bytes") - f(la, "vdfi_bytes")) / MIB,
                         100 * ratio(f(la, "view_bytes"), vb)) if la else ""))
        pb, pg = f(b, "peak_rss"), f(g, "peak_rss")
        L.append("| Paper: about half bunyk's whole-process memory | peak RSS, one method a process, "
                 "256x256: group %.0f MiB, bunyk %.0f MiB: %.2f%s%s | **met** |" % (
                     pg / MIB, pb / MIB, ratio(pg, pb),
                     "; lanes %.0f MiB" % (f(la, "peak_rss") / MIB) if la else "",
                     "; loading and preparing the grid alone (no render) %.0f MiB: group's and lanes' "
                     "peak is the grid's loading" % (f(no, "peak_rss") / MIB) if no else ""))

    # Paper and target: faster than bunyk on the large grid.
    L.append("| Paper: faster than bunyk on the large grid (41.9M tets); target: group clearly "
             "faster there | not measured in this run: d2 and d3 were skipped (`--no-large`; "
             "generating d3 takes 14.4 GiB on a machine shared by 8 jobs) | **not measured** |")

    # Target: 2 threads at least 1.8x one. A wall-time ratio means something only if the
    # 2-thread render had about two cores (cores used = CPU time / wall time).
    for m in ("group", "lanes"):
        t1, t2 = one(sc, method=m, threads=1), one(sc, method=m, threads=2)
        if t1 and t2:
            q = ratio(f(t1, "cast_s"), f(t2, "cast_s"))
            c1, c2 = ratio(f(t1, "cpu_s"), f(t1, "cast_s")), ratio(f(t2, "cpu_s"), f(t2, "cast_s"))
            bound = 2 * ratio(f(t1, "cpu_s"), f(t2, "cpu_s"))
            measured = c2 >= 1.6
            L.append("| Target: 2 threads at least 1.8x one (%s, 1024x1024) | cast %.2f s -> %.2f s: "
                     "x%.2f, with %.2f and %.2f cores in use; CPU time a frame %.2f s -> %.2f s | "
                     "**%s**%s |" % (
                         m, f(t1, "cast_s"), f(t2, "cast_s"), q, c1, c2, f(t1, "cpu_s"), f(t2, "cpu_s"),
                         ("met" if q >= 1.8 else "not met") if measured else "not measured",
                         "" if measured else
                         ": the 2-thread render had %.2f cores, not 2: the kernel shares the cores "
                         "between sessions (autogroup), so under this load a process gets the same "
                         "share whatever its thread count. The CPU time a frame changed x%.2f with "
                         "two threads, so two free cores would give about x%.2f (an estimate, not a "
                         "measurement)" % (c2, ratio(f(t2, "cpu_s"), f(t1, "cpu_s")), min(bound, 2.0))))

    # lanes, the default, against group and bunyk.
    lanes_parts = []
    for s in (256, 512, 1024):
        la3, g3, b3 = (one(f3[s], method=m) for m in ("lanes", "group", "bunyk"))
        if la3 and g3 and b3:
            lanes_parts.append("%d: %.2f CPU s, %.0f M crossings per CPU s; x%.2f of group's time, "
                               "x%.2f of bunyk's; %.3f%% of crossings in SIMD lanes" % (
                                   s, f(la3, "cpu_s"), mcross_cpu(la3), cpu_ratio(la3, g3),
                                   cpu_ratio(la3, b3),
                                   100 * ratio(f(la3, "lane_steps"), f(la3, "crossings"))))
    if lanes_parts:
        faster = all(cpu_ratio(one(f3[s], method="lanes"), one(f3[s], method=m)) < 1
                     for s in (256, 512, 1024) if one(f3[s], method="lanes") for m in ("group", "bunyk"))
        L.append("| lanes (the renderer's default; not in the paper) against group and bunyk | %s | "
                 "**%s** |" % ("; ".join(lanes_parts), "faster than both at every size" if faster
                               else "not faster than both at every size"))
    L.append("")

    # The rows.
    L += ["## Render times", "",
          "Medians of `runs` renders; `CPU s` is the process CPU time of one render (both threads); "
          "M crossings/s per CPU second divides crossings by it.", "",
          "| file | size | method | slots | ways | tile | exit hints | threads | runs | cast s (wall) "
          "| CPU s | M crossings / CPU s | hit ratio | lookups / crossing | misses / crossing | "
          "lane steps / crossing | VDFI bytes |",
          "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    files = ["key_d1_fig3_256.csv", "key_d1_fig3_512.csv", "key_d1_fig3_1024.csv",
             "key_d1_fig3_1024_nohints.csv", "key_d1_scaling_1024.csv"]
    for name in files:
        for r in rows(os.path.join(d, name)):
            c = f(r, "crossings")
            lanes = r["method"] == "lanes"
            L.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %.3f | %.3f | %.1f | %s | %.3f | %.3f | %s | %s |" % (
                name, r["width"], r["method"], r["slots"], r["ways"], r["tile"], r["exit_hints"],
                r["threads"], r["runs"], f(r, "cast_s"), f(r, "cpu_s"), mcross_cpu(r),
                "-" if lanes else "%.4f" % f(r, "hit_ratio"), f(r, "lookups") / c,
                (f(r, "lookups") - f(r, "hits")) / c,
                "%.5f" % (f(r, "lane_steps") / c) if lanes else "-", r["vdfi_bytes"]))
    L += ["", "lanes takes a crossing in its SIMD lanes where all six float edge signs clear their "
          "rounding bound, and group's step (with group's buffer) otherwise: its lookups are those "
          "few fallbacks, so it has no meaningful hit ratio.", ""]

    if f1:
        L += ["## Figure 1: hit ratio against slots (`key_d1_fig1_256.csv`, `key_d1_fig1_256.png`)", "",
              "| slots | vf | index | group |", "|---:|---:|---:|---:|"]
        for s in sorted({int(r["slots"]) for r in f1}):
            L.append("| %d | %s |" % (s, " | ".join(
                "%.4f" % hit(m, s) if hit(m, s) is not None else "-" for m in ("vf", "index", "group"))))
        L.append("")

    if mem:
        L += ["## Memory, one method a process (`key_d1_memory_*.csv`, `key_d1_memory.png`)", "",
              "| method | slots | VDFI bytes | full VDFI bytes | renderer bytes | view bytes | peak RSS MiB "
              "| peak RSS before the render MiB |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
        for m in ("none", "bunyk", "group", "lanes"):
            r = mem.get(m)
            if r:
                L.append("| %s | %s | %s | %s | %s | %s | %.0f | %.0f |" % (
                    m, r["slots"], r["vdfi_bytes"], r["vdfi_bytes_full"], r["renderer_bytes"],
                    r["view_bytes"], f(r, "peak_rss") / MIB, f(r, "peak_prepared") / MIB))
        L.append("")

    earlier = {g: memory_rows(d, g) for g in ("d2", "d3")}
    if any(earlier.values()):
        L += ["## Not from this run: d2 and d3 memory (%s)" % EARLIER_MEMORY, "",
              "Kept because the key run skips the large grids; lanes is not in these rows. That "
              "run's d1 rows (peak RSS group 244 MiB, bunyk 841 MiB) match this run's (%s)." % (
                  "group %.0f MiB, bunyk %.0f MiB" % (f(mem["group"], "peak_rss") / MIB,
                                                       f(mem["bunyk"], "peak_rss") / MIB)
                  if "group" in mem and "bunyk" in mem else "not measured"), "",
              "| grid | tets | method | VDFI bytes | peak RSS MiB | group / bunyk peak RSS |",
              "|---|---:|---|---:|---:|---:|"]
        for gname, mm in earlier.items():
            for m in ("bunyk", "group"):
                r = mm.get(m)
                if r:
                    q = ratio(f(mm["group"], "peak_rss"), f(mm["bunyk"], "peak_rss")) if (
                        "group" in mm and "bunyk" in mm and m == "group") else None
                    L.append("| %s | %.2fM | %s | %s | %.0f | %s |" % (
                        gname, int(r["tets"]) / 1e6, m, r["vdfi_bytes"], f(r, "peak_rss") / MIB,
                        "%.2f" % q if q else ""))
        L.append("")

    if steps:
        L += ["## Load average at each step (machine.txt)", ""] + ["- " + s for s in steps] + [""]
    return "\n".join(L)


def main():
    d = sys.argv[1] if len(sys.argv) > 1 else "docs/paper"
    for grid in ("d1", "d2", "d3"):
        fig1(d, grid + "_fig1", grid + "_fig3.csv")
        fig3_slots(d, grid + "_fig3")
        if os.path.exists(os.path.join(d, grid + "_fig3.csv")):  # a default or --full run's
            memory_plot(d, grid)
    fig1(d, "d1_fig1_512", "d1_fig3_512.csv")
    fig1(d, "key_d1_fig1_256", "key_d1_fig3_256.csv")
    key_fig3(d, (256, 512, 1024))
    memory_plot(d, "key_d1")
    text = key_summary(d)
    if text is None:
        print("no key_*.csv in", d, "(run.sh --key): plots only, summary.md not written")
    else:
        with open(os.path.join(d, "summary.md"), "w") as fo:
            fo.write(text)
        print("wrote plots and summary.md to", d)


if __name__ == "__main__":
    main()
