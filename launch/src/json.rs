//! Messages as JSON objects (`topic echo --json`): the fields of the contract, in SI units,
//! with infinite ranges as `null`.

use serde_json::{json, Value};
use shared_types::messages::*;

/// A map as the summary `map-server --check --json` prints, plus `seq`, `stamp_ns` and
/// `map_id` (hex); the cells themselves are left out.
pub fn grid(header: &GridHeader, cells: &[i8]) -> Value {
    let counts = shared_types::grid::count_cells(cells);
    json!({
        "width": header.width,
        "height": header.height,
        "resolution": header.resolution,
        "origin": [header.origin.x, header.origin.y, header.origin.yaw],
        "occupied": counts.occupied,
        "free": counts.free,
        "unknown": counts.unknown,
        "map_id": format!("{:016x}", header.map_id),
        "seq": header.seq,
        "stamp_ns": header.stamp_ns,
    })
}

/// An odometry message.
pub fn odometry(o: &Odometry) -> Value {
    json!({
        "x": o.pose.x, "y": o.pose.y, "yaw": o.pose.yaw,
        "v": o.twist.v_x, "vy": o.twist.v_y, "w": o.twist.w,
        "sim_time_ns": o.sim_time_ns,
        "seq": o.seq, "stamp_ns": o.stamp_ns,
    })
}

/// A laser scan; `+inf` ranges (nothing hit) become `null`.
pub fn scan(h: &ScanHeader, ranges: &[f32]) -> Value {
    let ranges: Vec<Value> = ranges
        .iter()
        .map(|&r| if r.is_finite() { json!(r) } else { Value::Null })
        .collect();
    json!({
        "angle_min": h.angle_min,
        "angle_increment": h.angle_increment,
        "range_min": h.range_min,
        "range_max": h.range_max,
        "pose": [h.pose.x, h.pose.y, h.pose.yaw],
        "ranges": ranges,
        "seq": h.seq, "stamp_ns": h.stamp_ns,
    })
}

/// A plan with its points as `[x, y, yaw]`.
pub fn plan(h: &PlanHeader, poses: &[Pose2D]) -> Value {
    let status = PlanStatus::from_wire(h.status)
        .map(PlanStatus::name)
        .unwrap_or("?");
    let path: Vec<Value> = poses.iter().map(|p| json!([p.x, p.y, p.yaw])).collect();
    json!({
        "status": status,
        "goal_seq": h.goal_seq,
        "length_m": h.length_m,
        "raw_length_m": h.raw_length_m,
        "raw_count": h.raw_count,
        "path": path,
        "seq": h.seq, "stamp_ns": h.stamp_ns,
    })
}

/// The tracked obstacles, each as `{x, y, v_x, v_y, radius, tracked_s}`.
pub fn obstacles(h: &ObstaclesHeader, obstacles: &[TrackedObstacle]) -> Value {
    let list: Vec<Value> = obstacles
        .iter()
        .map(|o| json!({"x": o.x, "y": o.y, "v_x": o.v_x, "v_y": o.v_y, "radius": o.radius, "tracked_s": o.tracked_s}))
        .collect();
    json!({
        "scan_seq": h.scan_seq, "stamp_ns": h.stamp_ns, "sim_time_ns": h.sim_time_ns,
        "obstacles": list,
    })
}

/// A goal.
pub fn goal(g: &Goal) -> Value {
    json!({
        "x": g.pose.x, "y": g.pose.y, "yaw": g.pose.yaw, "use_yaw": g.use_yaw == 1,
        "seq": g.seq, "stamp_ns": g.stamp_ns,
    })
}

/// A velocity command with the stamps and weights it carries.
pub fn cmd_vel(c: &CmdVel) -> Value {
    let state = PlannerState::from_wire(c.state)
        .map(PlannerState::name)
        .unwrap_or("?");
    json!({
        "v": c.twist.v_x, "vy": c.twist.v_y, "w": c.twist.w,
        "state": state,
        "sub_target": c.sub_target,
        "plan_seq": c.plan_seq,
        "weights": {
            "alpha": c.weights.alpha, "beta": c.weights.beta,
            "gamma": c.weights.gamma, "smooth": c.weights.smooth,
        },
        "odom_seq": c.odom_seq,
        "odom_stamp_ns": c.odom_stamp_ns,
        "receive_stamp_ns": c.receive_stamp_ns,
        "send_stamp_ns": c.send_stamp_ns,
    })
}

/// A base's receipt of one command, with the loop's latency it gives [us].
pub fn cmd_receipt(r: &CmdReceipt) -> Value {
    let us = |ns: u64| ns as f64 * 1e-3;
    json!({
        "odom_seq": r.odom_seq,
        "odom_stamp_ns": r.odom_stamp_ns,
        "receive_stamp_ns": r.receive_stamp_ns,
        "send_stamp_ns": r.send_stamp_ns,
        "base_receive_stamp_ns": r.base_receive_stamp_ns,
        "latency_us": us(r.base_receive_stamp_ns.saturating_sub(r.odom_stamp_ns)),
    })
}

/// A status message.
pub fn status(s: &Status) -> Value {
    let process = ProcessKind::from_wire(s.process)
        .map(ProcessKind::name)
        .unwrap_or("?");
    let event = StatusEvent::from_wire(s.event)
        .map(StatusEvent::name)
        .unwrap_or("?");
    json!({
        "process": process, "pid": s.pid, "event": event, "code": s.code,
        "value": if s.value.is_finite() { json!(s.value) } else { Value::Null },
        "text": s.text(),
        "seq": s.seq, "stamp_ns": s.stamp_ns,
    })
}

fn latency(l: &LatencySummary) -> Value {
    json!({"count": l.count, "p50": l.p50 / 1000, "p90": l.p90 / 1000, "p99": l.p99 / 1000, "p999": l.p999 / 1000, "max": l.max / 1000})
}

/// A simulated base's ground truth (latencies in microseconds).
pub fn truth(t: &SimTruth) -> Value {
    let obstacles: Vec<Value> = t.obstacles[..(t.obstacle_count as usize).min(TRUTH_OBSTACLES)]
        .iter()
        .map(|p| json!([p.x, p.y]))
        .collect();
    let finite = |v: f64| if v.is_finite() { json!(v) } else { Value::Null };
    json!({
        "seq": t.seq,
        "sim_time_s": t.sim_time_ns as f64 * 1e-9,
        "x": t.pose.x, "y": t.pose.y, "yaw": t.pose.yaw,
        "v": t.twist.v_x, "w": t.twist.w,
        "driven_m": t.driven_m,
        "turning_deg": t.turning_rad.to_degrees(),
        "min_clearance_m": finite(t.min_clearance_m),
        "min_obstacle_gap_m": finite(t.min_obstacle_gap_m),
        "collisions": t.collisions,
        "rejected_commands": t.rejected_commands,
        "missed_deadlines": t.missed_deadlines,
        "stale_command_ticks": t.stale_command_ticks,
        "latency_us": latency(&t.latency),
        "odom_delivery_us": latency(&t.odom_delivery),
        "compute_us": latency(&t.compute),
        "cmd_delivery_us": latency(&t.cmd_delivery),
        "obstacles": obstacles,
        "planner_state": PlannerState::from_wire(t.planner_state).map(PlannerState::name),
        "run_digest": format!("{:016x}", t.run_digest),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn infinite_ranges_are_null() {
        let h = ScanHeader {
            count: 2,
            ..ScanHeader::default()
        };
        let v = scan(&h, &[1.5, f32::INFINITY]);
        assert_eq!(v["ranges"], json!([1.5, null]));
    }

    #[test]
    fn grid_summary_has_check_keys() {
        let h = GridHeader {
            width: 2,
            height: 1,
            resolution: 1.0,
            seq: 3,
            ..GridHeader::default()
        };
        let v = grid(&h, &[100, -1]);
        for k in [
            "width",
            "height",
            "resolution",
            "origin",
            "occupied",
            "free",
            "unknown",
            "seq",
            "stamp_ns",
        ] {
            assert!(v.get(k).is_some(), "{k}");
        }
        assert_eq!(v["occupied"], 1);
        assert_eq!(v["unknown"], 1);
    }
}
