//! The localizer process: on each odometry tick the newest scan goes into the filter; after
//! each update the estimate goes out on `localization` (with the map -> odom transform every
//! consumer corrects its odometry with) and the particles on `particles`.

use anyhow::Context;
use localizer::{Localizer, LocalizerConfig, Step};
use shared_types::cli::RejectionReport;
use shared_types::clock::monotonic_ns;
use shared_types::geometry::ScanGeometry;
use shared_types::grid::OccupancyGrid;
use shared_types::ipc::{Node, Publisher, SlicePublisher};
use shared_types::messages::*;
use shared_types::topics::*;
use std::time::{Duration, Instant};

/// Without odometry, how often the loop still looks at the map and the initial pose.
const IDLE_WAKE: Duration = Duration::from_millis(200);
/// How long a tick's work waits for the tick's command before it starts anyway (a stack
/// whose local planner is not up, or not ours).
const YIELD_MAX: Duration = Duration::from_millis(50);

/// Waits until the command answering odometry `seq` is out (at most [`YIELD_MAX`]): the
/// estimate is not on the control loop's path (every consumer applies the newest it has), so
/// on a machine of two cores its work starts once the loop's tick is done rather than taking
/// a core from the base that is waking for the command.
fn yield_to_the_control_loop(
    cmd_sub: &shared_types::ipc::Subscriber<CmdVelTopic>,
    seq: u64,
) -> anyhow::Result<()> {
    let deadline = Instant::now() + YIELD_MAX;
    loop {
        while let Some(c) = cmd_sub.receive()? {
            if c.odom_seq >= seq {
                return Ok(());
            }
        }
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() || Node::termination_requested() {
            return Ok(());
        }
        match cmd_sub.wait(left)? {
            Some(c) if c.odom_seq >= seq => return Ok(()),
            _ => {}
        }
    }
}

/// Where the filter starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    /// Around a pose, with the configured initial spread.
    At(Pose2D),
    /// Anywhere on the free map (global localization).
    Anywhere,
}

/// The filter and what the process keeps about it.
struct Filter {
    localizer: Localizer,
    map_id: u64,
    /// The seq of the last scan taken into the filter.
    last_scan: Option<u64>,
    /// The seq of the next estimate.
    next_seq: u64,
}

/// Runs until SIGINT/SIGTERM.
/// With `every_tick`, every scan taken is answered on `localization` (the estimate as it
/// stands when the filter did not update): what a lockstep base waits for.
pub fn run(
    namespace: &str,
    config: LocalizerConfig,
    start: Start,
    every_tick: bool,
) -> anyhow::Result<()> {
    let node = Node::new(namespace, "localizer").context("starting localizer")?;
    let map_sub = node.slice_subscriber::<MapTopic>()?;
    let scan_sub = node.slice_subscriber::<ScanTopic>()?;
    let odom_sub = node.subscriber::<OdomTopic>()?;
    let initial_sub = node.subscriber::<InitialPoseTopic>()?;
    let cmd_sub = node.subscriber::<CmdVelTopic>()?;
    // the scan and an initial pose are taken when the odometry comes (the map too, once
    // there is one)
    scan_sub.never_notify();
    initial_sub.never_notify();
    let estimate_pub = node.publisher::<LocalizationTopic>()?;
    let particles_pub = node.slice_publisher::<ParticlesTopic>(config.max_particles)?;
    let status_pub = node.publisher::<StatusTopic>()?;
    let mut rejections = RejectionReport::new(ProcessKind::Localizer);
    let mut filter: Option<Filter> = None;
    let mut start = start;
    // ready once the filter is on the map: the base starts after, and its first tick is
    // answered as every other
    tracing::info!("waiting for the map on zeronav/{namespace}/map");
    while filter.is_none() {
        if Node::termination_requested() {
            return Ok(());
        }
        if let Some(m) = map_sub.wait(IDLE_WAKE)? {
            take_map(
                m.user_header(),
                m.payload(),
                &mut filter,
                &config,
                &mut start,
            )?;
        }
    }
    map_sub.never_notify();
    status_pub.send(Status::new(
        ProcessKind::Localizer,
        StatusEvent::Ready,
        "on the map, waiting for odom and scan",
    ))?;
    tracing::info!("ready on zeronav/{namespace}");
    while !Node::termination_requested() {
        let odom = odom_sub.wait(IDLE_WAKE)?.map(|o| *o);
        if let Some(m) = map_sub.latest()? {
            take_map(
                m.user_header(),
                m.payload(),
                &mut filter,
                &config,
                &mut start,
            )?;
        }
        while let Some(p) = initial_sub.receive()? {
            let pose = p.pose;
            drop(p);
            take_initial_pose(filter.as_mut(), pose, &status_pub)?;
        }
        rejections.check("map", &map_sub, &status_pub);
        rejections.check("scan", &scan_sub, &status_pub);
        rejections.check("odom", &odom_sub, &status_pub);
        rejections.check("initial_pose", &initial_sub, &status_pub);
        let (Some(f), Some(odom)) = (filter.as_mut(), odom) else {
            continue;
        };
        yield_to_the_control_loop(&cmd_sub, odom.seq)?;
        let Some(scan) = scan_sub.latest()? else {
            continue;
        };
        let h = *scan.user_header();
        // (a restarted base counts its ticks from 0 again: only the same scan is skipped)
        if f.last_scan == Some(h.seq) {
            continue;
        }
        f.last_scan = Some(h.seq);
        let was = f.localizer.state();
        let began = Instant::now();
        let time_s = odom.sim_time_ns as f64 * 1e-9;
        let step = f.localizer.step(
            h.pose,
            time_s,
            &ScanGeometry::from_header(&h),
            scan.payload(),
        );
        drop(scan);
        let updated = step == Step::Updated;
        if step == Step::Unchanged && !every_tick {
            continue;
        }
        let update_ns = if updated {
            began.elapsed().as_nanos() as u64
        } else {
            0
        };
        publish(
            f,
            &h,
            odom.sim_time_ns,
            update_ns,
            updated,
            &estimate_pub,
            &particles_pub,
        )?;
        if !updated {
            continue;
        }
        let now = f.localizer.state();
        if now != was {
            let (std_m, _) = f.localizer.spread();
            let why = format!(
                "{} -> {}: position spread {std_m:.2} m",
                was.name(),
                now.name()
            );
            match now {
                LocalizationState::Lost => tracing::warn!("{why}"),
                _ => tracing::info!("{why}"),
            }
            let mut st = Status::new(ProcessKind::Localizer, StatusEvent::Localization, &why)
                .at(odom.sim_time_ns);
            st.code = now as u32;
            st.value = std_m;
            status_pub.send(st)?;
        }
    }
    let _ = status_pub.send(Status::new(
        ProcessKind::Localizer,
        StatusEvent::Stopping,
        "signal",
    ));
    Ok(())
}

/// A localizer on `grid` from `start`; a start off the map or in an obstacle is refused with
/// the nearest free cell.
fn new_localizer(
    grid: &OccupancyGrid,
    config: &LocalizerConfig,
    start: Start,
) -> anyhow::Result<Localizer> {
    let spread = [
        config.initial_std_xy,
        config.initial_std_xy,
        config.initial_std_yaw,
    ];
    let at = match start {
        Start::At(pose) => Some((pose, spread)),
        Start::Anywhere => None,
    };
    let localizer = Localizer::new(grid, config.clone(), at);
    if let Start::At(pose) = start {
        if let Err(nearest) = localizer.check_pose(pose) {
            anyhow::bail!("{}", refused_pose(pose, nearest));
        }
    }
    Ok(localizer)
}

/// Why a pose was refused, naming the nearest free cell.
fn refused_pose(pose: Pose2D, nearest: Option<(f64, f64)>) -> String {
    match nearest {
        Some((x, y)) => format!(
            "the pose ({:.2}, {:.2}) is not in a free cell of the map; the nearest free cell is \
             at ({x:.2}, {y:.2})",
            pose.x, pose.y
        ),
        None => format!(
            "the pose ({:.2}, {:.2}) is not in a free cell of the map, which has none",
            pose.x, pose.y
        ),
    }
}

/// Starts the filter over around an initial pose given by hand, or refuses it on `status`.
fn take_initial_pose(
    filter: Option<&mut Filter>,
    pose: Pose2D,
    status: &Publisher<StatusTopic>,
) -> anyhow::Result<()> {
    let Some(f) = filter else {
        tracing::warn!("initial pose before the map: ignored");
        return Ok(());
    };
    match f.localizer.check_pose(pose) {
        Ok(()) => {
            tracing::info!(
                "initial pose ({:.2}, {:.2}, {:.2}): starting over",
                pose.x,
                pose.y,
                pose.yaw
            );
            f.localizer.start_over_at(pose);
            f.last_scan = None;
        }
        Err(nearest) => {
            let why = format!("initial pose refused: {}", refused_pose(pose, nearest));
            tracing::warn!("{why}");
            status.send(Status::new(
                ProcessKind::Localizer,
                StatusEvent::Error,
                &why,
            ))?;
        }
    }
    Ok(())
}

/// Publishes the estimate of the update on scan `h`, and the particles when anyone looks.
fn publish(
    f: &mut Filter,
    h: &ScanHeader,
    sim_time_ns: u64,
    update_ns: u64,
    updated: bool,
    estimate_pub: &Publisher<LocalizationTopic>,
    particles_pub: &SlicePublisher<ParticlesTopic>,
) -> anyhow::Result<()> {
    let l = &f.localizer;
    let Some(map_to_odom) = l.map_to_odom() else {
        return Ok(());
    };
    let e = l.estimate();
    let seq = f.next_seq;
    f.next_seq += 1;
    // (an acknowledgement carries the estimate of the last update)
    let mut covariance = [0.0; 9];
    for (i, c) in covariance.iter_mut().enumerate() {
        *c = e.covariance[(i / 3, i % 3)];
    }
    estimate_pub.send(PoseEstimate {
        seq,
        stamp_ns: monotonic_ns(),
        odom_seq: h.seq,
        sim_time_ns,
        update_ns,
        map_to_odom,
        pose: e.pose,
        covariance,
        particles: l.particles().len() as u32,
        state: l.state() as u32,
        updated: updated as u32,
        _reserved: 0,
    })?;
    if updated && particles_pub.has_subscribers() {
        let particles = l.particles();
        particles_pub.send_with(particles.len(), |header, out| {
            *header = ParticlesHeader {
                seq,
                stamp_ns: monotonic_ns(),
                count: particles.len() as u32,
                _reserved: 0,
            };
            for (o, p) in out.iter_mut().zip(particles) {
                o.write(p.pose);
            }
        })?;
    }
    Ok(())
}

/// Takes a map when it is new (another `map_id`): a filter on it, started where the robot
/// was believed to be on the last one (or at `start` on the first).
fn take_map(
    header: &GridHeader,
    cells: &[i8],
    filter: &mut Option<Filter>,
    config: &LocalizerConfig,
    start: &mut Start,
) -> anyhow::Result<()> {
    if filter.as_ref().is_some_and(|f| f.map_id == header.map_id) {
        return Ok(());
    }
    let grid = OccupancyGrid::from_wire(header, cells);
    if let Some(f) = filter.as_ref() {
        *start = Start::At(f.localizer.estimate().pose);
    }
    let next_seq = filter.as_ref().map_or(1, |f| f.next_seq);
    *filter = Some(Filter {
        localizer: new_localizer(&grid, config, *start)?,
        map_id: header.map_id,
        last_scan: None,
        next_seq,
    });
    tracing::info!(
        "map {:016x}: likelihood field ready; {}",
        header.map_id,
        match *start {
            Start::At(p) => format!("starting at ({:.2}, {:.2}, {:.2})", p.x, p.y, p.yaw),
            Start::Anywhere => "starting anywhere on the map".to_string(),
        }
    );
    Ok(())
}
