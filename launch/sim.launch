<launch>
  <!-- The simulated RGB-D world of a scenario file with the move_base stand-in (test double for
       move_base + AMCL). With sim_time:=true the simulator owns /clock and every node started
       after this file follows it (the global /use_sim_time is set here). lockstep:=true (test
       harness, see followme.ros.sim.sim_node): the clock waits after each camera frame until the
       topics of lockstep_consumers answered it; false = free-running (interactive, rviz). -->
  <arg name="scenario" default="$(find followme)/test/scenarios/follow_l.yaml"/>
  <arg name="sim_time" default="true"/>
  <arg name="real_time_factor" default="1.0" doc="the most simulated s per wall s"/>
  <arg name="lockstep" default="false" doc="hold the clock after each frame until its consumers answered it"/>
  <arg name="lockstep_consumers" default="[]" doc="answer topics, e.g. [target_status, gestures/processed]"/>
  <arg name="lockstep_timeout" default="5.0" doc="wall s a consumer has to answer one frame"/>
  <arg name="width" default="320"/>
  <arg name="height" default="240"/>
  <arg name="keypoints" default="$(find followme)/data/gestures/keypoint.csv"/>
  <arg name="output" default="screen"/>
  <arg name="launch_prefix" default="" doc="sim_node's launch-prefix, e.g. 'python3 -m cProfile -o /tmp/sim.prof'"/>
  <param name="/use_sim_time" value="$(arg sim_time)"/>
  <group ns="followme">
    <node pkg="followme" type="sim_node" name="sim" output="$(arg output)" required="true"
          launch-prefix="$(arg launch_prefix)">
      <rosparam command="load" file="$(find followme)/config/sim.yaml"/>
      <param name="scenario" value="$(arg scenario)"/>
      <param name="real_time_factor" value="$(arg real_time_factor)"/>
      <param name="lockstep" value="$(arg lockstep)"/>
      <rosparam param="lockstep_consumers" subst_value="true">$(arg lockstep_consumers)</rosparam>
      <param name="lockstep_timeout" value="$(arg lockstep_timeout)"/>
      <param name="width" value="$(arg width)"/>
      <param name="height" value="$(arg height)"/>
      <param name="keypoints" value="$(arg keypoints)"/>
    </node>
  </group>
</launch>
