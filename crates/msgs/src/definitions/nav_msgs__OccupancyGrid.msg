# Row-major occupancy in [0, 100], -1 unknown.
std_msgs/Header header
nav_msgs/MapMetaData info
int8[] data
