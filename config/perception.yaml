# perception_node parameters (loaded into its private namespace by launch/perception.launch).
segmenter: hog_selfie          # hog_selfie (CPU default) | yolo_onnx (real-time on a robot) | ground_truth (sim)
segmenter_params: {}           # e.g. {model_path: /path/yolov8n-seg.onnx} for yolo_onnx
extractor: mobilenetv2_imagenet  # mobilenetv2_imagenet | onnx | resnet50_ibn
extractor_params: {}           # e.g. {weights: /path/osnet.onnx, input_size: [256, 128]}
profile_path: ~/.ros/followme/target.npz   # loaded at start when present; calibrate writes it
map_frame: map
tf_timeout: 0.1                # s to wait for camera -> map at the image stamp
sync_queue_size: 5
sync_slop: 0.05                # s between colour and depth stamps
threshold_k: 2.0               # lambda = mu_d + k sigma_d (paper)
calibration_samples: 60        # frames with the person alone (paper: a short calibration)
calibration_timeout: 60.0      # s
calibration_plot: true         # <profile>_calibration.png next to the profile
calibration_max_distance: 3.5  # m: people farther away do not spoil "alone in view"
t_exp: 3.0                     # s without re-identification before the target expires (paper)
process_noise: 0.5             # Kalman white-acceleration density (m^2/s^3)
measurement_noise: 0.1         # centroid std (m)
min_depth: 0.3
max_depth: 8.0
erode_px: 3                    # mask erosion before the centroid (background edges)
centroid_method: median        # median | trimmed_mean
adapt: false                   # online adaptation of the target model (opt-in: see README, issue notes)
adapt_params: {}               # followme.core.target.adaptation.AdaptiveIdentifier arguments, e.g. {damping: 0.05}
