//! The seeded random number generator of the workspace, with named streams.
//!
//! SplitMix64 from `rand_xoshiro` (pinned to an exact version in the workspace), wrapped with
//! streams, uniform deviates and Box-Muller normals. The sequence for a seed must never
//! change: a scenario plus a seed must give the same episode next year, so the first numbers
//! of a few seeds and streams are pinned by a test, as the simulator drew them before the
//! generator came from a crate. Each consumer (bolt sampling, obstacle placement, depth
//! noise, F/T noise) draws from its own stream, so turning one noise source on does not
//! shift the numbers another one sees.

use rand_core::{Rng as _, SeedableRng as _};
use rand_xoshiro::SplitMix64;

/// Multiplier that spreads the stream number over the seed's bits.
const STREAM_MIX: u64 = 0xD6E8_FEB8_6659_FD93;

/// SplitMix64 (Steele, Lea, Flood 2014): 64 bits of state, passes BigCrush, trivially seeded;
/// one generator per stream of an episode.
#[derive(Debug, Clone)]
pub struct Rng {
    inner: SplitMix64,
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
            inner: SplitMix64::seed_from_u64(seed ^ (stream as u64).wrapping_mul(STREAM_MIX)),
            spare: None,
        };
        // Decorrelate nearby seeds.
        r.next_u64();
        r
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.inner.next_u64()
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
    ///
    /// Our own rather than `rand_distr`'s `Normal`, which draws by the ziggurat method: its
    /// deviates are other numbers, and every seeded episode would change.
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

    /// The first numbers of a few seeds and streams, as the hand-written SplitMix64 drew
    /// them: a scenario plus a seed must give the same episode whatever implements the
    /// generator. The deviates' bits also pin the Box-Muller pairing (through the
    /// platform's `ln` and `sin_cos`, as the simulator draws them).
    #[test]
    fn the_first_numbers_of_each_stream_are_pinned() {
        #[allow(clippy::type_complexity)]
        let pinned: [(u64, Stream, [u64; 4], [u64; 5]); 5] = [
            (
                0,
                Stream::Bolts,
                [
                    0xED71_FD2D_7CCA_751A,
                    0x499F_BFBC_1E7E_F79B,
                    0x1B0B_CE69_1021_4D9A,
                    0x80EF_2FCC_460B_CD94,
                ],
                [
                    0x3FED_AE3F_A5AF_994E,
                    0xBFE1_FC28_2A6C_F0AA,
                    0xBFDE_3C66_7F01_2D09,
                    0xBF86_3105_CF0A_EBCB,
                    0x3FE4_98D3_2C48_1908,
                ],
            ),
            (
                11,
                Stream::CoarsePose,
                [
                    0x5F6E_8C14_4652_2D4E,
                    0x9197_80B0_2DEF_B0C3,
                    0xA51A_E64D_A5E7_DEEA,
                    0xBA5B_7228_2982_8829,
                ],
                [
                    0x3FD7_DBA3_0511_948A,
                    0x3FEA_FEB0_6E1C_B5D0,
                    0xBFC9_6DF7_EA14_9953,
                    0xBFF6_CE06_649A_5036,
                    0x3FBA_9EC4_1FE1_5010,
                ],
            ),
            (
                11,
                Stream::WristNoise,
                [
                    0xFCA9_DDB8_E5E2_5125,
                    0x19DC_FAB6_6491_9852,
                    0x4205_F2C4_2B6F_F79F,
                    0xBB37_D2DA_903E_D802,
                ],
                [
                    0x3FEF_953B_B71C_BC4A,
                    0xBFF7_EAF1_A700_9280,
                    0xBFB7_2735_8A24_583C,
                    0xBFE8_8BB4_7AFB_AF1A,
                    0x4001_FE32_6FFD_4A36,
                ],
            ),
            (
                u64::MAX,
                Stream::Dataset,
                [
                    0xB678_2B97_9299_9A9A,
                    0x657D_910A_AB5D_F56D,
                    0xC56F_1A90_80AB_C8F0,
                    0xA22F_4A51_A497_B306,
                ],
                [
                    0x3FE6_CF05_72F2_5333,
                    0xBF92_30AB_2A9C_A940,
                    0xBFF2_5CD8_ADDB_4FAE,
                    0xBFF4_7214_C6E8_53E3,
                    0x3FF3_DD0B_CCE3_D4BF,
                ],
            ),
            (
                0x1234_5678_9ABC_DEF0,
                Stream::SensorNoise,
                [
                    0xE590_6275_EACB_2ABB,
                    0x9F05_DA3D_B02E_B812,
                    0xF5EF_5847_A24C_63C8,
                    0x599F_EEFD_D589_1FF9,
                ],
                [
                    0x3FEC_B20C_4EBD_5965,
                    0x3FF1_B1D4_3347_0E9A,
                    0xBFF7_F21A_9D5C_A800,
                    0x4000_754C_B37F_DC99,
                    0x3FDF_3D02_918B_899A,
                ],
            ),
        ];
        for (seed, stream, words, deviates) in pinned {
            let mut r = Rng::new(seed, stream);
            let got: Vec<u64> = (0..4).map(|_| r.next_u64()).collect();
            assert_eq!(got, words, "seed {seed}, {stream:?}: next_u64");
            let mut r = Rng::new(seed, stream);
            let got = [
                r.uniform(),
                r.range(-2.0, 3.0),
                r.gaussian(),
                r.gaussian(),
                r.normal(1.0, 0.5),
            ]
            .map(f64::to_bits);
            assert_eq!(got, deviates, "seed {seed}, {stream:?}: deviates");
        }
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
