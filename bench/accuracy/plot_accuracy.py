#!/usr/bin/python3
"""Log-log plot of frame time against error from bench_accuracy's CSV, one panel per scene.

usage: /usr/bin/python3 plot_accuracy.py accuracy.csv accuracy.png [--metric max_abs|rmse|p999_abs]

Each point is an integrator (traversal method group). The Pareto front (no other integrator is
both faster and more accurate) is drawn as a line through its points. Errors of exactly 0 (the
reference itself, or float-identical results) are drawn at the floor 1e-9 with an open marker.
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

FLOOR = 1e-9


def pareto(points):
    """Points (time, err, name) not dominated by a faster-and-more-accurate one, by time."""
    front, best = [], math.inf
    for p in sorted(points, key=lambda q: (q[0], q[1])):
        if p[1] < best:
            front.append(p)
            best = p[1]
    return front


def main(argv):
    if len(argv) < 3:
        sys.stderr.write(__doc__)
        return 2
    metric = "max_abs"
    if len(argv) >= 5 and argv[3] == "--metric":
        metric = argv[4]
    with open(argv[1], newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["method"] == "group"]
    if not rows:
        sys.stderr.write("plot_accuracy: no rows with method 'group' in %s\n" % argv[1])
        return 1
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    integrators = list(dict.fromkeys(r["integrator"] for r in rows))
    colours = {name: plt.cm.tab10(i % 10) for i, name in enumerate(integrators)}
    cols = 3
    nrows = (len(scenes) + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(5 * cols, 3.8 * nrows), squeeze=False)
    for ax, scene in zip(axes.flat, scenes):
        pts = []
        for r in rows:
            if r["scene"] != scene:
                continue
            t = float(r["median_ms"])
            e = float(r[metric])
            pts.append((t, max(e, FLOOR), r["integrator"], e == 0))
        for t, e, name, zero in pts:
            ax.scatter([t], [e], color=colours[name], marker="o", s=40,
                       facecolors="none" if zero else colours[name], label=name, zorder=3)
        # The reference is the yardstick (error 0 by definition): leave it out of the front.
        front = pareto([(t, e, n) for t, e, n, _ in pts if n != "reference"])
        ax.plot([p[0] for p in front], [p[1] for p in front], "k--", lw=1, zorder=2, label="Pareto front")
        ax.axhline(1e-5, color="grey", lw=0.8, ls=":")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(scene)
        ax.set_xlabel("frame time, median (ms)")
        ax.set_ylabel(metric.replace("_", " ") + " error vs reference")
        ax.grid(True, which="both", lw=0.3)
    for ax in list(axes.flat)[len(scenes):]:
        ax.axis("off")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    fig.legend(uniq.values(), uniq.keys(), loc="lower center", ncol=min(9, len(uniq)), fontsize=8)
    fig.suptitle("tetcast: time against error (open marker: error 0, drawn at 1e-9; dotted: 1e-5)")
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    fig.savefig(argv[2], dpi=90)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
