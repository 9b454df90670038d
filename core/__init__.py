"""lampcap's core: detection, identification, tracking, angles, synchronisation and 3D.

Pure Python on numpy and OpenCV; never imports Blender.
"""
