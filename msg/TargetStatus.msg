# Identity confidence of the followed person, one per processed frame (perception_node).
Header header              # stamp of the camera frame; frame_id = the map frame
bool calibrated            # a target profile is loaded
bool seen                  # the target was re-identified in this frame
bool tracking              # the filtered position is valid (not expired)
float32 distance           # Re-ID distance d of the best candidate (NaN when nobody is in view)
float32 threshold          # lambda of the profile (NaN when not calibrated)
float32 gap_to_next        # second-best distance minus best (NaN with fewer than 2 people)
uint32 persons             # people segmented in this frame
int32 target_index         # index of the target among this frame's persons, -1 when not seen
