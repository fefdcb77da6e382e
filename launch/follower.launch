<launch>
  <!-- follower_node: FollowMe's decision making (Steady / Follow / Search / Wait) driving
       move_base. Parameters: config/follower.yaml, in the node's private namespace. -->
  <arg name="ns" default="followme" doc="namespace of the followme nodes"/>
  <arg name="config" default="$(find followme)/config/follower.yaml" doc="parameter file"/>
  <arg name="target_pose" default="target_pose" doc="filtered target pose (map frame)"/>
  <arg name="gesture" default="gesture" doc="gesture commands (follow / wait)"/>
  <arg name="move_base" default="move_base" doc="move_base action namespace"/>
  <arg name="map_frame" default="map" doc="frame of goals and target"/>
  <arg name="base_frame" default="base_link" doc="robot base frame"/>
  <group ns="$(arg ns)">
    <node pkg="followme" type="follower_node" name="follower" output="screen">
      <rosparam command="load" file="$(arg config)"/>
      <param name="move_base_action" value="$(arg move_base)"/>
      <param name="map_frame" value="$(arg map_frame)"/>
      <param name="base_frame" value="$(arg base_frame)"/>
      <remap from="target_pose" to="$(arg target_pose)"/>
      <remap from="gesture" to="$(arg gesture)"/>
    </node>
  </group>
</launch>
