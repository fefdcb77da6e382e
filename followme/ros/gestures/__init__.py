"""gesture_node and record_gestures (the recorder of labelled hand landmarks)."""
