//! A recorded sequence of ticks: what a run's planners and localizer received (each tick's
//! odometry and scan, and the plan that was followed), replayed by the local planner's and the
//! localizer's benchmarks.
//!
//! The file is little-endian: `ZNTICKS1`, then `u32` plan points, `u32` ticks, `u32` beams,
//! `u32` 0; the plan as `f64` x, y pairs; then per tick `f64` base time \[s\], x, y, yaw \[m,
//! rad\], forward speed, yaw rate; `f32` angle_min, angle_increment, range_min, range_max; and
//! `beams` ranges as `u16` millimetres, [`NO_RETURN`] for a beam that hit nothing.

use crate::geometry::ScanGeometry;
use crate::messages::Pose2D;

const MAGIC: &[u8; 8] = b"ZNTICKS1";
/// A beam that hit nothing.
pub const NO_RETURN: u16 = u16::MAX;

/// One tick as the base published it.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedTick {
    /// The base's time \[s\].
    pub now: f64,
    /// The odometry's pose.
    pub pose: Pose2D,
    /// The odometry's forward speed \[m/s\] and yaw rate \[rad/s\].
    pub v: f64,
    /// See `v`.
    pub w: f64,
    /// The scan's geometry (its pose is the robot's).
    pub geometry: ScanGeometry,
    /// The ranges \[m\], `+inf` for no return.
    pub ranges: Vec<f32>,
}

/// A plan and the ticks that followed it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Recording {
    /// The global path the planner followed.
    pub plan: Vec<(f64, f64)>,
    /// Each tick, in order.
    pub ticks: Vec<RecordedTick>,
}

/// Reads little-endian values off the front of a byte slice.
struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let (head, rest) = self
            .0
            .split_first_chunk::<N>()
            .ok_or("the recording ends early")?;
        self.0 = rest;
        Ok(*head)
    }
    fn u32(&mut self) -> Result<u32, String> {
        self.take().map(u32::from_le_bytes)
    }
    fn f64(&mut self) -> Result<f64, String> {
        self.take().map(f64::from_le_bytes)
    }
    fn f32(&mut self) -> Result<f32, String> {
        self.take().map(f32::from_le_bytes)
    }
}

impl Recording {
    /// The file's bytes.
    pub fn encode(&self) -> Vec<u8> {
        let beams = self.ticks.first().map_or(0, |t| t.ranges.len());
        let mut out = MAGIC.to_vec();
        for n in [self.plan.len(), self.ticks.len(), beams, 0] {
            out.extend((n as u32).to_le_bytes());
        }
        for &(x, y) in &self.plan {
            out.extend(x.to_le_bytes());
            out.extend(y.to_le_bytes());
        }
        for t in &self.ticks {
            let p = &t.pose;
            for v in [t.now, p.x, p.y, p.yaw, t.v, t.w] {
                out.extend(v.to_le_bytes());
            }
            let g = &t.geometry;
            for v in [g.angle_min, g.angle_increment, g.range_min, g.range_max] {
                out.extend((v as f32).to_le_bytes());
            }
            for &range in &t.ranges {
                let mm = if range.is_finite() {
                    (range * 1000.0).round().min((NO_RETURN - 1) as f32) as u16
                } else {
                    NO_RETURN
                };
                out.extend(mm.to_le_bytes());
            }
        }
        out
    }

    /// Reads a recording; the error says what is wrong with it.
    pub fn decode(bytes: &[u8]) -> Result<Self, String> {
        let mut r = Reader(bytes);
        if &r.take::<8>()? != MAGIC {
            return Err("not a tick recording (no ZNTICKS1 at the start)".into());
        }
        let (plan_len, ticks, beams, _) = (r.u32()?, r.u32()?, r.u32()?, r.u32()?);
        let plan = (0..plan_len)
            .map(|_| Ok((r.f64()?, r.f64()?)))
            .collect::<Result<_, String>>()?;
        let ticks = (0..ticks)
            .map(|_| {
                let [now, x, y, yaw, v, w] =
                    [r.f64()?, r.f64()?, r.f64()?, r.f64()?, r.f64()?, r.f64()?];
                let [angle_min, angle_increment, range_min, range_max] =
                    [r.f32()?, r.f32()?, r.f32()?, r.f32()?].map(f64::from);
                let ranges = (0..beams)
                    .map(|_| {
                        let mm = u16::from_le_bytes(r.take()?);
                        Ok(if mm == NO_RETURN {
                            f32::INFINITY
                        } else {
                            mm as f32 / 1000.0
                        })
                    })
                    .collect::<Result<_, String>>()?;
                let geometry = ScanGeometry {
                    pose: Pose2D::new(x, y, yaw),
                    angle_min,
                    angle_increment,
                    range_min,
                    range_max,
                };
                Ok(RecordedTick {
                    now,
                    pose: Pose2D::new(x, y, yaw),
                    v,
                    w,
                    geometry,
                    ranges,
                })
            })
            .collect::<Result<_, String>>()?;
        if !r.0.is_empty() {
            return Err(format!("{} bytes after the last tick", r.0.len()));
        }
        Ok(Recording { plan, ticks })
    }

    /// The ticks of the paper's dynamic scenario (`launch/paper-dynamic.toml`): the robot's
    /// first 25 s from the start, the obstacle driving at it in view for part of them.
    pub fn paper_dynamic() -> Self {
        Self::decode(include_bytes!("../data/paper-dynamic-ticks.bin"))
            .expect("the recording shipped with the crate reads")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recording_reads_back_as_written_to_the_millimetre() {
        let tick = |now: f64, ranges: Vec<f32>| RecordedTick {
            now,
            pose: Pose2D::new(3.0, 3.5, 0.25),
            v: 0.4,
            w: -0.1,
            geometry: ScanGeometry {
                pose: Pose2D::new(3.0, 3.5, 0.25),
                angle_min: 0.0,
                angle_increment: 0.5,
                range_min: 0.05,
                range_max: 30.0,
            },
            ranges,
        };
        let rec = Recording {
            plan: vec![(3.0, 3.0), (9.0, 6.0)],
            ticks: vec![
                tick(0.0, vec![1.2345, f32::INFINITY, 29.9994]),
                tick(0.1, vec![0.05, 2.0, f32::INFINITY]),
            ],
        };
        let back = Recording::decode(&rec.encode()).unwrap();
        assert_eq!(back.plan, rec.plan);
        assert_eq!(back.ticks.len(), 2);
        assert_eq!(back.ticks[0].pose, rec.ticks[0].pose);
        assert_eq!((back.ticks[0].v, back.ticks[0].w), (0.4, -0.1));
        assert_eq!(back.ticks[0].ranges[1], f32::INFINITY);
        assert!((back.ticks[0].ranges[0] - 1.235).abs() < 1e-6);
        assert!((back.ticks[0].ranges[2] - 29.999).abs() < 1e-4);
        let mut cut = rec.encode();
        cut.pop();
        assert_eq!(
            Recording::decode(&cut).unwrap_err(),
            "the recording ends early"
        );
        assert!(Recording::decode(b"nonsense").is_err());
    }
}
