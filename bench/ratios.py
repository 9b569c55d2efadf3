#!/usr/bin/env python3
"""Summarises the rounds of bench/mesh_vs_embree.sh: for each mesh, raydiant's rays per second
over Embree's (camera and incoherent rays, one ray at a time and as streams; camera rays as
packets) and raydiant's BVH
build time over Embree's, as the median and range over the rounds.

usage: ratios.py LOG   (the rounds' output: Embree's RESULT lines, then raydiant's JSON lines)
"""
import json
import re
import statistics
import sys

rounds = open(sys.argv[1]).read().split("=== round")[1:]
rows = {}
for r in rounds:
    embree = {(m, k): float(v)
              for m, k, v in re.findall(r"RESULT embree\.(\w+)\.t\d+\.(\w+)=([0-9.]+)", r)}
    for line in r.splitlines():
        if not line.startswith("{"):
            continue
        d = json.loads(line)
        m = d["mesh"].rsplit("/", 1)[-1].rsplit(".", 1)[0]
        for ours, theirs, name in [
            ("primary_single_mrays_s", "primary_mrays_s", "camera rays, one at a time"),
            ("primary_mrays_s", "primary_mrays_s", "camera rays, streams"),
            ("primary_packet_mrays_s", "primary_mrays_s", "camera rays, packets of 8"),
            ("incoherent_single_mrays_s", "incoherent_mrays_s", "incoherent rays, one at a time"),
            ("incoherent_mrays_s", "incoherent_mrays_s", "incoherent rays, streams"),
        ]:
            rows.setdefault((m, name + " (x Embree's speed)"), []).append(d[ours] / embree[(m, theirs)])
        rows.setdefault((m, "BVH build (x Embree's time)"), []).append(d["build_s"] / embree[(m, "build_s")])
for (m, name), v in rows.items():
    print(f"RESULT {m}: {name}: {statistics.median(v):.2f} (range {min(v):.2f}-{max(v):.2f}, "
          f"{len(v)} rounds)")
