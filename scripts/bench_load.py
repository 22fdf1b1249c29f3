#!/usr/bin/env python3
"""Bounded load benchmark of the live node: a real ROS 2 Jazzy rclpy peer publishes
640 x 480 16UC1 depth + CameraInfo + ground truth at 30 Hz for `--seconds` (60 by default),
a Cyclone DDS peer publishes the matching /tf, and the node (the default pipeline: classical
matcher and the belief, `--matcher ground_truth` for the instrument, `--tracker off` for
chunks aligned on their own; every view kept, chunks of `--max-views`) localizes. Reported:
- dropped views: published views that are in no chunk (the last, unfinished chunk excluded);
- end-to-end latency: from the publication of a chunk's last view to the reception of its
  `floorplan_pose` (p50 / p95 / max; in robot mode only chunks the belief publishes), and to
  the reception of its `~/alignment` (every chunk, published or not);
- the node's CPU (utime + stime from /proc/<pid>/stat) and RSS (VmRSS, VmHWM from
  /proc/<pid>/status) sampled every second; RSS must stay flat (growth over the second half).
Bounded: it publishes for `--seconds`, drains for at most `--drain-seconds`, then ends the node
by its pid. All DDS traffic stays in a loopback-only network namespace: run outside one, the
script re-executes itself inside `unshare -n` (root needed). Run with the ROS venv:

    scripts/setup_ros_python.sh && cargo build --profile test --bins
    .venv-ros/bin/python scripts/bench_load.py --seconds 60 [--out out/bench_load.json]
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "ros"))
sys.path.insert(0, str(REPO / "tests" / "python"))
NS_PER_S = 1_000_000_000
CLK_TCK = os.sysconf("SC_CLK_TCK")


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=60.0, help="publishing time (s), max 600")
    p.add_argument("--rate", type=float, default=30.0, help="depth frames per second")
    p.add_argument("--width", type=int, default=640, help="depth image width (px)")
    p.add_argument("--height", type=int, default=480, help="depth image height (px)")
    p.add_argument("--max-views", type=int, default=10, help="chunk.max_views of the node")
    p.add_argument("--matcher", default="classical", choices=["classical", "ground_truth"],
                   help="matcher.backend of the node (default: the default pipeline's)")
    p.add_argument("--tracker", default="on", choices=["on", "off"],
                   help="tracker.enabled of the node: robot mode, the belief (default: on, the "
                        "default pipeline's); off = each chunk aligned on its own")
    p.add_argument("--distinct-views", type=int, default=12,
                   help="ray-cast views cycled along the path (rendering all is too slow)")
    p.add_argument("--drain-seconds", type=float, default=20.0,
                   help="wait at most this long for the last poses after publishing")
    p.add_argument("--binary", type=pathlib.Path,
                   default=REPO / "target" / "debug" / "floorplan_localizer",
                   help="node binary (the optimised test-profile build by default)")
    p.add_argument("--domain-id", type=int, default=77, help="ROS_DOMAIN_ID of the run")
    p.add_argument("--out", type=pathlib.Path, help="write the figures as JSON here")
    args = p.parse_args()
    if not 0 < args.seconds <= 600 or not 0 < args.rate <= 100:
        p.error("--seconds must be in (0, 600] and --rate in (0, 100]")
    return args


def ensure_loopback_namespace() -> None:
    """Re-executes this script inside a fresh loopback-only network namespace if needed."""
    lines = pathlib.Path("/proc/net/dev").read_text().splitlines()[2:]  # per namespace
    if sorted(line.split(":", 1)[0].strip() for line in lines) == ["lo"]:
        return
    if os.environ.get("FPL_BENCH_IN_NAMESPACE"):
        sys.exit("error: still not in a loopback-only namespace; refusing to open DDS")
    os.environ["FPL_BENCH_IN_NAMESPACE"] = "1"
    inner = ('set -e; ip link set lo up; ip link set lo multicast on; '
             'ip route add 224.0.0.0/4 dev lo; exec "$@"')
    os.execvp("unshare", ["unshare", "-n", "sh", "-c", inner, "sh", sys.executable,
                          *sys.argv])


class ProcSampler:
    """CPU and memory of one process from /proc, sampled on demand."""

    def __init__(self, pid: int):
        self.pid = pid
        self.samples: list[dict] = []
        self._last = None

    def _cpu_ticks(self) -> int:
        fields = pathlib.Path(f"/proc/{self.pid}/stat").read_text().rsplit(")", 1)[1].split()
        return int(fields[11]) + int(fields[12])  # utime, stime (fields 14, 15)

    def _status_kb(self) -> dict[str, int]:
        out = {}
        for line in pathlib.Path(f"/proc/{self.pid}/status").read_text().splitlines():
            key, _, value = line.partition(":")
            if key in ("VmRSS", "VmHWM", "Threads"):
                out[key] = int(value.split()[0])
        return out

    def sample(self, t_s: float) -> None:
        try:
            ticks, status = self._cpu_ticks(), self._status_kb()
        except (FileNotFoundError, ProcessLookupError):
            return
        now = time.monotonic()
        cpu = None
        if self._last is not None:
            dt = now - self._last[0]
            cpu = 100.0 * (ticks - self._last[1]) / CLK_TCK / dt if dt > 0 else None
        self._last = (now, ticks)
        self.samples.append({"t_s": round(t_s, 2), "cpu_percent": cpu,
                             "rss_mb": status.get("VmRSS", 0) / 1024,
                             "hwm_mb": status.get("VmHWM", 0) / 1024,
                             "threads": status.get("Threads", 0)})


def percentile(values: list[float], q: float) -> float | None:
    if not values:
        return None
    ordered = sorted(values)
    k = (len(ordered) - 1) * q / 100.0
    lo, hi = int(k), min(int(k) + 1, len(ordered) - 1)
    return ordered[lo] + (ordered[hi] - ordered[lo]) * (k - lo)


def slope_per_min(samples: list[dict]) -> float | None:
    """Least-squares slope of RSS over time, MB per minute (flat memory: about 0)."""
    if len(samples) < 3:
        return None
    ts = [s["t_s"] for s in samples]
    rs = [s["rss_mb"] for s in samples]
    mt, mr = sum(ts) / len(ts), sum(rs) / len(rs)
    var = sum((x - mt) ** 2 for x in ts)
    return 60.0 * sum((x - mt) * (y - mr) for x, y in zip(ts, rs)) / var if var else None


def make_frames(args, peers, sim_bag):
    """Distinct views (ray cast once) to cycle, forth and back along the path."""
    scene = peers.Scene.make(num_views=args.distinct_views, width_px=args.width,
                             height_px=args.height, max_views=args.max_views)
    frames = []
    for view in scene.views:
        frames.append((view, scene.depth_msg(view), scene.camera_info_msg(view)))
    order = list(range(len(frames))) + list(range(len(frames) - 2, 0, -1))
    return scene, frames, order


def run(args) -> dict:
    import peers
    import sim_bag

    if not args.binary.exists():
        sys.exit(f"error: {args.binary} does not exist: run `cargo build --profile test --bins`")
    os.environ.update({"ROS_DOMAIN_ID": str(args.domain_id),
                       "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
                       "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp"})
    from dds_env import CYCLONE_LOOPBACK
    os.environ["CYCLONEDDS_URI"] = CYCLONE_LOOPBACK

    t0 = time.monotonic()
    scene, frames, order = make_frames(args, peers, sim_bag)
    print(f"rendered {len(frames)} views of {args.width}x{args.height} in "
          f"{time.monotonic() - t0:.1f} s", file=sys.stderr)
    ros = peers.RosPeer("load_peer")
    cyc = peers.CyclonePeer(args.domain_id)
    ros.subscribe_outputs("/floorplan_localizer")
    ros.floorplan.publish(scene.floorplan_msg())
    cyc.publish_static(scene.first_stamp, scene.static_transforms())
    params = pathlib.Path(f"/tmp/fpl_bench_load_{os.getpid()}.yaml")
    params.write_text(scene.params_yaml())
    log_path = pathlib.Path(f"/tmp/fpl_bench_load_{os.getpid()}.log")
    log = open(log_path, "w")
    node = subprocess.Popen(
        [str(args.binary), "--ros-args", "--params-file", str(params),
         "-p", f"matcher.backend:={args.matcher}", "-p", f"chunk.max_views:={args.max_views}",
         "-p", f"tracker.enabled:={'true' if args.tracker == 'on' else 'false'}",
         "-p", "chunk.max_time_span_s:=0.0"],
        stdout=log, stderr=subprocess.STDOUT)
    sampler = ProcSampler(node.pid)
    try:
        wait_for_node(ros, cyc, node, log_path)
        return drive(args, scene, frames, order, ros, cyc, node, sampler, peers)
    finally:
        if node.poll() is None:
            os.kill(node.pid, signal.SIGINT)
            try:
                node.wait(timeout=5)
            except subprocess.TimeoutExpired:
                os.kill(node.pid, signal.SIGKILL)
                node.wait()
        log.close()
        ros.close()


def wait_for_node(ros, cyc, node, log_path: pathlib.Path, timeout_s: float = 30.0) -> None:
    """Until the node is discovered and has the latched floorplan (it joined after it)."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        ros.spin(0.05)
        matched = ros.depth.get_subscription_count() > 0 and ros.poses_matched() > 0
        if matched and "floorplan from topic" in log_path.read_text(errors="replace"):
            time.sleep(1.0)  # let every reader/writer pair match
            return
        if node.poll() is not None:
            sys.exit(f"error: the node exited ({node.returncode}) before discovery")
    sys.exit(f"error: node not discovered, or no floorplan, in {timeout_s} s (log: {log_path})")


def drive(args, scene, frames, order, ros, cyc, node, sampler, peers) -> dict:
    import sim_bag

    period = 1.0 / args.rate
    total = int(round(args.seconds * args.rate))
    published: list[int] = []  # stamps (wall clock ns) of the published views
    start = time.monotonic()
    next_sample = start
    for k in range(total):
        due = start + k * period
        while time.monotonic() < due:
            ros.spin(min(0.002, max(0.0, due - time.monotonic())))
            cyc.poll()
        view, depth, info = frames[order[k % len(order)]]
        stamp = time.time_ns()
        stamped = sim_bag.View(stamp, view.map_from_base, view.map_from_optical, view.depth_m)
        cyc.publish_tf([scene.odom_transform(stamped)])
        t = peers.ros_time(stamp)
        depth.header.stamp = t
        info.header.stamp = t
        ros.info.publish(info)
        ros.depth.publish(depth)
        ros.truth.publish(peers.pose_stamped(stamp, "map", view.map_from_optical))
        published.append(stamp)
        cyc.poll()
        if time.monotonic() >= next_sample:
            sampler.sample(time.monotonic() - start)
            next_sample += 1.0
    publish_s = time.monotonic() - start
    expected_chunks = total // args.max_views
    drain_end = time.monotonic() + args.drain_seconds
    quiet_since, seen = time.monotonic(), len(cyc.alignments)
    while (time.monotonic() < drain_end and len(cyc.alignments) < expected_chunks
           and time.monotonic() - quiet_since < 5.0):  # 5 s without output: done
        ros.spin(0.05)
        cyc.poll()
        if len(cyc.alignments) != seen:
            quiet_since, seen = time.monotonic(), len(cyc.alignments)
        if time.monotonic() >= next_sample:
            sampler.sample(time.monotonic() - start)
            next_sample += 1.0
    ros.spin(0.2)
    cyc.poll()
    sampler.sample(time.monotonic() - start)
    return summarize(args, published, publish_s, ros, cyc, sampler, node)


def summarize(args, published, publish_s, ros, cyc, sampler, node) -> dict:
    import peers

    latencies_ms = [(recv - peers.stamp_ns(pose.header.stamp)) / 1e6
                    for pose, recv in zip(ros.poses.items, ros.poses.receive_ns)]
    # Every chunk's ~/alignment (published or not), as polled (every few ms): the chunk's
    # latency, where floorplan_pose only comes once the belief is sure.
    chunk_ms = [(recv - peers.stamp_ns(a.header.stamp)) / 1e6
                for a, recv in zip(cyc.alignments, cyc.alignment_receive_ns)]
    in_chunks = sum(a.num_views for a in cyc.alignments)
    last_chunked = max((peers.stamp_ns(a.header.stamp) for a in cyc.alignments), default=0)
    pending = sum(1 for s in published if s > last_chunked)
    statuses: dict[str, int] = {}
    for a in cyc.alignments:
        statuses[a.status] = statuses.get(a.status, 0) + 1
    load = [s for s in sampler.samples if s["t_s"] <= publish_s]
    rss = [s["rss_mb"] for s in load]
    cpu = [s["cpu_percent"] for s in load if s["cpu_percent"] is not None]
    second = load[len(load) // 2:]
    return {
        "config": {"seconds": args.seconds, "rate_hz": args.rate,
                   "image": f"{args.width}x{args.height} 16UC1",
                   "max_views": args.max_views, "matcher": args.matcher, "tracker": args.tracker,
                   "binary": str(args.binary)},
        "published_views": len(published),
        "publish_rate_hz": len(published) / publish_s if publish_s > 0 else None,
        "alignments": len(cyc.alignments),
        "alignment_status": statuses,
        "poses_received": len(ros.poses.items),
        "views_in_chunks": in_chunks,
        "views_pending_in_last_chunk": pending,
        "dropped_views": len(published) - in_chunks - pending,
        "latency_ms": {"p50": percentile(latencies_ms, 50), "p95": percentile(latencies_ms, 95),
                       "max": max(latencies_ms, default=None), "count": len(latencies_ms)},
        "chunk_latency_ms": {"p50": percentile(chunk_ms, 50), "p95": percentile(chunk_ms, 95),
                             "max": max(chunk_ms, default=None), "count": len(chunk_ms)},
        "cpu_percent": {"mean": sum(cpu) / len(cpu) if cpu else None,
                        "max": max(cpu, default=None)},
        "rss_mb": {"first": rss[0] if rss else None, "last": rss[-1] if rss else None,
                   "min_max_second_half": [min(r["rss_mb"] for r in second),
                                           max(r["rss_mb"] for r in second)] if second else None,
                   "hwm_at_half": second[0]["hwm_mb"] if second else None,
                   "hwm_at_end": sampler.samples[-1]["hwm_mb"] if sampler.samples else None,
                   "slope_second_half_mb_per_min": slope_per_min(second)},
        "node_alive_at_end": node.poll() is None,
        "samples": sampler.samples,
    }


def main() -> None:
    args = parse_args()
    ensure_loopback_namespace()
    result = run(args)
    text = json.dumps(result, indent=2)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + "\n")
    brief = {k: v for k, v in result.items() if k != "samples"}
    print(json.dumps(brief, indent=2))


if __name__ == "__main__":
    main()
