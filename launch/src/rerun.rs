//! `launch replay --check` on a lockstep recording: the whole run again, every process, from
//! the launch file and map the recording carries, and its run digest compared with the
//! recorded one at the tick the rerun ended.

use crate::launch_file::{Clock, LaunchFile};
use crate::run::{self, Overrides};
use anyhow::{bail, Context};
use std::path::Path;

/// What the whole rerun gave beside the recording.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WholeRun {
    /// The tick the rerun ended at.
    pub tick: u64,
    /// The recorded digest of that tick; `None` when the recording lacks the tick.
    pub recorded: Option<String>,
    /// The rerun's digest.
    pub rerun: String,
}

impl WholeRun {
    /// True when the rerun computed what the recorded run did.
    pub fn identical(&self) -> bool {
        self.recorded.as_ref() == Some(&self.rerun)
    }
}

impl std::fmt::Display for WholeRun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.recorded {
            Some(r) if *r == self.rerun => write!(
                f,
                "whole run: rerun identical to the recording (run digest {r} at tick {})",
                self.tick
            ),
            Some(r) => write!(
                f,
                "whole run: the rerun DIFFERS: run digest {} at tick {}, recorded {r}",
                self.rerun, self.tick
            ),
            None => write!(
                f,
                "whole run: the rerun ended at tick {} (digest {}), which the recording does \
                 not hold",
                self.tick, self.rerun
            ),
        }
    }
}

/// Reruns the run recorded in `file`, unpacked by `viewer` into `work` (its attachments and
/// recorded truth), the rerun's outputs in `work/rerun`. `None` when the recording carries no
/// launch file (made by something else than `launch run --record`) or was not made in lockstep
/// (a realtime run's timing is part of what it computed: nothing to compare).
pub fn rerun(file: &Path, viewer: &Path, work: &Path) -> anyhow::Result<Option<WholeRun>> {
    let unpacked = work.join("recorded");
    let status = std::process::Command::new(viewer)
        .arg("unpack")
        .arg(file)
        .arg("--into")
        .arg(&unpacked)
        .stdout(std::process::Stdio::null())
        .status()
        .context("starting the viewer to unpack the recording")?;
    if !status.success() {
        bail!("{}: the viewer could not unpack it", file.display());
    }
    let launch = unpacked.join("launch.toml");
    if !launch.exists() {
        return Ok(None);
    }
    let lf = LaunchFile::load(&launch)?;
    if lf.clock != Clock::Lockstep {
        return Ok(None);
    }
    let overrides = Overrides {
        quiet: true,
        ..Overrides::default()
    };
    let result = run::run(&launch, &overrides, &work.join("rerun"))?;
    let tick = result.report["ticks"].as_u64().unwrap_or(0);
    let rerun = result.report["run_digest"]
        .as_str()
        .context("the rerun's report has no run_digest")?
        .to_string();
    let text = std::fs::read_to_string(unpacked.join("truth.json"))?;
    let truths: Vec<(u64, String)> =
        serde_json::from_str(&text).context("the unpacked truth.json")?;
    let recorded = truths
        .into_iter()
        .rev()
        .find(|(seq, _)| *seq == tick)
        .map(|(_, d)| d);
    Ok(Some(WholeRun {
        tick,
        recorded,
        rerun,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rerun_is_identical_only_with_the_recorded_digest_of_its_own_tick() {
        let same = WholeRun {
            tick: 736,
            recorded: Some("00ff".into()),
            rerun: "00ff".into(),
        };
        assert!(same.identical());
        assert!(same.to_string().contains("identical"), "{same}");
        let other = WholeRun {
            rerun: "00fe".into(),
            ..same.clone()
        };
        assert!(!other.identical());
        assert!(other.to_string().contains("DIFFERS"), "{other}");
        let missing = WholeRun {
            recorded: None,
            ..same
        };
        assert!(!missing.identical());
        assert!(missing.to_string().contains("does not hold"), "{missing}");
    }
}
