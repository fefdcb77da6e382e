"""The target: who to follow and where they are.

model (calibration, the paper's distance and threshold, profiles on disk), adaptation (opt-in
online update of the model), filter (the map-frame Kalman filter with expiry), calibration_plot.
Imports numpy / scipy / sklearn / filterpy and followme.core.checks only; never perception
backends, ROS, the simulator or tools.
"""
