"""A fake ROS 2 robot for zeronav's bridge, on Cyclone DDS (a different DDS implementation from
the bridge's RustDDS): a unicycle with a ray-cast laser on the map the bridge publishes, that
publishes nav_msgs/Odometry and sensor_msgs/LaserScan and follows geometry_msgs/Twist, and
checks that it never touches an obstacle. Its odometry may drift as a real wheel base's does
(scale errors and a yaw-rate bias); its own localization may then publish map -> odom on /tf
(exact, from the true pose, as a well-tuned AMCL would), and may stop doing so for a while;
otherwise it reads the bridge's map -> odom from /tf, and says where that puts it.

    peer.py scenario --launch BIN --launch-file F --namespace NS --out DIR --summary FILE [...]
        the robot, and `launch run F` beside it; a ROS node that joins late and reads /map;
        everything they saw, as JSON in FILE
    peer.py listen-map [--timeout S]
        waits for /map (transient local) and prints its size as JSON

Run inside a network namespace with only loopback (`launch netns -- ...`).
"""

import argparse
import json
import math
import subprocess
import sys
import threading
import time

import numpy as np
from cyclonedds.core import ReadCondition, SampleState, ViewState, InstanceState, WaitSet
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

import ros2_types as ros

# the robot: Table III's limits, the paper's radius
RADIUS = 0.2
ACC_V = 0.2
ACC_W = math.radians(50)
CMD_TIMEOUT = 0.5  # wall [s], as diff_drive_controller
# the laser: REP-117 readings, every NAN_EVERY-th beam an invalid reading
BEAMS = 360
RANGE_MIN = 0.05
RANGE_MAX = 12.0
NAN_EVERY = 37
# the robot's clock starts here [s] (its odometry stamps)
CLOCK_START = 1000.0


def yaw_quaternion(yaw):
    return ros.Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def compose(a, b):
    """Pose b given in the frame whose pose is a, in a's parent frame."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2])


def inverse(a):
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-(c * a[0] + s * a[1]), s * a[0] - c * a[1], -a[2])


class Grid:
    """The occupancy grid from /map: occupied is >= 50, and anything off the map."""

    def __init__(self, msg):
        self.res = msg.info.resolution
        self.w, self.h = msg.info.width, msg.info.height
        self.ox, self.oy = msg.info.origin.position.x, msg.info.origin.position.y
        cells = np.array(msg.data, dtype=np.int16).reshape(self.h, self.w)
        self.occupied = cells >= 50
        iy, ix = np.nonzero(self.occupied)
        self.centres = np.stack(
            [self.ox + (ix + 0.5) * self.res, self.oy + (iy + 0.5) * self.res], axis=1
        )

    def clearance(self, x, y):
        """Distance from (x, y) to the nearest occupied cell's edge [m]."""
        d = np.hypot(self.centres[:, 0] - x, self.centres[:, 1] - y).min()
        return float(d - self.res / 2)

    def ranges(self, x, y, yaw, angles):
        """Ray-cast ranges from (x, y) heading yaw, one per angle, to the first occupied cell's
        edge (exact: the cells each beam crosses in turn, Amanatides and Woo 1987); inf where
        nothing is hit within RANGE_MAX."""
        a = yaw + angles
        dx, dy = np.cos(a), np.sin(a)
        gx, gy = (x - self.ox) / self.res, (y - self.oy) / self.res  # in cells
        n = len(angles)
        ix = np.full(n, math.floor(gx), dtype=np.int64)
        iy = np.full(n, math.floor(gy), dtype=np.int64)
        step_x, step_y = np.where(dx > 0, 1, -1), np.where(dy > 0, 1, -1)
        with np.errstate(divide="ignore", invalid="ignore"):
            delta_x = np.where(dx != 0, np.abs(1.0 / dx), np.inf)
            delta_y = np.where(dy != 0, np.abs(1.0 / dy), np.inf)
            next_x = np.where(dx > 0, (ix + 1 - gx) / dx, np.where(dx < 0, (ix - gx) / dx, np.inf))
            next_y = np.where(dy > 0, (iy + 1 - gy) / dy, np.where(dy < 0, (iy - gy) / dy, np.inf))
        out = np.full(n, np.inf)
        done = np.zeros(n, dtype=bool)
        reach = RANGE_MAX / self.res
        for _ in range(int(2 * reach) + 4):
            across_x = next_x < next_y
            t = np.where(across_x, next_x, next_y)
            ix = np.where(across_x, ix + step_x, ix)
            iy = np.where(across_x, iy, iy + step_y)
            next_x = np.where(across_x, next_x + delta_x, next_x)
            next_y = np.where(across_x, next_y, next_y + delta_y)
            off = (ix < 0) | (iy < 0) | (ix >= self.w) | (iy >= self.h)
            hit = off.copy()
            hit[~off] = self.occupied[iy[~off], ix[~off]]
            new = hit & ~done & (t <= reach)
            out[new] = t[new] * self.res
            done |= hit | (t > reach)
            if done.all():
                break
        return out.astype(np.float32)


class Robot:
    """The fake robot; `run` ticks until `stop` is set."""

    def __init__(self, dp, args):
        self.args = args
        self.odom_w = DataWriter(dp, Topic(dp, ros.ros_topic("/odom"), ros.Odometry), qos=ros.reliable())
        self.scan_w = DataWriter(dp, Topic(dp, ros.ros_topic("/scan"), ros.LaserScan), qos=ros.sensor_data())
        self.cmd_type = ros.TwistStamped if args.twist_stamped else ros.Twist
        self.cmd_r = DataReader(dp, Topic(dp, ros.ros_topic("/cmd_vel"), self.cmd_type), qos=ros.reliable())
        self.map_r = DataReader(dp, Topic(dp, ros.ros_topic("/map"), ros.OccupancyGrid), qos=ros.latched())
        self.waitset = WaitSet(dp)
        self.waitset.attach(ReadCondition(self.cmd_r, SampleState.Any | ViewState.Any | InstanceState.Any))
        self.grid = None
        self.truth = tuple(args.start)
        self.map_to_odom = tuple(args.map_to_odom)
        # what the wheels report: the true start in the odom frame, then integrated with the
        # odometry's errors
        self.odom = compose(inverse(self.map_to_odom), self.truth)
        self.tf_w = self.tf_r = None
        tf_topic = Topic(dp, ros.ros_topic("/tf"), ros.TFMessage)
        if args.tf_rate > 0:
            self.tf_w = DataWriter(dp, tf_topic, qos=ros.reliable(100))
        else:
            # the bridge's map -> odom: where ROS tools see the robot
            self.tf_r = DataReader(dp, tf_topic, qos=ros.reliable(100))
        self.bridge_map_to_odom = None
        self.laser = (args.laser_x, 0.0, 0.0)
        self.summary = {
            "ticks": 0,
            "collisions": 0,
            "min_clearance_m": None,
            "commands": 0,
            "latency_ms": [],
            "pause": None,
            "tf_pause": None,
            "transforms_sent": 0,
            "error": None,
        }

    def wait_map(self, timeout):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for m in self.map_r.take(N=4):
                if isinstance(m, ros.OccupancyGrid):
                    self.grid = Grid(m)
            if self.grid is not None:
                return True
            time.sleep(0.05)
        return False

    def publish(self, t, v, w):
        stamp = ros.Time.of_seconds(CLOCK_START + t)
        lx, ly, lyaw = compose(self.truth, self.laser)
        angles = -math.pi + np.arange(BEAMS) * (2 * math.pi / BEAMS)
        ranges = self.grid.ranges(lx, ly, lyaw, angles)
        ranges[::NAN_EVERY] = np.nan
        self.scan_w.write(
            ros.LaserScan(
                header=ros.Header(stamp=stamp, frame_id="laser"),
                angle_min=-math.pi,
                angle_max=-math.pi + (BEAMS - 1) * (2 * math.pi / BEAMS),
                angle_increment=2 * math.pi / BEAMS,
                time_increment=0.0,
                scan_time=0.1,
                range_min=RANGE_MIN,
                range_max=RANGE_MAX,
                ranges=ranges.tolist(),
                intensities=[],
            )
        )
        ox, oy, oyaw = self.odom
        odom = ros.Odometry(
            header=ros.Header(stamp=stamp, frame_id="odom"),
            child_frame_id="base_link",
        )
        odom.pose.pose.position = ros.Point(x=ox, y=oy, z=0.0)
        odom.pose.pose.orientation = yaw_quaternion(oyaw)
        odom.twist.twist.linear = ros.Vector3(x=v, y=0.0, z=0.0)
        odom.twist.twist.angular = ros.Vector3(x=0.0, y=0.0, z=w)
        self.odom_w.write(odom)

    def publish_tf(self, t):
        """The robot's localization: map -> odom (from the true pose: what a localization
        that is right reports), with odom -> base_link beside it as a robot's /tf has it."""
        stamp = ros.Time.of_seconds(CLOCK_START + t)
        mx, my, myaw = compose(self.truth, inverse(self.odom))

        def stamped(parent, child, x, y, yaw):
            return ros.TransformStamped(
                header=ros.Header(stamp=stamp, frame_id=parent),
                child_frame_id=child,
                transform=ros.Transform(
                    translation=ros.Vector3(x=x, y=y, z=0.0), rotation=yaw_quaternion(yaw)
                ),
            )

        ox, oy, oyaw = self.odom
        self.tf_w.write(ros.TFMessage(transforms=[
            stamped("odom", "base_link", ox, oy, oyaw),
            stamped("map", "odom", mx, my, myaw),
        ]))
        self.summary["transforms_sent"] += 1

    def publish_bad(self, t):
        """What the bridge must refuse: an odometry message with a NaN position, and a scan
        whose beam count disagrees with its angles."""
        stamp = ros.Time.of_seconds(CLOCK_START + t)
        odom = ros.Odometry(header=ros.Header(stamp=stamp, frame_id="odom"), child_frame_id="base_link")
        odom.pose.pose.position = ros.Point(x=math.nan, y=0.0, z=0.0)
        self.odom_w.write(odom)
        self.scan_w.write(
            ros.LaserScan(
                header=ros.Header(stamp=stamp, frame_id="laser"),
                angle_min=-math.pi,
                angle_max=math.pi,
                angle_increment=2 * math.pi / BEAMS,
                range_min=RANGE_MIN,
                range_max=RANGE_MAX,
                ranges=[1.0] * (BEAMS // 2),
            )
        )
        self.summary["bad_sent"] = 2

    def commands(self, until):
        """The twists that arrive until `until` (wall, monotonic), with their arrival times."""
        got = []
        while True:
            for c in self.cmd_r.take(N=64):
                if isinstance(c, self.cmd_type):  # not a writer's disposal or unregistration
                    got.append((time.monotonic(), c.twist if self.args.twist_stamped else c))
            left = until - time.monotonic()
            if left <= 0:
                return got
            self.waitset.wait(duration(seconds=left))

    def pause(self, seconds):
        """No odometry, no scan for `seconds`: what commands come meanwhile."""
        started = time.monotonic()
        got = self.commands(started + seconds)
        rel = [(t - started, c.linear.x, c.angular.z) for t, c in got]
        zero_at = next((t for t, v, w in rel if v == 0.0 and w == 0.0), None)
        after_zero = [r for r in rel if zero_at is not None and r[0] > zero_at and (r[1] != 0.0 or r[2] != 0.0)]
        self.summary["pause"] = {
            "seconds": seconds,
            "at_tick": self.summary["ticks"],
            "commands": len(rel),
            "first_zero_s": zero_at,
            "nonzero_after_zero": len(after_zero),
        }

    def run(self, stop):
        try:
            self.drive(stop)
        except Exception as e:  # the summary says what went wrong
            self.summary["error"] = f"the robot failed: {e!r}"
        self.summary["final_pose"] = list(self.truth)
        # where the odometry alone would put the robot on the map, against the truth
        believed = compose(self.map_to_odom, self.odom)
        self.summary["odometry_error_m"] = math.hypot(believed[0] - self.truth[0], believed[1] - self.truth[1])
        # where the bridge's newest map -> odom on /tf puts it
        self.take_bridge_tf()
        if self.bridge_map_to_odom is not None:
            seen = compose(self.bridge_map_to_odom, self.odom)
            self.summary["tf_pose_error_m"] = math.hypot(seen[0] - self.truth[0], seen[1] - self.truth[1])

    def take_bridge_tf(self):
        if self.tf_r is None:
            return
        for m in self.tf_r.take(N=256):
            if not isinstance(m, ros.TFMessage):
                continue
            for t in m.transforms:
                if t.header.frame_id == "map" and t.child_frame_id == "odom":
                    q = t.transform.rotation
                    yaw = 2.0 * math.atan2(q.z, q.w)
                    self.bridge_map_to_odom = (t.transform.translation.x, t.transform.translation.y, yaw)

    def drive(self, stop):
        dt = 1.0 / self.args.rate
        period = dt / self.args.time_scale
        v = w = 0.0
        cmd, cmd_at = (0.0, 0.0), -math.inf
        t, next_tick = 0.0, time.monotonic()
        tf_every = max(1, round(self.args.rate / self.args.tf_rate)) if self.args.tf_rate > 0 else 0
        tf_pause = None  # (tick, wall time) the robot's localization fell silent
        tf_pause_commands = []
        v_scale, w_scale, bias = self.args.odometry_error
        while not stop.is_set():
            if self.args.pause_at_tick and self.summary["ticks"] == self.args.pause_at_tick and self.summary["pause"] is None:
                self.pause(self.args.pause_for)
                next_tick = time.monotonic()
                cmd_at = -math.inf
            if self.args.bad_at_tick and self.summary["ticks"] == self.args.bad_at_tick:
                self.publish_bad(t)
            ticks = self.summary["ticks"]
            if self.args.tf_pause_at_tick and ticks == self.args.tf_pause_at_tick and tf_pause is None:
                tf_pause = (ticks, time.monotonic())
            silent = tf_pause is not None and time.monotonic() - tf_pause[1] < self.args.tf_pause_for
            if tf_pause is not None and not silent and self.summary["tf_pause"] is None:
                zero = next((k for k, cv, cw in tf_pause_commands if cv == 0.0 and cw == 0.0), None)
                self.summary["tf_pause"] = {
                    "at_tick": tf_pause[0],
                    "commands": len(tf_pause_commands),
                    "first_zero_after_ticks": None if zero is None else zero - tf_pause[0],
                    "nonzero_after_zero": sum(
                        1 for k, cv, cw in tf_pause_commands if zero is not None and k > zero and (cv != 0.0 or cw != 0.0)
                    ),
                }
            if tf_every and ticks % tf_every == 0 and not silent:
                self.publish_tf(t)
            self.publish(t, v, w)
            sent = time.monotonic()
            self.take_bridge_tf()
            next_tick += period
            got = self.commands(next_tick)
            if got:
                self.summary["latency_ms"].append((got[0][0] - sent) * 1e3)
                self.summary["commands"] += len(got)
                cmd, cmd_at = (got[-1][1].linear.x, got[-1][1].angular.z), got[-1][0]
                if silent:
                    tf_pause_commands += [(ticks, c.linear.x, c.angular.z) for _, c in got]
            target = cmd if time.monotonic() - cmd_at <= CMD_TIMEOUT else (0.0, 0.0)
            v += max(-ACC_V * dt, min(ACC_V * dt, target[0] - v))
            w += max(-ACC_W * dt, min(ACC_W * dt, target[1] - w))
            x, y, yaw = self.truth
            self.truth = (x + v * math.cos(yaw) * dt, y + v * math.sin(yaw) * dt, yaw + w * dt)
            # the wheels' report of the same motion, with their errors
            ov, ow = v * v_scale, w * w_scale + bias
            x, y, yaw = self.odom
            self.odom = (x + ov * math.cos(yaw) * dt, y + ov * math.sin(yaw) * dt, yaw + ow * dt)
            t += dt
            self.summary["ticks"] += 1
            c = self.grid.clearance(self.truth[0], self.truth[1])
            if self.summary["min_clearance_m"] is None or c < self.summary["min_clearance_m"]:
                self.summary["min_clearance_m"] = c
            if c < RADIUS:
                self.summary["collisions"] += 1
        self.summary["robot_time_s"] = t


def percentile(values, p):
    if not values:
        return None
    s = sorted(values)
    return s[min(len(s) - 1, int(p / 100 * len(s)))]


def scenario(args):
    dp = DomainParticipant()
    robot = Robot(dp, args)
    launcher = subprocess.Popen(
        [args.launch, "run", args.launch_file, "--namespace", args.namespace, "--out", args.out, "--quiet"]
        + args.launch_args,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    summary = robot.summary
    if not robot.wait_map(60):
        launcher.terminate()
        out, err = launcher.communicate()
        summary["error"] = "no /map from the bridge within 60 s: " + err[-2000:]
        print(json.dumps(summary))
        return 1
    summary["map"] = {"width": robot.grid.w, "height": robot.grid.h, "resolution": robot.grid.res}
    stop = threading.Event()
    thread = threading.Thread(target=robot.run, args=(stop,), daemon=True)
    thread.start()
    # a ROS node that joins once the run is under way still gets the map (transient local)
    while thread.is_alive() and summary["ticks"] < 20 and launcher.poll() is None:
        time.sleep(0.05)
    late = subprocess.run(
        [sys.executable, __file__, "listen-map", "--timeout", "20"], capture_output=True, text=True
    )
    summary["late_map"] = json.loads(late.stdout) if late.returncode == 0 else {"error": late.stderr[-2000:]}
    try:
        out, err = launcher.communicate(timeout=args.timeout)
    except subprocess.TimeoutExpired:
        launcher.terminate()
        out, err = launcher.communicate()
        summary["error"] = f"the run took longer than {args.timeout} s"
    stop.set()
    thread.join()
    summary["launch_exit"] = launcher.returncode
    summary["launch_stderr"] = err[-4000:]
    lat = summary.pop("latency_ms")
    summary["latency_ms"] = {"p50": percentile(lat, 50), "p99": percentile(lat, 99), "count": len(lat)}
    gx, gy = args.goal
    summary["distance_to_goal_m"] = math.hypot(summary["final_pose"][0] - gx, summary["final_pose"][1] - gy)
    with open(args.summary, "w") as f:
        json.dump(summary, f, indent=1)
    return 0


def listen_map(args):
    dp = DomainParticipant()
    reader = DataReader(dp, Topic(dp, ros.ros_topic("/map"), ros.OccupancyGrid), qos=ros.latched())
    started = time.monotonic()
    deadline = started + args.timeout
    while time.monotonic() < deadline:
        for m in reader.take(N=4):
            if not isinstance(m, ros.OccupancyGrid):
                continue
            occupied = sum(1 for c in m.data if c >= 50)
            print(json.dumps({
                "width": m.info.width,
                "height": m.info.height,
                "resolution": m.info.resolution,
                "frame_id": m.header.frame_id,
                "cells": len(m.data),
                "occupied": occupied,
                "unknown": sum(1 for c in m.data if c < 0),
                "after_s": time.monotonic() - started,
            }))
            return 0
        time.sleep(0.05)
    print(f"no /map within {args.timeout} s", file=sys.stderr)
    return 1


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="mode", required=True)
    s = sub.add_parser("scenario")
    s.add_argument("--launch", required=True)
    s.add_argument("--launch-file", required=True)
    s.add_argument("--namespace", required=True)
    s.add_argument("--out", required=True)
    s.add_argument("--summary", required=True)
    s.add_argument("--start", type=float, nargs=3, default=[3.0, 3.0, 0.0])
    s.add_argument("--goal", type=float, nargs=2, default=[28.0, 20.0])
    s.add_argument("--map-to-odom", type=float, nargs=3, default=[0.0, 0.0, 0.0])
    s.add_argument("--laser-x", type=float, default=0.0)
    s.add_argument("--twist-stamped", action="store_true", help="take geometry_msgs/TwistStamped on /cmd_vel")
    s.add_argument("--rate", type=float, default=10.0, help="odometry rate on the robot's clock [Hz]")
    s.add_argument("--time-scale", type=float, default=4.0, help="the robot's clock runs this much faster than the wall's")
    s.add_argument("--pause-at-tick", type=int, default=0)
    s.add_argument("--pause-for", type=float, default=0.0, help="wall seconds without odometry")
    s.add_argument("--bad-at-tick", type=int, default=0, help="publish a NaN odometry and a scan of the wrong length before this tick")
    s.add_argument("--odometry-error", type=float, nargs=3, default=[1.0, 1.0, 0.0],
                   metavar=("V_SCALE", "W_SCALE", "YAW_RATE_BIAS"),
                   help="the odometry reports v * V_SCALE and w * W_SCALE + YAW_RATE_BIAS [rad/s]")
    s.add_argument("--tf-rate", type=float, default=0.0, help="map -> odom on /tf at this rate [Hz]; 0: none")
    s.add_argument("--tf-pause-at-tick", type=int, default=0)
    s.add_argument("--tf-pause-for", type=float, default=0.0, help="wall seconds without map -> odom")
    s.add_argument("--timeout", type=float, default=180.0)
    s.add_argument("launch_args", nargs="*")
    m = sub.add_parser("listen-map")
    m.add_argument("--timeout", type=float, default=20.0)
    args = p.parse_args()
    sys.exit(scenario(args) if args.mode == "scenario" else listen_map(args))


if __name__ == "__main__":
    main()
