"""The node as nav2's lifecycle_manager drives it, over DDS, from a real rclpy (Jazzy) client:
`lifecycle.autostart: false`, then configure (failing first: the floorplan file is missing),
activate, deactivate, cleanup and shutdown through `~/change_state`, each answered with the
state rcl's own state machine would reach and reported on `~/transition_event`.

Also checked on the same node:
- the states and the transition graph equal those of an rclpy LifecycleNode (rcl_lifecycle's
  default state machine), the independent reference;
- `map` (nav_msgs/OccupancyGrid, latched) arrives on activation and is the drawing pixel for
  pixel: its walls occupied, the room free, the outside unknown, at `floorplan.resolution` and
  `floorplan.origin`;
- nothing is published while inactive (`/diagnostics` stops);
- `describe_parameters` gives every parameter its type, doc line and the validator's range:
  each range's ends are accepted by `set_parameters` and the values just outside refused,
  naming the parameter; read-only parameters are refused once configured, accepted while
  unconfigured.
"""

from __future__ import annotations

import math
import pathlib
import struct
import zlib

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from lifecycle_msgs.msg import State, Transition, TransitionEvent
from lifecycle_msgs.srv import ChangeState, GetAvailableStates, GetAvailableTransitions, GetState
from nav_msgs.msg import OccupancyGrid
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
from rclpy.lifecycle import LifecycleNode
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from conftest import wait_until

NODE = "/floorplan_localizer"
TIMEOUT_S = 30.0
RESOLUTION = 0.05
ORIGIN = (-1.0, -2.0)
W, H = 240, 160


def drawing() -> np.ndarray:
    """A white W x H drawing with one room: a 4-px black outline from (30, 20) to (209, 139)
    and a door gap of 12 px (0.6 m) in its bottom wall."""
    img = np.full((H, W), 255, np.uint8)
    img[20:24, 30:210] = 0
    img[136:140, 30:210] = 0
    img[20:140, 30:34] = 0
    img[20:140, 206:210] = 0
    img[136:140, 110:122] = 255
    return img


class Peer:
    def __init__(self):
        if not rclpy.ok():
            rclpy.init()
        self.node = rclpy.create_node("lifecycle_manager_test")
        n = self.node
        self.change = n.create_client(ChangeState, f"{NODE}/change_state")
        self.get_state = n.create_client(GetState, f"{NODE}/get_state")
        self.states = n.create_client(GetAvailableStates, f"{NODE}/get_available_states")
        self.available = n.create_client(GetAvailableTransitions,
                                         f"{NODE}/get_available_transitions")
        self.graph = n.create_client(GetAvailableTransitions, f"{NODE}/get_transition_graph")
        self.describe = n.create_client(DescribeParameters, f"{NODE}/describe_parameters")
        self.list = n.create_client(ListParameters, f"{NODE}/list_parameters")
        self.set = n.create_client(SetParameters, f"{NODE}/set_parameters")
        self.change_ready = False
        self.events: list[TransitionEvent] = []
        self.maps: list[OccupancyGrid] = []
        self.diagnostics: list[DiagnosticArray] = []
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        n.create_subscription(TransitionEvent, f"{NODE}/transition_event", self.events.append, 10)
        n.create_subscription(OccupancyGrid, "/map", self.maps.append, latched)
        n.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics.append, 50)

    def spin(self, t: float = 0.02) -> None:
        rclpy.spin_once(self.node, timeout_sec=t)

    def call(self, client, request, timeout_s: float = TIMEOUT_S, attempts: int = 4):
        """The response to `request`, sent again when none came: a DDS service reply is lost
        when the server's reply writer has not yet matched this client's reader (the client
        sees the service before the server sees the client). Only for requests that may be
        repeated; `transition` warms its client up with a request that changes nothing."""
        assert client.wait_for_service(timeout_sec=timeout_s), client.srv_name
        for _ in range(attempts):
            future = client.call_async(request)
            if wait_until(future.done, timeout_s / attempts, spin=self.spin):
                return future.result()
        raise AssertionError(f"{client.srv_name}: no response in {timeout_s} s")

    def state(self) -> tuple[int, str]:
        s = self.call(self.get_state, GetState.Request()).current_state
        return s.id, s.label

    def transition(self, tid: int) -> bool:
        if not self.change_ready:
            # A transition no state has: refused, and once answered the reply path is matched.
            nothing = ChangeState.Request()
            nothing.transition.id = 99
            assert not self.call(self.change, nothing).success
            self.change_ready = True
        req = ChangeState.Request()
        req.transition.id = tid
        return self.call(self.change, req, attempts=1).success

    def diagnostics_stay_quiet(self) -> tuple[bool, int]:
        """Whether no /diagnostics arrives in 1.5 s (5 Hz would bring ~7 arrays), after 0.2 s
        for those already on the way; and how many had arrived."""
        for _ in range(10):
            self.spin(0.02)
        seen = len(self.diagnostics)
        for _ in range(75):
            self.spin(0.02)
        return len(self.diagnostics) == seen, seen

    def set_params(self, pairs: list[tuple[str, ParameterValue]]):
        req = SetParameters.Request()
        req.parameters = [ParameterMsg(name=n, value=v) for n, v in pairs]
        return self.call(self.set, req).results


def value(kind: int, x) -> ParameterValue:
    v = ParameterValue(type=kind)
    if kind == ParameterType.PARAMETER_INTEGER:
        v.integer_value = int(x)
    elif kind == ParameterType.PARAMETER_DOUBLE:
        v.double_value = float(x)
    elif kind == ParameterType.PARAMETER_STRING:
        v.string_value = str(x)
    return v


def graph_of(response) -> set:
    return {(t.transition.id, t.transition.label, t.start_state.id, t.goal_state.id)
            for t in response.available_transitions}


def reference_machine(peer: Peer) -> tuple[set, set]:
    """States and transition graph of an rclpy LifecycleNode, asked through its services."""
    ref = LifecycleNode("reference_lifecycle")
    try:
        states = peer.node.create_client(GetAvailableStates,
                                         "/reference_lifecycle/get_available_states")
        graph = peer.node.create_client(GetAvailableTransitions,
                                        "/reference_lifecycle/get_transition_graph")

        def call(client, req):
            assert client.wait_for_service(timeout_sec=TIMEOUT_S)
            future = client.call_async(req)

            def spin():
                rclpy.spin_once(peer.node, timeout_sec=0.01)
                rclpy.spin_once(ref, timeout_sec=0.01)
            assert wait_until(future.done, TIMEOUT_S, spin=spin)
            return future.result()
        s = call(states, GetAvailableStates.Request())
        g = call(graph, GetAvailableTransitions.Request())
        return {(x.id, x.label) for x in s.available_states}, graph_of(g)
    finally:
        ref.destroy_node()


def write_drawing(folder: pathlib.Path) -> pathlib.Path:
    """The drawing as a grey PNG (written here: the ROS venv has no image library)."""
    img = drawing()
    raw = b"".join(b"\x00" + img[y].tobytes() for y in range(H))

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))
    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 0, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
    path = folder / "room.png"
    path.write_bytes(png)
    return path


def room_node_args(plan: pathlib.Path) -> list[str]:
    """The node on the drawing `plan` at RESOLUTION / ORIGIN, oracle matcher, 5 Hz diagnostics."""
    return ["-p", f"floorplan.path:={plan}",
            "-p", f"floorplan.resolution:={RESOLUTION}",
            "-p", f"floorplan.origin:=[{ORIGIN[0]}, {ORIGIN[1]}, 0.0]",
            "-p", "matcher.backend:=ground_truth",
            "-p", "diagnostics_rate:=5.0"]


def test_a_lifecycle_manager_drives_the_node_through_every_transition(start_node, tmp_path):
    plan = write_drawing(tmp_path)
    missing = tmp_path / "no_such_drawing.png"
    node = start_node("-p", "lifecycle.autostart:=false", *room_node_args(missing))
    peer = Peer()
    try:
        S, T = State, Transition
        assert peer.state() == (S.PRIMARY_STATE_UNCONFIGURED, "unconfigured"), node.log()
        ours = {(t.transition.id, t.transition.label) for t in
                peer.call(peer.available, GetAvailableTransitions.Request()).available_transitions}
        assert ours == {(T.TRANSITION_CONFIGURE, "configure"),
                        (T.TRANSITION_UNCONFIGURED_SHUTDOWN, "shutdown")}

        # The machine is rcl_lifecycle's.
        states, graph = reference_machine(peer)
        assert {(x.id, x.label) for x in
                peer.call(peer.states, GetAvailableStates.Request()).available_states} == states
        assert graph_of(peer.call(peer.graph, GetAvailableTransitions.Request())) == graph

        # Unconfigured: nothing is published.
        for _ in range(50):
            peer.spin(0.02)
        assert peer.diagnostics == [] and peer.maps == []

        # A failing configure: back to unconfigured, the reason logged.
        assert not peer.transition(T.TRANSITION_CONFIGURE)
        assert peer.state()[0] == S.PRIMARY_STATE_UNCONFIGURED
        assert wait_until(lambda: "lifecycle: configure failed" in node.log(), 5.0), node.log()
        assert "no_such_drawing.png" in node.log()

        # Unconfigured: any parameter may change (validated), here the drawing.
        results = peer.set_params([
            ("floorplan.path", value(ParameterType.PARAMETER_STRING, plan)),
            ("chunk.max_views", value(ParameterType.PARAMETER_INTEGER, 6)),
            ("chunk.max_views", value(ParameterType.PARAMETER_INTEGER, -3)),
        ])
        assert [r.successful for r in results] == [True, True, False], results
        assert "chunk.max_views" in results[2].reason

        assert peer.transition(T.TRANSITION_CONFIGURE), node.log()
        assert peer.state() == (S.PRIMARY_STATE_INACTIVE, "inactive")
        # Configured: structural parameters are read-only, run-time ones still change.
        results = peer.set_params([
            ("chunk.max_views", value(ParameterType.PARAMETER_INTEGER, 7)),
            ("alignment.min_inliers", value(ParameterType.PARAMETER_INTEGER, 25)),
        ])
        assert [r.successful for r in results] == [False, True], results
        assert "read-only" in results[0].reason
        for _ in range(25):
            peer.spin(0.02)
        assert peer.maps == [], "inactive: map waits for activation"

        assert peer.transition(T.TRANSITION_ACTIVATE)
        assert peer.state() == (S.PRIMARY_STATE_ACTIVE, "active")
        assert wait_until(lambda: peer.maps and len(peer.diagnostics) >= 2, TIMEOUT_S,
                          spin=peer.spin), node.log()
        check_map(peer.maps[0])

        assert peer.transition(T.TRANSITION_DEACTIVATE)
        assert peer.state()[0] == S.PRIMARY_STATE_INACTIVE
        quiet, seen = peer.diagnostics_stay_quiet()
        assert quiet, "inactive: /diagnostics stopped"

        # Back to active and inactive once more: the belief is kept, publishing resumes.
        assert peer.transition(T.TRANSITION_ACTIVATE)
        assert wait_until(lambda: len(peer.diagnostics) > seen, TIMEOUT_S, spin=peer.spin)
        assert peer.transition(T.TRANSITION_DEACTIVATE)

        assert peer.transition(T.TRANSITION_CLEANUP)
        assert peer.state()[0] == S.PRIMARY_STATE_UNCONFIGURED
        results = peer.set_params([("chunk.max_views", value(ParameterType.PARAMETER_INTEGER, 5))])
        assert results[0].successful, results

        # A transition the state does not have is refused.
        assert not peer.transition(T.TRANSITION_ACTIVATE)

        assert peer.transition(T.TRANSITION_UNCONFIGURED_SHUTDOWN)
        assert peer.state() == (S.PRIMARY_STATE_FINALIZED, "finalized")
        assert peer.call(peer.available,
                         GetAvailableTransitions.Request()).available_transitions == []

        expected = [
            (1, 1, 10), (11, 10, 1),  # configure, failed
            (1, 1, 10), (10, 10, 2),  # configure
            (3, 2, 13), (30, 13, 3),  # activate
            (4, 3, 14), (40, 14, 2),  # deactivate
            (3, 2, 13), (30, 13, 3),
            (4, 3, 14), (40, 14, 2),
            (2, 2, 11), (20, 11, 1),  # cleanup
            (5, 1, 12), (50, 12, 4),  # shutdown
        ]
        assert wait_until(lambda: len(peer.events) >= len(expected), 5.0, spin=peer.spin)
        got = [(e.transition.id, e.start_state.id, e.goal_state.id) for e in peer.events]
        assert got == expected, got
        assert all(e.timestamp > 0 for e in peer.events)
        assert node.alive(), node.log()
    finally:
        peer.node.destroy_node()
    assert node.stop() == 0, node.log()


def check_map(grid: OccupancyGrid) -> None:
    assert grid.header.frame_id == "map"
    assert (grid.info.width, grid.info.height) == (W, H)
    assert math.isclose(grid.info.resolution, RESOLUTION, rel_tol=1e-6)
    assert (grid.info.origin.position.x, grid.info.origin.position.y) == ORIGIN
    cells = np.array(grid.data, np.int8).reshape(H, W)[::-1]  # row 0 is the drawing's bottom
    black = drawing() == 0
    assert np.array_equal(cells == 100, black), np.argwhere((cells == 100) != black)[:5]
    assert cells[80, 120] == 0 and cells[130, 116] == 0, "the room and behind the door: free"
    assert cells[5, 5] == -1 and cells[150, 116] == -1, "outside, in front of the door: unknown"
    assert set(np.unique(cells)) == {-1, 0, 100}


def test_every_parameter_is_described_with_the_validators_range(start_node):
    node = start_node("-p", "lifecycle.autostart:=false")
    peer = Peer()
    try:
        names = peer.call(peer.list, ListParameters.Request()).result.names
        assert "chunk.max_views" in names and "lifecycle.autostart" in names
        req = DescribeParameters.Request()
        req.names = list(names)
        described = peer.call(peer.describe, req).descriptors
        assert [d.name for d in described] == list(names)
        by_name = {d.name: d for d in described}
        for d in described:
            if d.name == "use_sim_time" and d.type == ParameterType.PARAMETER_BOOL:
                continue
            assert d.description and "not implemented" not in d.description, d
            assert d.type != ParameterType.PARAMETER_NOT_SET, d
        assert by_name["chunk.max_views"].read_only
        assert not by_name["alignment.min_inliers"].read_only
        assert by_name["chunk.max_views"].integer_range[0].from_value == 1

        # Probe every range: its ends accepted (unless a rule relating it to another
        # parameter at its default refuses), the values just outside refused by the range.
        getter = peer.node.create_client(GetParameters, f"{NODE}/get_parameters")
        got = peer.call(getter, GetParameters.Request(names=list(names)))
        current = dict(zip(names, got.values))
        probes, expect = [], []
        for d in described:
            ranges = list(d.integer_range) + list(d.floating_point_range)
            if not ranges or d.type not in (ParameterType.PARAMETER_INTEGER,
                                            ParameterType.PARAMETER_DOUBLE):
                continue
            r = ranges[0]
            if d.type == ParameterType.PARAMETER_INTEGER:
                inside, outside = [r.from_value, r.to_value], []
                if r.from_value > -2**63:
                    outside.append(r.from_value - 1)
                if r.to_value < 2**63 - 1:
                    outside.append(r.to_value + 1)
            else:
                inside = [r.from_value, r.to_value]
                outside = [np.nextafter(r.from_value, -np.inf), np.nextafter(r.to_value, np.inf)]
                inside = [x for x in inside if math.isfinite(x)]
                outside = [x for x in outside if math.isfinite(x)]
            for x in inside:
                probes += [(d.name, value(d.type, x)), (d.name, current[d.name])]
                expect += [("inside", d), ("restore", d)]
            for x in outside:
                probes.append((d.name, value(d.type, x)))
                expect.append(("outside", d))
        assert len(expect) > 200
        results = peer.set_params(probes)
        for (kind, d), (name, v), r in zip(expect, probes, results):
            range_refusal = f"`{name}`" in r.reason and ("must be in" in r.reason
                                                         or "expects" in r.reason)
            if kind == "outside":
                assert not r.successful and range_refusal, (name, v, r.reason)
            elif kind == "inside":
                own = [c for c in d.additional_constraints.split("; ") if c.startswith("range: ")]
                assert r.successful or not (own and f"must be in {own[0][7:]}" in r.reason), (
                    name, v, r.reason)
            else:
                assert r.successful, (name, r.reason)
    finally:
        peer.node.destroy_node()
    assert node.alive(), node.log()


def test_autostart_comes_up_active_and_shuts_down_from_active(start_node, tmp_path):
    """`lifecycle.autostart: true` (the default): the node is active at start, as before the
    lifecycle, with its map out; shutdown from active (nav2's path on a fault) finalizes it
    and stops its publications."""
    node = start_node(*room_node_args(write_drawing(tmp_path)))
    peer = Peer()
    try:
        assert peer.state() == (State.PRIMARY_STATE_ACTIVE, "active"), node.log()
        assert wait_until(lambda: peer.maps and len(peer.diagnostics) >= 2, TIMEOUT_S,
                          spin=peer.spin), node.log()
        check_map(peer.maps[0])
        assert peer.transition(Transition.TRANSITION_ACTIVE_SHUTDOWN)
        assert peer.state() == (State.PRIMARY_STATE_FINALIZED, "finalized")
        assert peer.diagnostics_stay_quiet()[0], "finalized: nothing published"
        got = [(e.transition.id, e.goal_state.id) for e in peer.events]
        assert got[-2:] == [(7, 12), (50, 4)], got
        assert node.alive(), node.log()
    finally:
        peer.node.destroy_node()
    assert node.stop() == 0, node.log()
