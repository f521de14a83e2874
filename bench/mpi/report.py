#!/usr/bin/python3
"""Prints bench/mpi's results_*.json as the markdown tables of results.md."""
import glob
import json
import os

HERE = os.path.dirname(os.path.abspath(__file__))


def mib(b):
    return f"{b / 2**20:.0f}"


for path in sorted(glob.glob(os.path.join(HERE, "results_*.json"))):
    d = json.load(open(path))
    print(f"### {os.path.basename(path)} (load average {d['load'][0]:.1f})\n")
    rows = [r for r in d["results"] if "experiment" not in r]
    if rows:
        print("| grid | image | pieces | ranks x threads | s/frame | vs 1 process | peak RSS per "
              "rank (MiB) | fragments | bytes exchanged | compositing share | max abs diff | "
              "lost rays |")
        print("|---|---|---:|---|---:|---:|---|---:|---:|---:|---:|---:|")
        for r in rows:
            rss = r.get("rank_peak_rss_bytes", [r.get("peak_rss_bytes", 0)])
            print(f"| {r['grid']} | {r['size']}^2 | {r['pieces'] or 'none (.vtu)'} | "
                  f"{r['ranks']} x {r['threads']} | {r['frame_seconds']:.3f} | "
                  f"{r.get('speed_vs_single', 1.0):.2f} | {', '.join(mib(x) for x in rss)} | "
                  f"{r.get('fragments', '-')} | {r.get('fragment_bytes_exchanged', '-')} | "
                  f"{r.get('compositing_share', 0):.3f} | {r.get('max_abs_diff', 0):.1e} | "
                  f"{r['lost_rays']} |")
        print()
    for r in d["results"]:
        if r.get("experiment") == "speed_pairs":
            print(f"Speed pairs ({r['grid']}, {r['size']}^2, {r.get('mode', 'pieces')}, "
                  f"2 ranks x 1 thread on 2 pieces "
                  f"against 1 process x 2 threads, alternated): ratios "
                  f"{', '.join(f'{x:.3f}' for x in r['ratios'])}, median "
                  f"{r['median_ratio']:.3f}\n")
