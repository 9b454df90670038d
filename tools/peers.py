"""The peers the benchmarks compare lampcap with, set up once so both benchmarks agree."""
from __future__ import annotations

import cv2


def blob_detector(scale: float) -> cv2.SimpleBlobDetector:
    """OpenCV's SimpleBlobDetector tuned for bright lamps on black; scale = frame height / 240."""
    params = cv2.SimpleBlobDetector_Params()
    params.filterByColor, params.blobColor = True, 255
    params.minThreshold, params.maxThreshold, params.thresholdStep = 20, 250, 20
    params.filterByArea, params.minArea, params.maxArea = True, 8 * scale ** 2, 4000 * scale ** 2
    params.filterByCircularity = params.filterByConvexity = params.filterByInertia = False
    params.minDistBetweenBlobs = 2.0 * scale
    return cv2.SimpleBlobDetector_create(params)
