# move_base's global costmap: the map (static layer), the scan (people, furniture) and inflation.
global_frame: map
robot_base_frame: base_link
update_frequency: 5.0         # Hz of simulated time
publish_frequency: 2.0
rolling_window: false
track_unknown_space: false
plugins:
  - {name: static_layer, type: "costmap_2d::StaticLayer"}
  - {name: obstacle_layer, type: "costmap_2d::ObstacleLayer"}
  - {name: inflation_layer, type: "costmap_2d::InflationLayer"}
static_layer:
  map_topic: map
  subscribe_to_updates: false
