<launch>
  <!-- gesture_node: hand-gesture commands of the target person -> followme/gesture ("follow" / "wait").
       Parameters: followme.ros.gestures.node.PARAMETERS (defaults), overridden by
       config/gestures.yaml and the args below, in the node's private namespace. -->
  <arg name="ns" default="followme" doc="namespace of the followme nodes"/>
  <arg name="config" default="$(find followme)/config/gestures.yaml" doc="parameter file"/>
  <arg name="model" default="$(find followme)/data/gestures/gesture_svm.onnx" doc="trained gesture classifier (scripts/train_gestures)"/>
  <arg name="image" default="camera/color/image_raw" doc="colour image (relative to ns)"/>
  <arg name="target_roi" default="target_roi" doc="the target's box from perception_node"/>
  <arg name="hand_landmarks" default="hand_landmarks" doc="landmark input instead of images (simulator, tests)"/>
  <arg name="output" default="screen" doc="node output: screen or log"/>
  <group ns="$(arg ns)">
    <node pkg="followme" type="gesture_node" name="gestures" output="$(arg output)" required="false">
      <rosparam command="load" file="$(arg config)"/>
      <param name="model" value="$(arg model)"/>
      <remap from="camera/color/image_raw" to="$(arg image)"/>
      <remap from="target_roi" to="$(arg target_roi)"/>
      <remap from="hand_landmarks" to="$(arg hand_landmarks)"/>
    </node>
  </group>
</launch>
