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

    /// Two independent standard normal samples, by Marsaglia's polar method: no trigonometry
    /// and one logarithm for the pair, for the many draws of a particle filter.
    pub fn gaussian_pair(&mut self) -> (f64, f64) {
        loop {
            let (u, v) = (2.0 * self.uniform() - 1.0, 2.0 * self.uniform() - 1.0);
            let s = u * u + v * v;
            if s < 1.0 && s > 0.0 {
                // the logarithm in f32: a sample 1e-7 off is as random, at a third of the cost
                let f = (-2.0 * f64::from((s as f32).ln()) / s).sqrt();
                return (u * f, v * f);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_pairs_are_standard_normal_and_independent() {
        let mut noise = Noise::new(7);
        let n = 200_000;
        let (mut sum, mut sq, mut cross, mut within_one) = (0.0, 0.0, 0.0, 0usize);
        for _ in 0..n {
            let (a, b) = noise.gaussian_pair();
            sum += a + b;
            sq += a * a + b * b;
            cross += a * b;
            within_one += usize::from(a.abs() < 1.0) + usize::from(b.abs() < 1.0);
        }
        let m = 2.0 * n as f64;
        assert!((sum / m).abs() < 0.01, "mean {}", sum / m);
        assert!((sq / m - 1.0).abs() < 0.01, "variance {}", sq / m);
        assert!(
            (cross / n as f64).abs() < 0.01,
            "correlation {}",
            cross / n as f64
        );
        // 68.27 % of a standard normal lies within one standard deviation
        assert!((within_one as f64 / m - 0.6827).abs() < 0.005);
    }
}
