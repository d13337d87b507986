"""Peer timing for `cargo bench --bench propagate` and `ashlar bench`: Open3D's
estimate_normals with KDTreeSearchParamKNN(16) (and statistical outlier removal) on a wall
like the cargo bench's (40 x 20 m, jittered grid, relief), or on a PLY cloud such as the
`ashlar bench` scene's `cloud.ply`.

Usage: python3 scripts/open3d_normals_peer.py [POINTS | CLOUD.ply]   (default 8 000 000)
"""
import sys
import time

import numpy as np
import open3d as o3d

arg = sys.argv[1] if len(sys.argv) > 1 else "8000000"
if arg.endswith(".ply"):
    xyz = np.asarray(o3d.io.read_point_cloud(arg).points)
else:
    points = int(arg)
    rows = int((points / 2.0) ** 0.5)
    cols = points // rows
    spacing = 20.0 / rows
    rng = np.random.default_rng(0)
    c, r = np.meshgrid(np.arange(cols), np.arange(rows))
    x = (c.ravel() + 0.5 + 0.6 * (rng.random(rows * cols) - 0.5)) * spacing
    z = (r.ravel() + 0.5 + 0.6 * (rng.random(rows * cols) - 0.5)) * spacing
    y = 0.002 * (rng.random(rows * cols) - 0.5) + 0.01 * np.sin(3 * x) * np.cos(2 * z)
    xyz = np.stack([x - 20.0, y, z - 10.0], axis=1)
pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(xyz))
print(f"points {len(xyz)}, open3d {o3d.__version__}")
start = time.perf_counter()
pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(16))
print(f"open3d estimate_normals KNN 16: {time.perf_counter() - start:.3f} s")
start = time.perf_counter()
pcd.remove_statistical_outlier(16, 2.0)
print(f"open3d remove_statistical_outlier 16: {time.perf_counter() - start:.3f} s")
