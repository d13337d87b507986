#!/usr/bin/env python3
"""Independent check of a LAS/LAZ file written by Ashlar, using laspy.

Usage: scripts/check_las.py [--pairs] FILE

Prints the LAS version and point format, the point count, the classification histogram
and a summary of the `instance` extra-bytes dimension (plus `source` and `confidence`
when present). Exits non-zero when laspy cannot read the file or `instance` is missing,
so CI can run it on a file from `ashlar export --format las`. With `--pairs`, also prints
every (classification, instance) pair with its point count, so a test can compare the
file's labels with what Ashlar wrote.
Needs `pip install laspy lazrs numpy` (lazrs only for .laz).
"""

import sys

import laspy
import numpy as np


def main(path: str, pairs: bool) -> int:
    las = laspy.read(path)
    header = las.header
    print(f"version {header.version.major}.{header.version.minor}, "
          f"point format {header.point_format.id}")
    print(f"points {header.point_count}")
    codes, counts = np.unique(np.asarray(las.classification), return_counts=True)
    print("classification " + " ".join(f"{c}:{n}" for c, n in zip(codes, counts)))
    extra = list(header.point_format.extra_dimension_names)
    print("extra dimensions " + " ".join(extra))
    if "instance" not in extra:
        print("error: no 'instance' extra-bytes dimension", file=sys.stderr)
        return 1
    instance = np.asarray(las["instance"])
    ids = np.unique(instance[instance != 0])
    print(f"instance dtype {instance.dtype}, {ids.size} ids, "
          f"{int((instance != 0).sum())} points with an instance, max {int(instance.max(initial=0))}")
    if pairs:
        both = np.stack([np.asarray(las.classification).astype(np.int64),
                         instance.astype(np.int64)], axis=1)
        keys, counts = np.unique(both, axis=0, return_counts=True)
        print("pairs " + " ".join(f"{c}:{i}:{n}" for (c, i), n in zip(keys, counts)))
    for name in ("source", "confidence"):
        if name in extra:
            values = np.asarray(las[name])
            print(f"{name} dtype {values.dtype}, min {values.min(initial=0)}, max {values.max(initial=0)}")
    return 0


if __name__ == "__main__":
    args = sys.argv[1:]
    with_pairs = "--pairs" in args
    args = [a for a in args if a != "--pairs"]
    if len(args) != 1:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(args[0], with_pairs))
