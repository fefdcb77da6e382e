<launch>
  <!-- follower_node: FollowMe's decision making (Steady / Follow / Search / Wait) driving
       move_base. Parameters: followme.ros.follower.node.PARAMETERS (defaults), overridden by
       config/follower.yaml and the args below, in the node's private namespace. -->
  <arg name="ns" default="followme" doc="namespace of the followme nodes"/>
  <arg name="config" default="$(find followme)/config/follower.yaml" doc="parameter file"/>
  <arg name="target_pose" default="target_pose" doc="filtered target pose (map frame)"/>
  <arg name="gesture" default="gesture" doc="gesture commands (follow / wait)"/>
  <arg name="laser_people" default="" doc="a laser's people (PoseArray, laser_node's laser_people; '' = none):
       the search turns the camera to those near the last sighting"/>
  <arg name="move_base" default="move_base" doc="move_base action namespace"/>
  <arg name="map_frame" default="map" doc="frame of goals and target"/>
  <arg name="base_frame" default="base_link" doc="robot base frame"/>
  <arg name="t_exp" default="" doc="s, perception's target expiration (for d_safe); empty: the package
       default followme.core.target.filter.T_EXP_DEFAULT. followme.launch passes one value to both nodes"/>
  <arg name="info_topic" default="/camera/color/camera_info" doc="colour camera_info (the camera's field of view
       when camera_fov is 0)"/>
  <arg name="camera_fov" default="" doc="rad, the camera's horizontal field of view (0 = from camera_info: the
       lens's less a margin); empty: the node's default (followme.ros.camera_view). followme.launch passes one
       value to the follower, laser and status nodes"/>
  <arg name="camera_range" default="" doc="m, the camera identifies people up to this far; empty: the node's
       default. followme.launch passes one value to the follower, laser and status nodes"/>
  <group ns="$(arg ns)">
    <node pkg="followme" type="follower_node" name="follower" output="screen">
      <rosparam command="load" file="$(arg config)"/>
      <param name="move_base_action" value="$(arg move_base)"/>
      <param name="map_frame" value="$(arg map_frame)"/>
      <param name="base_frame" value="$(arg base_frame)"/>
      <param unless="$(eval arg('t_exp') == '')" name="t_exp" type="double" value="$(arg t_exp)"/>
      <param name="laser_people_topic" value="$(arg laser_people)"/>
      <param unless="$(eval arg('camera_fov') == '')" name="camera_fov" type="double" value="$(arg camera_fov)"/>
      <param unless="$(eval arg('camera_range') == '')" name="camera_range" type="double" value="$(arg camera_range)"/>
      <remap from="camera/color/camera_info" to="$(arg info_topic)"/>
      <remap from="target_pose" to="$(arg target_pose)"/>
      <remap from="gesture" to="$(arg gesture)"/>
    </node>
  </group>
</launch>
