<launch>
  <!-- Hand-gesture commands of the target person: publishes followme/gesture ("follow" / "wait"). -->
  <arg name="model" default="$(find followme)/data/gestures/gesture_svm.joblib"/>
  <arg name="image" default="camera/color/image_raw"/>
  <arg name="target_roi" default="target_roi"/>
  <arg name="hand_landmarks" default="hand_landmarks"/>
  <arg name="output" default="screen"/>
  <group ns="followme">
    <node pkg="followme" type="gesture_node" name="gesture_node" output="$(arg output)" required="false">
      <rosparam command="load" file="$(find followme)/config/gestures.yaml"/>
      <param name="model" value="$(arg model)"/>
      <remap from="camera/color/image_raw" to="$(arg image)"/>
      <remap from="target_roi" to="$(arg target_roi)"/>
      <remap from="hand_landmarks" to="$(arg hand_landmarks)"/>
    </node>
  </group>
</launch>
