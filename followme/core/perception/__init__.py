"""Perception: RGB-D frame -> people (masks, Re-ID features, 3D centroids) -> the identified target.

camera (pinhole model, depth, masked centroid), segmentation (one module per backend), reid
(feature extractors, one module per backend, and their torch networks), pipeline (the per-frame
composition of those stages), debug_view (the annotated image). May import followme.core.target
for identification, never ROS, the simulator or tools.
"""
