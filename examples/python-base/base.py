#!/usr/bin/env python3
"""A zeronav base in Python, written from shared-types/README.md alone.

A unicycle with the acceleration limits of the paper's Table III, a 360-beam laser ray-cast
on a ROS map, the command timeout, and validation of every command. Each tick it publishes
the scan and the odometry (notifying each), waits for the command that answers them,
reports a receipt for every command it applies, and steps. Copy it for your own robot:
replace `Robot.step` and `Laser.scan` with your hardware.

    base.py --namespace NS --map MAP.yaml --start X,Y,YAW [--rate HZ] [--time-scale K]
"""

import argparse
import ctypes
import math
import os
import signal
import sys
import time

import iceoryx2 as iox2

# --- the contract's layouts (shared-types/README.md, "Layouts") -------------------------

# The version of the contract this base speaks (shared-types/CHANGELOG.md lists every one): it
# is in every type name, and the stack's event services carry it as an attribute.
CONTRACT_VERSION = 10
VERSION_KEY = iox2.AttributeKey.new("zeronav.contract")
CHANGELOG = "shared-types/CHANGELOG.md"


def message(name, fields):
    """A ctypes structure with the contract's type name."""
    return type(name, (ctypes.Structure,), {
        "_fields_": fields,
        "type_name": staticmethod(lambda: f"zeronav::v{CONTRACT_VERSION}::{name}"),
    })


U64, U32, F64, F32 = ctypes.c_uint64, ctypes.c_uint32, ctypes.c_double, ctypes.c_float
Pose2D = message("Pose2D", [("x", F64), ("y", F64), ("yaw", F64)])
Twist2D = message("Twist2D", [("v_x", F64), ("v_y", F64), ("w", F64)])
Odometry = message("Odometry", [("seq", U64), ("stamp_ns", U64), ("sim_time_ns", U64),
                                ("pose", Pose2D), ("twist", Twist2D)])
ScanHeader = message("ScanHeader", [("seq", U64), ("stamp_ns", U64), ("pose", Pose2D),
                                    ("angle_min", F32), ("angle_increment", F32),
                                    ("range_min", F32), ("range_max", F32),
                                    ("count", U32), ("_reserved", U32)])
CmdVel = message("CmdVel", [("twist", Twist2D), ("odom_seq", U64), ("odom_stamp_ns", U64),
                            ("receive_stamp_ns", U64), ("send_stamp_ns", U64),
                            ("weights", F32 * 4), ("state", U32), ("sub_target", U32),
                            ("plan_seq", U64)])
CmdReceipt = message("CmdReceipt", [("odom_seq", U64), ("odom_stamp_ns", U64),
                                    ("receive_stamp_ns", U64), ("send_stamp_ns", U64),
                                    ("base_receive_stamp_ns", U64)])
Status = message("Status", [("seq", U64), ("stamp_ns", U64), ("value", F64), ("pid", U32),
                            ("process", U32), ("event", U32), ("code", U32),
                            ("text", ctypes.c_char * 192), ("sim_time_ns", U64)])
for layout, size in [(Pose2D, 24), (Twist2D, 24), (Odometry, 72), (ScanHeader, 64),
                     (CmdVel, 88), (CmdReceipt, 40), (Status, 240)]:
    assert ctypes.sizeof(layout) == size, f"{layout.__name__}: {ctypes.sizeof(layout)} bytes"

BASE, READY, REJECTED = 4, 0, 3  # Status.process and Status.event values

# --- the robot: Table III's limits, ROS's command timeout -------------------------------
MAX_V, MAX_W = 1.0, math.radians(20.0)  # [m/s], [rad/s]
ACC_V, ACC_W = 0.2, math.radians(50.0)  # [m/s^2], [rad/s^2]
EMERGENCY_DECEL = 2.0  # [m/s^2] braking once commands stop
CMD_TIMEOUT = 0.5  # [s] of base time
BEAMS, RANGE_MIN, RANGE_MAX = 360, 0.05, 30.0  # [m]


def now_ns():
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC)


def approach(current, target, step):
    return current + max(-step, min(step, target - current))


class Robot:
    """A unicycle that follows its command through acceleration limits."""

    def __init__(self, x, y, yaw):
        self.x, self.y, self.yaw, self.v, self.w = x, y, yaw, 0.0, 0.0
        self.driven = 0.0

    def step(self, command, dt):
        """Advances dt [s] toward command (v, w), or brakes when it is None."""
        if command is None:
            self.v = approach(self.v, 0.0, EMERGENCY_DECEL * dt)
            self.w = approach(self.w, 0.0, max(ACC_W, EMERGENCY_DECEL) * dt)
        else:
            self.v = approach(self.v, command[0], ACC_V * dt)
            self.w = approach(self.w, command[1], ACC_W * dt)
        # the exact arc of constant (v, w) over dt
        if abs(self.w) < 1e-12:
            self.x += self.v * dt * math.cos(self.yaw)
            self.y += self.v * dt * math.sin(self.yaw)
        else:
            r = self.v / self.w
            self.x += r * (math.sin(self.yaw + self.w * dt) - math.sin(self.yaw))
            self.y -= r * (math.cos(self.yaw + self.w * dt) - math.cos(self.yaw))
        self.yaw = math.atan2(math.sin(self.yaw + self.w * dt), math.cos(self.yaw + self.w * dt))
        self.driven += abs(self.v) * dt


class Laser:
    """Beams cast through the occupied cells of a ROS map (map_server's YAML and P5 PGM)."""

    def __init__(self, yaml_path):
        meta = {}
        for line in open(yaml_path):
            key, _, value = line.partition("#")[0].partition(":")
            if value.strip():
                meta[key.strip()] = value.strip()
        self.resolution = float(meta["resolution"])
        self.origin = [float(v) for v in meta["origin"].strip("[]").split(",")][:2]
        negate, occupied = int(meta.get("negate", 0)), float(meta["occupied_thresh"])
        image = os.path.join(os.path.dirname(yaml_path), meta["image"])
        with open(image, "rb") as f:
            magic, width, height, maxval = f.readline().split()[0], None, None, None
            assert magic == b"P5", f"{image}: only binary PGM (P5) is read here"
            words = []
            while len(words) < 3:
                line = f.readline().split(b"#")[0]
                words += line.split()
            width, height, maxval = (int(w) for w in words)
            pixels = f.read(width * height)
        self.width, self.height = width, height
        # ROS's rule: p = (255 - value) / 255 (value / 255 when negated), occupied above thresh
        self.occupied = [
            [((p if negate else maxval - p) / maxval) > occupied
             for p in pixels[(height - 1 - row) * width:(height - row) * width]]
            for row in range(height)  # row 0 is the map's bottom (y = origin y)
        ]

    def cast(self, x, y, angle):
        """Distance to the first occupied cell along angle from (x, y), inf when none."""
        gx, gy = (x - self.origin[0]) / self.resolution, (y - self.origin[1]) / self.resolution
        dx, dy = math.cos(angle), math.sin(angle)
        col, row = int(math.floor(gx)), int(math.floor(gy))
        step_c, step_r = (1 if dx > 0 else -1), (1 if dy > 0 else -1)
        # distances (in cells) along the beam to the next column and row boundary
        t_c = ((col + (dx > 0) - gx) / dx) if dx else math.inf
        t_r = ((row + (dy > 0) - gy) / dy) if dy else math.inf
        dt_c, dt_r = (abs(1 / dx) if dx else math.inf), (abs(1 / dy) if dy else math.inf)
        t, limit = 0.0, RANGE_MAX / self.resolution
        while t <= limit:
            if not (0 <= col < self.width and 0 <= row < self.height):
                return math.inf
            if self.occupied[row][col]:
                return max(t * self.resolution, RANGE_MIN)
            if t_c < t_r:
                t, t_c, col = t_c, t_c + dt_c, col + step_c
            else:
                t, t_r, row = t_r, t_r + dt_r, row + step_r
        return math.inf

    def scan(self, robot):
        """The ranges of one scan, beam 0 straight ahead, counter-clockwise."""
        return [self.cast(robot.x, robot.y, robot.yaw + i * 2 * math.pi / BEAMS)
                for i in range(BEAMS)]


# --- the services (shared-types/README.md, "Services") ----------------------------------


class ContractMismatch(Exception):
    """The stack on this namespace speaks another version of the contract."""


def event_service(node, service_name):
    """A topic's event service, made with the contract's version (iceoryx2's open_or_create
    waits out another process making it); one that a base made without the version, or a
    process of another version, is opened as it is, and its attributes tell which."""
    def builder():
        return (node.service_builder(service_name).event().max_listeners(17)
                .max_notifiers(24).max_nodes(32))
    version = iox2.AttributeVerifier.new().require(
        VERSION_KEY, iox2.AttributeValue.new(str(CONTRACT_VERSION)))
    try:
        return builder().open_or_create_with_attributes(version)
    except Exception as e:  # noqa: BLE001 (the bindings raise one type for every reason)
        if "IncompatibleAttributes" not in str(e):
            raise
        return builder().open()


class Topic:
    """One topic: its publish-subscribe service and its event service, same name."""

    def __init__(self, node, namespace, name, payload, buffer, header=None):
        full_name = f"zeronav/{namespace}/{name}"
        service_name = iox2.ServiceName.new(full_name)
        # the event service first: it has no payload type, so it opens whatever version
        # made it, and says which
        self.event = event_service(node, service_name)
        theirs = [v.to_string() for v in self.event.attributes.key_values(VERSION_KEY)]
        if theirs and theirs != [str(CONTRACT_VERSION)]:
            raise ContractMismatch(
                f"{full_name} speaks contract v{theirs[0]}; this base speaks contract "
                f"v{CONTRACT_VERSION}: build both against the same contract ({CHANGELOG} "
                f"lists what changed between versions)")
        builder = node.service_builder(service_name).publish_subscribe(payload)
        if header is not None:
            builder = builder.user_header(header)
        try:
            self.service = (builder.history_size(0).subscriber_max_buffer_size(buffer)
                            .subscriber_max_borrowed_samples(4).max_publishers(8)
                            .max_subscribers(16).max_nodes(32).enable_safe_overflow(True)
                            .open_or_create())
        except Exception as e:
            if "IncompatibleTypes" not in str(e):
                raise
            raise ContractMismatch(
                f"{full_name} speaks another contract than this base's v{CONTRACT_VERSION} "
                f"(its type is not {(header or payload).type_name()}: a contract of v4 or "
                f"earlier, whose event services carry no version): build both against the "
                f"same contract ({CHANGELOG} lists what changed between versions)") from e

    def publisher(self, slice_len=None):
        builder = self.service.publisher_builder()
        if slice_len is not None:
            builder = builder.initial_max_slice_len(slice_len)
        return builder.create(), self.event.notifier_builder().create()

    def subscriber(self):
        return self.service.subscriber_builder().create(), self.event.listener_builder().create()


def send(publisher_notifier, value):
    publisher, notifier = publisher_notifier
    publisher.send_copy(value)
    notifier.notify()


def valid(c):
    """Why the command cannot be applied, or None: finite, within limits, no sideways."""
    t = c.twist
    if not all(math.isfinite(v) for v in (t.v_x, t.v_y, t.w)):
        return f"twist must be finite, got ({t.v_x}, {t.v_y}, {t.w})"
    if abs(t.v_x) > MAX_V + 1e-9 or abs(t.w) > MAX_W + 1e-9 or abs(t.v_y) > 1e-9:
        return f"twist ({t.v_x}, {t.v_y}, {t.w}) beyond the base's limits"
    return None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--namespace", required=True)
    parser.add_argument("--map", required=True, help="ROS map YAML the laser sees")
    parser.add_argument("--start", required=True, help="X,Y,YAW [m, m, rad]")
    parser.add_argument("--rate", type=float, default=10.0, help="ticks per base second")
    parser.add_argument("--time-scale", type=float, default=1.0,
                        help="base seconds per wall second")
    args = parser.parse_args()
    stop = []
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, lambda *_: stop.append(True))

    laser = Laser(args.map)
    robot = Robot(*(float(v) for v in args.start.split(",")))
    node = iox2.NodeBuilder.new().name(iox2.NodeName.new(f"python-base@{args.namespace}")) \
        .signal_handling_mode(iox2.SignalHandlingMode.Disabled).create(iox2.ServiceType.Ipc)
    topic = lambda *a, **k: Topic(node, args.namespace, *a, **k)  # noqa: E731
    try:
        scan_pub = topic("scan", iox2.Slice[F32], 1024, header=ScanHeader).publisher(BEAMS)
        odom_pub = topic("odom", Odometry, 1024).publisher()
        receipt_pub = topic("cmd_receipt", CmdReceipt, 1024).publisher()
        status_pub = topic("status", Status, 64).publisher()
        cmd_sub, cmd_wakeup = topic("cmd_vel", CmdVel, 1024).subscriber()
    except ContractMismatch as e:
        print(f"base.py: {e}", file=sys.stderr, flush=True)
        return 1
    status_seq, rejected = 0, 0

    def status(event, value, text):
        nonlocal status_seq
        status_seq += 1
        send(status_pub, Status(seq=status_seq, stamp_ns=now_ns(), value=value, pid=os.getpid(),
                                process=BASE, event=event, text=text.encode()[:191]))

    status(READY, 0.0, "python base")
    print(f"ready: {args.rate} Hz (x{args.time_scale}), start {args.start}", flush=True)

    dt = 1.0 / args.rate  # [base s] per tick
    period_ns = int(dt / args.time_scale * 1e9)  # [wall ns] per tick
    command, command_t = None, -math.inf  # newest valid (v, w) and its base time
    seq, next_tick = 0, now_ns()
    while not stop:
        base_t = seq * dt
        # 1. the scan, then the odometry of the same tick, each stamped just before sending
        ranges = laser.scan(robot)
        pose = Pose2D(robot.x, robot.y, robot.yaw)
        sample = scan_pub[0].loan_slice_uninit(BEAMS)
        payload = sample.payload()
        for i, r in enumerate(ranges):
            payload[i] = r
        sample.user_header()[0] = ScanHeader(
            seq=seq, stamp_ns=now_ns(), pose=pose, angle_min=0.0,
            angle_increment=2 * math.pi / BEAMS, range_min=RANGE_MIN, range_max=RANGE_MAX,
            count=BEAMS)
        sample.assume_init().send()
        scan_pub[1].notify()
        odom = Odometry(seq=seq, sim_time_ns=round(base_t * 1e9), pose=pose,
                        twist=Twist2D(robot.v, 0.0, robot.w))
        odom.stamp_ns = odom_stamp = now_ns()
        send(odom_pub, odom)
        # 2. commands until the one answering this odometry, or the next tick
        next_tick += period_ns
        answered = False
        while not answered and not stop:
            left = next_tick - now_ns()
            if left <= 0:
                break
            try:
                cmd_wakeup.timed_wait(iox2.Duration.from_nanos(left))
            except iox2.ListenerWaitError:
                # a signal (the launcher's SIGINT at the end of the run) interrupted the wait;
                # the handler has set `stop`, and the commands already there are still taken
                pass
            received = now_ns()
            while (s := cmd_sub.receive()) is not None:
                c = s.payload().contents
                why = valid(c)
                if why is not None:
                    rejected += 1
                    status(REJECTED, float(rejected), f"cmd_vel: {why}")
                    continue
                # 3. the newest valid command is applied; its receipt says when it came
                command, command_t = (c.twist.v_x, c.twist.w), base_t
                send(receipt_pub, CmdReceipt(c.odom_seq, c.odom_stamp_ns, c.receive_stamp_ns,
                                             c.send_stamp_ns, received))
                answered = answered or (c.odom_seq == seq and c.odom_stamp_ns == odom_stamp)
        # a command older than the timeout is ignored: the base brakes
        robot.step(command if base_t - command_t <= CMD_TIMEOUT + 1e-9 else None, dt)
        seq += 1
        left = next_tick - now_ns()
        if left > 0:
            time.sleep(left * 1e-9)
        elif -left > period_ns:
            next_tick = now_ns()  # far behind: do not catch up in a burst
    print(f"stopped after {seq} ticks ({seq * dt:.1f} s of base time): "
          f"driven {robot.driven:.3f} m, {rejected} commands refused", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
