//! What a launch file may say, and the errors for what it may not.

use super::*;

const MINIMAL: &str = "map = \"paper\"\n[scenario]\nstart = [3.0, 3.0, 0.0]\ngoal = [28.0, 20.0]\n";

#[test]
fn the_robots_limits_are_the_bases_and_bound_the_local_planners() {
    let parse = |extra: &str| {
        LaunchFile::parse(&format!("{MINIMAL}{extra}"), Path::new("robot.toml"))
            .map_err(|e| e.to_string())
    };
    // a faster-turning robot: the base turns as fast, the planner may use it all
    let f = parse("[robot]\nmax_w = 0.7\nacc_v = 0.5\n[local_planner]\nmax_w = 0.7\n").unwrap();
    assert_eq!((f.base.max_w, f.base.acc_v), (0.7, 0.5));
    // or less
    let f = parse("[robot]\nmax_w = 0.7\n[local_planner]\nmax_w = 0.5\n").unwrap();
    assert_eq!((f.base.max_w, f.local_planner.max_w), (0.7, 0.5));
    // never more, refused naming both fields
    let err = parse("[local_planner]\nmax_w = 0.6\n").unwrap_err();
    assert!(
        err.contains("local_planner.max_w") && err.contains("robot.max_w 0.349"),
        "{err}"
    );
    let err = parse("[robot]\nacc_v = 0.1\n").unwrap_err();
    assert!(
        err.contains("local_planner.acc_v") && err.contains("robot.acc_v 0.1"),
        "{err}"
    );
    // limits in sim-base's table are the robot's, written in the wrong place
    let err = parse("[base]\nmax_w = 0.6\n").unwrap_err();
    assert!(
        err.contains("base.max_w") && err.contains("robot.max_w = 0.6"),
        "{err}"
    );
    let err = parse("[robot]\nmax_v = 0\n").unwrap_err();
    assert!(err.contains("robot.max_v"), "{err}");
}

#[test]
fn minimal_file_gets_the_defaults() {
    let f = LaunchFile::parse(MINIMAL, Path::new("m.toml")).unwrap();
    assert_eq!(f.clock, Clock::Realtime);
    assert_eq!(f.rate, 10.0);
    assert_eq!(f.processes.len(), 5);
    // the localizer is among the roles only when the file asks for it
    assert_eq!(f.localization, Localization::Odometry);
    assert!(!f.roles().any(|r| r == "localizer"));
    assert!(f.processes["base"].is_simulated());
    // robot radius 0.2, the local planner's margin 0.1 (0.03 at a crawl), the path margin 0.05
    let g = &f.global_planner;
    assert!((g.lethal_radius_m - 0.23).abs() < 1e-12);
    assert!((g.inflation_radius_m - 0.35).abs() < 1e-12);
    assert!((g.obstacle_layer.lethal_radius_m - 0.35).abs() < 1e-12);
    assert!((g.obstacle_layer.blocking_clearance_m - 0.3).abs() < 1e-12);
}

#[test]
fn unknown_keys_name_the_key_and_the_file() {
    let e = LaunchFile::parse(&format!("{MINIMAL}colour = 3\n"), Path::new("bad.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad.toml") && e.contains("colour"), "{e}");
    let e = LaunchFile::parse(
        &format!("{MINIMAL}[local_planner]\nalpah = 0.3\n"),
        Path::new("bad.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("alpah"), "{e}");
    let e = LaunchFile::parse(
        &format!("{MINIMAL}[processes.planner]\ncommand = \"x\"\n"),
        Path::new("bad.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("processes.planner"), "{e}");
}

#[test]
fn a_process_asks_for_cpus_and_a_real_time_priority_under_the_realtime_clock_only() {
    let text = format!(
        "{MINIMAL}[processes.base]\ncommand = \"sim-base\"\ncpus = [1]\nrealtime_priority = 20\n"
    );
    let f = LaunchFile::parse(&text, Path::new("rt.toml")).unwrap();
    let base = &f.processes["base"];
    assert_eq!(
        base.scheduling(Clock::Realtime).to_string(),
        "SCHED_FIFO 20, CPUs 1"
    );
    // a lockstep loop never sleeps: at a real-time priority it would starve the machine
    assert_eq!(
        base.scheduling(Clock::Lockstep).to_string(),
        "normal, CPUs 1"
    );
    assert!(f.processes["local-planner"]
        .scheduling(Clock::Realtime)
        .is_default());
    for (bad, field) in [
        (
            "realtime_priority = 100",
            "processes.base.realtime_priority",
        ),
        ("cpus = [4096]", "processes.base.cpus"),
    ] {
        let text = format!("{MINIMAL}[processes.base]\ncommand = \"sim-base\"\n{bad}\n");
        let e = LaunchFile::parse(&text, Path::new("rt.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(field), "{e}");
    }
}

/// A launch file split as split.toml is (planners of the map on `server`, the loop on
/// `robot`), with `domains` after it.
fn split_text(domains: &str) -> String {
    let mut text = MINIMAL.to_string();
    for (role, d) in [
        ("map-server", "server"),
        ("global-planner", "server"),
        ("local-planner", "robot"),
        ("base", "robot"),
    ] {
        text += &format!("[processes.{role}]\ndomain = \"{d}\"\n");
    }
    text + domains
}

#[test]
fn domains_are_checked_with_the_field_named() {
    let split = |domains: &str| split_text(domains);
    let good = "[domains.server]\nlisten = [\"tcp/127.0.0.1:7447\"]\n\
                [domains.robot]\nconnect = [\"tcp/127.0.0.1:7447\"]\n\
                max_rate_hz = { odom = 10.0 }\n";
    let f = LaunchFile::parse(&split(good), Path::new("split.toml")).unwrap();
    assert_eq!(f.base_domain(), Some("robot"));
    assert_eq!(f.domains["robot"].max_rates()["odom"], 10.0);
    assert_eq!(
        f.domains["server"].topics,
        CROSSING_BY_DEFAULT.map(String::from)
    );
    // by default the odometry crosses ten times a second, when it crosses
    assert_eq!(
        f.domains["server"].max_rates(),
        BTreeMap::from([("odom".to_string(), 10.0)])
    );
    let every = split(&good.replace("{ odom = 10.0 }", "{}"));
    let f = LaunchFile::parse(&every, Path::new("split.toml")).unwrap();
    assert!(f.domains["robot"].max_rates().is_empty());
    let no_odom = split(
        &format!("{good}topics = [\"map\"]\n").replace("max_rate_hz = { odom = 10.0 }\n", ""),
    );
    let f = LaunchFile::parse(&no_odom, Path::new("split.toml")).unwrap();
    assert!(f.domains["robot"].max_rates().is_empty());
    let server = "[domains.server]\nlisten = [\"tcp/127.0.0.1:7447\"]\n";
    for (robot, field, says) in [
        (
            "listen = [\"tcp/0.0.0.0:7447\"]",
            "domains.robot",
            "0.0.0.0",
        ),
        ("topics = []", "domains.robot.topics", "nothing would cross"),
        (
            "topics = [\"odometry\"]",
            "domains.robot.topics",
            "odometry",
        ),
        (
            "topics = [\"map\"]\nmax_rate_hz = { odom = 10.0 }",
            "domains.robot.max_rate_hz.odom",
            "does not cross",
        ),
        (
            "max_rate_hz = { status = 10.0 }",
            "domains.robot.max_rate_hz.status",
            "only a stream",
        ),
        (
            "max_rate_hz = { odom = 0.0 }",
            "domains.robot.max_rate_hz.odom",
            "> 0",
        ),
    ] {
        let connect = if robot.starts_with("listen") {
            ""
        } else {
            "connect = [\"tcp/127.0.0.1:7447\"]\n"
        };
        let text = split(&format!("{server}[domains.robot]\n{connect}{robot}\n"));
        let e = LaunchFile::parse(&text, Path::new("split.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(field) && e.contains(says), "{robot}: {e}");
    }
    // every process names a domain among [domains]
    let e = LaunchFile::parse(&split(server), Path::new("split.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("processes.") && e.contains("\"robot\" is not among"),
        "{e}"
    );
}

#[test]
fn a_tls_domain_needs_its_files_and_tls_endpoints_and_lets_in_what_others_publish() {
    let dir = std::env::temp_dir().join(format!("zeronav-lf-tls-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("certs")).unwrap();
    for f in [
        "ca.pem",
        "robot.pem",
        "robot.key",
        "server.pem",
        "server.key",
    ] {
        std::fs::write(dir.join("certs").join(f), "x").unwrap();
    }
    let split = |server: &str, robot: &str| {
        let text = split_text(&format!(
            "[domains.server]\n{server}\n[domains.robot]\n{robot}\n"
        ));
        LaunchFile::parse(&text, &dir.join("split.toml")).map_err(|e| e.to_string())
    };
    let tls = |host: &str| {
        format!(
            "tls = {{ ca = \"certs/ca.pem\", cert = \"certs/{host}.pem\", key = \"certs/{host}.key\" }}"
        )
    };
    let server = format!("listen = [\"tls/127.0.0.1:7448\"]\n{}", tls("server"));
    let robot = format!("connect = [\"tls/127.0.0.1:7448\"]\n{}", tls("robot"));
    let f = split(&server, &robot).unwrap();
    // the files are the launch file's neighbours
    let robot_tls = f.domains["robot"].tls.as_ref().unwrap();
    assert_eq!(robot_tls.ca, dir.join("certs/ca.pem"));
    assert_eq!(robot_tls.key, dir.join("certs/robot.key"));
    // what crosses into each: what the other side publishes (the goal from the base's launcher)
    assert_eq!(f.inbound("robot"), ["map", "plan", "status"]);
    assert_eq!(f.inbound("server"), ["goal", "status", "odom"]);
    assert!(f.domains["robot"].unauthenticated_off_loopback().is_empty());
    for (robot, field, says) in [
        (
            format!("connect = [\"tcp/127.0.0.1:7448\"]\n{}", tls("robot")),
            "domains.robot",
            "insecure = true",
        ),
        (
            "connect = [\"tcp/127.0.0.1:7448\"]\ninsecure = true".to_string(),
            "domains.robot.insecure",
            "beside tls",
        ),
        (
            "connect = [\"tls/127.0.0.1:7448\"]".to_string(),
            "domains.robot",
            "needs tls",
        ),
        (
            robot.replace("robot.pem", "nope.pem"),
            "domains.robot.tls.cert",
            "no such file",
        ),
        (
            format!("{robot}\ninbound = [\"cmd_vel\"]"),
            "domains.robot.inbound",
            "does not cross",
        ),
    ] {
        let e = split(&server, &robot).unwrap_err();
        assert!(e.contains(field) && e.contains(says), "{robot}: {e}");
    }
    // plain TCP beside TLS on purpose, and a given inbound list
    let insecure =
        format!("{robot}\nlisten = [\"tcp/10.0.0.5:7449\"]\ninsecure = true\ninbound = [\"map\"]");
    let f = split(&server, &insecure).unwrap();
    assert_eq!(f.inbound("robot"), ["map"]);
    assert_eq!(
        f.domains["robot"].unauthenticated_off_loopback(),
        ["tcp/10.0.0.5:7449"]
    );
    // a plain domain off loopback loads (and is warned of when its tunnel starts)
    let plain = split(
        "listen = [\"tcp/10.0.0.2:7447\"]",
        "connect = [\"tcp/10.0.0.2:7447\"]",
    )
    .unwrap();
    assert_eq!(
        plain.domains["server"].unauthenticated_off_loopback(),
        ["tcp/10.0.0.2:7447"]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn paper_toml_copies_the_defaults() {
    // paper.toml spells out the paper's parameters; they must be the code's defaults
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("paper.toml");
    let f = LaunchFile::load(&path).unwrap();
    let mut defaults = LaunchFile::parse(MINIMAL, Path::new("m.toml")).unwrap();
    defaults.apply_robot();
    assert_eq!(f.local_planner, defaults.local_planner);
    assert_eq!(f.global_planner, defaults.global_planner);
    assert_eq!(f.base, defaults.base);
    assert_eq!(f.robot, defaults.robot);
}

#[test]
fn the_documented_parameter_block_copies_the_defaults() {
    let doc = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/parameters.md");
    let section = std::fs::read_to_string(doc).unwrap();
    let start = section.find("```toml\n").expect("a TOML block") + "```toml\n".len();
    let block = &section[start..start + section[start..].find("```").unwrap()];
    let f = LaunchFile::parse(&format!("{MINIMAL}{block}"), Path::new("parameters.md"))
        .unwrap_or_else(|e| panic!("{e}"));
    let defaults = LaunchFile::parse(MINIMAL, Path::new("m.toml")).unwrap();
    assert_eq!(f.local_planner, defaults.local_planner);
    assert_eq!(f.global_planner, defaults.global_planner);
    assert_eq!(f.base, defaults.base);
    assert_eq!(f.robot, defaults.robot);
    assert_eq!(f.processes["local-planner"].realtime_priority, 10);
}

#[test]
fn the_documented_imperfect_base_block_parses_and_is_checked() {
    let doc = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/parameters.md");
    let text = std::fs::read_to_string(doc).unwrap();
    let opening = "```toml\n[base.odometry_error]";
    let section = &text[text.find(opening).expect("the block") + "```toml\n".len()..];
    let block = &section[..section.find("```").unwrap()];
    let f = LaunchFile::parse(&format!("{MINIMAL}{block}"), Path::new("parameters.md"))
        .unwrap_or_else(|e| panic!("{e}"));
    f.validate().unwrap();
    let e = f.base.odometry_error.expect("the odometry error");
    assert_eq!((e.v_scale, e.w_scale, e.yaw_rate_bias), (0.02, 0.05, 0.005));
    assert_eq!(f.laser.dropout_rate, 0.01);
    let bad = block.replace("w_scale = 0.05", "w_scale = 0.9");
    let err = LaunchFile::parse(&format!("{MINIMAL}{bad}"), Path::new("parameters.md"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("base.odometry_error.w_scale"), "{err}");
}

#[test]
fn shipped_launch_files_parse() {
    for name in [
        "paper.toml",
        "paper-dynamic.toml",
        "crowd.toml",
        "../examples/minimal-base.toml",
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(name);
        LaunchFile::load(&path).unwrap_or_else(|e| panic!("{e}"));
    }
}

#[test]
fn every_robot_profile_drives_every_shipped_launch_file_within_its_limits() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let profiles = ["turtlebot3_burger", "turtlebot3_waffle", "jackal"];
    for launch in [
        "paper.toml",
        "paper-dynamic.toml",
        "crowd.toml",
        "split.toml",
    ] {
        let file = dir.join(launch);
        for name in profiles {
            let path = LaunchFile::robot_profile_path(name, &file).unwrap();
            let f = LaunchFile::load(&file)
                .unwrap()
                .with_robot_profile(&path)
                .unwrap_or_else(|e| panic!("{launch} with {name}: {e}"));
            let (r, lp) = (&f.robot, &f.local_planner);
            // the robot's limits are the base's; the local planner's are at most them
            assert_eq!((f.base.max_v, f.base.max_w), (r.max_v, r.max_w), "{name}");
            assert!(lp.max_v <= r.max_v && lp.max_w <= r.max_w, "{name}");
            assert!(lp.acc_v <= r.acc_v && lp.acc_w <= r.acc_w, "{name}");
            // and its footprint everywhere: the local planner's and the base's, the global
            // planner lethal beyond the inscribed radius and costing beyond the circumscribed
            assert_eq!(lp.robot_radius, r.radius());
            assert_eq!(f.base.robot_radius, r.radius());
            assert_eq!(
                (&lp.footprint, &f.base.footprint),
                (&r.footprint, &r.footprint)
            );
            let footprint = r.footprint().unwrap();
            assert!(f.global_planner.lethal_radius_m > footprint.inscribed_radius());
            assert!(f.global_planner.inflation_radius_m > footprint.circumscribed_radius());
        }
    }
    let f = LaunchFile::load(&dir.join("paper.toml")).unwrap();
    let burger = f
        .clone()
        .with_robot_profile(&dir.join("robots/turtlebot3_burger.toml"))
        .unwrap();
    assert_eq!(burger.robot.max_v, 0.22);
    // the paper's 1 m/s lowered to the burger's 0.22; its yaw rate (20 deg/s) kept
    assert_eq!(burger.local_planner.max_v, 0.22);
    assert_eq!(burger.local_planner.max_w, f.local_planner.max_w);
    assert_eq!(burger.laser.range_max, 3.5);
    // the Jackal is a polygon, the burger a circle
    let jackal = f
        .with_robot_profile(&dir.join("robots/jackal.toml"))
        .unwrap();
    assert_eq!(jackal.robot.footprint.len(), 4);
    assert!((jackal.robot.radius() - 0.254f64.hypot(0.215)).abs() < 1e-12);
    assert!(burger.robot.footprint.is_empty() && burger.robot.radius() == 0.105);
}

#[test]
fn a_footprint_is_checked_at_load_and_not_given_with_a_radius() {
    let parse = |extra: &str| {
        LaunchFile::parse(&format!("{MINIMAL}{extra}"), Path::new("robot.toml"))
            .map_err(|e| e.to_string())
    };
    let both =
        "[robot]\nradius = 0.2\nfootprint = [[0.2, 0.1], [-0.2, 0.1], [-0.2, -0.1], [0.2, -0.1]]\n";
    let err = parse(both).unwrap_err();
    assert!(
        err.contains("robot.radius") && err.contains("not both"),
        "{err}"
    );
    let outside = "[robot]\nfootprint = [[1.0, 1.0], [2.0, 1.0], [2.0, 2.0]]\n";
    let err = parse(outside).unwrap_err();
    assert!(
        err.contains("robot.footprint") && err.contains("origin"),
        "{err}"
    );
    // a 0.4 x 0.2 m rectangle: lethal beyond its half width (as the DWA's discs cover it),
    // costed out to its corners plus the margins
    let f = parse("[robot]\nfootprint = [[0.2, 0.1], [-0.2, 0.1], [-0.2, -0.1], [0.2, -0.1]]\n")
        .unwrap();
    let g = &f.global_planner;
    let crawl = f.local_planner.min_safety_margin;
    let tolerance = f.local_planner.footprint_tolerance;
    assert!(
        g.lethal_radius_m > 0.1 + crawl && g.lethal_radius_m <= 0.1 + tolerance + crawl + 1e-12
    );
    let corner = 0.2f64.hypot(0.1);
    let full = corner + f.local_planner.safety_margin + f.robot.path_margin;
    assert!(
        (g.inflation_radius_m - full).abs() < 1e-12,
        "{}",
        g.inflation_radius_m
    );
}

#[test]
fn a_robot_profile_that_is_missing_or_wrong_is_refused_saying_why() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let e = LaunchFile::robot_profile_path("hal9000", &dir.join("paper.toml")).unwrap_err();
    assert!(
        e.contains("hal9000") && e.contains("jackal, turtlebot3_burger, turtlebot3_waffle"),
        "{e}"
    );
    let bad = std::env::temp_dir().join(format!("zeronav-profile-{}.toml", std::process::id()));
    let f = LaunchFile::load(&dir.join("paper.toml")).unwrap();
    std::fs::write(&bad, "[robot]\nradius = 0.2\nwheels = 4\n").unwrap();
    let e = f.clone().with_robot_profile(&bad).unwrap_err().to_string();
    assert!(e.contains("wheels"), "{e}");
    std::fs::write(&bad, "[robot]\nmax_v = -1.0\n").unwrap();
    let e = f.with_robot_profile(&bad).unwrap_err().to_string();
    assert!(e.contains("robot.max_v"), "{e}");
    let _ = std::fs::remove_file(&bad);
}

#[test]
fn a_ros2_robot_s_own_map_to_odom_goes_with_localization_by_the_base() {
    let parse = |localization: &str, map_to_odom: &str| {
        let text = format!(
            "localization = \"{localization}\"\n{MINIMAL}[processes.base]\n\
             command = \"ros2-bridge\"\nsimulated = false\n[ros2_bridge]\n\
             map_to_odom = {map_to_odom}\n"
        );
        LaunchFile::parse(&text, Path::new("ros2.toml")).map_err(|e| e.to_string())
    };
    assert_eq!(
        parse("base", "\"tf\"").unwrap().localization,
        Localization::Base
    );
    assert!(parse("localizer", "[1.0, 0.0, 0.0]").is_ok());
    // the robot's own transform beside the stack's localizer (or none): refused
    for other in ["localizer", "odometry"] {
        let err = parse(other, "\"tf\"").unwrap_err();
        assert!(
            err.contains("localization") && err.contains("map_to_odom = \"tf\""),
            "{err}"
        );
    }
    // a base said to localize itself whose bridge would publish no pose on the map
    let err = parse("base", "[0.0, 0.0, 0.0]").unwrap_err();
    assert!(err.contains("map_to_odom = \"tf\""), "{err}");
}

#[test]
fn a_run_s_saved_launch_file_with_a_robot_profile_loads_back_as_it_ran() {
    // the launcher copies the robot's limits into sim-base's table; the saved file carries
    // the copies and must still load (a rerun, `launch replay --check`), to the same file
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = dir.join("paper.toml");
    let profile = LaunchFile::robot_profile_path("jackal", &file).unwrap();
    let lf = LaunchFile::load(&file)
        .unwrap()
        .with_robot_profile(&profile)
        .unwrap();
    assert_eq!(lf.base.max_v, 2.0);
    let out = std::env::temp_dir().join(format!("zeronav-rerun-file-{}", std::process::id()));
    let files = lf.write_rerun(&out).unwrap();
    let back = LaunchFile::load(&files[0]);
    let _ = std::fs::remove_dir_all(&out);
    let back = back.unwrap();
    assert_eq!((&back.robot, &back.base), (&lf.robot, &lf.base));
    // a limit in the base's table that is neither the default nor the robot's is refused
    let err = LaunchFile::parse(
        &format!("{MINIMAL}[robot]\nmax_v = 2.0\n[base]\nmax_v = 1.5\n"),
        Path::new("x.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("base.max_v"), "{err}");
}
