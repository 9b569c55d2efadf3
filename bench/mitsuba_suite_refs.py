#!/usr/bin/env python3
"""The Mitsuba suite's references: each scene of crates/raydiant/tests/data/mitsuba/suite rendered by
Mitsuba 3 (scalar_rgb) at high spp, its integrator wrapped in `moment`, as Mitsuba's own render
tests make theirs (src/render/tests/test_renders.py): the per-pixel mean and the per-sample
variance, both in XYZ (the moment integrator's AOVs), written as NAME.mean.exr and NAME.var.exr
(the three channels hold X, Y, Z) under suite/refs.

    python3 bench/mitsuba_suite_refs.py [--spp 32768] [--scene NAME] [--overwrite]

Needs Mitsuba 3 (bash ../shared/bench/setup.sh, or pip install mitsuba). The references made for
the committed suite used the defaults, Mitsuba 3.9.1.
"""
import argparse, glob, os, time
import numpy as np
import mitsuba as mi

mi.set_variant("scalar_rgb")
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
suite = os.path.join(root, "crates/raydiant/tests/data/mitsuba/suite")
ap = argparse.ArgumentParser()
ap.add_argument("--spp", type=int, default=32768)
ap.add_argument("--scene", default=None)
ap.add_argument("--overwrite", action="store_true")
a = ap.parse_args()
os.makedirs(os.path.join(suite, "refs"), exist_ok=True)
for path in sorted(glob.glob(os.path.join(suite, "*.xml"))):
    name = os.path.splitext(os.path.basename(path))[0]
    if a.scene and name != a.scene:
        continue
    mean_f = os.path.join(suite, "refs", name + ".mean.exr")
    var_f = os.path.join(suite, "refs", name + ".var.exr")
    if os.path.exists(mean_f) and os.path.exists(var_f) and not a.overwrite:
        continue
    t0 = time.perf_counter()
    scene = mi.load_file(path, spp=a.spp)
    moment = mi.load_dict({"type": "moment", "nested": scene.integrator()})
    moment.render(scene, seed=0, spp=a.spp, develop=False)
    channels = dict(scene.sensors()[0].film().bitmap(raw=False).split())
    mean = np.array(channels["nested"], copy=True)
    m2 = np.array(channels["m2_nested"], copy=True)
    var = np.maximum(m2 - mean * mean, 0.0)
    mi.Bitmap(mean.astype(np.float32)).write(mean_f)
    mi.Bitmap(var.astype(np.float32)).write(var_f)
    print(f"{name}: {a.spp} spp, {time.perf_counter() - t0:.1f} s, mean Y {mean[..., 1].mean():.5f}")
