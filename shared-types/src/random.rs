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

    /// 64 random bits.
    fn next_bits(&mut self) -> u64 {
        self.state ^= self.state >> 12;
        self.state ^= self.state << 25;
        self.state ^= self.state >> 27;
        self.state.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// A uniform sample in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        ((self.next_bits() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// A standard normal sample.
    pub fn gaussian(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// A standard normal sample by Marsaglia and Tsang's ziggurat ("The Ziggurat Method for
    /// Generating Random Variables", 2000; 128 layers): one draw of 64 bits and no
    /// logarithm nearly every time, for the many draws of a particle filter.
    pub fn normal(&mut self) -> f64 {
        let z = ziggurat();
        loop {
            let bits = self.next_bits();
            // the top 32 bits the signed abscissa, the bottom 7 the layer
            let hz = (bits >> 32) as u32 as i32;
            let layer = (bits & 127) as usize;
            let x = f64::from(hz) * z.w[layer];
            if hz.unsigned_abs() < z.k[layer] {
                return x; // inside the layer's rectangle: under the curve
            }
            if layer == 0 {
                // the tail beyond R (Marsaglia 1964)
                loop {
                    let x = -self.uniform().ln() / ZIGGURAT_R;
                    let y = -self.uniform().ln();
                    if y + y >= x * x {
                        return if hz > 0 {
                            ZIGGURAT_R + x
                        } else {
                            -ZIGGURAT_R - x
                        };
                    }
                }
            }
            let f = z.f[layer] + self.uniform() * (z.f[layer - 1] - z.f[layer]);
            if f < (-0.5 * x * x).exp() {
                return x; // in the wedge, under the curve
            }
        }
    }
}

/// Where the ziggurat's base layer's tail begins (Marsaglia and Tsang's 128-layer table).
const ZIGGURAT_R: f64 = 3.442_619_855_899;
/// The area of each layer (Marsaglia and Tsang's 128-layer table).
const ZIGGURAT_V: f64 = 9.912_563_035_262_17e-3;

/// The ziggurat's 128 layers: for each, the bound under which a 32-bit abscissa falls
/// inside its rectangle (`k`), the scale from those bits to x (`w`), and the density at its
/// edge (`f`).
struct Ziggurat {
    k: [u32; 128],
    w: [f64; 128],
    f: [f64; 128],
}

/// The layers, made once (Marsaglia and Tsang's `zigset`).
fn ziggurat() -> &'static Ziggurat {
    static LAYERS: std::sync::OnceLock<Ziggurat> = std::sync::OnceLock::new();
    LAYERS.get_or_init(|| {
        let m = 2_147_483_648.0; // 2^31
        let density = |x: f64| (-0.5 * x * x).exp();
        let mut z = Ziggurat {
            k: [0; 128],
            w: [0.0; 128],
            f: [0.0; 128],
        };
        let (mut d, mut t) = (ZIGGURAT_R, ZIGGURAT_R);
        let q = ZIGGURAT_V / density(d);
        z.k[0] = (d / q * m) as u32;
        z.w[0] = q / m;
        z.w[127] = d / m;
        z.f[0] = 1.0;
        z.f[127] = density(d);
        for i in (1..=126).rev() {
            d = (-2.0 * (ZIGGURAT_V / d + density(d)).ln()).sqrt();
            z.k[i + 1] = (d / t * m) as u32;
            t = d;
            z.f[i] = density(d);
            z.w[i] = d / m;
        }
        z
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ziggurat_draws_are_standard_normal_and_independent() {
        let mut noise = Noise::new(7);
        let n = 400_000;
        let draws: Vec<f64> = (0..n).map(|_| noise.normal()).collect();
        let m = n as f64;
        let mean = draws.iter().sum::<f64>() / m;
        let variance = draws.iter().map(|x| x * x).sum::<f64>() / m;
        let cross = draws.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / m;
        let share = |bound: f64| draws.iter().filter(|x| x.abs() < bound).count() as f64 / m;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((variance - 1.0).abs() < 0.01, "variance {variance}");
        assert!(cross.abs() < 0.01, "correlation of neighbours {cross}");
        // 68.27 % within one standard deviation, 99.73 % within three; the tail beyond the
        // base layer's R (3.44) is drawn too, 0.058 % of the draws
        assert!((share(1.0) - 0.6827).abs() < 0.003, "{}", share(1.0));
        assert!((share(3.0) - 0.9973).abs() < 0.0005, "{}", share(3.0));
        let tail = 1.0 - share(super::ZIGGURAT_R);
        assert!((tail - 0.000_576).abs() < 0.000_15, "tail {tail}");
        assert!(draws.iter().all(|x| x.is_finite()));
    }
}
