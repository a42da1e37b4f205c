//! The one frame naming scheme of every hx log (`docs/formats.md#frames`): `world`, the hand's URDF link
//! names with the URDF's root link as the palm frame, and the object frames below.

/// The fixed world frame of the simulator (z up).
pub const WORLD: &str = "world";
/// The palm frame: the root link of the Allegro URDF (`data/hands/allegro_right.urdf`). Positions, forces
/// and poses of the logs are in this frame.
pub const PALM: &str = "palm_link";
/// The simulator's true object pose.
pub const OBJECT: &str = "object";
/// The marker-tracked object pose.
pub const OBJECT_MARKER: &str = "object_marker";
/// The desired object pose (manipulation).
pub const OBJECT_DESIRED: &str = "object_desired";
/// The virtual object frame computed from the fingertips (eq. 1).
pub const VIRTUAL_FRAME: &str = "virtual_frame";

/// Rate of `/tf` (Hz): a display rate. Foxglove interpolates between transforms, and the hand and object
/// move a few cm/s, so 50 Hz draws every motion smoothly at a twentieth of the bytes of the 1 kHz control
/// rate; the numbers themselves are on their own channels at their full rate.
pub const TF_RATE: f64 = 50.0;

/// Every how many control ticks of period `dt` (s) `/tf` is logged.
pub fn tf_every(dt: f64) -> u64 {
    ((1.0 / TF_RATE) / dt).round().max(1.0) as u64
}

/// A URDF joint's transform: parent link, child link (names borrowed from the model), the pose of the child
/// in the parent, and whether the joint is fixed (its transform never changes: `/tf_static`).
pub type LinkTransform<'a> = (&'a str, &'a str, nalgebra::Isometry3<f64>, bool);

/// The transform of every URDF joint of `model` at joint values `q`, so that `/tf` and `/tf_static` drive
/// a URDF display of the hand.
pub fn link_transforms<'a>(
    model: &'a crate::hand::HandModel,
    q: &nalgebra::DVector<f64>,
) -> Vec<LinkTransform<'a>> {
    let tree = &model.tree;
    if q.len() != tree.dof() {
        return Vec::new();
    }
    let poses = model.fk(q);
    tree.joints
        .iter()
        .filter_map(|j| {
            let (p, c) = (poses.get(j.parent)?, poses.get(j.child)?);
            Some((
                tree.links.get(j.parent)?.name.as_str(),
                tree.links.get(j.child)?.name.as_str(),
                p.inverse() * c,
                !j.kind.is_actuated(),
            ))
        })
        .collect()
}
