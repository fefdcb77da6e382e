"""The target: who to follow and where they are.

model (calibration, the paper's distance and threshold, profiles on disk), adaptation (opt-in
online update of the model), filter (the map-frame Kalman filter with expiry), state (TargetState:
the model, adaptation, filter and calibration lifecycle that perception_node feeds frame by frame),
calibration_plot. Imports numpy / scipy / sklearn / filterpy and followme.core.checks only; never
perception backends, ROS, the simulator or tools (state reads the perception pipeline's FrameResult
by its attributes, without importing it).
"""
