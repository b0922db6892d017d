//! Gaussian range noise, drawn exactly as `rand_distr`'s `Normal<f32>`
//! draws it, with the common case inlined.
//!
//! `rand_distr` samples the standard normal with a ziggurat: one 64-bit draw
//! gives a strip `i` (its low 8 bits) and a uniform `u` in `[-1, 1)` (its top
//! 52 bits); `u · x[i]` is returned at once when it lies inside the strip's
//! rectangle, `|u · x[i]| < x[i + 1]`, which is so for about 99 % of draws.
//! The LiDAR model draws one sample per returned beam, and the call with its
//! generic random source was a large part of a scan's cost. [`RangeNoise`]
//! takes that first draw itself and, when it lands inside the rectangle,
//! returns the same value; otherwise it hands the very same draw back to
//! `rand_distr` (through [`Replay`]), which carries on as it always would. The
//! strip table is read out of `rand_distr` once, by sampling it with chosen
//! draws, so every sample, and the random stream after it, stays bit for bit
//! what `Normal::sample` gives.

use rand::{rand_core, RngCore};
use rand_distr::{Distribution, Normal, StandardNormal};

/// Strips of the ziggurat (the low 8 bits of a draw pick one).
const STRIPS: usize = 256;

/// The top 52 bits of a draw as `rand_distr` makes its uniform from them: a
/// float in `[2, 4)`, less 3.
#[inline(always)]
fn uniform(bits: u64) -> f64 {
    f64::from_bits((bits >> 12) | (1024u64 << 52)) - 3.0
}

/// Gaussian noise of a given mean and standard deviation (metres), the same
/// samples as `Normal<f32>`'s from the same random stream.
#[derive(Clone, Debug)]
pub struct RangeNoise {
    normal: Normal<f32>,
    /// The ziggurat's strip edges `x[0..=256]` (`x[256]`, the top strip's
    /// edge, is 0: that strip never takes the quick path).
    x: Box<[f64; STRIPS + 1]>,
}

impl RangeNoise {
    /// Noise as `normal` draws it.
    pub fn new(normal: Normal<f32>) -> Self {
        let mut x = Box::new([0.0f64; STRIPS + 1]);
        // A draw of strip `k` with `u = 1/2` gives `x[k] / 2` (halving is
        // exact). It lies inside the rectangle for every strip but the top
        // one; there the next draw, all ones, is a uniform just below 1 for
        // the density test, which `x[255] / 2` passes (its density is above
        // the strip's).
        let half = 3u64 << 50; // 1.75 in [1, 2): 3.5 in [2, 4), less 3.
        for (k, edge) in x.iter_mut().take(STRIPS).enumerate() {
            let mut probe = Scripted {
                words: [(half << 12) | k as u64, u64::MAX],
                next: 0,
            };
            let z: f64 = StandardNormal.sample(&mut probe);
            *edge = 2.0 * z;
        }
        RangeNoise { normal, x }
    }

    /// One sample, metres, from `rng` (which moves on exactly as
    /// `Normal::sample` would move it).
    #[inline]
    pub fn sample<R: RngCore>(&self, rng: &mut R) -> f32 {
        let bits = rng.next_u64();
        let i = (bits & 0xff) as usize;
        let quick = match (self.x.get(i), self.x.get(i + 1)) {
            (Some(&xi), Some(&edge)) => {
                let z = uniform(bits) * xi;
                (z.abs() < edge).then_some(z)
            }
            _ => None,
        };
        let z = match quick {
            Some(z) => z as f32,
            None => StandardNormal.sample(&mut Replay {
                pending: Pending::Word64(bits),
                rng,
            }),
        };
        self.normal.from_zscore(z)
    }
}

/// Words not yet handed out again by [`Replay`].
enum Pending {
    None,
    Word64(u64),
    /// The upper half of a 64-bit draw whose lower half was taken as a u32.
    Word32(u32),
}

/// A random source that first gives back a draw already taken from `rng`,
/// then `rng`'s own: as if the draw had not been taken. Words go out in
/// `rng`'s order (a 64-bit draw is its next two 32-bit words, the first one
/// low, as block generators such as ChaCha give them).
struct Replay<'a, R> {
    pending: Pending,
    rng: &'a mut R,
}

impl<R: RngCore> RngCore for Replay<'_, R> {
    fn next_u32(&mut self) -> u32 {
        match core::mem::replace(&mut self.pending, Pending::None) {
            Pending::None => self.rng.next_u32(),
            Pending::Word64(w) => {
                self.pending = Pending::Word32((w >> 32) as u32);
                w as u32
            }
            Pending::Word32(w) => w,
        }
    }

    fn next_u64(&mut self) -> u64 {
        match core::mem::replace(&mut self.pending, Pending::None) {
            Pending::None => self.rng.next_u64(),
            Pending::Word64(w) => w,
            Pending::Word32(w) => u64::from(w) | (u64::from(self.rng.next_u32()) << 32),
        }
    }

    fn fill_bytes(&mut self, dest: &mut [u8]) {
        rand_core::impls::fill_bytes_via_next(self, dest)
    }
}

/// A source of given 64-bit draws (then all ones), to read the strip table.
struct Scripted {
    words: [u64; 2],
    next: usize,
}

impl RngCore for Scripted {
    fn next_u32(&mut self) -> u32 {
        self.next_u64() as u32
    }

    fn next_u64(&mut self) -> u64 {
        let w = self.words.get(self.next).copied().unwrap_or(u64::MAX);
        self.next += 1;
        w
    }

    fn fill_bytes(&mut self, dest: &mut [u8]) {
        rand_core::impls::fill_bytes_via_next(self, dest)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    // Named, not by the globs: proptest's prelude has an `RngCore` too.
    use rand::{RngCore, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// `RangeNoise` against `Normal::sample` on two copies of one stream,
    /// with uniform draws between the samples as the LiDAR model makes them:
    /// the same bits, and the streams in the same place after.
    fn same_stream(seed: u64, sd: f32, samples: usize) {
        let normal = Normal::new(0.0, sd).unwrap();
        let noise = RangeNoise::new(normal);
        let mut a = ChaCha8Rng::seed_from_u64(seed);
        let mut b = a.clone();
        for k in 0..samples {
            if k % 3 == 0 {
                assert_eq!(a.next_u32(), b.next_u32());
            }
            let (x, y) = (noise.sample(&mut a), normal.sample(&mut b));
            assert_eq!(x.to_bits(), y.to_bits(), "sample {k}: {x} against {y}");
        }
        assert_eq!(a.get_word_pos(), b.get_word_pos());
    }

    #[test]
    fn a_million_samples_are_normals_bit_for_bit() {
        // About 1 % of draws leave the quick path, a few hundred the tail.
        same_stream(7, 0.012, 1_000_000);
    }

    #[test]
    fn the_strip_table_falls_and_ends_at_zero() {
        let noise = RangeNoise::new(Normal::new(0.0, 1.0).unwrap());
        assert!(
            (noise.x[1] - 3.654_152_885_361_009).abs() < 1e-12,
            "{}",
            noise.x[1]
        );
        assert!(noise.x.windows(2).all(|w| w[0] > w[1]));
        assert_eq!(noise.x[STRIPS], 0.0);
    }

    #[test]
    fn noise_statistics() {
        let noise = RangeNoise::new(Normal::new(0.5, 0.01).unwrap());
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| f64::from(noise.sample(&mut rng))).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        assert!((mean - 0.5).abs() < 1e-4, "mean {mean}");
        assert!((sd - 0.01).abs() < 1e-4, "sd {sd}");
    }

    #[test]
    fn replay_gives_the_taken_draw_back_in_word_order() {
        let mut a = ChaCha8Rng::seed_from_u64(9);
        let mut b = a.clone();
        let w = a.next_u64();
        let mut r = Replay {
            pending: Pending::Word64(w),
            rng: &mut a,
        };
        assert_eq!(r.next_u32(), b.next_u32());
        assert_eq!(r.next_u64(), b.next_u64());
        assert_eq!(r.next_u32(), b.next_u32());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]
        #[test]
        fn any_seed_and_deviation_matches(seed in any::<u64>(), sd in 1e-4f32..2.0) {
            same_stream(seed, sd, 5_000);
        }
    }
}
