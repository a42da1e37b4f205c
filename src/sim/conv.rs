//! The one conversion layer between nalgebra (`f64`, used everywhere in hx) and rapier's glam types (`f32`).

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d::math::{Pose, Vector};
use rapier3d::prelude::glamx::Rot3;

/// nalgebra vector -> rapier vector.
pub fn vec_to_rapier(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// nalgebra point -> rapier vector.
pub fn point_to_rapier(p: &Point3<f64>) -> Vector {
    vec_to_rapier(&p.coords)
}

/// rapier vector -> nalgebra vector.
pub fn vec_from_rapier(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// rapier vector -> nalgebra point.
pub fn point_from_rapier(v: Vector) -> Point3<f64> {
    Point3::from(vec_from_rapier(v))
}

/// nalgebra isometry -> rapier pose.
pub fn pose_to_rapier(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.quaternion();
    let rot = Rot3::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize();
    Pose::from_parts(vec_to_rapier(&iso.translation.vector), rot)
}

/// rapier pose -> nalgebra isometry.
pub fn pose_from_rapier(p: &Pose) -> Isometry3<f64> {
    let r = p.rotation;
    let q = UnitQuaternion::from_quaternion(Quaternion::new(
        r.w as f64, r.x as f64, r.y as f64, r.z as f64,
    ));
    Isometry3::from_parts(Translation3::from(vec_from_rapier(p.translation)), q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_round_trip() {
        let iso = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 0.5, -0.6));
        let back = pose_from_rapier(&pose_to_rapier(&iso));
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-6);
        assert!(back.rotation.angle_to(&iso.rotation) < 1e-6);
        let p = Point3::new(0.01, 0.02, 0.03);
        let a = iso * p;
        let b = point_from_rapier(pose_to_rapier(&iso).transform_point(point_to_rapier(&p)));
        assert!((a - b).norm() < 1e-6);
    }
}
