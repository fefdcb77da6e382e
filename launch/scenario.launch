<launch>
  <!-- One closed-loop scenario: the simulated world (sim.launch) + the real followme pipeline
       (perception with the ground_truth segmenter and the Re-ID network, gestures fed by the
       simulator's hand landmarks, follower driving the move_base stand-in), a director that
       calibrates the target through perception's calibrate service and injects scripted faults,
       and a monitor that writes metrics.json + timeline.json to output_dir when the scenario ends.
       Lock-step (on by default, a test-harness feature): the simulator's clock waits after each
       camera frame until perception (target_status), the gesture node (gestures/processed) and the
       follower (follower/processed, after its step of that frame) answered it, so the outcome does not depend on how busy the machine is; lockstep:=false
       runs free (interactive use, rviz; a busy pipeline then drops frames).
       Example: roslaunch followme scenario.launch name:=follow_l rviz:=true
       Used by test/rostest/scenario_*.test and scripts/run_demo. -->
  <arg name="name" default="follow_l" doc="scenario name: test/scenarios/NAME.yaml"/>
  <arg name="scenario" default="$(find followme)/test/scenarios/$(arg name).yaml" doc="scenario YAML"/>
  <arg name="real_time_factor" default="1.0" doc="the most simulated seconds per wall second"/>
  <arg name="lockstep" default="true" doc="the clock waits for perception, gestures and the follower after each frame"/>
  <arg name="lockstep_timeout" default="5.0" doc="wall s a consumer has to answer one frame (then the
       simulation goes on without it until it answers again; metrics.json lockstep counts it)"/>
  <arg name="rviz" default="false" doc="open config/followme.rviz"/>
  <arg name="profile_dir" default="/tmp/followme_$(arg name)" doc="where calibrate writes target.npz"/>
  <arg name="output_dir" default="/tmp/followme_$(arg name)" doc="where the monitor writes metrics.json"/>
  <arg name="exit_when_done" default="false" doc="the monitor ends the launch when the scenario ends (demo)"/>
  <arg name="calibration_samples" default="60" doc="frames of the target alone for the calibrate call"/>
  <arg name="calibrate_at" default="0.5" doc="s: the director's calibrate call; the simulator's clock holds
       there until the director announces it sent the call (the same first calibration frame every run)"/>
  <arg name="calibration_plot" default="false" doc="write the calibration plot PNG next to the profile"/>
  <arg name="adapt" default="" doc="perception ~adapt (true / false: online adaptation of the target
       model, issue 8); empty = config/perception.yaml's value"/>
  <arg name="threshold_k" default="" doc="perception ~threshold_k (lambda = mu_d + k sigma_d); empty = the robot's
       (config/perception.yaml: the node's default, the paper's k = 2). The scenario tests pass at it with the track
       identity; identity:=paper needs threshold_k:=5 here (the renders' near-duplicate calibration frames make
       sigma_d small: the target re-found at range has d ~1.8 lambda at k = 2)"/>
  <arg name="identity" default="" doc="perception ~identity (paper / track); empty = config/perception.yaml's value"/>
  <arg name="moving_search" default="" doc="follower ~moving_search (true / false); empty = config/follower.yaml's value"/>
  <arg name="camera_fov" default="" doc="rad, the camera's field of view for the follower, laser and status nodes
       (0 = from the simulator's camera_info); empty = the nodes' default (0)"/>
  <arg name="camera_range" default="" doc="m, the camera identifies people up to this far (follower, laser, status);
       empty = the nodes' default"/>
  <arg name="events" default="[]" doc="director events, e.g. [{t: 30, action: kill_perception}]"/>
  <arg name="camera_outages" default="[]" doc="sim: [[start, end], ...] s without camera topics"/>
  <arg name="abort_goals_at" default="[]" doc="sim: [t, ...] s at which the active goal is aborted"/>
  <arg name="false_follow_tolerance" default="0.75" doc="m, see followme.sim.metrics"/>
  <arg name="output" default="log" doc="node output: screen or log"/>
  <arg name="laser" default="false" doc="run laser_node on the simulator's scan and give the follower its
       fused_target_pose and laser_people (issue 14; the search's Glance). Off by default (the scenario tests
       are the camera-only system); with it every search scenario passes (README known limits)"/>
  <arg name="navigation" default="move_base" doc="move_base: the real move_base and AMCL
       (launch/navigation.launch, built by make setup) drive the simulated base through cmd_vel and
       AMCL localises it; standin: the simulator's move_base stand-in (perfect localisation, a grid
       planner, pure pursuit: the fast tests)"/>
  <arg name="odom_noise" default="" doc="relative std of the executed v and w in the simulated wheel
       odometry (odom -> base_link drifts; AMCL corrects it); empty = config/sim.yaml's (0)"/>
  <arg name="nav_output" default="log" doc="move_base / amcl output: screen or log"/>
  <arg name="sim_launch_prefix" default="" doc="sim_node's launch-prefix (profiling: python3 -m cProfile -o FILE)"/>

  <include file="$(find followme)/launch/sim.launch">
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="lockstep" value="$(arg lockstep)"/>
    <arg name="lockstep_consumers" value="[target_status, gestures/processed, follower/processed]"/>
    <arg name="lockstep_timeout" value="$(arg lockstep_timeout)"/>
    <arg name="output" value="$(arg output)"/>
    <arg name="launch_prefix" value="$(arg sim_launch_prefix)"/>
  </include>
  <!-- sim_node: start the world once perception serves calibrate (scenario t = 0: pipeline up) -->
  <rosparam param="/followme/sim/wait_for_services">[/followme/calibrate]</rosparam>
  <param unless="$(eval arg('odom_noise') == '')" name="/followme/sim/odom_noise_v" type="double" value="$(arg odom_noise)"/>
  <param unless="$(eval arg('odom_noise') == '')" name="/followme/sim/odom_noise_w" type="double" value="$(arg odom_noise)"/>
  <param name="/followme/sim/navigation" value="$(eval 'external' if arg('navigation') == 'move_base' else 'standin')"/>
  <rosparam param="/followme/sim/camera_outages" subst_value="true">$(arg camera_outages)</rosparam>
  <rosparam param="/followme/sim/abort_goals_at" subst_value="true">$(arg abort_goals_at)</rosparam>
  <param name="/followme/sim/hold_until" value="calibrating"/>
  <!-- just before the frame at calibrate_at: the call is in before that frame, which is the calibration's first -->
  <param name="/followme/sim/hold_at" value="$(eval max(0.0, arg('calibrate_at') - 0.04))"/>
  <!-- and again after the calibration's frames until the
       director announces the result: what is scripted after "calibrated" starts at the same time every run -->
  <!-- the follower's answer to a frame counts once the goals of its step reached the move_base stand-in
       (or, with move_base, the action's goal topic) -->
  <rosparam param="/followme/sim/lockstep_goal_senders">[follower/processed]</rosparam>
  <rosparam param="/followme/sim/hold_again_until">[calibrated, calibration_failed]</rosparam>
  <param name="/followme/sim/hold_again_frames" value="$(arg calibration_samples)"/>

  <group ns="followme">
    <node pkg="followme" type="perception_node" name="perception" output="$(arg output)"
          respawn="true" respawn_delay="1">
      <rosparam command="load" file="$(find followme)/config/perception.yaml"/>
      <!-- The renders carry none of the detail a person Re-ID network uses (a look-alike sits
           nearer the calibration than the target: docs/MODELS.md), so the simulator keeps the
           features and the metric its scenarios were made with. -->
      <param name="segmenter" value="ground_truth"/>
      <param name="extractor" value="mobilenetv2_imagenet"/>
      <param name="metric" value="paper"/>
      <param name="profile_path" value="$(arg profile_dir)/target.npz"/>
      <param name="calibration_plot" value="$(arg calibration_plot)"/>
      <param unless="$(eval arg('adapt') == '')" name="adapt" value="$(arg adapt)"/>
      <param unless="$(eval arg('threshold_k') == '')" name="threshold_k" value="$(arg threshold_k)"/>
      <param unless="$(eval arg('identity') == '')" name="identity" value="$(arg identity)"/>
    </node>

    <node pkg="followme" type="gesture_node" name="gestures" output="$(arg output)">
      <rosparam command="load" file="$(find followme)/config/gestures.yaml"/>
      <param name="model" value="$(find followme)/data/gestures/gesture_svm.onnx"/>
      <!-- only the simulator's landmark rows feed it: no MediaPipe on rendered frames -->
      <remap from="camera/color/image_raw" to="sim/no_image"/>
    </node>

    <node pkg="followme" type="follower_node" name="follower" output="$(arg output)">
      <rosparam command="load" file="$(find followme)/config/follower.yaml"/>
      <param name="move_base_action" value="/followme/move_base"/>
      <param name="map_frame" value="map"/>
      <param name="base_frame" value="base_link"/>
      <param name="map_topic" value="/followme/map"/>
      <!-- each frame's step waits for the gesture node's answer too (lock-step: a gesture acts in its own frame) -->
      <param name="gesture_answers" value="gestures/processed"/>
      <param unless="$(eval arg('moving_search') == '')" name="moving_search" value="$(arg moving_search)"/>
      <remap if="$(arg laser)" from="target_pose" to="fused_target_pose"/>
      <param if="$(arg laser)" name="laser_people_topic" value="laser_people"/>
      <param unless="$(eval arg('camera_fov') == '')" name="camera_fov" type="double" value="$(arg camera_fov)"/>
      <param unless="$(eval arg('camera_range') == '')" name="camera_range" type="double" value="$(arg camera_range)"/>
    </node>

    <!-- rviz's status text and debugging markers (followme.ros.status.node); the simulated robot's radius -->
    <node pkg="followme" type="status_node" name="status" output="$(arg output)">
      <param name="robot_radius" value="0.25"/>
      <param unless="$(eval arg('camera_fov') == '')" name="camera_fov" type="double" value="$(arg camera_fov)"/>
      <param unless="$(eval arg('camera_range') == '')" name="camera_range" type="double" value="$(arg camera_range)"/>
    </node>

    <node pkg="followme" type="scenario_director" name="director" output="screen">
      <param name="calibration_samples" value="$(arg calibration_samples)"/>
      <param name="calibrate_at" value="$(eval max(0.0, arg('calibrate_at') - 0.05))"/>
      <param name="profile_path" value="$(arg profile_dir)/target.npz"/>
      <rosparam param="events" subst_value="true">$(arg events)</rosparam>
    </node>

    <include if="$(eval arg('navigation') == 'move_base')" file="$(find followme)/launch/navigation.launch">
      <arg name="output" value="$(arg nav_output)"/>
    </include>

    <node pkg="followme" type="scenario_monitor" name="monitor" output="screen"
          required="$(arg exit_when_done)">
      <param name="scenario" value="$(arg scenario)"/>
      <param name="navigation" value="$(arg navigation)"/>
      <param name="output_dir" value="$(arg output_dir)"/>
      <param name="exit_when_done" value="$(arg exit_when_done)"/>
      <param name="false_follow_tolerance" value="$(arg false_follow_tolerance)"/>
      <rosparam command="load" file="$(find followme)/config/follower.yaml" ns="follower"/>
    </node>
  </group>

  <include if="$(arg laser)" file="$(find followme)/launch/laser.launch">
    <arg name="scan" value="scan"/>
    <arg name="map_topic" value="/followme/map"/>
    <arg name="output" value="$(arg output)"/>
    <arg name="info_topic" value="/followme/camera/color/camera_info"/>
    <arg name="camera_fov" value="$(arg camera_fov)"/>
    <arg name="camera_range" value="$(arg camera_range)"/>
  </include>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="followme_rviz"
        args="-d $(find followme)/config/followme.rviz">
    <remap from="/map" to="/followme/map"/>
    <remap from="/move_base/current_goal" to="/followme/move_base/current_goal"/>
    <remap from="/move_base/NavfnROS/plan" to="/followme/move_base/NavfnROS/plan"/>
    <remap from="/scan" to="/followme/scan"/>
    <!-- move_base and AMCL (navigation:=move_base); a Map display also reads <topic>_updates -->
    <remap from="/move_base/global_costmap/costmap" to="/followme/move_base/global_costmap/costmap"/>
    <remap from="/move_base/global_costmap/costmap_updates"
           to="/followme/move_base/global_costmap/costmap_updates"/>
    <remap from="/move_base/local_costmap/costmap" to="/followme/move_base/local_costmap/costmap"/>
    <remap from="/move_base/local_costmap/costmap_updates"
           to="/followme/move_base/local_costmap/costmap_updates"/>
    <remap from="/move_base/DWAPlannerROS/global_plan" to="/followme/move_base/DWAPlannerROS/global_plan"/>
    <remap from="/move_base/DWAPlannerROS/local_plan" to="/followme/move_base/DWAPlannerROS/local_plan"/>
    <remap from="/particlecloud" to="/followme/particlecloud"/>
  </node>
</launch>
