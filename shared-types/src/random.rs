//! Seeded random numbers (xorshift64*): the same seed gives the same run on every machine,
//! for the simulator's noise and the localizer's particles alike.

/// A small deterministic Gaussian source (xorshift64*, Box-Muller and the ziggurat), so a seeded run is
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
        let v = self.next_u64();
        ((v >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// A standard normal sample.
    pub fn gaussian(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// A standard normal sample by the ziggurat method (Marsaglia and Tsang 2000, with the
    /// layer and the abscissa from separate bits of one draw, as Doornik 2005 advises): one
    /// draw, a table look-up and a comparison for 99 % of the samples, and no logarithm, for
    /// the many draws of a particle filter.
    pub fn standard_normal(&mut self) -> f64 {
        let z = ziggurat();
        loop {
            let bits = self.next_u64();
            // the layer from the top 8 bits (xorshift64*'s best), the abscissa from 52 others
            let layer = (bits >> 56) as usize;
            let u = 2.0 * ((bits >> 4) & ((1 << 52) - 1)) as f64 / (1u64 << 52) as f64 - 1.0;
            let x = u * z.x[layer];
            if x.abs() < z.x[layer + 1] {
                return x;
            }
            if layer == 0 {
                return self.normal_tail(u < 0.0);
            }
            let y = z.f[layer + 1] + (z.f[layer] - z.f[layer + 1]) * self.uniform();
            if y < (-0.5 * x * x).exp() {
                return x;
            }
        }
    }

    /// A sample of the normal's tail beyond the ziggurat's base (Marsaglia 1964).
    fn normal_tail(&mut self, negative: bool) -> f64 {
        loop {
            let x = self.uniform().ln() / ZIGGURAT_R;
            let y = self.uniform().ln();
            if -2.0 * y >= x * x {
                return if negative {
                    x - ZIGGURAT_R
                } else {
                    ZIGGURAT_R - x
                };
            }
        }
    }

    /// The next 64 bits of xorshift64*.
    fn next_u64(&mut self) -> u64 {
        self.state ^= self.state >> 12;
        self.state ^= self.state << 25;
        self.state ^= self.state >> 27;
        self.state.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
}

/// Layers of the ziggurat.
const ZIGGURAT_LAYERS: usize = 256;
/// Where the ziggurat's base layer gives way to the tail, for 256 layers.
const ZIGGURAT_R: f64 = 3.654_152_885_361_009;
/// The area of each layer, for 256 layers.
const ZIGGURAT_V: f64 = 0.004_928_673_233_99;

/// The ziggurat's layers: `x[i]` the right edge of layer i (x\[0\] the base's effective
/// width, x\[1\] = R, down to x\[256\] = 0), `f[i]` the density's exp(-x^2 / 2) there.
struct Ziggurat {
    x: [f64; ZIGGURAT_LAYERS + 1],
    f: [f64; ZIGGURAT_LAYERS + 1],
}

/// The ziggurat, built once: each layer's edge from the one below it, `x[i + 1] =
/// f^-1(f(x[i]) + V / x[i])`.
fn ziggurat() -> &'static Ziggurat {
    static TABLES: std::sync::OnceLock<Ziggurat> = std::sync::OnceLock::new();
    TABLES.get_or_init(|| {
        let density = |x: f64| (-0.5 * x * x).exp();
        let mut x = [0.0; ZIGGURAT_LAYERS + 1];
        x[0] = ZIGGURAT_V / density(ZIGGURAT_R);
        x[1] = ZIGGURAT_R;
        for i in 1..ZIGGURAT_LAYERS - 1 {
            x[i + 1] = (-2.0 * (density(x[i]) + ZIGGURAT_V / x[i]).ln()).sqrt();
        }
        x[ZIGGURAT_LAYERS] = 0.0;
        Ziggurat {
            x,
            f: x.map(density),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ziggurat_s_samples_are_standard_normal_tails_included() {
        // the top layer ends at 0 and the one below the base at R
        let z = ziggurat();
        assert_eq!(z.x[1], ZIGGURAT_R);
        assert!(z.x[255] > 0.0 && z.x[255] < 0.3, "{}", z.x[255]);
        let mut noise = Noise::new(7);
        let n = 2_000_000;
        let (mut sum, mut sq, mut cross, mut prev) = (0.0, 0.0, 0.0, 0.0);
        // how many fall below each quantile of the standard normal
        let quantiles = [
            (-3.0, 0.001_350),
            (-2.0, 0.022_750),
            (-1.0, 0.158_655),
            (0.0, 0.5),
            (0.5, 0.691_462),
            (1.0, 0.841_345),
            (3.0, 0.998_650),
            (3.8, 0.999_928),
        ];
        let mut below = [0usize; 8];
        for _ in 0..n {
            let v = noise.standard_normal();
            sum += v;
            sq += v * v;
            cross += v * prev;
            prev = v;
            for (count, &(q, _)) in below.iter_mut().zip(&quantiles) {
                *count += usize::from(v < q);
            }
        }
        let n = n as f64;
        assert!((sum / n).abs() < 0.003, "mean {}", sum / n);
        assert!((sq / n - 1.0).abs() < 0.005, "variance {}", sq / n);
        assert!((cross / n).abs() < 0.003, "lag-1 correlation {}", cross / n);
        for (&count, &(q, p)) in below.iter().zip(&quantiles) {
            // within five standard errors of the binomial count
            let tolerance = 5.0 * (p * (1.0 - p) / n).sqrt();
            let share = count as f64 / n;
            assert!((share - p).abs() < tolerance, "below {q}: {share}, not {p}");
        }
    }
}
