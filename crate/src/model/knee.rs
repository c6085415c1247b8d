//! The rolling knee of `settings.knee = "rolling"` (README, The model, "Knee kinematics").
//!
//! The segment poses come from skin-marker clusters, which do not resolve the femur's rollback
//! on the tibia (1-2 cm over a squat): tracked, the knee behaves as a hinge about KJC, the shank
//! frame's origin. The rolling knee puts gait2392's tibiofemoral translation back: at knee
//! flexion θ every tibial (shank) attachment sits at its hinge position plus the roll r(θ), the
//! tibia's displacement relative to KJC since full extension, in the shank frame; and the knee's
//! flexion moment is balanced about the tibia's instantaneous centre of rotation c(θ), the
//! point through which a one-degree-of-freedom knee's contact force does no work, so that the
//! balance is the generalised-force balance OpenSim's inverse dynamics and static optimisation
//! make. The net joint load, given about KJC, is carried to c by
//! `M_c = M_KJC + (KJC − c) × F` (F the net joint force on the shank).
//!
//! Scaling: both vectors scale with the thigh's transverse factor (the epicondylar width's),
//! in both sagittal components: the roll and the centre follow the femoral condyles' size. The
//! left leg's are the same vectors (they have no mediolateral component).

use crate::geom::{Pose, Vec3};
use crate::model::database::{DbKneeKinematics, table_row};

/// The rolling knee of one scaled leg.
#[derive(Clone, Debug, PartialEq)]
pub struct ScaledKnee {
    /// Rows `[knee flexion deg, roll x, roll y, centre x, centre y]` in the leg's shank
    /// anatomical frame (X anterior, Y proximal), m, from KJC.
    pub rows: Vec<[f64; 5]>,
}

impl ScaledKnee {
    /// From the database's block: each vector turned from the database's shank body axes into
    /// its shank anatomical axes (`body_to_anatomical`, a rotation) and scaled by `factor`.
    pub fn new(db: &DbKneeKinematics, body_to_anatomical: &Pose, factor: f64) -> ScaledKnee {
        let turn = |x: f64, y: f64| body_to_anatomical.vector_to_parent(&Vec3::new(x, y, 0.0)) * factor;
        let rows = db
            .rows
            .iter()
            .map(|r| {
                let (roll, centre) = (turn(r[1], r[2]), turn(r[3], r[4]));
                [r[0], roll.x, roll.y, centre.x, centre.y]
            })
            .collect();
        ScaledKnee { rows }
    }

    /// The roll at knee flexion `knee_deg`: the offset of every tibial attachment in the shank
    /// frame, m.
    pub fn roll(&self, knee_deg: f64) -> Vec3 {
        let r = table_row(&self.rows, knee_deg);
        Vec3::new(r[1], r[2], 0.0)
    }

    /// The instantaneous centre at knee flexion `knee_deg`, in the shank frame (from KJC, its
    /// origin), m.
    pub fn centre(&self, knee_deg: f64) -> Vec3 {
        let r = table_row(&self.rows, knee_deg);
        Vec3::new(r[3], r[4], 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_interpolated_and_turned_into_the_anatomical_axes() {
        let db =
            DbKneeKinematics { rows: vec![[0.0, 0.0, 0.0, -0.01, 0.003], [90.0, 0.018, -0.009, 0.003, -0.016]], source: String::new() };
        let k = ScaledKnee::new(&db, &Pose::identity(), 0.5);
        assert!((k.roll(45.0) - Vec3::new(0.0045, -0.00225, 0.0)).norm() < 1e-15);
        assert!((k.centre(120.0) - Vec3::new(0.0015, -0.008, 0.0)).norm() < 1e-15);
        assert!((k.centre(-5.0) - Vec3::new(-0.005, 0.0015, 0.0)).norm() < 1e-15);
        // A body frame turned 90 deg about Z: the body's X is the anatomical Y.
        let quarter = Pose {
            rot: *nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), std::f64::consts::FRAC_PI_2).matrix(),
            origin: Vec3::zeros(),
        };
        let t = ScaledKnee::new(&db, &quarter, 1.0);
        assert!((t.roll(90.0) - Vec3::new(0.009, 0.018, 0.0)).norm() < 1e-15);
    }
}
