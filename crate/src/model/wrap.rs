//! The quadriceps wrap over a thigh-fixed cylinder standing in for the patella (method.md §7;
//! Modenese et al. 2010, Charlton & Johnson 2001), in closed form.
//!
//! Cylinder frame: origin at the centre (KJC), e_z the epicondylar axis (oriented to the
//! subject's right), e_x anterior (the thigh's X made perpendicular to e_z), e_y = e_z × e_x
//! (proximal). Angles φ are measured in the e_x-e_y plane from e_x towards e_y. The
//! quadriceps run from P (proximal, φ near +90°) over the anterior side (φ near 0) to S on the
//! tibia, i.e. clockwise: σ = -1 on both sides (both legs' frames have Z to the right, so the
//! sagittal geometry is the same).

use crate::geom::Vec3;

/// Wrap direction: clockwise about e_z, over the anterior side.
pub const SIGMA: f64 = -1.0;

/// A cylinder in some frame (the thigh's anatomical frame in the model; the lab per frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    /// Centre on the axis, m.
    pub centre: Vec3,
    /// Unit axis e_z.
    pub axis: Vec3,
    /// Unit anterior direction e_x, perpendicular to the axis.
    pub anterior: Vec3,
    /// Radius R, m.
    pub radius: f64,
}

/// What the wrap found for one path segment P -> S.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Wrap {
    /// The straight line P -> S clears the cylinder.
    Straight,
    /// The path is P -> Q -> arc -> T -> S.
    Wrapped {
        /// Tangent point from P, m.
        q: Vec3,
        /// Tangent point from S, m.
        t: Vec3,
        /// Wrap angle θ > 0, rad.
        angle: f64,
    },
    /// P lies inside the cylinder (the caller shrinks the radius: see `paths::leg_lines`).
    OriginInside,
    /// S lies inside the cylinder (likewise).
    InsertionInside,
}

impl Cylinder {
    /// Distance of a point from the cylinder's axis, m.
    pub fn radial_distance(&self, p: &Vec3) -> f64 {
        let d = p - self.centre;
        (d - self.axis * self.axis.dot(&d)).norm()
    }

    /// The path from P to S (same frame as the cylinder).
    pub fn wrap(&self, p: &Vec3, s: &Vec3) -> Wrap {
        let ex = self.anterior;
        let ez = self.axis;
        let ey = ez.cross(&ex);
        let r = self.radius;
        let (dp, ds) = (p - self.centre, s - self.centre);
        let (px, py, pz) = (dp.dot(&ex), dp.dot(&ey), dp.dot(&ez));
        let (sx, sy, sz) = (ds.dot(&ex), ds.dot(&ey), ds.dot(&ez));
        let rp = px.hypot(py);
        let rs = sx.hypot(sy);
        if rp <= r {
            return Wrap::OriginInside;
        }
        if rs <= r {
            return Wrap::InsertionInside;
        }
        // Tangent points at φ_q = φ_p + σ α_p and φ_t = φ_s − σ α_s, cos α = R / r, sin α = l / r
        // (l the tangent length): their cosines and sines by the angle-sum formulas from those of
        // φ_p (p_x / r_p, p_y / r_p) and α, without evaluating any angle (the same points as
        // through atan2, acos, cos and sin, to rounding, at a fraction of the cost).
        let lp = (rp * rp - r * r).sqrt();
        let ls = (rs * rs - r * r).sqrt();
        let (cq, sq) = ((px * r - SIGMA * py * lp) / (rp * rp), (py * r + SIGMA * px * lp) / (rp * rp));
        let (ct, st) = ((sx * r + SIGMA * sy * ls) / (rs * rs), (sy * r - SIGMA * sx * ls) / (rs * rs));
        // θ = σ (φ_t − φ_q) wrapped into (−π, π]: one atan2 of its sine and cosine.
        let theta = (SIGMA * (st * cq - ct * sq)).atan2(ct * cq + st * sq);
        if theta <= 0.0 {
            return Wrap::Straight;
        }
        // Axial positions interpolated along the unrolled path length.
        let total = lp + r * theta + ls;
        let zq = pz + (sz - pz) * lp / total;
        let zt = pz + (sz - pz) * (lp + r * theta) / total;
        let at = |c: f64, s: f64, z: f64| self.centre + ex * (r * c) + ey * (r * s) + ez * z;
        Wrap::Wrapped { q: at(cq, sq, zq), t: at(ct, st, zt), angle: theta }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cyl() -> Cylinder {
        Cylinder { centre: Vec3::zeros(), axis: Vec3::z(), anterior: Vec3::x(), radius: 0.035 }
    }

    #[test]
    fn tangent_points_are_on_the_cylinder_and_tangent() {
        let c = cyl();
        let p = Vec3::new(0.04, 0.2, 0.01);
        let s = Vec3::new(-0.045, -0.035, -0.005);
        let Wrap::Wrapped { q, t, angle } = c.wrap(&p, &s) else { panic!("expected a wrap") };
        assert!(angle > 0.0);
        for (end, tp) in [(p, q), (s, t)] {
            let radial = Vec3::new(tp.x, tp.y, 0.0);
            assert!((radial.norm() - 0.035).abs() < 1e-12);
            // Tangency: the in-plane segment end->tangent point is perpendicular to the radius.
            let d = Vec3::new(end.x - tp.x, end.y - tp.y, 0.0);
            assert!(d.dot(&radial).abs() < 1e-12 * d.norm());
        }
    }

    #[test]
    fn a_line_clear_of_the_cylinder_stays_straight() {
        let c = cyl();
        assert_eq!(c.wrap(&Vec3::new(0.08, 0.2, 0.0), &Vec3::new(0.08, -0.1, 0.0)), Wrap::Straight);
        assert_eq!(c.wrap(&Vec3::new(0.01, 0.0, 0.0), &Vec3::new(0.08, -0.1, 0.0)), Wrap::OriginInside);
    }
}
