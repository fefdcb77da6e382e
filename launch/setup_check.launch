<launch>
  <!-- Checks that this machine can run followme; `once:=true` prints the report and exits. -->
  <arg name="once" default="false" doc="run the checks once, print the report and exit"/>
  <group ns="followme">
    <node pkg="followme" type="setup_check_node" name="setup_check" output="screen"
          required="$(arg once)">
      <param name="once" value="$(arg once)"/>
    </node>
  </group>
</launch>
