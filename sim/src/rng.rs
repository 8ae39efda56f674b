//! A small seeded random number generator with named streams.
//!
//! Hand-written (SplitMix64) rather than a crate so the sequence for a seed can never change
//! under a version bump: a scenario plus a seed must give the same episode next year. Each
//! consumer (bolt sampling, obstacle placement, depth noise, F/T noise) draws from its own
//! stream, so turning one noise source on does not shift the numbers another one sees.

/// SplitMix64 (Steele, Lea, Flood 2014): 64 bits of state, passes BigCrush, trivially seeded.
#[derive(Debug, Clone)]
pub struct Rng {
    state: u64,
    /// The second normal deviate of the last Box-Muller pair, if not yet used.
    spare: Option<f64>,
}

/// Streams, so consumers do not share sequences.
#[derive(Debug, Clone, Copy)]
#[repr(u64)]
pub enum Stream {
    /// True bolt poses, break-loose torques, head orientations.
    Bolts = 1,
    /// The coarse pose handed to the planner.
    CoarsePose = 2,
    /// Obstacle placement.
    Obstacles = 3,
    /// Wrist camera noise.
    WristNoise = 4,
    /// Global camera noise.
    GlobalNoise = 5,
    /// Force/torque and spindle sensor noise.
    SensorNoise = 6,
    /// The poses and scenes of a data set's samples.
    Dataset = 7,
}

impl Rng {
    /// The generator for `stream` of episode `seed`.
    pub fn new(seed: u64, stream: Stream) -> Self {
        let mut r = Self {
            state: seed ^ (stream as u64).wrapping_mul(0xD6E8_FEB8_6659_FD93),
            spare: None,
        };
        // Decorrelate nearby seeds.
        r.next_u64();
        r
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A standard normal deviate (Box-Muller, both values of each pair used).
    pub fn gaussian(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        // u1 in (0, 1] so ln is finite.
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }

    /// N(mean, std^2).
    pub fn normal(&mut self, mean: f64, std: f64) -> f64 {
        if std == 0.0 {
            return mean;
        }
        mean + std * self.gaussian()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_same_numbers_and_streams_differ() {
        let mut a = Rng::new(7, Stream::Bolts);
        let mut b = Rng::new(7, Stream::Bolts);
        let mut c = Rng::new(7, Stream::Obstacles);
        let xs: Vec<u64> = (0..8).map(|_| a.next_u64()).collect();
        let ys: Vec<u64> = (0..8).map(|_| b.next_u64()).collect();
        let zs: Vec<u64> = (0..8).map(|_| c.next_u64()).collect();
        assert_eq!(xs, ys);
        assert_ne!(xs, zs);
    }

    #[test]
    fn gaussian_has_unit_variance() {
        let mut r = Rng::new(1, Stream::SensorNoise);
        let n = 200_000;
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let x = r.gaussian();
            s += x;
            s2 += x * x;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var - 1.0).abs() < 0.02, "{var}");
    }
}
