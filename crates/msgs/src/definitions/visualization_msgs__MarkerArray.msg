# Markers shown together.
visualization_msgs/Marker[] markers
