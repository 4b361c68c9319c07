//! A split run whose tunnels speak mutual TLS (`launch/split-tls.toml`, certificates made by
//! `launch certs` into `out/certs`): it reaches the goal in one launcher and in two; peers
//! without a certificate of its CA, or speaking plain TCP, are refused and reported (Zenoh's
//! Python package, pinned, in a venv under `target/`); a peer with a valid certificate gets
//! nothing in that the launch file does not let in. Every run is inside `launch netns`.

use serde_json::Value;
use shared_types::ipc::{Domain, Node};
use shared_types::messages::{CmdVel, Odometry, PlanHeader, Pose2D};
use shared_types::topics::{CmdVelTopic, OdomTopic, PlanTopic};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;
use std::time::Duration;
use zeronav::*;

/// The hosts whose certificates the tests use: the two of split-tls.toml and a peer that
/// holds a valid certificate without being one of the run's.
const HOSTS: &str = "robot,server,rogue";

/// `out/certs` as split-tls.toml names it, made once with `launch certs` (by the first test
/// of any test process that needs it; the others wait, and find it made).
fn certs() -> PathBuf {
    static MADE: OnceLock<PathBuf> = OnceLock::new();
    MADE.get_or_init(|| {
        let dir = root().join("out/certs");
        std::fs::create_dir_all(&dir).unwrap();
        let lock = std::fs::File::create(dir.join(".lock")).unwrap();
        lock.lock().expect("locking out/certs");
        let have = |host: &str| dir.join(format!("{host}.pem")).exists();
        if !HOSTS.split(',').all(have) || !dir.join("ca.pem").exists() {
            let dir_arg = dir.to_string_lossy();
            let (code, out, err) = run(
                "launch",
                &["certs", &dir_arg, "--hosts", HOSTS],
                Duration::from_secs(30),
            );
            assert_eq!(code, 0, "launch certs: {out}{err}");
            assert!(
                out.contains("[domains.robot]") && out.contains("tls = {"),
                "{out}"
            );
        }
        dir
    })
    .clone()
}

/// A CA of its own and a certificate it signed, for a peer that is not ours.
fn foreign_certs() -> PathBuf {
    static MADE: OnceLock<PathBuf> = OnceLock::new();
    MADE.get_or_init(|| {
        let dir = out_dir("foreign-ca");
        let dir_arg = dir.to_string_lossy();
        let (code, out, err) = run(
            "launch",
            &["certs", &dir_arg, "--hosts", "intruder"],
            Duration::from_secs(30),
        );
        assert_eq!(code, 0, "launch certs: {out}{err}");
        dir
    })
    .clone()
}

/// Runs `script` with `sh` inside a loopback-only network namespace (`$LAUNCH` the launcher,
/// `$TUNNEL` the tunnel, `$PY` the venv's Python with Zenoh, `$INTRUDER` the intruder
/// script); its stdout.
fn in_namespace(script: &str) -> String {
    let python = python_env("zenoh", &root().join("tests/split/requirements.txt"));
    in_netns(
        script,
        &[
            ("LAUNCH", bin("launch")),
            ("TUNNEL", bin("zeronav-tunnel")),
            ("PY", python.join("python")),
            ("INTRUDER", root().join("tests/split/intruder.py")),
        ],
    )
}

/// The certificate names of the peers a domain's tunnel was linked to.
fn identities(report: &Value, domain: &str) -> Vec<String> {
    let tunnel = &report["domains"][domain]["tunnel"];
    assert_eq!(tunnel["authenticated"], true, "{tunnel:#}");
    tunnel["peers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            assert_eq!(p["authenticated"], true, "{p}");
            p["identity"].as_str().unwrap().to_string()
        })
        .collect()
}

/// What the intruder script printed: the peers it was linked to and the offers it saw.
fn intruder_saw(line: &str) -> (usize, usize) {
    let v: Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("{line:?}: {e}"));
    let n = |k: &str| v[k].as_array().unwrap().len();
    (n("peers"), n("offers"))
}

#[test]
fn over_mutual_tls_the_goal_is_reached_and_peers_without_our_ca_s_certificate_are_refused() {
    let (certs, foreign) = (certs(), foreign_certs());
    let (ns, out) = (namespace("split-tls"), out_dir("split-tls"));
    let said = out_dir("split-tls-intruders");
    std::fs::create_dir_all(&said).unwrap();
    let tls = "tls/127.0.0.1:7448";
    // three peers that are not ours try to join while the run goes on: one without a
    // certificate, one with another CA's, one speaking plain TCP to the TLS port; a fourth
    // with a certificate of our CA shows that the script sees a tunnel it may join
    let script = format!(
        "$LAUNCH run {file} --namespace {ns} --out {out} --quiet >/dev/null 2>&1 & L=$!; \
         sleep 2; \
         $PY $INTRUDER {tls} 3 --ca {c}/ca.pem > {d}/none.json & A=$!; \
         $PY $INTRUDER {tls} 3 --ca {c}/ca.pem --cert {f}/intruder.pem --key {f}/intruder.key \
           > {d}/foreign.json & B=$!; \
         $PY $INTRUDER tcp/127.0.0.1:7448 3 > {d}/plain.json & C=$!; \
         $PY $INTRUDER {tls} 3 --ca {c}/ca.pem --cert {c}/rogue.pem --key {c}/rogue.key \
           > {d}/ours.json & D=$!; \
         wait $A $B $C $D; wait $L; L=$?; \
         for f in none foreign plain ours; do cat {d}/$f.json; done; test $L = 0",
        file = launch_file("split-tls.toml"),
        out = out.display(),
        c = certs.display(),
        f = foreign.display(),
        d = said.display(),
    );
    let printed = in_namespace(&script);
    let lines: Vec<&str> = printed.lines().collect();
    assert_eq!(lines.len(), 4, "{printed}");
    for (what, line) in ["no certificate", "another CA's", "plain TCP"]
        .iter()
        .zip(&lines)
    {
        assert_eq!(
            intruder_saw(line),
            (0, 0),
            "the peer with {what} got in: {line}"
        );
    }
    let (peers, offers) = intruder_saw(lines[3]);
    assert!(
        peers >= 1 && offers >= 1,
        "a peer of our CA saw nothing: {}",
        lines[3]
    );

    let r = report(&out);
    assert_eq!(r["outcome"], "reached", "{r:#}");
    assert_eq!(identities(&r, "robot"), vec!["server"]);
    let server_peers = identities(&r, "server");
    assert!(
        server_peers.contains(&"robot".to_string()),
        "{server_peers:?}"
    );
    // each refused peer is a fault with its address and rustls's reason
    let faults = r["faults"].as_array().unwrap();
    let refused = |words: &str| {
        faults.iter().any(|f| {
            f["fault"] == "peer refused"
                && f["process"] == "tunnel:server"
                && f["address"].as_str().unwrap().starts_with("127.0.0.1:")
                && f["reason"].as_str().unwrap().contains(words)
        })
    };
    assert!(refused("no certificates"), "{faults:#?}");
    assert!(refused("invalid peer certificate"), "{faults:#?}");
    assert!(refused("corrupt message"), "{faults:#?}");
    // nothing of theirs came in: the goal the server received is the one the robot sent
    let tunnel = |d: &str| &r["domains"][d]["tunnel"];
    assert_eq!(
        tunnel("server")["topics"]["goal"]["received"]["messages"],
        tunnel("robot")["topics"]["goal"]["sent"]["messages"],
        "{r:#}"
    );
    assert_eq!(tunnel("server")["refused"], serde_json::json!({}));
    assert_eq!(r["rejected_messages"], 0);
}

#[test]
fn over_mutual_tls_two_launchers_with_only_reach_the_goal() {
    certs();
    let ns = namespace("split-tls-only");
    let (robot, server) = (out_dir("split-tls-robot"), out_dir("split-tls-server"));
    let file = launch_file("split-tls.toml");
    let script = format!(
        "$LAUNCH run {file} --only robot --namespace {ns} --out {r} --quiet --clock lockstep \
         >/dev/null 2>&1 & R=$!; sleep 2; \
         timeout {SERVER_LIMIT_S} $LAUNCH run {file} --only server --namespace {ns} --out {s} --quiet >/dev/null 2>&1; \
         S=$?; wait $R; R=$?; echo server=$S robot=$R; test $S = 0 -a $R = 0",
        r = robot.display(),
        s = server.display()
    );
    in_namespace(&script);
    let r = report(&robot);
    assert_eq!(r["outcome"], "reached", "{r:#}");
    assert_eq!(identities(&r, "robot"), vec!["server"]);
    let s = report(&server);
    assert_eq!(s["outcome"], "reached", "{s:#}");
    assert_eq!(identities(&s, "server"), vec!["robot"]);
    assert_eq!(s["faults"], serde_json::json!([]));
}

/// split-tls.toml with the robot's tunnel also listening on `tls/127.0.0.1:7449`, for a peer
/// that reaches it directly; the credentials' paths made absolute.
fn split_tls_with_the_robot_listening(dir: &Path, certs: &Path) -> PathBuf {
    let text = std::fs::read_to_string(launch_file("split-tls.toml"))
        .unwrap()
        .replace("../out/certs", &certs.to_string_lossy())
        .replace(
            "connect = [\"tls/127.0.0.1:7448\"]",
            "connect = [\"tls/127.0.0.1:7448\"]\nlisten = [\"tls/127.0.0.1:7449\"]",
        );
    assert!(text.contains("7449"), "{text}");
    std::fs::create_dir_all(dir).unwrap();
    let file = dir.join("split-tls-listening.toml");
    std::fs::write(&file, text).unwrap();
    file
}

#[test]
fn a_peer_with_a_valid_certificate_gets_nothing_in_that_does_not_cross_into_the_robot() {
    let certs = certs();
    let (ns, out) = (namespace("split-tls-rogue"), out_dir("split-tls-rogue"));
    let file = split_tls_with_the_robot_listening(&out_dir("split-tls-rogue-file"), &certs);
    // the rogue host's tunnel joins the robot's with a certificate of the run's CA and
    // carries, from a domain of its own, odometry (which crosses only out of the robot), a
    // plan with a NaN (which crosses into it) and commands (which do not cross at all)
    let script = format!(
        "$LAUNCH run {file} --namespace {ns} --out {out} --quiet >/dev/null 2>&1 & L=$!; \
         sleep 1; \
         $TUNNEL --namespace {ns} --domain rogue --connect tls/127.0.0.1:7449 --topic odom \
           --topic plan --topic cmd_vel --tls-ca {c}/ca.pem --tls-cert {c}/rogue.pem \
           --tls-key {c}/rogue.key >/dev/null 2>&1 & T=$!; \
         wait $L; L=$?; kill -INT $T; wait $T; test $L = 0",
        file = file.display(),
        out = out.display(),
        c = certs.display(),
    );
    // the rogue domain's messages, published here (shared memory needs no network) until the
    // run ends
    let done = AtomicBool::new(false);
    std::thread::scope(|s| {
        s.spawn(|| {
            let node = Node::in_domain(&Domain::named("rogue").unwrap(), &ns, "rogue").unwrap();
            let odom = node.publisher::<OdomTopic>().unwrap();
            let cmd = node.publisher::<CmdVelTopic>().unwrap();
            let plan = node.slice_publisher::<PlanTopic>(3).unwrap();
            let mut seq = 0;
            while !done.load(Ordering::Relaxed) {
                seq += 1;
                let mut o = Odometry {
                    seq,
                    ..Default::default()
                };
                o.pose = Pose2D::new(1.0, 20.0, 0.0);
                let _ = odom.send(o);
                let _ = cmd.send(CmdVel::default());
                let header = PlanHeader {
                    seq: 1_000_000 + seq,
                    count: 3,
                    raw_count: 3,
                    ..Default::default()
                };
                let poses = [
                    Pose2D::new(3.0, 3.0, 0.0),
                    Pose2D::new(f64::NAN, 4.0, 0.0),
                    Pose2D::new(5.0, 5.0, 0.0),
                ];
                let _ = plan.send_slice(header, &poses);
                std::thread::sleep(Duration::from_millis(50));
            }
        });
        in_namespace(&script);
        done.store(true, Ordering::Relaxed);
    });
    let r = report(&out);
    assert_eq!(r["outcome"], "reached", "{r:#}");
    assert_eq!(r["collisions"], 0, "{r:#}");
    let robot = &r["domains"]["robot"]["tunnel"];
    let peers = identities(&r, "robot");
    assert!(peers.contains(&"rogue".to_string()), "{peers:?}");
    // its odometry and its plan were counted and kept out, its commands never bridged
    let refused = |topic: &str| robot["refused"][topic]["messages"].as_u64().unwrap_or(0);
    assert!(refused("odom") >= 1, "{robot:#}");
    assert!(
        robot["refused"]["odom"]["last_reason"]
            .as_str()
            .unwrap()
            .contains("does not cross into"),
        "{robot:#}"
    );
    assert!(refused("plan") >= 1, "{robot:#}");
    assert!(
        robot["refused"]["plan"]["last_reason"]
            .as_str()
            .unwrap()
            .contains("finite"),
        "{robot:#}"
    );
    assert_eq!(
        robot["topics"]["odom"]["received"]["messages"], 0,
        "{robot:#}"
    );
    let offers = robot["refused_offers"].as_array().unwrap();
    assert!(
        offers
            .iter()
            .any(|o| o["topic"] == "cmd_vel" && o["identity"] == "rogue"),
        "{offers:?}"
    );
    // nothing of it reached the robot's processes: no message refused by them
    assert_eq!(r["rejected_messages"], 0, "{r:#}");
}

#[test]
fn the_tunnel_is_the_only_crate_of_the_workspace_that_links_the_tls_stack() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    for stack in ["rustls", "ring"] {
        let out = Command::new(&cargo)
            .current_dir(root())
            .args([
                "tree",
                "--offline",
                "--workspace",
                "-e",
                "normal",
                "--prefix",
                "none",
            ])
            .args(["-i", stack])
            .output()
            .expect("cargo tree");
        assert!(
            out.status.success(),
            "cargo tree -i {stack}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let ours = format!("({}/", root().display());
        let mut crates: Vec<String> = String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter(|l| l.contains(&ours) && !l.contains("/vendor/"))
            .filter_map(|l| l.split_whitespace().next().map(String::from))
            .collect();
        crates.sort();
        crates.dedup();
        assert_eq!(crates, ["tunnel"], "{stack} is linked by {crates:?}");
    }
}
