# AMCL on the 2D scan (launch/navigation.launch). The simulator sends the scenario's start pose on
# initialpose before its first scan; on a robot, set it in rviz (2D Pose Estimate) or here.
use_map_topic: true
first_map_only: true
global_frame_id: map
odom_frame_id: odom
base_frame_id: base_link
tf_broadcast: true
transform_tolerance: 0.2      # s; map -> odom is post-dated by this (lookups at image stamps)
odom_model_type: diff-corrected
odom_alpha1: 0.03
odom_alpha2: 0.03
odom_alpha3: 0.03
odom_alpha4: 0.03
min_particles: 300
max_particles: 2000
kld_err: 0.05
update_min_d: 0.1             # m moved between filter updates
update_min_a: 0.2             # rad turned
resample_interval: 1
recovery_alpha_slow: 0.0
recovery_alpha_fast: 0.0
laser_model_type: likelihood_field
laser_max_beams: 180
laser_max_range: 10.0
laser_z_hit: 0.9              # people are not in the map: z_rand takes their returns
laser_z_rand: 0.1
laser_sigma_hit: 0.1
laser_likelihood_max_dist: 2.0
gui_publish_rate: 5.0         # Hz, particlecloud (rviz)
save_pose_rate: -1.0          # never writes ~initial_pose_* back to the parameter server
