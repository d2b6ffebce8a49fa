//! The initial grasp (seed 003, section 3.2).
//!
//! Three fingertips (thumb, index, middle) touch an object whose shape is
//! known up to one dimension, at contact points known in part (their
//! heights `a`, `b`, `c` on the object, and for the parallelepiped the
//! thumb's offset `e` from the end). Unknowns, 15: the object's position
//! `O_B` and pitch-yaw-roll angles `phi` (6), each fingertip's contact
//! coordinates `(alpha, beta)` (6), and three shape unknowns: `(l, x2, x3)`
//! for the parallelepiped, `(R, psi2, psi3)` for the cylinder and the sphere.
//! Equations per finger: (1') the contact point reached through the finger
//! equals the one on the object (3), and (2') the normals agree (2
//! independent of 3): 15 in all.
//!
//! The normals: the appendix writes `^P A_T ^T n = ^P A_B ^B n`; with both
//! normals pointing out of their bodies (as the appendix's fingertip normal
//! and the object normals of section 3.2 do), at a contact they are
//! opposite, so the equation solved is `^P A_T ^T n + ^P A_B ^B n = 0`. All
//! three components are kept, and the 18 residuals are minimised by
//! Levenberg-Marquardt ([`crate::solver`]), which is Newton-Raphson with
//! damping on a system of rank 15.

use crate::kinematics::FingerGeometry;
use crate::real::Real;
use crate::solver::{LmOptions, LmReport, LmSolve, SolveError};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Known geometry of the grasped object and of its contact points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ObjectShape<T> {
    /// A box of length `length` (x), width `l` (y, unknown) and height
    /// `height` (z), centred on `O_B`. The thumb (contact 1) touches the
    /// `+y` face at `x = length/2 - e`, height `a`; index and middle the
    /// `-y` face at heights `b`, `c` (from the bottom), `x2`, `x3` unknown.
    Parallelepiped {
        /// `L`, along x.
        length: T,
        /// `H`, along z.
        height: T,
        /// Thumb contact's distance from the `+x` end.
        e: T,
        /// Contact heights from the bottom face.
        a: T,
        /// See `a`.
        b: T,
        /// See `a`.
        c: T,
    },
    /// A cylinder about `z` through `O_B`, radius `R` unknown; contact 1 at
    /// angle 0, height `a`; contacts 2 and 3 at heights `b`, `c` and angles
    /// `psi2`, `psi3` unknown.
    Cylinder {
        /// Contact heights along the axis.
        a: T,
        /// See `a`.
        b: T,
        /// See `a`.
        c: T,
    },
    /// A sphere about `O_B`, radius `R` unknown; contacts at heights `a`,
    /// `b`, `c` (z in `B`), contact 1 in the `xz` plane, 2 and 3 at azimuths
    /// `psi2`, `psi3`.
    Sphere {
        /// Contact heights.
        a: T,
        /// See `a`.
        b: T,
        /// See `a`.
        c: T,
    },
}

impl<T: Real> ObjectShape<T> {
    /// Contact point and outward normal of contact `i` (0, 1, 2) in frame
    /// `B`, for shape unknowns `s`.
    pub fn contact(&self, i: usize, s: [T; 3]) -> (Vector3<T>, Vector3<T>) {
        let half = T::of(0.5);
        let [s0, s1, s2] = s;
        match *self {
            ObjectShape::Parallelepiped {
                length,
                height,
                e,
                a,
                b,
                c,
            } => {
                let l = s0;
                match i {
                    0 => (
                        Vector3::new(length * half - e, l * half, a - height * half),
                        Vector3::y(),
                    ),
                    1 => (
                        Vector3::new(s1, -l * half, b - height * half),
                        -Vector3::y(),
                    ),
                    _ => (
                        Vector3::new(s2, -l * half, c - height * half),
                        -Vector3::y(),
                    ),
                }
            }
            ObjectShape::Cylinder { a, b, c } => {
                let r = s0;
                let (psi, z) = match i {
                    0 => (T::zero(), a),
                    1 => (s1, b),
                    _ => (s2, c),
                };
                let (sp, cp) = psi.sine_cosine();
                (
                    Vector3::new(r * cp, r * sp, z),
                    Vector3::new(cp, sp, T::zero()),
                )
            }
            ObjectShape::Sphere { a, b, c } => {
                let r = s0;
                let (psi, z) = match i {
                    0 => (T::zero(), a),
                    1 => (s1, b),
                    _ => (s2, c),
                };
                // sqrt of a negative (|z| > R) is clamped to 0: the residual
                // then stays finite and the solver moves R back up.
                let rho = (r * r - z * z).max(T::zero()).square_root();
                let (sp, cp) = psi.sine_cosine();
                let point = Vector3::new(rho * cp, rho * sp, z);
                let normal = if r.abs() > T::zero() {
                    point / r
                } else {
                    Vector3::z()
                };
                (point, normal)
            }
        }
    }
}

/// `^P A_B` from pitch, yaw and roll (appendix): `R_x(phi1) R_y(phi2) R_z(phi3)`.
pub fn pitch_yaw_roll<T: Real>(phi: [T; 3]) -> Matrix3<T> {
    let [p1, p2, p3] = phi;
    let (s1, c1) = p1.sine_cosine();
    let (s2, c2) = p2.sine_cosine();
    let (s3, c3) = p3.sine_cosine();
    Matrix3::new(
        c2 * c3,
        -c2 * s3,
        s2,
        c1 * s3 + s1 * s2 * c3,
        c1 * c3 - s1 * s2 * s3,
        -s1 * c2,
        s1 * s3 - c1 * s2 * c3,
        s1 * c3 + c1 * s2 * s3,
        c1 * c2,
    )
}

/// A solved initial grasp.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitialGrasp<T> {
    /// `^P O_B`.
    pub position: Vector3<T>,
    /// Pitch, yaw, roll.
    pub angles: [T; 3],
    /// `(alpha, beta)` of each fingertip.
    pub fingertip_contacts: [(T, T); 3],
    /// `(l, x2, x3)` or `(R, psi2, psi3)`.
    pub shape_unknowns: [T; 3],
    /// Iterations and residual.
    pub report: LmReport,
}

/// The unknowns packed for the solver.
type Unknowns<T> = SVector<T, 15>;

fn unpack<T: Real>(x: &Unknowns<T>) -> InitialGrasp<T> {
    let v = |i: usize| x.get(i).copied().unwrap_or_else(T::zero);
    InitialGrasp {
        position: Vector3::new(v(0), v(1), v(2)),
        angles: [v(3), v(4), v(5)],
        fingertip_contacts: [(v(6), v(7)), (v(8), v(9)), (v(10), v(11))],
        shape_unknowns: [v(12), v(13), v(14)],
        report: LmReport {
            iterations: 0,
            residual: 0.0,
        },
    }
}

/// The 18 residuals of (1') and (2') for three fingers at joint angles `q`.
pub fn residuals<T: Real>(
    fingers: &[FingerGeometry<T>; 3],
    q: &[[T; 4]; 3],
    shape: &ObjectShape<T>,
    x: &Unknowns<T>,
) -> SVector<T, 18> {
    Equations::new(fingers, q, shape).residuals(x)
}

/// The equations at one joint setting: the fingertip frames computed once
/// (the joints do not move during the solve).
#[derive(Clone, Copy, Debug)]
struct Equations<T: Real> {
    fingers: [FingerGeometry<T>; 3],
    frames: [(Vector3<T>, Matrix3<T>); 3],
    shape: ObjectShape<T>,
}

impl<T: Real> Equations<T> {
    /// The equations of `fingers` at `q` on `shape`, the frames computed.
    fn new(fingers: &[FingerGeometry<T>; 3], q: &[[T; 4]; 3], shape: &ObjectShape<T>) -> Self {
        let frames = core::array::from_fn(|i| match (fingers.get(i), q.get(i)) {
            (Some(finger), Some(q)) => finger.fingertip_frame(*q),
            _ => (Vector3::zeros(), Matrix3::identity()),
        });
        Equations {
            fingers: *fingers,
            frames,
            shape: *shape,
        }
    }

    /// Finger `i`'s six residuals at `x`, the object turned by `a_b`.
    // Out of line, as the two below: called from many places of one
    // iteration, inlined it would be copied into each (flash).
    #[inline(never)]
    fn finger_rows(&self, i: usize, x: &Unknowns<T>, a_b: &Matrix3<T>) -> [T; 6] {
        let v = |k: usize| x.get(k).copied().unwrap_or_else(T::zero);
        let (Some(finger), Some(frame)) = (self.fingers.get(i), self.frames.get(i)) else {
            return [T::zero(); 6];
        };
        let (on_finger, finger_normal) = finger.contact_in(frame, v(6 + 2 * i), v(7 + 2 * i));
        let (c_b, n_b) = self.shape.contact(i, [v(12), v(13), v(14)]);
        let d = on_finger - (Vector3::new(v(0), v(1), v(2)) + a_b * c_b);
        let n = finger_normal + a_b * n_b;
        [d.x, d.y, d.z, n.x, n.y, n.z]
    }

    fn orientation(x: &Unknowns<T>) -> Matrix3<T> {
        let v = |k: usize| x.get(k).copied().unwrap_or_else(T::zero);
        pitch_yaw_roll([v(3), v(4), v(5)])
    }

    #[inline(never)]
    fn residuals(&self, x: &Unknowns<T>) -> SVector<T, 18> {
        let a_b = Self::orientation(x);
        let mut out = SVector::<T, 18>::zeros();
        for (i, rows) in out.as_mut_slice().chunks_exact_mut(6).enumerate() {
            for (slot, v) in rows.iter_mut().zip(self.finger_rows(i, x, &a_b)) {
                *slot = v;
            }
        }
        out
    }

    /// Central differences ([`crate::solver::central_differences`], the
    /// same bits) that know the structure: a fingertip's `(alpha, beta)`
    /// moves only its own six rows, so those six columns evaluate one
    /// finger, not three (22 residual evaluations' worth instead of 30).
    #[inline(never)]
    fn jacobian(&self, x: &Unknowns<T>) -> SMatrix<T, 18, 15> {
        let relative = crate::solver::difference_step::<T>();
        let mut jacobian = SMatrix::<T, 18, 15>::zeros();
        let a_b = Self::orientation(x);
        for (k, column) in jacobian.as_mut_slice().chunks_exact_mut(18).enumerate() {
            let xk = x.get(k).copied().unwrap_or_else(T::zero);
            let h = relative * xk.abs().max(T::one());
            let (mut plus, mut minus) = (*x, *x);
            if let (Some(p), Some(m)) = (plus.get_mut(k), minus.get_mut(k)) {
                *p += h;
                *m -= h;
            }
            if (6..12).contains(&k) {
                let i = (k - 6) / 2;
                let up = self.finger_rows(i, &plus, &a_b);
                let down = self.finger_rows(i, &minus, &a_b);
                let rows = column.iter_mut().skip(6 * i).take(6);
                for (slot, (a, b)) in rows.zip(up.into_iter().zip(down)) {
                    *slot = (a - b) / (h + h);
                }
            } else {
                let (up, down) = (self.residuals(&plus), self.residuals(&minus));
                for (slot, (a, b)) in column.iter_mut().zip(up.iter().zip(down.iter())) {
                    *slot = (*a - *b) / (h + h);
                }
            }
        }
        jacobian
    }
}

/// Solves the initial grasp from an initial guess of the unknowns (the
/// object roughly where the fingertips are; shape unknowns roughly right).
pub fn solve_initial_grasp<T: Real>(
    fingers: &[FingerGeometry<T>; 3],
    q: &[[T; 4]; 3],
    shape: &ObjectShape<T>,
    guess: &InitialGrasp<T>,
    options: &LmOptions,
) -> Result<InitialGrasp<T>, SolveError> {
    let mut solve = InitialGraspSolve::start(fingers, q, shape, guess, options)?;
    loop {
        if let Some(done) = solve.advance(options) {
            return done;
        }
    }
}

/// [`solve_initial_grasp`] one Levenberg-Marquardt iteration at a time
/// ([`InitialGraspSolve::advance`]), for a controller that spreads it over
/// its samples: each call costs one Jacobian (22 residual evaluations'
/// worth), at most `max_trials` damped 15 x 15 solves and as many
/// residuals.
#[derive(Clone, Copy, Debug)]
pub struct InitialGraspSolve<T: Real> {
    equations: Equations<T>,
    solve: LmSolve<T, 18, 15>,
}

impl<T: Real> InitialGraspSolve<T> {
    /// The fingertip frames at `q` and the residual at `guess`.
    pub fn start(
        fingers: &[FingerGeometry<T>; 3],
        q: &[[T; 4]; 3],
        shape: &ObjectShape<T>,
        guess: &InitialGrasp<T>,
        options: &LmOptions,
    ) -> Result<Self, SolveError> {
        let equations = Equations::new(fingers, q, shape);
        let mut x0 = Unknowns::<T>::zeros();
        let values = [
            guess.position.x,
            guess.position.y,
            guess.position.z,
            guess.angles[0],
            guess.angles[1],
            guess.angles[2],
            guess.fingertip_contacts[0].0,
            guess.fingertip_contacts[0].1,
            guess.fingertip_contacts[1].0,
            guess.fingertip_contacts[1].1,
            guess.fingertip_contacts[2].0,
            guess.fingertip_contacts[2].1,
            guess.shape_unknowns[0],
            guess.shape_unknowns[1],
            guess.shape_unknowns[2],
        ];
        for (slot, v) in x0.iter_mut().zip(values) {
            *slot = v;
        }
        let solve = LmSolve::start(&|x| equations.residuals(x), x0, options)?;
        Ok(InitialGraspSolve { equations, solve })
    }

    /// One iteration: `Some` with the grasp (or why not) when the solve has
    /// ended, `None` to go on. The same `options` as at the start.
    pub fn advance(&mut self, options: &LmOptions) -> Option<Result<InitialGrasp<T>, SolveError>> {
        let equations = self.equations;
        let done = self.solve.iterate(
            &|x| equations.residuals(x),
            &|x| equations.jacobian(x),
            options,
        )?;
        Some(done.map(|(x, report)| InitialGrasp {
            report,
            ..unpack(&x)
        }))
    }

    /// [`InitialGraspSolve::advance`] with at most `trials` damped solves
    /// in this call ([`LmSolve::iterate_bounded`]): an iteration whose
    /// trials are refused goes on in the next call rather than ending the
    /// solve, so each call costs at most one Jacobian and `trials` damped
    /// solves and residuals, and the solve reaches the point
    /// [`InitialGraspSolve::advance`] reaches.
    pub fn advance_within(
        &mut self,
        options: &LmOptions,
        trials: u32,
    ) -> Option<Result<InitialGrasp<T>, SolveError>> {
        let equations = self.equations;
        let done = self.solve.iterate_bounded(
            &|x| equations.residuals(x),
            &|x| equations.jacobian(x),
            options,
            trials,
        )?;
        Some(done.map(|(x, report)| InitialGrasp {
            report,
            ..unpack(&x)
        }))
    }

    /// Iterations so far.
    pub fn iterations(&self) -> u32 {
        self.solve.iterations()
    }

    /// The residual norm so far.
    pub fn residual(&self) -> f64 {
        self.solve.residual()
    }
}

/// The circumcentre of three points and the unit normal of their plane
/// (`None` when they are collinear).
pub fn circumcentre<T: Real>(p: [Vector3<T>; 3]) -> Option<(Vector3<T>, Vector3<T>)> {
    let [a, b, c] = p;
    let (u, v) = (b - a, c - a);
    let w = u.cross(&v);
    let w2 = w.norm_squared();
    if w2 <= T::EPSILON * (u.norm_squared() * v.norm_squared()) {
        return None;
    }
    let centre =
        a + (w.cross(&u) * v.norm_squared() + v.cross(&w) * u.norm_squared()) / (T::of(2.0) * w2);
    Some((centre, w / w2.square_root()))
}

/// Why [`guess_initial_grasp`] found no starting point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GuessError {
    /// The three fingertips are (nearly) on one line.
    CollinearFingertips,
    /// The nominal dimension is not positive and finite.
    BadDimension,
}

/// A starting point for [`solve_initial_grasp`] from the joint readings
/// alone, the shape's partial knowledge and a nominal value of its unknown
/// dimension (`R` or `l`, within a few millimetres is enough).
///
/// The fingertip centres lie at `R + r` from a cylinder's axis or a
/// sphere's centre, and `l / 2 + r` off a box's mid-plane: the axis is
/// taken normal to the fingertips' plane (oriented along the palm's `+z`)
/// through their circumcentre, `x` towards the thumb; for a box, `y` from
/// the two fingers towards the thumb and `z` from the height difference of
/// the fingers' contacts (or the palm's `z` when they are at one height).
/// Each fingertip's contact coordinates point at the object. Cost: a few
/// dozen flops and three forward kinematics.
pub fn guess_initial_grasp<T: Real>(
    fingers: &[FingerGeometry<T>; 3],
    q: &[[T; 4]; 3],
    shape: &ObjectShape<T>,
    nominal: T,
) -> Result<InitialGrasp<T>, GuessError> {
    if !(nominal.is_finite() && nominal > T::zero()) {
        return Err(GuessError::BadDimension);
    }
    let [f0, f1, f2] = fingers;
    let [q0, q1, q2] = q;
    let tips = [
        f0.fingertip_origin(*q0),
        f1.fingertip_origin(*q1),
        f2.fingertip_origin(*q2),
    ];
    let [t0, t1, t2] = tips;
    let r_tip = f0.fingertip_radius;
    let half = T::of(0.5);
    let (position, orientation, shape_unknowns) = match *shape {
        ObjectShape::Cylinder { a, b, c } | ObjectShape::Sphere { a, b, c } => {
            let (centre, mut z) = circumcentre(tips).ok_or(GuessError::CollinearFingertips)?;
            if z.z < T::zero() {
                z = -z;
            }
            let radial = t0 - centre - z * (t0 - centre).dot(&z);
            let x = crate::real::try_unit(&radial, T::EPSILON)
                .ok_or(GuessError::CollinearFingertips)?;
            let orientation = Matrix3::from_columns(&[x, z.cross(&x), z]);
            let third = T::of(1.0 / 3.0);
            let mean_height = (a + b + c) * third;
            let (radius, position) = match shape {
                ObjectShape::Cylinder { .. } => (
                    (t0 - centre).norm_squared().square_root() - r_tip,
                    centre - z * mean_height,
                ),
                _ => {
                    let scale = (nominal + r_tip) / nominal;
                    (nominal, centre - z * (mean_height * scale))
                }
            };
            let azimuth = |t: Vector3<T>| {
                let d = orientation.transpose() * (t - position);
                d.y.arc_tangent2(d.x)
            };
            (position, orientation, [radius, azimuth(t1), azimuth(t2)])
        }
        ObjectShape::Parallelepiped {
            length,
            height,
            e,
            a,
            b,
            c,
        } => {
            let fingers_mid = (t1 + t2) * half;
            let y = crate::real::try_unit(&(t0 - fingers_mid), T::EPSILON)
                .ok_or(GuessError::CollinearFingertips)?;
            let across = t1 - t2;
            let across = across - y * across.dot(&y);
            let z = if (b - c).abs() > T::of(5.0) {
                across * (b - c).signum()
            } else {
                Vector3::z() - y * y.z
            };
            let z = crate::real::try_unit(&z, T::EPSILON).ok_or(GuessError::CollinearFingertips)?;
            let x = y.cross(&z);
            let orientation = Matrix3::from_columns(&[x, y, z]);
            let width = (t0 - fingers_mid).dot(&y) - T::of(2.0) * r_tip;
            let thumb_contact = Vector3::new(length * half - e, width * half, a - height * half);
            let position = t0 - y * r_tip - orientation * thumb_contact;
            let along = |t: Vector3<T>| (orientation.transpose() * (t - position)).x;
            (position, orientation, [width, along(t1), along(t2)])
        }
    };
    let angles = crate::grasp::tracking::pitch_yaw_roll_of(&orientation);
    let toward = |finger: &FingerGeometry<T>, q: [T; 4], tip: Vector3<T>| {
        let target = match *shape {
            ObjectShape::Parallelepiped { .. } => {
                let side = if (tip - position).dot(&orientation.column(1)) > T::zero() {
                    -T::one()
                } else {
                    T::one()
                };
                tip + orientation.column(1) * side
            }
            _ => position + orientation.column(2) * (tip - position).dot(&orientation.column(2)),
        };
        let d = finger.orientation(q).transpose() * (target - tip);
        let d = crate::real::try_unit(&d, T::EPSILON).unwrap_or_else(Vector3::x);
        (
            d.z.clamp(-T::one(), T::one()).arc_sine(),
            d.y.arc_tangent2(d.x),
        )
    };
    Ok(InitialGrasp {
        position,
        angles,
        fingertip_contacts: [
            toward(f0, *q0, t0),
            toward(f1, *q1, t1),
            toward(f2, *q2, t2),
        ],
        shape_unknowns,
        report: LmReport {
            iterations: 0,
            residual: 0.0,
        },
    })
}

impl<T: Real> InitialGrasp<T> {
    /// The grasp as the tracker's starting state at joint angles `q`, with
    /// the surface under each fingertip.
    pub fn tracking_start(
        &self,
        shape: &ObjectShape<T>,
        q: [[T; 4]; 3],
    ) -> (
        crate::grasp::tracking::TrackState<T>,
        [crate::grasp::tracking::Surface<T>; 3],
    ) {
        use crate::grasp::tracking::{Contact, Surface, TrackState};
        let s = self.shape_unknowns;
        let half = T::of(0.5);
        let contact = |i: usize| {
            let (alpha, beta) = self
                .fingertip_contacts
                .get(i)
                .copied()
                .unwrap_or((T::zero(), T::zero()));
            let (point, _) = shape.contact(i, s);
            let (eta, zeta) = match shape {
                ObjectShape::Cylinder { .. } => (point.y.arc_tangent2(point.x), point.z),
                ObjectShape::Sphere { .. } => {
                    let rho = (point.x * point.x + point.y * point.y).square_root();
                    (point.y.arc_tangent2(point.x), point.z.arc_tangent2(rho))
                }
                ObjectShape::Parallelepiped { .. } => (point.x, point.z),
            };
            Contact {
                alpha,
                beta,
                eta,
                zeta,
            }
        };
        let surface = |i: usize| match *shape {
            ObjectShape::Cylinder { .. } => Surface::Cylinder { radius: s[0] },
            ObjectShape::Sphere { .. } => Surface::Sphere { radius: s[0] },
            ObjectShape::Parallelepiped { .. } => Surface::BoxFace {
                side: if i == 0 { T::one() } else { -T::one() },
                half_width: s[0] * half,
            },
        };
        (
            TrackState {
                position: self.position,
                orientation: pitch_yaw_roll(self.angles),
                contacts: [contact(0), contact(1), contact(2)],
                q,
            },
            [surface(0), surface(1), surface(2)],
        )
    }
}

#[cfg(test)]
// The tests compare against nalgebra's own f64 functions.
#[allow(clippy::disallowed_methods)]
mod tests;
