//! Configuration matrices (eq. 7), residuals (eq. 3-5) and `A F A^T = G`.

use super::bounded::Bounded;
use super::circle::{Circle, G_INVERSE};
use crate::real::Real;
use nalgebra::{Matrix3, Matrix4, Vector4};

/// How two circles of a configuration meet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Interaction<T> {
    /// Externally tangent: `h = 1`.
    ExternalTangent,
    /// Internally tangent: `h = -1`.
    InternalTangent,
    /// Crossing at angle `phi`: `h = cos(phi)` (a soft fingertip).
    Angle {
        /// The angle of intersection, radians.
        phi: T,
    },
    /// Whatever the geometry gives: `h = (d^2 - r1^2 - r2^2) / (2 r1 r2)`.
    Geometric,
}

impl<T: Real> Interaction<T> {
    fn value(&self, a: &Circle<T>, b: &Circle<T>) -> T {
        match *self {
            Interaction::ExternalTangent => T::one(),
            Interaction::InternalTangent => -T::one(),
            Interaction::Angle { phi } => phi.cosine(),
            Interaction::Geometric => a.pedoe_product(b),
        }
    }
}

/// The pairwise interactions of four circles (symmetric; the diagonal is -1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interactions<T> {
    pairs: [[Interaction<T>; 4]; 4],
}

impl<T: Real> Default for Interactions<T> {
    fn default() -> Self {
        Self::geometric()
    }
}

impl<T: Real> Interactions<T> {
    /// Every pair computed from the geometry.
    pub fn geometric() -> Self {
        Interactions {
            pairs: [[Interaction::Geometric; 4]; 4],
        }
    }

    /// Sets the interaction of circles `i` and `j` (both orders); indices
    /// above 3 are ignored.
    #[must_use]
    pub fn with(mut self, i: usize, j: usize, interaction: Interaction<T>) -> Self {
        if let Some(cell) = self.pairs.get_mut(i).and_then(|row| row.get_mut(j)) {
            *cell = interaction;
        }
        if let Some(cell) = self.pairs.get_mut(j).and_then(|row| row.get_mut(i)) {
            *cell = interaction;
        }
        self
    }

    /// The interaction of circles `i` and `j`.
    pub fn get(&self, i: usize, j: usize) -> Option<Interaction<T>> {
        self.pairs.get(i)?.get(j).copied()
    }
}

/// The configuration matrix `f`: -1 on the diagonal, `f_ij` from the
/// interactions elsewhere.
pub fn configuration_matrix<T: Real>(
    circles: &[Circle<T>; 4],
    interactions: &Interactions<T>,
) -> Matrix4<T> {
    Matrix4::from_fn(|i, j| {
        if i == j {
            return -T::one();
        }
        match (circles.get(i), circles.get(j), interactions.get(i, j)) {
            (Some(a), Some(b), Some(interaction)) => interaction.value(a, b),
            _ => T::zero(),
        }
    })
}

/// Why residuals could not be computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CircleError {
    /// The configuration matrix is singular (rank below 4, e.g. eq. 12): the
    /// circles are not independent and `F = f^-1` does not exist.
    Singular {
        /// `|det f|` divided by the product of the rows' norms (Hadamard's
        /// bound), 0 for an exactly singular matrix.
        relative_determinant: f64,
    },
    /// A radius is not finite and positive, or a centre not finite.
    BadCircle {
        /// Which circle (0 to 3).
        index: u8,
    },
}

impl core::fmt::Display for CircleError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            CircleError::Singular {
                relative_determinant,
            } => write!(
                f,
                "the configuration matrix is singular (relative determinant {relative_determinant:e}): the circles are not independent"
            ),
            CircleError::BadCircle { index } => write!(
                f,
                "circle {index} has a non-finite centre or a non-positive radius"
            ),
        }
    }
}

impl core::error::Error for CircleError {}

/// The residuals of eq. 3-5: `b^T F b`, `x'^T F x' + 1`, `y'^T F y' + 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Residuals<T> {
    /// Eq. 3 (curvatures).
    pub eq3: T,
    /// Eq. 4 (reduced x).
    pub eq4: T,
    /// Eq. 5 (reduced y).
    pub eq5: T,
}

/// The residuals as `numerator / det f`, with `F = adj(f) / det f`:
/// `n3 = b^T adj(f) b`, `n4 = x'^T adj(f) x' + det f`, `n5` likewise. The
/// numerators are smooth where `f` is singular, which is what the root
/// finder needs to tell a root from a pole.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Numerators<T> {
    /// `det f`.
    pub determinant: T,
    /// Numerators of eq. 3, 4 and 5.
    pub n: [T; 3],
}

fn check_circles<T: Real>(circles: &[Circle<T>; 4]) -> Result<(), CircleError> {
    for (index, c) in (0u8..).zip(circles) {
        if !(c.radius.is_finite()
            && c.radius > T::zero()
            && c.centre.x.is_finite()
            && c.centre.y.is_finite())
        {
            return Err(CircleError::BadCircle { index });
        }
    }
    Ok(())
}

/// The adjugate (transposed cofactor matrix) of a 4x4 matrix.
pub fn adjugate<T: Real>(m: &Matrix4<T>) -> Matrix4<T> {
    Matrix4::from_fn(|i, j| {
        // Cofactor C_ji: delete row j and column i.
        let minor = Matrix3::from_fn(|r, c| {
            let row = if r < j { r } else { r + 1 };
            let col = if c < i { c } else { c + 1 };
            m.get((row, col)).copied().unwrap_or_else(T::zero)
        });
        let sign = if (i + j) % 2 == 0 {
            T::one()
        } else {
            -T::one()
        };
        sign * minor.determinant()
    })
}

fn quadratic<T: Real>(v: &Vector4<T>, m: &Matrix4<T>) -> T {
    v.dot(&(m * v))
}

fn columns<T: Real>(circles: &[Circle<T>; 4]) -> [Vector4<T>; 4] {
    circles.map(|c| c.pedoe_vector())
}

/// Curvature and reduced-position vectors `b`, `x'`, `y'` of eq. 6.
fn eq6_vectors<T: Real>(circles: &[Circle<T>; 4]) -> [Vector4<T>; 3] {
    let [a, b, c, d] = columns(circles);
    [
        Vector4::new(a.x, b.x, c.x, d.x),
        Vector4::new(a.z, b.z, c.z, d.z),
        Vector4::new(a.w, b.w, c.w, d.w),
    ]
}

/// Numerators and determinant of eq. 3-5. Never fails on a singular `f`.
pub fn numerators<T: Real>(
    circles: &[Circle<T>; 4],
    f: &Matrix4<T>,
) -> Result<Numerators<T>, CircleError> {
    check_circles(circles)?;
    let adj = adjugate(f);
    let det = f.determinant();
    let [b, x, y] = eq6_vectors(circles);
    Ok(Numerators {
        determinant: det,
        n: [
            quadratic(&b, &adj),
            quadratic(&x, &adj) + det,
            quadratic(&y, &adj) + det,
        ],
    })
}

/// A circle whose centre and radius are known to within error bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundedCircle {
    /// Centre abscissa.
    pub x: Bounded,
    /// Centre ordinate.
    pub y: Bounded,
    /// Radius.
    pub radius: Bounded,
}

impl BoundedCircle {
    /// A circle given exactly.
    pub fn exact(circle: &Circle<f64>) -> Self {
        BoundedCircle {
            x: Bounded::exact(circle.centre.x),
            y: Bounded::exact(circle.centre.y),
            radius: Bounded::exact(circle.radius),
        }
    }

    /// The circle's values, without their bounds.
    pub fn circle(&self) -> Circle<f64> {
        Circle::new(self.x.value, self.y.value, self.radius.value)
    }

    fn pedoe_vector(&self) -> [Bounded; 4] {
        let (x, y, r) = (self.x, self.y, self.radius);
        [
            1.0 / r,
            (x.squared() + y.squared() - r.squared()) / r,
            x / r,
            y / r,
        ]
    }

    fn pedoe_product(&self, other: &BoundedCircle) -> Bounded {
        let (dx, dy) = (self.x - other.x, self.y - other.y);
        (dx.squared() + dy.squared() - self.radius.squared() - other.radius.squared())
            / (2.0 * self.radius * other.radius)
    }
}

/// [`Numerators`] with each value's rounding-error bound (see
/// [`super::bounded`]), computed in the same pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundedNumerators {
    /// `det f`.
    pub determinant: Bounded,
    /// Numerators of eq. 3, 4 and 5.
    pub n: [Bounded; 3],
}

fn determinant3(m: &[[Bounded; 3]; 3]) -> Bounded {
    let [[a, b, c], [d, e, f], [g, h, i]] = *m;
    a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
}

/// Determinant and numerators of eq. 3-5 with rounding bounds: the
/// configuration matrix from `interactions` (as [`configuration_matrix`]),
/// its adjugate by cofactors, the determinant by expansion along the first
/// row. The values agree with [`numerators`] to within the bounds. Never fails
/// on a singular `f`; a circle with a non-finite or non-positive radius is
/// [`CircleError::BadCircle`].
pub fn bounded_numerators(
    circles: &[BoundedCircle; 4],
    interactions: &Interactions<f64>,
) -> Result<BoundedNumerators, CircleError> {
    check_circles(&circles.map(|c| c.circle()))?;
    let mut f = [[Bounded::exact(-1.0); 4]; 4];
    for (i, row) in f.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            if i == j {
                continue;
            }
            let (Some(a), Some(b)) = (circles.get(i), circles.get(j)) else {
                continue;
            };
            *cell = match interactions.get(i, j) {
                Some(Interaction::ExternalTangent) => Bounded::exact(1.0),
                Some(Interaction::InternalTangent) => Bounded::exact(-1.0),
                Some(Interaction::Angle { phi }) => Bounded::rounded(phi.cosine()),
                Some(Interaction::Geometric) | None => a.pedoe_product(b),
            };
        }
    }
    let cofactor = |row: usize, column: usize| {
        let minor: [[Bounded; 3]; 3] = core::array::from_fn(|r| {
            let r = if r < row { r } else { r + 1 };
            core::array::from_fn(|c| {
                let c = if c < column { c } else { c + 1 };
                f.get(r)
                    .and_then(|cells| cells.get(c))
                    .copied()
                    .unwrap_or(Bounded::exact(0.0))
            })
        });
        let d = determinant3(&minor);
        if (row + column).is_multiple_of(2) {
            d
        } else {
            -d
        }
    };
    // cofactors[i][j] = C_ij; the adjugate is its transpose.
    let cofactors: [[Bounded; 4]; 4] =
        core::array::from_fn(|i| core::array::from_fn(|j| cofactor(i, j)));
    let zero = Bounded::exact(0.0);
    let [first_row, ..] = f;
    let [first_cofactors, ..] = cofactors;
    let determinant = first_row
        .iter()
        .zip(&first_cofactors)
        .fold(zero, |acc, (&entry, &c)| acc + entry * c);
    let vectors = circles.map(|c| c.pedoe_vector());
    let component =
        |k: usize| -> [Bounded; 4] { vectors.map(|v| v.get(k).copied().unwrap_or(zero)) };
    // v^T adj(f) v = sum_ij v_i C_ji v_j.
    let quadratic = |v: [Bounded; 4]| {
        let mut sum = zero;
        for (vi, column) in v.iter().zip(0..) {
            for (vj, row) in v.iter().zip(&cofactors) {
                let c = row.get(column).copied().unwrap_or(zero);
                sum = sum + *vi * c * *vj;
            }
        }
        sum
    };
    Ok(BoundedNumerators {
        determinant,
        n: [
            quadratic(component(0)),
            quadratic(component(2)) + determinant,
            quadratic(component(3)) + determinant,
        ],
    })
}

fn relative_determinant<T: Real>(f: &Matrix4<T>) -> T {
    let bound = f
        .row_iter()
        .fold(T::one(), |acc, row| acc * row.norm_squared().square_root());
    if bound > T::zero() {
        f.determinant().abs() / bound
    } else {
        T::zero()
    }
}

/// Below this (times epsilon) the relative determinant counts as zero.
const SINGULAR_EPSILONS: f64 = 64.0;

fn inverse<T: Real>(f: &Matrix4<T>) -> Result<Matrix4<T>, CircleError> {
    let relative = relative_determinant(f);
    let singular = CircleError::Singular {
        relative_determinant: relative.to_f64(),
    };
    if !relative.is_finite() || relative <= T::of(SINGULAR_EPSILONS) * T::EPSILON {
        return Err(singular);
    }
    f.try_inverse().ok_or(singular)
}

/// The residuals of eq. 3-5, or [`CircleError::Singular`].
pub fn residuals<T: Real>(
    circles: &[Circle<T>; 4],
    f: &Matrix4<T>,
) -> Result<Residuals<T>, CircleError> {
    check_circles(circles)?;
    let big_f = inverse(f)?;
    let [b, x, y] = eq6_vectors(circles);
    Ok(Residuals {
        eq3: quadratic(&b, &big_f),
        eq4: quadratic(&x, &big_f) + T::one(),
        eq5: quadratic(&y, &big_f) + T::one(),
    })
}

/// `max |A F A^T - G|` over the 16 entries (eq. 2). Zero, up to rounding,
/// when `f` holds the circles' actual Pedoe products.
pub fn identity_defect<T: Real>(
    circles: &[Circle<T>; 4],
    f: &Matrix4<T>,
) -> Result<T, CircleError> {
    check_circles(circles)?;
    let big_f = inverse(f)?;
    let [c0, c1, c2, c3] = columns(circles);
    let a = Matrix4::from_columns(&[c0, c1, c2, c3]);
    Ok((a * big_f * a.transpose() - G_INVERSE::<T>()).abs().max())
}

/// The circles of the case study (Figure 1, Table 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CircleName {
    /// Thumb tip.
    T,
    /// The virtual circle of radius R.
    R,
    /// Index fingertip.
    I,
    /// The object, one curvature.
    O,
    /// Object curvature at the index contact.
    O1,
    /// Object curvature at the thumb contact.
    O2,
}

impl CircleName {
    /// Every name.
    pub const ALL: [CircleName; 6] = [
        CircleName::T,
        CircleName::R,
        CircleName::I,
        CircleName::O,
        CircleName::O1,
        CircleName::O2,
    ];

    /// `"T"`, `"R"`, ...
    pub const fn label(self) -> &'static str {
        match self {
            CircleName::T => "T",
            CircleName::R => "R",
            CircleName::I => "I",
            CircleName::O => "O",
            CircleName::O1 => "O1",
            CircleName::O2 => "O2",
        }
    }
}

/// The six fingertip-grasp configurations of eq. 7.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Configuration {
    /// T, R, I, O: a circular object.
    Trio,
    /// T, I, O1, O2.
    Tio1o2,
    /// T, R, O1, O2.
    Tro1o2,
    /// R, I, O1, O2.
    Rio1o2,
    /// T, R, I, O1.
    Trio1,
    /// T, R, I, O2.
    Trio2,
}

impl Configuration {
    /// Every configuration.
    pub const ALL: [Configuration; 6] = [
        Configuration::Trio,
        Configuration::Tio1o2,
        Configuration::Tro1o2,
        Configuration::Rio1o2,
        Configuration::Trio1,
        Configuration::Trio2,
    ];

    /// The name as the seed writes it.
    pub const fn name(self) -> &'static str {
        match self {
            Configuration::Trio => "TRIO",
            Configuration::Tio1o2 => "TIO1O2",
            Configuration::Tro1o2 => "TRO1O2",
            Configuration::Rio1o2 => "RIO1O2",
            Configuration::Trio1 => "TRIO1",
            Configuration::Trio2 => "TRIO2",
        }
    }

    /// The configuration called `name` (case-insensitive).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(name))
    }

    /// The four circles, in matrix order.
    pub const fn circles(self) -> [CircleName; 4] {
        use CircleName::*;
        match self {
            Configuration::Trio => [T, R, I, O],
            Configuration::Tio1o2 => [T, I, O1, O2],
            Configuration::Tro1o2 => [T, R, O1, O2],
            Configuration::Rio1o2 => [R, I, O1, O2],
            Configuration::Trio1 => [T, R, I, O1],
            Configuration::Trio2 => [T, R, I, O2],
        }
    }

    /// The externally tangent pairs (`h = 1` in eq. 7), as indices into
    /// [`Configuration::circles`]; every other pair is geometric.
    pub const fn tangent_pairs(self) -> &'static [(usize, usize)] {
        match self {
            Configuration::Trio => &[(0, 1), (0, 3), (1, 2), (2, 3)],
            Configuration::Tio1o2 => &[(0, 3), (1, 2)],
            Configuration::Tro1o2 => &[(0, 1), (0, 3)],
            Configuration::Rio1o2 => &[(0, 1), (1, 2)],
            Configuration::Trio1 => &[(0, 1), (1, 2), (2, 3)],
            Configuration::Trio2 => &[(0, 1), (1, 2), (0, 3)],
        }
    }

    /// The interactions of eq. 7.
    pub fn interactions<T: Real>(self) -> Interactions<T> {
        self.tangent_pairs()
            .iter()
            .fold(Interactions::geometric(), |acc, &(i, j)| {
                acc.with(i, j, Interaction::ExternalTangent)
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq_12_is_a_singular_configuration_not_a_nan() {
        // The hand fully encompasses a circular object: C3 = C4.
        let circles: [Circle<f64>; 4] = [
            Circle::new(0.0, 0.0, 1.0),
            Circle::new(0.0, 3.0, 2.0),
            Circle::new(3.0, 3.0, 1.0),
            Circle::new(3.0, 3.0, 1.0),
        ];
        let f = configuration_matrix(&circles, &Interactions::geometric());
        assert!(matches!(
            residuals(&circles, &f),
            Err(CircleError::Singular { .. })
        ));
        let numerators = numerators(&circles, &f).unwrap();
        assert!(numerators.determinant.abs() < 1e-9);
    }

    #[test]
    fn adjugate_times_matrix_is_the_determinant() {
        let m = Matrix4::new(
            2.0, 1.0, 0.5, -1.0, 0.3, -2.0, 1.0, 0.0, 1.0, 1.0, 3.0, 0.2, -0.5, 0.0, 1.0, 1.5,
        );
        let product = adjugate(&m) * m;
        let det = m.determinant();
        assert!((product - Matrix4::identity() * det).abs().max() < 1e-12);
    }
}
