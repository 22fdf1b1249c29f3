# Occupancy grid geometry: metres per cell, size in cells, pose of cell (0, 0).
builtin_interfaces/Time map_load_time
float32 resolution
uint32 width
uint32 height
geometry_msgs/Pose origin
