"""Projects world points through one image of a cameras.json with OpenCV (the reference for
Ashlar's undistorted `opencv` cameras), for the panorama tests.

Usage: view_reference.py CAMERAS.json IMAGE_NAME POINTS.json

Prints the pixels as JSON in Ashlar's convention (top-left image corner at (0, 0)):
cameras.json's principal point is in that convention, OpenCV's is half a pixel less.
"""

import json
import sys

import cv2
import numpy as np


def main():
    cameras, name, points_path = sys.argv[1], sys.argv[2], sys.argv[3]
    image = next(i for i in json.load(open(cameras))["images"] if i["name"] == name)
    assert image["model"] == "opencv", image["model"]
    k = np.array([[image["fx"], 0.0, image["cx"] - 0.5], [0.0, image["fy"], image["cy"] - 0.5], [0.0, 0.0, 1.0]])
    pose = image["camera_from_world"]
    rvec, _ = cv2.Rodrigues(np.array(pose["rotation"], dtype=np.float64))
    tvec = np.array(pose["translation"], dtype=np.float64)
    points = np.array(json.load(open(points_path)), dtype=np.float64).reshape(-1, 1, 3)
    pixels, _ = cv2.projectPoints(points, rvec, tvec, k, np.zeros(5))
    print(json.dumps((pixels.reshape(-1, 2) + 0.5).tolist()))


if __name__ == "__main__":
    main()
