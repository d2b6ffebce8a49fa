//! Power-grasp classification by the grasp cohesive index (seed 004,
//! section 3.2, Fig. 13): the discrimination function
//! `tau_i = exp(-1/2 ((x - mu_i) / sigma_i)^2)` of each category's mean
//! and deviation (Tables 7, 8, 10), the largest wins; a cylindrical grasp
//! whose thumb is abducted more than 45 degrees from its standard position
//! is a type-2 coal-hammer grasp.

use crate::real::Real;

/// A volar (power) grasp category.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PowerGrasp {
    /// Cylindrical power grasp (Table 7: 0.528, 0.017), `{(0)(1)(2345)}`.
    Cylindrical,
    /// Type-1 coal-hammer grasp (Table 8: 0.666, 0.016), `{(0)(2345)}`.
    CoalHammerType1,
    /// Spherical power grasp (Table 10: 0.409, 0.051).
    Spherical,
    /// A cylindrical index with the thumb abducted beyond 45 degrees.
    CoalHammerType2,
}

impl PowerGrasp {
    /// The categories with a discrimination function, in table order.
    pub const DISCRIMINATED: [PowerGrasp; 3] = [
        PowerGrasp::Cylindrical,
        PowerGrasp::CoalHammerType1,
        PowerGrasp::Spherical,
    ];

    /// `(mu, sigma)` of the category's grasp cohesive index.
    pub const fn statistics(self) -> (f64, f64) {
        match self {
            PowerGrasp::Cylindrical | PowerGrasp::CoalHammerType2 => (0.528, 0.017),
            PowerGrasp::CoalHammerType1 => (0.666, 0.016),
            PowerGrasp::Spherical => (0.409, 0.051),
        }
    }

    /// A lower-case name.
    pub const fn name(self) -> &'static str {
        match self {
            PowerGrasp::Cylindrical => "cylindrical-power",
            PowerGrasp::CoalHammerType1 => "coal-hammer-type-1",
            PowerGrasp::Spherical => "spherical-power",
            PowerGrasp::CoalHammerType2 => "coal-hammer-type-2",
        }
    }
}

/// Thumb abduction beyond which a cylindrical grasp is a type-2 coal hammer.
pub const COAL_HAMMER_THUMB_DEG: f64 = 45.0;

/// `tau_i` for a grasp cohesive index `x`.
pub fn discrimination<T: Real>(x: T, category: PowerGrasp) -> T {
    let (mu, sigma) = category.statistics();
    let z = (x - T::of(mu)) / T::of(sigma);
    (-(z * z) * T::of(0.5)).exponential()
}

/// The category of a power grasp, and the three `tau`s (cylindrical,
/// type-1 coal hammer, spherical).
pub fn classify_power<T: Real>(c_eff: T, thumb_abduction_deg: T) -> (PowerGrasp, [T; 3]) {
    let taus = PowerGrasp::DISCRIMINATED.map(|c| discrimination(c_eff, c));
    let mut best = PowerGrasp::Cylindrical;
    let mut best_tau = T::zero() - T::one();
    for (category, tau) in PowerGrasp::DISCRIMINATED.iter().zip(taus) {
        if tau > best_tau {
            best = *category;
            best_tau = tau;
        }
    }
    if best == PowerGrasp::Cylindrical && thumb_abduction_deg > T::of(COAL_HAMMER_THUMB_DEG) {
        best = PowerGrasp::CoalHammerType2;
    }
    (best, taus)
}
