<launch>
  <!-- The real navigation stack of the simulator's closed loop: move_base (navfn + DWA, both costmaps
       on the scan) and AMCL (map -> odom from the scan), configured for a person follower
       (config/navigation/). Started by scenario.launch navigation:=move_base; on the robot move_base
       and AMCL are already running (use config/navigation/ as the starting point of their configuration).
       Every name is relative: include it inside the namespace the simulator publishes in (followme):
       scan, map (latched), odom, cmd_vel, initialpose; the action is <ns>/move_base. -->
  <arg name="output" default="log" doc="screen or log"/>
  <arg name="config" default="$(find followme)/config/navigation" doc="folder of the YAML files"/>

  <node pkg="amcl" type="amcl" name="amcl" output="$(arg output)">
    <rosparam command="load" file="$(arg config)/amcl.yaml"/>
  </node>

  <!-- respawned when it dies (the faults scenario kills it: the follower must reconnect) -->
  <node pkg="move_base" type="move_base" name="move_base" output="$(arg output)"
        respawn="true" respawn_delay="1">
    <rosparam command="load" file="$(arg config)/move_base.yaml"/>
    <rosparam command="load" file="$(arg config)/costmap_common.yaml" ns="global_costmap"/>
    <rosparam command="load" file="$(arg config)/global_costmap.yaml" ns="global_costmap"/>
    <rosparam command="load" file="$(arg config)/costmap_common.yaml" ns="local_costmap"/>
    <rosparam command="load" file="$(arg config)/local_costmap.yaml" ns="local_costmap"/>
  </node>
</launch>
