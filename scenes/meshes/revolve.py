#!/usr/bin/env python3
"""Surfaces of revolution for the photon-mapping scenes, as OBJ meshes with smooth normals:

  ring.obj   a metal ring (a napkin ring) standing on the table: scenes/ring-caustic.toml
  glass.obj  a drinking glass, its wall and base closed (a solid of glass)
  water.obj  the water in it, a solid just inside the glass's hollow: scenes/glass-of-water.toml

Each is a closed profile in the (r, y) half-plane turned about the y axis; every segment of the
profile is its own band of quads (so corners stay sharp), normals from the profile's own. Run
`python3 scenes/meshes/revolve.py` to rewrite them (the output is deterministic).
"""
import math
import os

SEGMENTS = 160  # around the axis


def revolve(profile, path):
    """`profile`: closed polyline of (r, y) points, counter-clockwise seen with r to the right
    and y up, so that the outward normal of segment (a, b) is (dy, -dr) normalised."""
    verts, norms, faces = [], [], []
    n = len(profile)
    for s in range(n):
        (r0, y0), (r1, y1) = profile[s], profile[(s + 1) % n]
        dr, dy = r1 - r0, y1 - y0
        length = math.hypot(dr, dy)
        if length == 0:
            continue
        nr, ny = dy / length, -dr / length
        base = len(verts)
        for k in range(SEGMENTS):
            t = 2 * math.pi * k / SEGMENTS
            c, si = math.cos(t), math.sin(t)
            for (r, y) in ((r0, y0), (r1, y1)):
                verts.append((r * c, y, r * si))
                norms.append((nr * c, ny, nr * si))
        for k in range(SEGMENTS):
            a = base + 2 * k
            b = base + 2 * ((k + 1) % SEGMENTS)
            # (a, a+1) at angle k, (b, b+1) at angle k+1: wound so that (b - a) x (c - a) is outward
            for tri in ((a, a + 1, b), (a + 1, b + 1, b)):
                # a degenerate triangle on the axis (r = 0) is left out
                pts = [verts[i] for i in tri]
                if len({p for p in pts}) == 3:
                    faces.append(tri)
    with open(path, "w") as f:
        f.write("# " + os.path.basename(path) + ": made by revolve.py\n")
        for v in verts:
            f.write("v %.6f %.6f %.6f\n" % v)
        for v in norms:
            f.write("vn %.6f %.6f %.6f\n" % v)
        for (a, b, c) in faces:
            f.write("f %d//%d %d//%d %d//%d\n" % (a + 1, a + 1, b + 1, b + 1, c + 1, c + 1))


here = os.path.dirname(os.path.abspath(__file__))
# the ring: inner radius 1, wall 0.06 thick, 0.4 high, resting on y = 0
revolve([(1.0, 0.0), (1.06, 0.0), (1.06, 0.4), (1.0, 0.4)], os.path.join(here, "ring.obj"))
# the glass: outer radius 0.5, wall 0.04, base 0.1 thick, 1.3 high
revolve(
    [(0.0, 0.0), (0.5, 0.0), (0.5, 1.3), (0.46, 1.3), (0.46, 0.1), (0.0, 0.1)],
    os.path.join(here, "glass.obj"),
)
# the water: filling the hollow to 0.9, 0.002 inside the glass's inner wall and base
revolve(
    [(0.0, 0.102), (0.458, 0.102), (0.458, 0.9), (0.0, 0.9)],
    os.path.join(here, "water.obj"),
)
