# gesture_node parameters (loaded into the node's private namespace by launch/gestures.launch).
xi: 5                       # equal consecutive frames before a command (paper: 5)
margin: 0.1                 # the target box grows by this fraction of its size on every side
min_confidence: 0.5         # SVM one-vs-one margin below which a frame counts as "other"
max_hands: 2                # MediaPipe Hands
min_detection_confidence: 0.5
model_complexity: 0         # 0: faster landmark model, 1: the full one
max_rate: 10.0              # at most this many images a second go to MediaPipe (0: all)
roi_timeout: 1.0            # s; an older target_roi means no target
landmarks_units: pixels     # hand_landmarks input: pixels | normalised (x image_width, image_height)
image_width: 640
image_height: 480
