//! Helpers for zeronav's end-to-end tests: finding the binaries, unique namespaces, child
//! processes that are always stopped and reaped, and watchdogs.
#![deny(missing_docs)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// How long a test lets a server's launcher (`--only server`) run in the foreground \[s\]: it
/// serves until the robot's launcher ends the run, and after a robot's launcher that failed
/// it would serve on forever (`timeout SERVER_LIMIT_S launch run ...`).
pub const SERVER_LIMIT_S: u32 = 240;

/// The workspace root (this package's manifest directory).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A file of the test data (`tests/data/...`).
pub fn data(rel: &str) -> PathBuf {
    root().join("tests/data").join(rel)
}

fn target_profile_dir() -> PathBuf {
    // The test binary lives in target/<profile>/deps/; the binaries in target/<profile>/.
    let exe = std::env::current_exe().expect("test executable path");
    exe.parent()
        .and_then(Path::parent)
        .expect("target/<profile>/deps")
        .to_path_buf()
}

/// The path of one of the stack's binaries, built once per test run.
///
/// Cargo only builds binaries of a test's own package, so the first call builds every binary
/// and example of the workspace with the same profile (a no-op when they are up to date).
pub fn bin(name: &str) -> PathBuf {
    static BUILT: OnceLock<()> = OnceLock::new();
    BUILT.get_or_init(|| {
        let dir = target_profile_dir();
        let release = dir.file_name().is_some_and(|n| n == "release");
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.current_dir(root())
            .args(["build", "--workspace", "--bins", "--examples", "--quiet"]);
        if release {
            cmd.arg("--release");
        }
        if let Some(target_dir) = dir.parent() {
            cmd.arg("--target-dir").arg(target_dir);
        }
        let status = cmd.status().expect("running cargo build for the binaries");
        assert!(
            status.success(),
            "cargo build --workspace --bins --examples failed"
        );
    });
    let path = target_profile_dir().join(name);
    assert!(
        path.exists(),
        "binary {} missing after build",
        path.display()
    );
    path
}

/// The path of one of the examples (`examples/NAME.rs`), built with the binaries.
pub fn example(name: &str) -> PathBuf {
    let launcher = bin("launch");
    let path = launcher.with_file_name("examples").join(name);
    assert!(
        path.exists(),
        "example {} missing after build",
        path.display()
    );
    path
}

/// A namespace no other test (or test run) uses: the test's name, the process id and a counter.
pub fn namespace(test: &str) -> String {
    static N: AtomicU32 = AtomicU32::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    let mut ns: String = test
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .take(40)
        .collect();
    ns.push_str(&format!("-{}-{n}", std::process::id()));
    ns
}

/// A child process that is stopped (SIGTERM, then SIGKILL) and reaped when dropped, so a
/// failing test leaves nothing behind.
pub struct Proc {
    /// The child.
    pub child: Child,
    name: String,
}

impl Proc {
    /// Starts `bin(name)` with `args`, stdout piped, stderr inherited.
    pub fn start(name: &str, args: &[&str]) -> Proc {
        let child = Command::new(bin(name))
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap_or_else(|e| panic!("starting {name}: {e}"));
        Proc {
            child,
            name: name.to_string(),
        }
    }

    /// Sends SIGINT and waits (up to `timeout`) for the exit status.
    pub fn interrupt(&mut self, timeout: Duration) -> std::process::ExitStatus {
        signal(self.child.id(), libc_sigint());
        self.wait_timeout(timeout)
            .unwrap_or_else(|| panic!("{} did not exit within {timeout:?} of SIGINT", self.name))
    }

    /// Waits up to `timeout` for the exit status.
    pub fn wait_timeout(&mut self, timeout: Duration) -> Option<std::process::ExitStatus> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(status) = self.child.try_wait().expect("try_wait") {
                return Some(status);
            }
            if Instant::now() >= deadline {
                return None;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            signal(self.child.id(), 15);
            if self.wait_timeout(Duration::from_secs(3)).is_none() {
                let _ = self.child.kill();
                let _ = self.child.wait();
            }
        }
    }
}

fn libc_sigint() -> i32 {
    2
}

/// Sends a signal by number (2 SIGINT, 9 SIGKILL, 15 SIGTERM) through `kill(1)`.
pub fn signal(pid: u32, sig: i32) {
    let _ = Command::new("kill")
        .arg(format!("-{sig}"))
        .arg(pid.to_string())
        .status();
}

/// Runs `bin(name)` with `args` to completion (with a watchdog) and returns
/// (exit code, stdout, stderr).
pub fn run(name: &str, args: &[&str], timeout: Duration) -> (i32, String, String) {
    run_with_path(name, args, None, timeout)
}

/// As [`run`], with `path_first` (when given) ahead of the rest of PATH.
pub fn run_with_path(
    name: &str,
    args: &[&str],
    path_first: Option<&Path>,
    timeout: Duration,
) -> (i32, String, String) {
    let mut command = Command::new(bin(name));
    if let Some(dir) = path_first {
        let rest = std::env::var_os("PATH").unwrap_or_default();
        let mut paths = vec![dir.to_path_buf()];
        paths.extend(std::env::split_paths(&rest));
        command.env("PATH", std::env::join_paths(paths).expect("PATH entries"));
    }
    let mut child = command
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("starting {name}: {e}"));
    let deadline = Instant::now() + timeout;
    loop {
        if child.try_wait().expect("try_wait").is_some() {
            break;
        }
        if Instant::now() >= deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{name} {args:?} did not finish within {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let out = child.wait_with_output().expect("output");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Live services of a namespace according to `topic list` (empty when all were cleaned up).
pub fn live_services(namespace: &str) -> Vec<String> {
    let (code, out, err) = run(
        "topic",
        &["list", "--namespace", namespace],
        Duration::from_secs(20),
    );
    assert_eq!(code, 0, "topic list failed: {err}");
    out.lines().map(str::to_string).collect()
}

/// A fresh output directory for one launcher run.
pub fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("zeronav-launch-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The path of a shipped launch file (`launch/NAME`).
pub fn launch_file(name: &str) -> String {
    root()
        .join("launch")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

/// The `report.json` a run wrote into `dir`.
pub fn report(dir: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("report.json")).expect("report.json");
    serde_json::from_str(&text).expect("report.json is JSON")
}

/// No process of the run is left, and no service of its namespace.
pub fn assert_clean(ns: &str) {
    let ps = std::process::Command::new("ps")
        .args(["-eo", "args"])
        .output()
        .unwrap();
    let ps = String::from_utf8_lossy(&ps.stdout);
    let left: Vec<&str> = ps
        .lines()
        .filter(|l| l.contains(&format!("--namespace {ns}")) && !l.contains("ps -eo"))
        .collect();
    assert!(left.is_empty(), "processes left behind: {left:?}");
    assert_eq!(
        live_services(ns),
        Vec::<String>::new(),
        "services left behind"
    );
}

/// `launch experiment robustness` with `pairs` pairs per map on depot and tb3_sandbox, drawn
/// with `seed`, and `extra` arguments, into a fresh directory named after `name`: its
/// `robustness.json`.
pub fn robustness(name: &str, pairs: usize, seed: u64, extra: &[&str]) -> serde_json::Value {
    let out = out_dir(name);
    let out_s = out.to_string_lossy().into_owned();
    let launch_dir = root().join("launch");
    let (depot, sandbox) = (
        data("ros-maps/depot/depot.yaml"),
        data("ros-maps/tb3_sandbox/tb3_sandbox.yaml"),
    );
    let (pairs, seed) = (pairs.to_string(), seed.to_string());
    let mut args = vec![
        "experiment",
        "robustness",
        "--pairs",
        &pairs,
        "--seed",
        &seed,
        "--out",
        &out_s,
        "--launch-dir",
        launch_dir.to_str().unwrap(),
        "--maps",
        depot.to_str().unwrap(),
        sandbox.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let (code, stdout, stderr) = run("launch", &args, Duration::from_secs(900));
    assert_eq!(code, 0, "stdout {stdout}\nstderr {stderr}");
    eprintln!("{stdout}");
    let text = std::fs::read_to_string(out.join("robustness.json")).expect("robustness.json");
    serde_json::from_str(&text).expect("robustness.json is JSON")
}

/// `launch run FILE --namespace NS --out DIR --quiet EXTRA...` to completion (with a watchdog):
/// (exit code, stdout, stderr).
pub fn launch_run(file: &str, ns: &str, out: &Path, extra: &[&str]) -> (i32, String, String) {
    let out = out.to_string_lossy();
    let mut args = vec!["run", file, "--namespace", ns, "--out", &out, "--quiet"];
    args.extend_from_slice(extra);
    run("launch", &args, Duration::from_secs(240))
}

/// A Python environment `target/python-NAME` with the pinned packages of `requirements`
/// installed, made on first use (and again when the requirements change); its `bin` folder.
/// Panics with what to install when Python 3 (with venv and pip) is missing.
pub fn python_env(name: &str, requirements: &Path) -> PathBuf {
    let target = target_profile_dir()
        .parent()
        .expect("target/<profile>")
        .to_path_buf();
    let venv = target.join(format!("python-{name}"));
    let wanted = std::fs::read_to_string(requirements)
        .unwrap_or_else(|e| panic!("{}: {e}", requirements.display()));
    // one test makes it; the others wait for it
    let lock = std::fs::File::create(target.join(format!("python-{name}.lock")))
        .expect("creating the venv's lock file");
    lock.lock().expect("locking the venv");
    let marker = venv.join("zeronav-requirements.txt");
    if std::fs::read_to_string(&marker).ok().as_deref() == Some(wanted.as_str()) {
        return venv.join("bin");
    }
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let made = Command::new(&python)
        .args(["-m", "venv", "--clear"])
        .arg(&venv)
        .status();
    assert!(
        made.is_ok_and(|s| s.success()),
        "this test needs Python 3 with venv and pip ({python} -m venv {} failed): install \
         python3 and python3-venv, or set PYTHON to an interpreter",
        venv.display()
    );
    let pip = Command::new(venv.join("bin/pip"))
        .args(["install", "--quiet", "--disable-pip-version-check", "-r"])
        .arg(requirements)
        .output()
        .expect("running pip");
    assert!(
        pip.status.success(),
        "pip install -r {} into {} failed:\n{}",
        requirements.display(),
        venv.display(),
        String::from_utf8_lossy(&pip.stderr)
    );
    std::fs::write(&marker, wanted).expect("writing the venv's marker");
    venv.join("bin")
}

/// Runs `script` with `sh` inside one loopback-only network namespace (`launch netns`), with
/// `env` set, and checks that it succeeded; returns its stdout.
pub fn in_netns(script: &str, env: &[(&str, PathBuf)]) -> String {
    let mut command = Command::new(bin("launch"));
    command.args(["netns", "--", "sh", "-c", script]);
    for (name, value) in env {
        command.env(name, value);
    }
    let output = command
        .stdin(std::process::Stdio::null())
        .output()
        .expect("launch netns");
    assert!(
        output.status.success(),
        "{script}: {}\n{}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}
