<launch>
  <!-- laser_node: leg people from a 2D laser, tracked in the map and fused with perception's target
       (followme.ros.laser.node). Started by followme.launch when its arg `scan` is not empty and by
       scenario.launch with laser:=true; the follower's target_pose is then remapped to
       fused_target_pose. Parameters: followme.ros.laser.node.PARAMETERS, overridden by
       config/laser.yaml and the args below, in the node's private namespace. -->
  <arg name="ns" default="followme" doc="namespace of the followme nodes"/>
  <arg name="scan" default="scan" doc="sensor_msgs/LaserScan topic"/>
  <arg name="config" default="$(find followme)/config/laser.yaml" doc="parameter file"/>
  <arg name="map_frame" default="map" doc="tracking frame (target_pose's)"/>
  <arg name="base_frame" default="base_link" doc="robot base frame"/>
  <arg name="map_topic" default="" doc="occupancy grid for the map filter ('' = none), e.g. /map"/>
  <arg name="output" default="screen" doc="node output"/>
  <arg name="info_topic" default="/camera/color/camera_info" doc="colour camera_info (the camera's field of view
       when camera_fov is 0)"/>
  <arg name="camera_fov" default="" doc="rad, the camera's horizontal field of view (0 = from camera_info: the
       lens's less a margin); empty: the node's default (followme.ros.camera_view). followme.launch passes one
       value to the follower, laser and status nodes"/>
  <arg name="camera_range" default="" doc="m, the camera identifies people up to this far; empty: the node's
       default. followme.launch passes one value to the follower, laser and status nodes"/>
  <group ns="$(arg ns)">
    <node pkg="followme" type="laser_node" name="laser" output="$(arg output)" respawn="true" respawn_delay="1">
      <rosparam command="load" file="$(arg config)"/>
      <param name="fixed_frame" value="$(arg map_frame)"/>
      <param name="base_frame" value="$(arg base_frame)"/>
      <param name="map_topic" value="$(arg map_topic)"/>
      <remap from="scan" to="$(arg scan)"/>
      <param unless="$(eval arg('camera_fov') == '')" name="camera_fov" type="double" value="$(arg camera_fov)"/>
      <param unless="$(eval arg('camera_range') == '')" name="camera_range" type="double" value="$(arg camera_range)"/>
      <remap from="camera/color/camera_info" to="$(arg info_topic)"/>
    </node>
  </group>
</launch>
