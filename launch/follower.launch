<launch>
  <!-- follower_node: FollowMe's decision making (Steady / Follow / Search / Wait) driving
       move_base. Parameters: config/follower.yaml, in the node's private namespace. -->
  <arg name="ns" default="followme" doc="namespace of the followme nodes"/>
  <arg name="config" default="$(find followme)/config/follower.yaml" doc="parameter file"/>
  <arg name="target_pose" default="target_pose" doc="filtered target pose (map frame)"/>
  <arg name="gesture" default="gesture" doc="gesture commands (follow / wait)"/>
  <arg name="move_base" default="move_base" doc="move_base action namespace"/>
  <group ns="$(arg ns)">
    <node pkg="followme" type="follower_node" name="follower" output="screen">
      <rosparam command="load" file="$(arg config)"/>
      <param name="move_base_action" value="$(arg move_base)"/>
      <remap from="target_pose" to="$(arg target_pose)"/>
      <remap from="gesture" to="$(arg gesture)"/>
    </node>
  </group>
</launch>
