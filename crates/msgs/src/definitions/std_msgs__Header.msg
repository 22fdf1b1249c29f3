# Stamped data in a coordinate frame.
builtin_interfaces/Time stamp
string frame_id
