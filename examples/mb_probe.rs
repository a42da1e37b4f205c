use rapier3d::prelude::*;
fn main() {
    let mut pw = PhysicsWorld::new();
    pw.gravity = Vector::new(0.0, 0.0, -9.81);
    pw.integration_parameters.dt = 0.001;
    let a = pw.insert_body(RigidBodyBuilder::fixed());
    let b = pw.insert_body(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, 0.0))
            .additional_mass_properties(MassProperties::new(
                Vector::new(0.0, 0.0, 0.05),
                0.05,
                Vector::splat(1e-5),
            ))
            .can_sleep(false),
    );
    let j = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
        .motor_model(JointAxis::AngX, MotorModel::ForceBased)
        .motor_position(JointAxis::AngX, 0.0, 0.0, 0.0)
        .build();
    let h = pw.insert_multibody_joint(a, b, j).unwrap();
    for i in 0..1000 {
        if i == 10 {
            let (mb, l) = pw.multibody_joints.get_mut(h).unwrap();
            mb.link_mut(l)
                .unwrap()
                .joint
                .data
                .set_motor_position(JointAxis::AngX, 1.0, 5.0, 0.05);
        }
        pw.step();
        if i % 100 == 0 {
            let r = pw.bodies[b].rotation();
            println!(
                "{i} rot {:?} tr {:?}",
                r.to_axis_angle(),
                pw.bodies[b].translation()
            );
        }
    }
}
