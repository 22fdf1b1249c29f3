# The pose of child_frame_id in header.frame_id (parent_from_child).
std_msgs/Header header
string child_frame_id
geometry_msgs/Transform transform
