//! The examples of `examples/` do what their headers say.

use std::process::{Command, Stdio};
use std::time::Duration;
use zeronav::{assert_clean, example, launch_run, namespace, out_dir, report, root, Proc};

#[test]
fn the_minimal_base_example_drives_the_stack_to_a_goal() {
    let (ns, out) = (namespace("minimal-base"), out_dir("minimal-base"));
    let file = root().join("examples/minimal-base.toml");
    // a goal on the paper path's first leg: the example ticks in real time, 10 Hz
    let (code, stdout, stderr) = launch_run(&file.to_string_lossy(), &ns, &out, &["--goal", "9,6"]);
    assert_eq!(code, 0, "stdout {stdout}\nstderr {stderr}");
    let r = report(&out);
    assert_eq!(r["outcome"], "reached", "{r}");
    assert_eq!(r["processes"]["base"]["exits"], 0, "{r}");
    assert_clean(&ns);
}

#[test]
fn the_echo_example_prints_the_odometry_of_a_running_stack() {
    let ns = namespace("echo-example");
    let _base = Proc::start(
        "sim-base",
        &["--namespace", &ns, "--rate", "50", "--max-ticks", "2000"],
    );
    let out = Command::new(example("echo_odom"))
        .args(["--namespace", &ns, "--count", "5"])
        .stdin(Stdio::null())
        .output()
        .expect("running echo_odom");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let seqs: Vec<u64> = text
        .lines()
        .map(|l| {
            let seq = l.strip_prefix("seq ").and_then(|r| r.split(' ').next());
            seq.and_then(|s| s.parse().ok())
                .unwrap_or_else(|| panic!("not an odometry line: {l:?}"))
        })
        .collect();
    assert_eq!(seqs.len(), 5, "{text}");
    assert!(seqs.windows(2).all(|w| w[1] > w[0]), "{text}");
    // the base starts at the paper's start, standing still
    assert!(
        text.lines().all(|l| l.contains("x 3.000 y 3.000")),
        "{text}"
    );
    drop(_base);
    std::thread::sleep(Duration::from_millis(100));
}
