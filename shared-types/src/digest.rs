//! A digest of what a run computed: the same values give the same digest on every machine and
//! build, so two runs compare by one number (`run_digest` in a run's report).
//!
//! FNV-1a over the values' bits, 64 bit: not cryptographic (it tells runs apart, it protects
//! nothing), and small enough to fold every tick's odometry, command and plan into it.

use crate::messages::{PlanHeader, Pose2D, Twist2D};

/// A running digest; fold values in with the `add_*` methods, read it with [`Self::value`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Digest(u64);

impl Default for Digest {
    fn default() -> Self {
        Self::new()
    }
}

impl Digest {
    const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;

    /// The digest of nothing.
    pub const fn new() -> Self {
        Digest(Self::OFFSET_BASIS)
    }

    /// Folds in `v`, byte by byte (little-endian).
    pub fn add_u64(&mut self, v: u64) {
        for b in v.to_le_bytes() {
            self.0 = (self.0 ^ b as u64).wrapping_mul(Self::PRIME);
        }
    }

    /// Folds in the bits of `v`: bit-exact, so -0.0 and 0.0 differ, as do two NaNs of other
    /// payloads.
    pub fn add_f64(&mut self, v: f64) {
        self.add_u64(v.to_bits());
    }

    /// Folds in a pose's x, y and yaw.
    pub fn add_pose(&mut self, p: &Pose2D) {
        self.add_f64(p.x);
        self.add_f64(p.y);
        self.add_f64(p.yaw);
    }

    /// Folds in a twist's v_x, v_y and w.
    pub fn add_twist(&mut self, t: &Twist2D) {
        self.add_f64(t.v_x);
        self.add_f64(t.v_y);
        self.add_f64(t.w);
    }

    /// Folds in a plan: what it answers, its status and its poses (not its wall-clock stamp).
    pub fn add_plan(&mut self, header: &PlanHeader, poses: &[Pose2D]) {
        self.add_u64(header.seq);
        self.add_u64(header.goal_seq);
        self.add_u64(header.status as u64);
        for p in poses {
            self.add_pose(p);
        }
    }

    /// The digest so far.
    pub fn value(&self) -> u64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_digest_is_fnv_1a_and_tells_bit_patterns_apart() {
        // FNV-1a 64 of the eight bytes 0x00: the published algorithm, not a local variant
        let mut d = Digest::new();
        d.add_u64(0);
        let mut expected = 0xcbf2_9ce4_8422_2325u64;
        for _ in 0..8 {
            expected = expected.wrapping_mul(0x100_0000_01b3);
        }
        assert_eq!(d.value(), expected);
        let (mut a, mut b) = (Digest::new(), Digest::new());
        a.add_f64(0.0);
        b.add_f64(-0.0);
        assert_ne!(a, b);
        // order matters: a digest of a sequence, not of a set
        let (mut a, mut b) = (Digest::new(), Digest::new());
        a.add_pose(&Pose2D::new(1.0, 2.0, 0.0));
        b.add_pose(&Pose2D::new(2.0, 1.0, 0.0));
        assert_ne!(a, b);
        let mut c = Digest::new();
        c.add_pose(&Pose2D::new(1.0, 2.0, 0.0));
        assert_eq!(a, c);
    }
}
