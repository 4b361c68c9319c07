//! A network namespace of its own with only loopback, for everything that starts DDS or
//! Zenoh in tests and benchmarks: no packet of theirs can reach another machine, whatever
//! address they pick. Loopback is brought up with multicast and a route for 224.0.0.0/4, so
//! DDS discovery works inside.

use std::ffi::OsStr;
use std::process::Command;

/// What runs inside before the program: loopback up, multicast on it, and routed to it.
const LOOPBACK_ONLY: &str = "ip link set lo up && ip link set lo multicast on && \
                             ip route add 224.0.0.0/4 dev lo && exec \"$@\"";

/// `program args...` in a new network namespace with only loopback (`unshare --net`; as
/// another user than root, in a user namespace too, where that user is root). Fails to start
/// with `unshare` or `ip`'s own error when the kernel refuses namespaces.
pub fn isolated<S: AsRef<OsStr>>(program: impl AsRef<OsStr>, args: &[S]) -> Command {
    let mut c = Command::new("unshare");
    // SAFETY: geteuid(2) cannot fail and touches no memory.
    if unsafe { libc::geteuid() } != 0 {
        c.arg("--map-root-user");
    }
    c.args(["--net", "--", "sh", "-c", LOOPBACK_ONLY, "netns"])
        .arg(program)
        .args(args);
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inside_only_loopback_is_up_with_a_multicast_route() {
        let out = isolated("sh", &["-c", "cat /proc/net/dev; ip route show table all"])
            .output()
            .expect("unshare and sh");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8_lossy(&out.stdout);
        let interfaces: Vec<&str> = text
            .lines()
            .skip(2)
            .take_while(|l| l.contains(':'))
            .filter_map(|l| l.split(':').next())
            .map(str::trim)
            .collect();
        assert_eq!(interfaces, ["lo"], "{text}");
        assert!(text.contains("224.0.0.0/4 dev lo"), "{text}");
    }
}
