//! Virtual fingers and the grasp cohesive index (seed 004, section 2.5).
//!
//! * Degree of force coupling `D_c(i, j) = f_i . f_j / (|f_i| |f_j|)`.
//! * Membership index `m_ij = min(|f_i|, |f_j|) / max(|f_i|, |f_j|) (1 +
//!   D_c) / 2`, in `[0, 1]`, `m_ii = 1`, `m_ij = m_ji`.
//! * Composite fingers (several contacts of one finger, section 2.5.4):
//!   `m = 1/2 (prod_q max_p m_pq + prod_p max_q m_pq)`, which is the rule of
//!   section 2.5.2 when one finger has a single contact.
//! * Cohesive index of a virtual finger, `C_VF = (prod_{i<j} m_ij)^xi`,
//!   `xi = 1 / C(N, 2)` (the geometric mean over the pairs; 1 for a single
//!   finger).
//! * Grasp cohesive index `C_eff = ((1 / n_VF!) prod C_VF)^(1 / n_VF)`,
//!   maximised over every partition of the contacting fingers (the palm
//!   included) into one to three virtual fingers ([`best_configurations`]).
//!
//! Everything is on fixed arrays: at most [`MAX_FINGERS`] real fingers
//! (palm, thumb and four fingers) of at most [`MAX_CONTACTS`] contacts each;
//! the search visits the 122 partitions of six fingers in place.

use crate::real::Real;
use nalgebra::Vector3;

/// Real fingers at most: the palm (0), the thumb (1), index to little (2-5).
pub const MAX_FINGERS: usize = 6;
/// Contacts of one real finger at most (three phalanges).
pub const MAX_CONTACTS: usize = 3;
/// Virtual fingers at most.
pub const MAX_VIRTUAL_FINGERS: usize = 3;

/// `D_c(i, j)`; 0 when a force is zero.
pub fn force_coupling<T: Real>(fi: &Vector3<T>, fj: &Vector3<T>) -> T {
    let n = fi.norm_squared().square_root() * fj.norm_squared().square_root();
    if n > T::zero() {
        (fi.dot(fj) / n).clamp(-T::one(), T::one())
    } else {
        T::zero()
    }
}

/// `m_ij` of two single contacts.
pub fn membership<T: Real>(fi: &Vector3<T>, fj: &Vector3<T>) -> T {
    let (a, b) = (
        fi.norm_squared().square_root(),
        fj.norm_squared().square_root(),
    );
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    if !hi.is_finite() || hi <= T::zero() {
        return T::zero();
    }
    lo / hi * (T::one() + force_coupling(fi, fj)) * T::of(0.5)
}

/// One real finger: its id (0 palm, 1 thumb, 2-5 index to little) and the
/// forces at its contacts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RealFinger<T: Real> {
    /// 0 palm, 1 thumb, 2 index, 3 middle, 4 ring, 5 little.
    pub id: u8,
    /// Contact forces (projected on the contact polygon's plane); the first
    /// `count` are used.
    pub forces: [Vector3<T>; MAX_CONTACTS],
    /// Contacts, 1 to [`MAX_CONTACTS`].
    pub count: u8,
}

impl<T: Real> RealFinger<T> {
    /// A finger with one contact.
    pub fn single(id: u8, force: Vector3<T>) -> Self {
        RealFinger {
            id,
            forces: [force; MAX_CONTACTS],
            count: 1,
        }
    }

    fn contacts(&self) -> &[Vector3<T>] {
        let n = usize::from(self.count).clamp(1, MAX_CONTACTS);
        self.forces.get(..n).unwrap_or(&[])
    }
}

/// Membership of two (possibly composite) fingers, section 2.5.4.
pub fn finger_membership<T: Real>(a: &RealFinger<T>, b: &RealFinger<T>) -> T {
    let (ca, cb) = (a.contacts(), b.contacts());
    let best_in = |f: &Vector3<T>, others: &[Vector3<T>]| {
        others
            .iter()
            .map(|g| membership(f, g))
            .fold(T::zero(), |m, v| if v > m { v } else { m })
    };
    let forward = cb.iter().fold(T::one(), |p, q| p * best_in(q, ca));
    let backward = ca.iter().fold(T::one(), |p, q| p * best_in(q, cb));
    (forward + backward) * T::of(0.5)
}

/// A real-to-virtual finger mapping: `block[k]` is the virtual finger of
/// the `k`-th real finger given to the search.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Configuration {
    /// Virtual finger per real finger (first `fingers` entries).
    pub block: [u8; MAX_FINGERS],
    /// Real fingers mapped.
    pub fingers: u8,
    /// Their ids, for the notation.
    pub ids: [u8; MAX_FINGERS],
}

impl Configuration {
    /// Virtual fingers used.
    pub fn virtual_fingers(&self) -> u8 {
        self.block
            .iter()
            .take(usize::from(self.fingers))
            .max()
            .map_or(0, |m| m + 1)
    }
}

/// The seed's notation: `{(0)(1)(2345)}`, virtual fingers in the order of
/// their first real finger.
impl core::fmt::Display for Configuration {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("{")?;
        for v in 0..self.virtual_fingers() {
            f.write_str("(")?;
            for (block, id) in self
                .block
                .iter()
                .zip(&self.ids)
                .take(usize::from(self.fingers))
            {
                if *block == v {
                    write!(f, "{id}")?;
                }
            }
            f.write_str(")")?;
        }
        f.write_str("}")
    }
}

/// A configuration and its grasp cohesive index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scored<T> {
    /// The mapping.
    pub configuration: Configuration,
    /// `C_eff`.
    pub c_eff: T,
}

/// `C_eff` of `configuration` for the pairwise memberships `m` (indexed by
/// position in the search's finger list).
pub fn grasp_cohesive_index<T: Real>(
    m: &[[T; MAX_FINGERS]; MAX_FINGERS],
    configuration: &Configuration,
) -> T {
    let n = usize::from(configuration.fingers).min(MAX_FINGERS);
    let vfs = configuration.virtual_fingers();
    let mut product = T::one();
    for v in 0..vfs {
        let mut pairs = 0u32;
        let mut prod = T::one();
        for i in 0..n {
            for j in (i + 1)..n {
                let (bi, bj) = (
                    configuration.block.get(i).copied(),
                    configuration.block.get(j).copied(),
                );
                if bi == Some(v) && bj == Some(v) {
                    pairs += 1;
                    prod *= m
                        .get(i)
                        .and_then(|row| row.get(j))
                        .copied()
                        .unwrap_or_else(T::zero);
                }
            }
        }
        let c_vf = if pairs == 0 {
            T::one()
        } else {
            prod.power(T::one() / T::of(f64::from(pairs)))
        };
        product *= c_vf;
    }
    let factorial: u32 = (1..=u32::from(vfs)).product();
    (product / T::of(f64::from(factorial))).power(T::one() / T::of(f64::from(vfs.max(1))))
}

/// The best and the runner-up configurations of `fingers` (1 to
/// [`MAX_FINGERS`]) over every partition into one to three virtual
/// fingers; `None` without fingers. Ties keep the first found (fewer
/// virtual fingers first by the `1/n_VF!` factor's design).
pub fn best_configurations<T: Real>(
    fingers: &[RealFinger<T>],
) -> Option<(Scored<T>, Option<Scored<T>>)> {
    let n = fingers.len().min(MAX_FINGERS);
    if n == 0 {
        return None;
    }
    let mut m = [[T::zero(); MAX_FINGERS]; MAX_FINGERS];
    let mut ids = [0u8; MAX_FINGERS];
    for (i, (row, a)) in m.iter_mut().zip(fingers).take(n).enumerate() {
        if let Some(slot) = ids.get_mut(i) {
            *slot = a.id;
        }
        for (cell, b) in row.iter_mut().zip(fingers).take(n) {
            *cell = finger_membership(a, b);
        }
    }
    let mut best: Option<Scored<T>> = None;
    let mut second: Option<Scored<T>> = None;
    // Restricted growth strings: block[0] = 0, block[k] <= max(block[..k]) + 1,
    // every block below MAX_VIRTUAL_FINGERS.
    let mut block = [0u8; MAX_FINGERS];
    loop {
        let configuration = Configuration {
            block,
            fingers: n as u8,
            ids,
        };
        let c_eff = grasp_cohesive_index(&m, &configuration);
        let scored = Scored {
            configuration,
            c_eff,
        };
        match best {
            Some(b) if !c_eff.is_finite() || c_eff <= b.c_eff => {
                if second.is_none_or(|s| c_eff > s.c_eff) {
                    second = Some(scored);
                }
            }
            _ => {
                second = best;
                best = Some(scored);
            }
        }
        if !next_partition(&mut block, n) {
            break;
        }
    }
    best.map(|b| (b, second))
}

/// The next restricted growth string of length `n` with values below
/// [`MAX_VIRTUAL_FINGERS`]; false after the last.
fn next_partition(block: &mut [u8; MAX_FINGERS], n: usize) -> bool {
    let limit = MAX_VIRTUAL_FINGERS as u8;
    for k in (1..n).rev() {
        let prefix_max = block.iter().take(k).copied().max().unwrap_or(0);
        let Some(&current) = block.get(k) else {
            return false;
        };
        if current <= prefix_max && current + 1 < limit {
            if let Some(slot) = block.get_mut(k) {
                *slot = current + 1;
            }
            for slot in block.iter_mut().take(n).skip(k + 1) {
                *slot = 0;
            }
            return true;
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_fingers_have_122_partitions_into_at_most_three() {
        let mut block = [0u8; MAX_FINGERS];
        let mut count = 1;
        while next_partition(&mut block, 6) {
            count += 1;
        }
        // S(6,1) + S(6,2) + S(6,3) = 1 + 31 + 90.
        assert_eq!(count, 122);
    }
}
