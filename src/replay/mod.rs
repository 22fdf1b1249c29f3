//! `floorplan_localizer replay BAG --params FILE [-p name:=value]... --output OUT [--report DIR]`
//! (SPEC 3.4): a recorded run through the very engine the live node runs, faster than real
//! time and reproducibly, written as the rosbag2 the node would have published.
