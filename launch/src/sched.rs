//! How a process is scheduled: the CPUs it may run on and a real-time (SCHED_FIFO) priority.
//!
//! On a two-core machine the control loop's base and local planner share the CPUs with the
//! other processes, the launcher and the kernel's own work. An ordinary process that polls
//! with `sched_yield` hands its CPU to whatever else is runnable there, for up to a scheduler
//! slice; then an odometry message waits that long to be seen. Given a FIFO priority, no
//! ordinary task can take the CPU from the loop, and pinning the two ends to different CPUs
//! keeps them from queueing behind each other. This is what ros2_control does for its
//! control thread. Both are asked for in the launch file, per process.

use std::os::unix::process::CommandExt;
use std::process::Command;

/// The scheduling a process is started with.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Scheduling {
    /// CPUs it may run on; empty: any.
    pub cpus: Vec<usize>,
    /// SCHED_FIFO priority (1-99); 0: the normal scheduler.
    pub fifo_priority: u8,
}

impl Scheduling {
    /// The normal scheduler on any CPU.
    pub fn is_default(&self) -> bool {
        self.cpus.is_empty() && self.fifo_priority == 0
    }

    /// The same CPUs under the normal scheduler.
    pub fn without_priority(&self) -> Scheduling {
        Scheduling {
            cpus: self.cpus.clone(),
            fifo_priority: 0,
        }
    }

    /// Makes `command`'s child apply this before it runs the program, so every thread the
    /// program starts inherits it. What the program forks goes back to the normal scheduler
    /// (SCHED_RESET_ON_FORK). If the kernel refuses (no CAP_SYS_NICE or RLIMIT_RTPRIO, a CPU
    /// that does not exist), the spawn fails with its error.
    pub fn apply_in_child(&self, command: &mut Command) {
        if self.is_default() {
            return;
        }
        // prepared here: the hook runs between fork and exec, where it must not allocate
        // (the launch file checks every cpu < CPU_SETSIZE)
        let cpus = (!self.cpus.is_empty()).then(|| cpu_set(&self.cpus));
        let priority = libc::sched_param {
            sched_priority: self.fifo_priority as i32,
        };
        let fifo = self.fifo_priority > 0;
        // SAFETY: the hook makes two syscalls on the calling (child) process and reads the
        // errno; it allocates nothing and takes no lock.
        unsafe {
            command.pre_exec(move || {
                if let Some(set) = &cpus {
                    set_affinity(set)?;
                }
                let policy = libc::SCHED_FIFO | libc::SCHED_RESET_ON_FORK;
                if fifo && libc::sched_setscheduler(0, policy, &priority) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
    }
}

impl std::fmt::Display for Scheduling {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.fifo_priority > 0 {
            write!(f, "SCHED_FIFO {}", self.fifo_priority)?;
        } else {
            write!(f, "normal")?;
        }
        if self.cpus.is_empty() {
            write!(f, ", any CPU")
        } else {
            let cpus: Vec<String> = self.cpus.iter().map(usize::to_string).collect();
            write!(f, ", CPUs {}", cpus.join(","))
        }
    }
}

/// The CPUs the calling thread may run on.
pub fn allowed_cpus() -> Vec<usize> {
    // SAFETY: a plain query of the calling thread into a local set.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Vec::new();
        }
        (0..libc::CPU_SETSIZE as usize)
            .filter(|&c| libc::CPU_ISSET(c, &set))
            .collect()
    }
}

/// Moves the calling thread to SCHED_IDLE: it runs only on a CPU nothing else wants, and any
/// other thread that wakes takes that CPU from it at once.
pub fn idle_this_thread() -> std::io::Result<()> {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: pid 0 is the calling thread; `param` is a valid sched_param.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Keeps the calling thread on `cpu`.
pub fn pin_this_thread(cpu: usize) -> std::io::Result<()> {
    if cpu >= libc::CPU_SETSIZE as usize {
        return Err(std::io::Error::from(std::io::ErrorKind::InvalidInput));
    }
    set_affinity(&cpu_set(&[cpu]))
}

/// The set of `cpus`, each below CPU_SETSIZE.
fn cpu_set(cpus: &[usize]) -> libc::cpu_set_t {
    // SAFETY: cpu_set_t is plain bits; all-zero is the empty set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    for &cpu in cpus {
        assert!(
            cpu < libc::CPU_SETSIZE as usize,
            "CPU {cpu} beyond CPU_SETSIZE"
        );
        // SAFETY: cpu < CPU_SETSIZE, checked above.
        unsafe { libc::CPU_SET(cpu, &mut set) };
    }
    set
}

/// Keeps the calling thread (or the child, between fork and exec) on `set`. One syscall, no
/// allocation.
fn set_affinity(set: &libc::cpu_set_t) -> std::io::Result<()> {
    // SAFETY: a valid set of the size given; the call affects the calling thread only.
    if unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), set) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_child_runs_on_the_cpu_it_is_given() {
        let Some(&cpu) = allowed_cpus().last() else {
            panic!("this process may run on no CPU");
        };
        let mut command = Command::new("sh");
        command.args(["-c", "grep Cpus_allowed_list /proc/self/status"]);
        Scheduling {
            cpus: vec![cpu],
            fifo_priority: 0,
        }
        .apply_in_child(&mut command);
        let out = command.output().expect("sh runs");
        let text = String::from_utf8_lossy(&out.stdout);
        assert_eq!(
            text.split_whitespace().last(),
            Some(cpu.to_string().as_str())
        );
    }

    /// (rt_priority, policy) of a /proc/PID/stat line: its fields 40 and 41.
    fn rt_fields(stat: &str) -> (u32, u32) {
        let after_comm = &stat[stat.rfind(')').expect("a stat line") + 1..];
        let f: Vec<u32> = after_comm
            .split_whitespace()
            .skip(37)
            .take(2)
            .map(|v| v.parse().unwrap())
            .collect();
        (f[0], f[1])
    }

    #[test]
    fn a_child_runs_at_the_fifo_priority_it_is_given_and_its_own_children_do_not() {
        // the shell reads its own stat without forking; `cat` is forked and reset
        let mut command = Command::new("sh");
        command.args([
            "-c",
            "read l < /proc/$$/stat; echo \"$l\"; cat /proc/self/stat",
        ]);
        Scheduling {
            cpus: Vec::new(),
            fifo_priority: 3,
        }
        .apply_in_child(&mut command);
        match command.output() {
            Ok(out) => {
                let text = String::from_utf8_lossy(&out.stdout);
                let lines: Vec<&str> = text.lines().collect();
                assert_eq!(lines.len(), 2, "{text}");
                assert_eq!(rt_fields(lines[0]), (3, libc::SCHED_FIFO as u32), "{text}");
                assert_eq!(rt_fields(lines[1]), (0, libc::SCHED_OTHER as u32), "{text}");
            }
            // without CAP_SYS_NICE or an RLIMIT_RTPRIO of 3 the kernel says why
            Err(e) => assert_eq!(e.raw_os_error(), Some(libc::EPERM), "{e}"),
        }
    }

    #[test]
    fn a_refused_scheduling_fails_the_spawn_with_the_kernels_reason() {
        // no machine has CPU 1023 (CPU_SETSIZE - 1): the kernel refuses the set
        let mut command = Command::new("true");
        Scheduling {
            cpus: vec![1023],
            fifo_priority: 0,
        }
        .apply_in_child(&mut command);
        let err = command.status().expect_err("an affinity to no CPU");
        assert_eq!(err.raw_os_error(), Some(libc::EINVAL), "{err}");
    }

    #[test]
    fn scheduling_reads_as_a_robotics_engineer_writes_it() {
        let s = Scheduling {
            cpus: vec![0, 1],
            fifo_priority: 10,
        };
        assert_eq!(s.to_string(), "SCHED_FIFO 10, CPUs 0,1");
        assert_eq!(s.without_priority().to_string(), "normal, CPUs 0,1");
        assert!(Scheduling::default().is_default());
        assert_eq!(Scheduling::default().to_string(), "normal, any CPU");
    }
}
