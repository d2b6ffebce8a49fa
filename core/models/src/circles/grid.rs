//! The scan grid: a fixed set of points on the real line, the same whatever
//! interval is searched.
//!
//! Each binary octave `[2^e, 2^(e+1))` holds `2^k` equally spaced points
//! `2^e (1 + j / 2^k)`, so the step is a fixed fraction `2^-k` to `2^-(k+1)`
//! of `|x|`: the grid resolves a residual's structure in proportion to the
//! radius, as the geometry scales with it. Below `2^finest` the step stays
//! `2^(finest - k)` down to zero; negative numbers mirror the positive ones.
//! Every point is exactly representable, and a search over `[lo, hi]`
//! samples `lo`, every grid point strictly inside, and `hi`: two searches see
//! the same samples wherever their intervals overlap, away from their ends.

/// Points per octave `2^log2_points`, uniform below `2^finest`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScanGrid {
    /// `k`: `2^k` points per octave.
    pub log2_points: i32,
    /// Below `2^finest` the spacing is uniform.
    pub finest: i32,
}

fn exponent(x: f64) -> i32 {
    // The biased exponent of a non-negative double; subnormals and zero
    // give -1023, below any `finest` in use.
    let biased = (x.to_bits() >> 52) & 0x7ff;
    i32::try_from(biased).unwrap_or(0) - 1023
}

impl ScanGrid {
    fn step(&self, magnitude: f64) -> (i32, f64) {
        let e = exponent(magnitude).max(self.finest);
        (e, libm::scalbn(1.0, e - self.log2_points))
    }

    /// The smallest grid point strictly greater than `x` (finite `x`).
    pub fn next_after(&self, x: f64) -> f64 {
        if x < 0.0 {
            return -self.previous_before(-x);
        }
        let (_, step) = self.step(x);
        (libm::floor(x / step) + 1.0) * step
    }

    /// The largest grid point strictly smaller than `y > 0`.
    fn previous_before(&self, y: f64) -> f64 {
        let (e, step) = self.step(y);
        let below = (libm::ceil(y / step) - 1.0) * step;
        if e > self.finest && below < libm::scalbn(1.0, e) {
            // `y` starts its octave; the octave below is twice as fine.
            y - 0.5 * step
        } else {
            below
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GRID: ScanGrid = ScanGrid {
        log2_points: 4,
        finest: -2,
    };

    #[test]
    fn the_points_step_by_a_fraction_of_the_octave() {
        let mut x = 0.0;
        let mut points = [0.0; 40];
        for p in &mut points {
            x = GRID.next_after(x);
            *p = x;
        }
        // Uniform 1/64 up to 1/4, then 1/64 in [1/4, 1/2), 1/32 in [1/2, 1)...
        assert_eq!(points[0], 1.0 / 64.0);
        assert_eq!(points[15], 0.25);
        assert_eq!(points[16], 0.25 + 1.0 / 64.0);
        assert_eq!(points[31], 0.5);
        assert_eq!(points[32], 0.5 + 1.0 / 32.0);
    }

    #[test]
    fn negative_points_mirror_positive_ones_and_the_walk_crosses_zero() {
        let mut x = -1.0;
        let mut seen = 0;
        while x < 1.0 {
            let next = GRID.next_after(x);
            assert!(next > x);
            // The mirror image is a grid point too.
            assert_eq!(GRID.next_after(-next - 1e-12), -next);
            x = next;
            seen += 1;
        }
        assert_eq!(x, 1.0);
        // Two octaves of 16 and the uniform 32 steps of [-1/4, 1/4], each side.
        assert_eq!(seen, 2 * 32 + 32);
    }

    #[test]
    fn walks_from_different_starts_meet_on_the_same_points() {
        let walk = |start: f64| {
            let mut x = start;
            let mut points = [0.0; 64];
            let mut n = 0;
            while x < 10.0 && n < 64 {
                x = GRID.next_after(x);
                if x > 3.0 {
                    points[n] = x;
                    n += 1;
                }
            }
            (points, n)
        };
        assert_eq!(walk(0.7), walk(2.9));
    }
}
