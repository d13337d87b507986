#!/usr/bin/env python3
"""Writes a LAZ benchmark scene: N random points (default 50 M) with RGB in a 100 × 50 × 10 m
box, point format 2, millimetre scale, and a scene.json naming it, into OUT_DIR. It times
the app opening a cloud it must decompress (`BENCHMARKS.md`, "The app on a real-size
project"). Usage: `.venv/bin/python scripts/make_bench_laz.py OUT_DIR [N]` (laspy and lazrs
come with scripts/requirements-test.txt)."""

import json, os, sys

import laspy
import numpy as np

out = sys.argv[1]
n = int(sys.argv[2]) if len(sys.argv) > 2 else 50_000_000
os.makedirs(out, exist_ok=True)
rng = np.random.default_rng(1)
header = laspy.LasHeader(point_format=2, version="1.2")
header.scales = [0.001] * 3
header.offsets = [0.0] * 3
las = laspy.LasData(header)
xyz = rng.random((n, 3)) * [100.0, 50.0, 10.0]
las.x, las.y, las.z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
rgb = (rng.random((n, 3)) * 65535).astype(np.uint16)
las.red, las.green, las.blue = rgb[:, 0], rgb[:, 1], rgb[:, 2]
las.write(os.path.join(out, "cloud.laz"), laz_backend=laspy.LazBackend.LazrsParallel)
with open(os.path.join(out, "scene.json"), "w") as f:
    json.dump({"format": "ashlar-scene", "version": 1, "cloud": "cloud.laz"}, f)
