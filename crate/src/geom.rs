//! Geometry shared by every stage: 3-vectors, rigid frames and the least-squares rigid fit.
//!
//! Units are whatever the caller uses (the pipeline uses metres). A [`Pose`] maps local
//! coordinates to its parent's: `p_parent = rot * p_local + origin`; the columns of `rot` are the
//! local X, Y, Z axes expressed in the parent.

use nalgebra::{Matrix3, Vector3};

/// A 3-vector (m, N, N·m ... as documented where used).
pub type Vec3 = Vector3<f64>;
/// A 3×3 matrix.
pub type Mat3 = Matrix3<f64>;

/// A rigid pose: a right-handed orthonormal coordinate frame (a segment's anatomical axes, say)
/// in a parent frame. Called a pose so that "frame" in this code means a time sample only where
/// the two meet (`poses.frames[f]`: frame f's segment poses).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Columns: the frame's X, Y, Z unit axes in parent coordinates.
    pub rot: Mat3,
    /// The frame's origin in parent coordinates.
    pub origin: Vec3,
}

impl Pose {
    /// The parent frame itself.
    pub fn identity() -> Self {
        Pose { rot: Mat3::identity(), origin: Vec3::zeros() }
    }

    /// A frame from its origin and its three axes (assumed orthonormal and right-handed).
    pub fn from_axes(origin: Vec3, x: Vec3, y: Vec3, z: Vec3) -> Self {
        Pose { rot: Mat3::from_columns(&[x, y, z]), origin }
    }

    /// The local X axis in parent coordinates.
    pub fn x(&self) -> Vec3 {
        self.rot.column(0).into_owned()
    }
    /// The local Y axis in parent coordinates.
    pub fn y(&self) -> Vec3 {
        self.rot.column(1).into_owned()
    }
    /// The local Z axis in parent coordinates.
    pub fn z(&self) -> Vec3 {
        self.rot.column(2).into_owned()
    }

    /// A point given in this frame, expressed in the parent.
    #[inline]
    pub fn point_to_parent(&self, p: &Vec3) -> Vec3 {
        self.rot * p + self.origin
    }
    /// A point given in the parent, expressed in this frame.
    #[inline]
    pub fn point_to_local(&self, p: &Vec3) -> Vec3 {
        self.rot.tr_mul(&(p - self.origin))
    }
    /// A free vector (direction, force, moment) given in this frame, expressed in the parent.
    #[inline]
    pub fn vector_to_parent(&self, v: &Vec3) -> Vec3 {
        self.rot * v
    }
    /// A free vector given in the parent, expressed in this frame.
    #[inline]
    pub fn vector_to_local(&self, v: &Vec3) -> Vec3 {
        self.rot.tr_mul(v)
    }

    /// `self ∘ inner`: the frame `inner` (given in this frame) expressed in this frame's parent.
    pub fn compose(&self, inner: &Pose) -> Pose {
        Pose { rot: self.rot * inner.rot, origin: self.point_to_parent(&inner.origin) }
    }

    /// The parent expressed in this frame.
    pub fn inverse(&self) -> Pose {
        let rt = self.rot.transpose();
        Pose { rot: rt, origin: -(rt * self.origin) }
    }

    /// The mirror image of this frame through the parent's sagittal plane z = 0 (for frames
    /// whose local axes follow the X anterior, Y proximal, Z right convention, the mirrored frame
    /// keeps that convention): origin z -> -z, and the rotation conjugated by diag(1, 1, -1).
    pub fn mirrored_z(&self) -> Pose {
        let s = Mat3::from_diagonal(&Vec3::new(1.0, 1.0, -1.0));
        Pose { rot: s * self.rot * s, origin: Vec3::new(self.origin.x, self.origin.y, -self.origin.z) }
    }
}

/// Mirror a point through the sagittal plane z = 0 (right limb <-> left limb).
#[inline]
pub fn mirror_z(p: &Vec3) -> Vec3 {
    Vec3::new(p.x, p.y, -p.z)
}

/// `v` normalised, or `None` when its length is below `1e-12` (in the units of `v`).
#[inline]
pub fn unit(v: &Vec3) -> Option<Vec3> {
    let n = v.norm();
    (n > 1e-12 && n.is_finite()).then(|| v / n)
}

/// The component of `v` perpendicular to the unit vector `axis`, normalised.
pub fn perpendicular_unit(v: &Vec3, axis: &Vec3) -> Option<Vec3> {
    unit(&(v - axis * axis.dot(v)))
}

/// The rigid transform that best maps `reference` points onto `current` points in the
/// least-squares sense (Kabsch / SVD, with the reflection guard), and the RMS residual of the fit
/// (same units as the points).
///
/// Returns `None` with fewer than three points or when the reference points are (nearly)
/// collinear, so a pose is never invented from insufficient data.
pub fn rigid_fit(reference: &[Vec3], current: &[Vec3]) -> Option<(Pose, f64)> {
    let n = reference.len();
    if n < 3 || current.len() != n {
        return None;
    }
    let inv_n = 1.0 / n as f64;
    let c_ref = reference.iter().fold(Vec3::zeros(), |a, p| a + p) * inv_n;
    let c_cur = current.iter().fold(Vec3::zeros(), |a, p| a + p) * inv_n;
    let mut h = Mat3::zeros();
    let mut spread = 0.0f64;
    for (r, c) in reference.iter().zip(current) {
        let dr = r - c_ref;
        spread = spread.max(dr.norm());
        h += (c - c_cur) * dr.transpose();
    }
    // `spread > 0.0` is false for NaN too.
    if spread.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || !h.iter().all(|x| x.is_finite()) {
        return None;
    }
    // Collinearity guard: the second singular value of the centred reference cloud must not
    // vanish relative to its extent.
    let mut cov = Mat3::zeros();
    for r in reference {
        let dr = r - c_ref;
        cov += dr * dr.transpose();
    }
    // Bounded: nalgebra's plain `symmetric_eigenvalues` iterates until convergence, which a
    // non-finite or astronomically large input never reaches.
    let ev = nalgebra::SymmetricEigen::try_new(cov, f64::EPSILON, MAX_DECOMPOSITION_ITERATIONS)?.eigenvalues;
    let mut ev = [ev[0], ev[1], ev[2]];
    ev.sort_by(|a, b| b.total_cmp(a));
    if ev[1] <= 1e-8 * ev[0] {
        return None;
    }
    let rot = svd_rotation(&h)?;
    let origin = c_cur - rot * c_ref;
    let frame = Pose { rot, origin };
    let ss: f64 = reference.iter().zip(current).map(|(r, c)| (frame.point_to_parent(r) - c).norm_squared()).sum();
    Some((frame, (ss * inv_n).sqrt()))
}

/// Iteration cap of the 3×3 SVD and eigen decompositions: they converge in under 20 sweeps for
/// any finite, sensibly scaled matrix; the cap turns a pathological input into `None` instead of
/// a hang.
pub const MAX_DECOMPOSITION_ITERATIONS: usize = 200;

/// The rotation maximising tr(Rᵀ H) (Kabsch, with the reflection guard); `None` when the SVD
/// does not converge within [`MAX_DECOMPOSITION_ITERATIONS`].
fn svd_rotation(h: &Mat3) -> Option<Mat3> {
    if !h.iter().all(|x| x.is_finite()) {
        return None;
    }
    let svd = nalgebra::SVD::try_new(*h, true, true, 5.0 * f64::EPSILON, MAX_DECOMPOSITION_ITERATIONS)?;
    let (u, v_t) = (svd.u?, svd.v_t?);
    let d = (u * v_t).determinant().signum();
    Some(u * Mat3::from_diagonal(&Vec3::new(1.0, 1.0, d)) * v_t)
}

/// The orthogonal polar factor of `h` by the scaled Newton iteration
/// X <- (γ X + X⁻ᵀ / γ) / 2, γ = (‖X⁻¹‖ / ‖X‖)^½ (Higham 1986); `None` unless det h > 0 and the
/// iteration converges (then it equals the Kabsch rotation U Vᵀ).
fn polar_rotation(h: &Mat3) -> Option<Mat3> {
    if h.determinant().partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let mut x = *h;
    for _ in 0..30 {
        let inv_t = x.try_inverse()?.transpose();
        let gamma = (inv_t.norm() / x.norm()).sqrt();
        let next = (x * gamma + inv_t / gamma) * 0.5;
        let step = (next - x).norm();
        x = next;
        // Quadratic convergence: the error of `next` is about step² / 2, so after a step below
        // 1e-8 it is at rounding already (waiting for a step at rounding cost one more inverse).
        if step < 1e-8 {
            // One unscaled step polishes to machine precision.
            let inv_t = x.try_inverse()?.transpose();
            return Some((x + inv_t) * 0.5);
        }
    }
    None
}

/// A least-squares rigid fit prepared for one fixed set of reference points, fitted frame after
/// frame (a segment's tracking markers): the same answer as [`rigid_fit`], faster. The
/// reference centroid and the collinearity check are done once for the full set (again only
/// for a frame in which some markers are missing), and the rotation, the orthogonal polar
/// factor of the cross-covariance H (which is the Kabsch rotation when det H > 0), is found by
/// the scaled Newton iteration (Higham 1986) instead of an SVD; a reflected or singular H falls
/// back to the SVD.
///
/// Three markers (the usual cluster) are coplanar, so H has rank 2 and its determinant is
/// rounding noise: the polar factor of H itself is then undefined (the iteration fails, slowly,
/// and the SVD did every such frame). For them the rotation is found in closed form instead.
/// With `p₁, p₂, n` orthonormal, `n` the reference plane's normal, H maps the plane to
/// `a₁ = H p₁`, `a₂ = H p₂` (and `n` to 0); the guarded Kabsch rotation (maximising tr(Rᵀ H)
/// over proper rotations) is `R = q₁ p₁ᵀ + q₂ p₂ᵀ + (q₁ × q₂) nᵀ` with `[q₁ q₂]` the polar
/// factor of `[a₁ a₂]`. That lies in the plane of `a₁, a₂`: in its orthonormal basis
/// `e₁ = a₁ / |a₁|`, `e₂` (Gram–Schmidt) the two columns are `(α, 0)`, `(β, γ)`, `α, γ > 0`,
/// whose polar factor is the plane rotation by `atan2(−β, α + γ)`. No iteration, no SVD.
#[derive(Clone, Debug)]
pub struct RigidFitter {
    reference: Vec<Vec3>,
    centroid: Vec3,
    usable: bool,
    /// For exactly three points: the reference plane's orthonormal in-plane axes and normal.
    plane: Option<[Vec3; 3]>,
    refs: Vec<Vec3>,
    curs: Vec<Vec3>,
}

impl RigidFitter {
    /// Prepare for these reference points (for example static-trial marker positions).
    pub fn new(reference: &[Vec3]) -> Self {
        let n = reference.len().max(1) as f64;
        let centroid = reference.iter().fold(Vec3::zeros(), |a, p| a + p) / n;
        let usable = rigid_fit(reference, reference).is_some();
        let plane = match reference {
            [a, b, c] if usable => unit(&(b - a)).and_then(|p1| {
                let normal = unit(&p1.cross(&(c - a)))?;
                Some([p1, normal.cross(&p1), normal])
            }),
            _ => None,
        };
        RigidFitter { reference: reference.to_vec(), centroid, usable, plane, refs: Vec::new(), curs: Vec::new() }
    }

    /// The rotation of the fit from the cross-covariance `h`: the polar factor of `h`, or with
    /// three points the closed form for a plane (see the type's docs); the SVD when that fails.
    fn rotation(&self, h: &Mat3) -> Option<Mat3> {
        if let Some([p1, p2, normal]) = &self.plane {
            let (a1, a2) = (h * p1, h * p2);
            let alpha = a1.norm();
            let e1 = a1 / alpha;
            let beta = e1.dot(&a2);
            let w = a2 - e1 * beta;
            let gamma = w.norm();
            // Current points (nearly) collinear, or not finite: left to the SVD.
            if gamma > 1e-9 * alpha && gamma.is_finite() {
                let e2 = w / gamma;
                let r = (alpha + gamma).hypot(beta);
                let (c, s) = ((alpha + gamma) / r, -beta / r);
                let (q1, q2) = (e1 * c + e2 * s, e2 * c - e1 * s);
                return Some(q1 * p1.transpose() + q2 * p2.transpose() + q1.cross(&q2) * normal.transpose());
            }
            return svd_rotation(h);
        }
        match polar_rotation(h) {
            Some(r) => Some(r),
            None => svd_rotation(h),
        }
    }

    /// Fit the current positions (one per reference point; non-finite ones are treated as
    /// missing). `None` with fewer than three usable, non-collinear points.
    pub fn fit(&mut self, current: &[Vec3]) -> Option<(Pose, f64)> {
        debug_assert_eq!(current.len(), self.reference.len());
        let all = current.iter().all(|p| p.iter().all(|x| x.is_finite()));
        if !all {
            self.refs.clear();
            self.curs.clear();
            for (r, c) in self.reference.iter().zip(current) {
                if c.iter().all(|x| x.is_finite()) {
                    self.refs.push(*r);
                    self.curs.push(*c);
                }
            }
            return rigid_fit(&self.refs, &self.curs);
        }
        if !self.usable {
            return None;
        }
        let n = current.len() as f64;
        let c_cur = current.iter().fold(Vec3::zeros(), |a, p| a + p) / n;
        let mut h = Mat3::zeros();
        for (r, c) in self.reference.iter().zip(current) {
            h += (c - c_cur) * (r - self.centroid).transpose();
        }
        let rot = self.rotation(&h)?;
        let frame = Pose { rot, origin: c_cur - rot * self.centroid };
        let ss: f64 = self.reference.iter().zip(current).map(|(r, c)| (frame.point_to_parent(r) - c).norm_squared()).sum();
        Some((frame, (ss / n).sqrt()))
    }
}

/// Convert a `[x, y, z]` array into a [`Vec3`].
#[inline]
pub fn v3(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rigid_fit_recovers_a_known_pose() {
        let rot = nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 1.1).into_inner();
        let truth = Pose { rot, origin: Vec3::new(0.1, -2.0, 0.5) };
        let pts = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.1, 0.0, 0.0), Vec3::new(0.0, 0.2, 0.0), Vec3::new(0.0, 0.0, 0.3)];
        let cur: Vec<Vec3> = pts.iter().map(|p| truth.point_to_parent(p)).collect();
        let (f, rms) = rigid_fit(&pts, &cur).unwrap();
        assert!(rms < 1e-12);
        assert!((f.rot - rot).norm() < 1e-12);
        assert!((f.origin - truth.origin).norm() < 1e-12);
    }

    #[test]
    fn prepared_fitter_equals_the_svd_fit_frame_after_frame() {
        let pts = [Vec3::new(0.01, 0.02, 0.0), Vec3::new(0.1, 0.0, 0.03), Vec3::new(0.0, 0.2, -0.02), Vec3::new(-0.05, 0.03, 0.3)];
        let mut fitter = RigidFitter::new(&pts);
        for k in 0..200 {
            let t = k as f64 * 0.02;
            let rot = nalgebra::Rotation3::from_euler_angles(0.3 * t.sin(), -0.2 + 0.5 * t, 1.1 * t.cos()).into_inner();
            let truth = Pose { rot, origin: Vec3::new(0.1 * t, -2.0, 0.5) };
            // Noisy, deterministic.
            let cur: Vec<Vec3> =
                pts.iter().enumerate().map(|(i, p)| truth.point_to_parent(p) + Vec3::repeat(1e-3 * ((i + k) as f64).sin())).collect();
            let (a, ra) = fitter.fit(&cur).unwrap();
            let (b, rb) = rigid_fit(&pts, &cur).unwrap();
            assert!((a.rot - b.rot).norm() < 1e-10, "frame {k}");
            assert!((a.origin - b.origin).norm() < 1e-10);
            assert!((ra - rb).abs() < 1e-12);
        }
        // A missing marker falls back to the subset fit.
        let mut cur: Vec<Vec3> = pts.to_vec();
        cur[1] = Vec3::repeat(f64::NAN);
        let (a, _) = fitter.fit(&cur).unwrap();
        assert!((a.rot - Mat3::identity()).norm() < 1e-12);
    }

    #[test]
    fn three_point_fitter_equals_the_svd_fit() {
        // Three markers: coplanar, H of rank 2 (the closed form for a plane).
        let pts = [Vec3::new(0.01, 0.02, 0.0), Vec3::new(0.1, 0.0, 0.03), Vec3::new(0.0, 0.2, -0.02)];
        let mut fitter = RigidFitter::new(&pts);
        for k in 0..200 {
            let t = k as f64 * 0.02;
            let rot = nalgebra::Rotation3::from_euler_angles(0.3 * t.sin(), -0.2 + 0.5 * t, 1.1 * t.cos()).into_inner();
            let truth = Pose { rot, origin: Vec3::new(0.1 * t, -2.0, 0.5) };
            let cur: Vec<Vec3> = pts
                .iter()
                .enumerate()
                .map(|(i, p)| truth.point_to_parent(p) + Vec3::new(1e-3 * ((i + k) as f64).sin(), -2e-3 * ((i * k) as f64).cos(), 0.0))
                .collect();
            let (a, ra) = fitter.fit(&cur).unwrap();
            let (b, rb) = rigid_fit(&pts, &cur).unwrap();
            assert!((a.rot - b.rot).norm() < 1e-12, "frame {k}: {}", (a.rot - b.rot).norm());
            assert!((a.rot.determinant() - 1.0).abs() < 1e-12);
            assert!((a.origin - b.origin).norm() < 1e-12);
            assert!((ra - rb).abs() < 1e-12);
        }
    }

    #[test]
    fn rigid_fit_refuses_collinear_points() {
        let pts = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.1, 0.0, 0.0), Vec3::new(0.2, 0.0, 0.0)];
        assert!(rigid_fit(&pts, &pts).is_none());
    }

    #[test]
    fn mirrored_frame_is_right_handed() {
        let rot = nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 1.1).into_inner();
        let f = Pose { rot, origin: Vec3::new(0.1, 0.2, 0.3) }.mirrored_z();
        assert!((f.rot.determinant() - 1.0).abs() < 1e-12);
        let p = Vec3::new(0.3, -0.1, 0.05);
        let q = Pose { rot, origin: Vec3::new(0.1, 0.2, 0.3) }.point_to_parent(&p);
        assert!((f.point_to_parent(&mirror_z(&p)) - mirror_z(&q)).norm() < 1e-12);
    }
}
