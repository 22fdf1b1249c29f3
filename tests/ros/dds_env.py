"""The DDS environment of every peer and node in tests/ros and scripts/bench_load.py: loopback
discovery for Fast DDS (`ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`, which rmw_fastrtps_cpp and
the node both honour) and for Cyclone DDS (the `lo` interface, unicast peer 127.0.0.1 with
participant indices so Fast DDS's localhost unicast discovery finds it), and a test domain.
These add to, never replace, the loopback-only network namespace (method.md §5)."""

import os

CYCLONE_LOOPBACK = (
    "<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
    "</General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>"
    "30</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>"
    "</Domain></CycloneDDS>"
)
DDS_ENV = {
    "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
    "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp",
    "CYCLONEDDS_URI": CYCLONE_LOOPBACK,
    "ROS_DOMAIN_ID": os.environ.get("FPL_TEST_DOMAIN_ID", "42"),
}
