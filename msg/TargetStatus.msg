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
# Track-level identity (issue 12; ~identity track): the state and evidence of the target's track
string state               # searching / confirming / tracking / held ("paper" with ~identity paper)
int32 track_id             # the target's track (also while held), -1 without one
float32 evidence           # the target's (or, confirming, the leading track's) evidence (NaN with paper)
float32 confidence         # evidence / window, in [0, 1] (NaN with ~identity paper)
uint32 reid_calls          # Re-ID features computed in this frame
