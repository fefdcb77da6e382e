<launch>
  <!-- `make demo`. The closed-loop simulation (issue: simulated RGB-D world) has not landed yet:
       until it does, the demo checks the installation and says that no camera is connected. -->
  <include file="$(find followme)/launch/setup_check.launch">
    <arg name="once" value="true"/>
  </include>
</launch>
