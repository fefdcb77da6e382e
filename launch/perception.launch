<launch>
  <!-- perception_node alone: RGB-D in, target_pose / target_roi / persons / debug_image out. -->
  <arg name="ns" default="followme" doc="namespace of the followme nodes"/>
  <arg name="color_topic" default="/camera/color/image_raw" doc="colour image (realsense2_camera default)"/>
  <arg name="depth_topic" default="/camera/aligned_depth_to_color/image_raw" doc="depth aligned to colour, 16UC1 mm or 32FC1 m"/>
  <arg name="info_topic" default="/camera/color/camera_info" doc="colour camera_info"/>
  <arg name="instance_topic" default="/camera/instance_mask" doc="ground-truth instance ids (simulator only)"/>
  <arg name="map_frame" default="map" doc="fixed frame of target_pose"/>
  <arg name="segmenter" default="" doc="yolox | hog_selfie | yolo_onnx | ground_truth; empty: the node's default"/>
  <arg name="extractor" default="" doc="openvino | mobilenetv2_imagenet | onnx | resnet50_ibn; empty: the node's default"/>
  <arg name="metric" default="" doc="cosine | paper; empty: the node's default"/>
  <arg name="profile_path" default="$(env HOME)/.ros/followme/target.npz" doc="target profile (loaded at start)"/>
  <arg name="config" default="$(find followme)/config/perception.yaml" doc="parameter file"/>
  <arg name="t_exp" default="" doc="s without re-identification before the target expires; empty: the
       package default followme.core.target.filter.T_EXP_DEFAULT. followme.launch passes one value to
       perception and follower"/>
  <group ns="$(arg ns)">
    <node pkg="followme" type="perception_node" name="perception" output="screen" required="false">
      <rosparam command="load" file="$(arg config)"/>
      <param name="map_frame" value="$(arg map_frame)"/>
      <param unless="$(eval arg('segmenter') == '')" name="segmenter" value="$(arg segmenter)"/>
      <param unless="$(eval arg('extractor') == '')" name="extractor" value="$(arg extractor)"/>
      <param unless="$(eval arg('metric') == '')" name="metric" value="$(arg metric)"/>
      <param name="profile_path" value="$(arg profile_path)"/>
      <param unless="$(eval arg('t_exp') == '')" name="t_exp" type="double" value="$(arg t_exp)"/>
      <remap from="camera/color/image_raw" to="$(arg color_topic)"/>
      <remap from="camera/aligned_depth_to_color/image_raw" to="$(arg depth_topic)"/>
      <remap from="camera/color/camera_info" to="$(arg info_topic)"/>
      <remap from="camera/instance_mask" to="$(arg instance_topic)"/>
    </node>
  </group>
</launch>
