<launch>
  <!-- followme on the robot: perception, gesture and follower nodes in the `followme` namespace.
       The camera (realsense2_camera), move_base, AMCL and map_server are the robot's own.
       Example: roslaunch followme followme.launch start_camera:=true rviz:=true -->
  <arg name="ns" default="followme" doc="namespace of the followme nodes"/>
  <!-- camera -->
  <arg name="start_camera" default="false" doc="also start realsense2_camera (rs_camera.launch, aligned depth)"/>
  <arg name="camera" default="camera" doc="realsense2_camera namespace"/>
  <arg name="color_topic" default="/$(arg camera)/color/image_raw" doc="colour image"/>
  <arg name="depth_topic" default="/$(arg camera)/aligned_depth_to_color/image_raw" doc="depth aligned to colour (16UC1 mm / 32FC1 m)"/>
  <arg name="info_topic" default="/$(arg camera)/color/camera_info" doc="colour camera_info"/>
  <arg name="instance_topic" default="/$(arg camera)/instance_mask" doc="ground-truth instance ids (simulator only)"/>
  <!-- frames and navigation -->
  <arg name="map_frame" default="map" doc="fixed frame of target_pose and goals"/>
  <arg name="base_frame" default="base_link" doc="robot base frame (tf map -> base_frame)"/>
  <arg name="move_base" default="/move_base" doc="move_base action namespace"/>
  <!-- the target expiration: perception's filter and the follower's d_safe use the same value -->
  <arg name="t_exp" default="" doc="s without re-identification before the target expires, for both
       perception and follower (d_safe); empty: followme.core.target.filter.T_EXP_DEFAULT"/>
  <!-- the camera's view: the follower's search, the laser's in-view test and status_node's wedge use one -->
  <arg name="camera_fov" default="" doc="rad, the camera's horizontal field of view for the follower, laser and
       status nodes (0 = from camera_info on info_topic: the lens's less a margin); empty: the nodes' default, 0"/>
  <arg name="camera_range" default="" doc="m, the camera identifies people up to this far (the follower, laser
       and status nodes); empty: the nodes' default (followme.core.camera_view.DEFAULT_RANGE)"/>
  <!-- backends and models -->
  <arg name="segmenter" default="" doc="yolox | hog_selfie (CPU fallback) | yolo_onnx (set segmenter_params)
       | ground_truth (sim); empty: the node's default (yolox, followme.core.perception.defaults)"/>
  <arg name="extractor" default="" doc="openvino | mobilenetv2_imagenet | onnx | resnet50_ibn; empty: the
       node's default (openvino: person-reidentification-retail-0287)"/>
  <arg name="metric" default="" doc="cosine | paper (the target metric); empty: the node's default (cosine)"/>
  <arg name="profile_path" default="$(env HOME)/.ros/followme/target.npz" doc="target profile (loaded at start, written by calibrate)"/>
  <arg name="gesture_model" default="$(find followme)/data/gestures/gesture_svm.onnx" doc="gesture classifier"/>
  <arg name="perception_config" default="$(find followme)/config/perception.yaml" doc="perception parameters"/>
  <arg name="gestures_config" default="$(find followme)/config/gestures.yaml" doc="gesture parameters"/>
  <arg name="follower_config" default="$(find followme)/config/follower.yaml" doc="follower parameters"/>
  <arg name="rviz" default="false" doc="open config/followme.rviz"/>
  <!-- 2D laser (issue 14) -->
  <arg name="scan" default="" doc="sensor_msgs/LaserScan topic of a 2D laser ('' = none: the camera alone). With
       one, laser_node (launch/laser.launch) tracks leg people and the follower follows its fused_target_pose"/>
  <arg name="laser_config" default="$(find followme)/config/laser.yaml" doc="laser_node parameters"/>
  <arg name="laser_map_topic" default="/map" doc="laser_node's map filter: the occupancy grid ('' = none)"/>

  <include if="$(arg start_camera)" file="$(find realsense2_camera)/launch/rs_camera.launch">
    <arg name="camera" value="$(arg camera)"/>
    <arg name="align_depth" value="true"/>
  </include>

  <include file="$(find followme)/launch/perception.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="color_topic" value="$(arg color_topic)"/>
    <arg name="depth_topic" value="$(arg depth_topic)"/>
    <arg name="info_topic" value="$(arg info_topic)"/>
    <arg name="instance_topic" value="$(arg instance_topic)"/>
    <arg name="map_frame" value="$(arg map_frame)"/>
    <arg name="segmenter" value="$(arg segmenter)"/>
    <arg name="extractor" value="$(arg extractor)"/>
    <arg name="metric" value="$(arg metric)"/>
    <arg name="profile_path" value="$(arg profile_path)"/>
    <arg name="config" value="$(arg perception_config)"/>
    <arg name="t_exp" value="$(arg t_exp)"/>
  </include>

  <include file="$(find followme)/launch/gestures.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="config" value="$(arg gestures_config)"/>
    <arg name="model" value="$(arg gesture_model)"/>
    <arg name="image" value="$(arg color_topic)"/>
  </include>

  <include file="$(find followme)/launch/follower.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="config" value="$(arg follower_config)"/>
    <arg name="move_base" value="$(arg move_base)"/>
    <arg name="map_frame" value="$(arg map_frame)"/>
    <arg name="base_frame" value="$(arg base_frame)"/>
    <arg name="t_exp" value="$(arg t_exp)"/>
    <arg name="target_pose" value="$(eval 'target_pose' if arg('scan') == '' else 'fused_target_pose')"/>
    <arg name="laser_people" value="$(eval '' if arg('scan') == '' else 'laser_people')"/>
    <arg name="info_topic" value="$(arg info_topic)"/>
    <arg name="camera_fov" value="$(arg camera_fov)"/>
    <arg name="camera_range" value="$(arg camera_range)"/>
  </include>

  <include unless="$(eval arg('scan') == '')" file="$(find followme)/launch/laser.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="scan" value="$(arg scan)"/>
    <arg name="config" value="$(arg laser_config)"/>
    <arg name="map_frame" value="$(arg map_frame)"/>
    <arg name="base_frame" value="$(arg base_frame)"/>
    <arg name="map_topic" value="$(arg laser_map_topic)"/>
    <arg name="info_topic" value="$(arg info_topic)"/>
    <arg name="camera_fov" value="$(arg camera_fov)"/>
    <arg name="camera_range" value="$(arg camera_range)"/>
  </include>

  <!-- what rviz shows to debug following: status text (state, identity, calibration, gesture, what is
       missing), footprint, target track + prediction, camera field of view -->
  <node pkg="followme" type="status_node" name="status" ns="$(arg ns)">
    <param name="map_frame" value="$(arg map_frame)"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param unless="$(eval arg('camera_fov') == '')" name="camera_fov" type="double" value="$(arg camera_fov)"/>
    <param unless="$(eval arg('camera_range') == '')" name="camera_range" type="double" value="$(arg camera_range)"/>
    <remap from="camera/color/camera_info" to="$(arg info_topic)"/>
  </node>

  <!-- config/followme.rviz names move_base's topics as /move_base/...: they follow the move_base arg
       (the plan of navfn, move_base's default global planner; GlobalPlanner: .../GlobalPlanner/plan) -->
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="followme_rviz"
        args="-d $(find followme)/config/followme.rviz">
    <remap from="/move_base/current_goal" to="$(arg move_base)/current_goal"/>
    <remap from="/move_base/NavfnROS/plan" to="$(arg move_base)/NavfnROS/plan"/>
    <remap unless="$(eval arg('scan') == '')" from="/scan" to="$(arg scan)"/>
  </node>
</launch>
