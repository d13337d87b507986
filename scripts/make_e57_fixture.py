"""Writes an E57 file with pye57 (libE57Format, the reference implementation) for Ashlar's
E57 reader tests, and beside it the expected world coordinates computed here with numpy.

Usage: make_e57_fixture.py OUT.e57 EXPECTED.json

Two scans: "station 1", a structured 20 x 50 grid with colours, turned 90 degrees about
+z (quaternion w = cos 45, z = sin 45) and moved to (10, 20, 1.5); "station 2", 500
points with intensity only and a general rotation, moved to (-5, 0, 0). World = R p + t
with R the rotation matrix of the unit quaternion (w, x, y, z).
"""

import json
import sys

import numpy as np
import pye57


def rotation(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def main():
    out, expected_path = sys.argv[1], sys.argv[2]
    rng = np.random.default_rng(57)
    rows, cols = np.meshgrid(np.arange(20), np.arange(50), indexing="ij")
    n1 = rows.size
    local1 = rng.uniform(-3.0, 3.0, size=(n1, 3))
    colours = rng.integers(0, 256, size=(n1, 3))
    q1 = np.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])
    t1 = np.array([10.0, 20.0, 1.5])
    n2 = 500
    local2 = rng.uniform(-2.0, 2.0, size=(n2, 3))
    intensity = rng.uniform(0.0, 1.0, size=n2)
    q2 = np.array([0.9, 0.1, -0.3, 0.3])
    q2 = q2 / np.linalg.norm(q2)
    t2 = np.array([-5.0, 0.0, 0.0])

    e57 = pye57.E57(out, mode="w")
    e57.write_scan_raw(
        {
            "cartesianX": local1[:, 0], "cartesianY": local1[:, 1], "cartesianZ": local1[:, 2],
            "colorRed": colours[:, 0].astype(np.uint8),
            "colorGreen": colours[:, 1].astype(np.uint8),
            "colorBlue": colours[:, 2].astype(np.uint8),
            "rowIndex": rows.ravel().astype(np.int32), "columnIndex": cols.ravel().astype(np.int32),
        },
        name="station 1", rotation=q1, translation=t1,
    )
    e57.write_scan_raw(
        {
            "cartesianX": local2[:, 0], "cartesianY": local2[:, 1], "cartesianZ": local2[:, 2],
            "intensity": intensity.astype(np.float32),
        },
        name="station 2", rotation=q2, translation=t2,
    )
    e57.close()

    world = np.vstack([local1 @ rotation(q1).T + t1, local2 @ rotation(q2).T + t2])
    json.dump({
        "world": world.tolist(),
        "colours": colours.tolist(),
        "intensity": intensity.tolist(),
        "scans": ["station 1", "station 2"],
    }, open(expected_path, "w"))


if __name__ == "__main__":
    main()
