//! The patellar mechanism of `settings.patella = "tendon"` (method.md §7b).
//!
//! A point patella sits on the patellar ligament, which runs from its tibial insertion S (each
//! quadriceps component's tibial point plus the database's insertion offset, scaled as the
//! shank's points are) at the published patellar tendon angle α(θ) for the
//! knee flexion θ, over the ligament length L (the database's, scaled by the shank's length
//! factor): in the shank's anatomical frame (X anterior, Y proximal, the same for both legs)
//! `P = S + L (sin α, cos α, 0)`. The quadriceps tendon runs straight from the component's last
//! thigh point to P; the ligament carries `r(θ)` times the quadriceps force to the tibia along
//! P - S, which is the line the knee's moment balance and contact force use. The femur's push
//! on the patella balances the two: `F_pf = -f (u_q + r u_l)`, with u_q the unit pull of the
//! tendon towards its thigh point and u_l that of the ligament towards the tuberosity.

use crate::anatomy::Side;
use crate::geom::{Pose, Vec3, mirror_z, v3};
use crate::model::database::{DbPatella, table_value};
use crate::settings::PatellarForceRatio;

/// The patellar mechanism of one scaled leg.
#[derive(Clone, Debug, PartialEq)]
pub struct ScaledPatella {
    /// Tuberosity-to-patella distance along the ligament, m (the database's times the shank's
    /// length factor).
    pub ligament_length_m: f64,
    /// The ligament's insertion relative to each quadriceps component's tibial point, in the
    /// leg's shank anatomical frame, m (the database's offset turned into the anatomical axes,
    /// scaled by the shank's factors and mirrored for the left leg).
    pub insertion_offset: Vec3,
    /// `[knee flexion deg, patellar tendon angle deg]` rows (anterior lean positive).
    pub tendon_angle_deg: Vec<[f64; 2]>,
    /// `[knee flexion deg, r]` rows, or `None` for the frictionless pulley (r = 1).
    pub force_ratio: Option<Vec<[f64; 2]>>,
}

impl ScaledPatella {
    /// From the database's block, the database's shank body axes in its shank anatomical axes
    /// (`body_to_anatomical`, a rotation), the shank's scale factors along its anatomical X, Y,
    /// Z, the leg and the ratio setting.
    pub fn new(db: &DbPatella, body_to_anatomical: &Pose, shank_factors: &Vec3, side: Side, ratio: PatellarForceRatio) -> ScaledPatella {
        let offset = body_to_anatomical.vector_to_parent(&v3(db.ligament_insertion_offset_m)).component_mul(shank_factors);
        ScaledPatella {
            ligament_length_m: db.ligament_length_m * shank_factors.y,
            insertion_offset: if side == Side::Left { mirror_z(&offset) } else { offset },
            tendon_angle_deg: db.tendon_angle_deg.clone(),
            force_ratio: match ratio {
                PatellarForceRatio::Published => Some(db.force_ratio.clone()),
                PatellarForceRatio::Pulley => None,
            },
        }
    }

    /// The patellar tendon angle at knee flexion `knee_deg`, deg.
    pub fn tendon_angle_deg(&self, knee_deg: f64) -> f64 {
        table_value(&self.tendon_angle_deg, knee_deg)
    }

    /// The ligament's force over the quadriceps force at knee flexion `knee_deg`.
    pub fn force_ratio(&self, knee_deg: f64) -> f64 {
        self.force_ratio.as_ref().map_or(1.0, |t| table_value(t, knee_deg))
    }

    /// The ligament's insertion (lab, m) of a component whose tibial point is `tibial` (lab, m)
    /// on a shank posed at `shank`.
    pub fn insertion(&self, tibial: &Vec3, shank: &Pose) -> Vec3 {
        tibial + shank.vector_to_parent(&self.insertion_offset)
    }

    /// The patella point (lab, m) of a component inserting at `insertion` (lab, m) on a shank
    /// posed at `shank`, at knee flexion `knee_deg`.
    pub fn patella_point(&self, insertion: &Vec3, shank: &Pose, knee_deg: f64) -> Vec3 {
        let a = self.tendon_angle_deg(knee_deg).to_radians();
        insertion + shank.vector_to_parent(&Vec3::new(a.sin(), a.cos(), 0.0)) * self.ligament_length_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn patella() -> ScaledPatella {
        ScaledPatella {
            ligament_length_m: 0.1,
            insertion_offset: Vec3::new(-0.01, 0.03, 0.005),
            tendon_angle_deg: vec![[0.0, 20.0], [90.0, -10.0]],
            force_ratio: Some(vec![[0.0, 1.1], [90.0, 0.7]]),
        }
    }

    #[test]
    fn the_patella_lies_on_the_ligament_at_the_tabulated_angle() {
        let p = patella();
        let shank = Pose::identity();
        let s = Vec3::new(0.03, -0.07, 0.0);
        for (knee, angle) in [(0.0, 20.0), (45.0, 5.0), (90.0, -10.0), (120.0, -10.0), (-5.0, 20.0)] {
            let d = p.patella_point(&s, &shank, knee) - s;
            assert!((d.norm() - 0.1).abs() < 1e-15);
            assert!((d.x.atan2(d.y).to_degrees() - angle).abs() < 1e-12, "knee {knee}");
        }
        assert!((p.force_ratio(45.0) - 0.9).abs() < 1e-15);
        // The ligament's insertion: the tibial point plus the offset, turned with the shank.
        assert!((p.insertion(&s, &shank) - (s + Vec3::new(-0.01, 0.03, 0.005))).norm() < 1e-15);
        let quarter = Pose {
            rot: *nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), std::f64::consts::FRAC_PI_2).matrix(),
            origin: Vec3::new(1.0, 2.0, 3.0),
        };
        assert!((p.insertion(&s, &quarter) - (s + Vec3::new(-0.03, -0.01, 0.005))).norm() < 1e-15);
        let pulley = ScaledPatella { force_ratio: None, ..p };
        assert_eq!(pulley.force_ratio(45.0), 1.0);
    }

    #[test]
    fn the_insertion_offset_is_scaled_as_the_shank_s_points_and_mirrored_for_the_left_leg() {
        let db = DbPatella {
            ligament_length_m: 0.08,
            ligament_length_source: String::new(),
            ligament_insertion_offset_m: [-0.01, 0.03, 0.002],
            ligament_insertion_source: String::new(),
            tendon_angle_deg: vec![[0.0, 20.0], [90.0, -10.0]],
            tendon_angle_source: String::new(),
            force_ratio: vec![[0.0, 1.0], [90.0, 0.7]],
            force_ratio_source: String::new(),
        };
        let factors = Vec3::new(0.5, 0.8, 0.6);
        let right = ScaledPatella::new(&db, &Pose::identity(), &factors, Side::Right, PatellarForceRatio::Published);
        let left = ScaledPatella::new(&db, &Pose::identity(), &factors, Side::Left, PatellarForceRatio::Published);
        assert!((right.insertion_offset - Vec3::new(-0.005, 0.024, 0.0012)).norm() < 1e-15);
        assert!((left.insertion_offset - Vec3::new(-0.005, 0.024, -0.0012)).norm() < 1e-15);
        assert!((right.ligament_length_m - 0.064).abs() < 1e-15);
    }
}
