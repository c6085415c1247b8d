//! The loads as data: net joint loads and ground reactions, lab frame, N and N·m. A leaf of
//! the pipeline: the input stage fills [`JointKinetics`] from a lab's export, inverse dynamics
//! ([`crate::dynamics`]) from force plates, and the optimisation balances them.

use crate::geom::Vec3;

/// The net (internal) load that the proximal segment applies to the distal one through a joint,
/// in the lab frame, about the joint centre (the distal segment's origin): method.md §2.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct JointLoad {
    /// Net joint force on the distal segment, N.
    pub force: Vec3,
    /// Net joint moment on the distal segment about the joint centre, N·m.
    pub moment: Vec3,
}

/// Joint loads of both legs for every motion frame: `frames[f][side][joint]`, side 0 left /
/// 1 right, joint 0 hip / 1 knee / 2 ankle. `None` where the frame has no valid load (a gap in
/// the export, or a pose missing for inverse dynamics).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct JointKinetics {
    /// Per frame, per side, per joint.
    pub frames: Vec<[[Option<JointLoad>; 3]; 2]>,
}

/// A ground reaction acting on one foot at one motion frame, lab frame.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FootReaction {
    /// Force the ground applies to the foot, N.
    pub force: Vec3,
    /// Centre of pressure, m.
    pub cop: Vec3,
    /// Free moment about the vertical through the centre of pressure, N·m (a vector, usually
    /// vertical).
    pub free_moment: Vec3,
}
