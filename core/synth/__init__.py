"""Synthetic lamp takes with known truth, from real motion capture (numpy + OpenCV, never bpy).

bvh (read BVH, forward kinematics) -> motion (15 lamp trajectories in the world frame) ->
camera (pinhole, the three-view rig) -> render (one frame of one view) -> takes (three videos
and truth.npz); encode writes the videos.
"""
