//! Seeded random numbers (xorshift64*): the same seed gives the same run on every machine,
//! for the simulator's noise and the localizer's particles alike.

/// A small deterministic Gaussian source (xorshift64* and Box-Muller), so a seeded run is
/// reproducible without a dependency.
#[derive(Debug, Clone)]
pub struct Noise {
    state: u64,
}

impl Noise {
    /// A source with `seed` (0 is replaced by 1).
    pub fn new(seed: u64) -> Self {
        Noise { state: seed.max(1) }
    }

    /// A uniform sample in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.state ^= self.state >> 12;
        self.state ^= self.state << 25;
        self.state ^= self.state >> 27;
        let v = self.state.wrapping_mul(0x2545_F491_4F6C_DD1D);
        ((v >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// A standard normal sample.
    pub fn gaussian(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}
