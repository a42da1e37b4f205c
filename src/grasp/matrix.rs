//! The grasp matrix for hard point contacts with friction, and the small geometric helpers shared by the
//! force solvers.
//!
//! Wrench convention (used everywhere in `hx::grasp`): contact `i` at position `p_i` (relative to the object
//! frame origin, in the palm frame's axes, metres) applies the force `f_i` (newtons) ON the object. The net
//! object wrench is `w = [sum_i f_i; sum_i p_i x f_i]` (force first, then torque about the object frame
//! origin), i.e. `w = G h` with `h = [f_1; f_2; ...; f_n]` and the 6 x 3n grasp matrix
//! `G = [I_3 ... I_3; [p_1]x ... [p_n]x]`.

use nalgebra::{DMatrix, Matrix3, Vector3, Vector6};

/// The skew-symmetric cross-product matrix: `skew(p) * f == p.cross(&f)`.
pub fn skew(p: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -p.z, p.y, p.z, 0.0, -p.x, -p.y, p.x, 0.0)
}

/// Grasp matrix `G` (6 x 3n) of hard point contacts with friction (paper Sec. IV-D, used in eq. 6 and 7b).
///
/// Column block `i` is `[I_3; [p_i]x]`, so `G h = [sum f_i; sum p_i x f_i]` (see the module doc).
pub fn grasp_matrix(positions: &[Vector3<f64>]) -> DMatrix<f64> {
    let mut g = DMatrix::zeros(6, 3 * positions.len());
    for (i, p) in positions.iter().enumerate() {
        g.fixed_view_mut::<3, 3>(0, 3 * i)
            .copy_from(&Matrix3::identity());
        g.fixed_view_mut::<3, 3>(3, 3 * i).copy_from(&skew(p));
    }
    g
}

/// Net wrench `[sum f_i; sum p_i x f_i]` of contact forces (equal to `grasp_matrix(positions) * h`, eq. 7b),
/// computed without building `G`. Extra entries of the longer slice are ignored.
pub fn net_wrench(positions: &[Vector3<f64>], forces: &[Vector3<f64>]) -> Vector6<f64> {
    let mut f = Vector3::zeros();
    let mut t = Vector3::zeros();
    for (p, fi) in positions.iter().zip(forces) {
        f += fi;
        t += p.cross(fi);
    }
    Vector6::new(f.x, f.y, f.z, t.x, t.y, t.z)
}

/// An orthonormal right-handed basis `[n, t1, t2]` (as matrix columns) whose first column is the unit vector
/// `n`. Deterministic: `t1` is `n x e` normalised, with `e` the coordinate axis least aligned with `n`.
pub fn normal_basis(n: &Vector3<f64>) -> Matrix3<f64> {
    let a = n.abs();
    let e = if a.x <= a.y && a.x <= a.z {
        Vector3::x()
    } else if a.y <= a.z {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let t1 = n.cross(&e).normalize();
    let t2 = n.cross(&t1);
    Matrix3::from_columns(&[*n, t1, t2])
}

/// Splits a contact force into its normal part `f.n` (signed, newtons) and the norm of its tangential part
/// `||f - (f.n) n||` (eq. 7c); `n` must be a unit vector.
pub fn normal_tangential(f: &Vector3<f64>, n: &Vector3<f64>) -> (f64, f64) {
    let fn_ = f.dot(n);
    (fn_, (f - n * fn_).norm())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grasp_matrix_maps_forces_to_force_and_torque_sum() {
        let ps = [
            Vector3::new(0.03, 0.0, 0.01),
            Vector3::new(-0.02, 0.04, 0.0),
            Vector3::new(0.0, -0.01, -0.05),
        ];
        let fs = [
            Vector3::new(1.0, 2.0, 3.0),
            Vector3::new(-0.5, 0.1, 0.7),
            Vector3::new(0.2, -3.0, 1.0),
        ];
        let g = grasp_matrix(&ps);
        assert_eq!(g.shape(), (6, 9));
        let h = nalgebra::DVector::from_iterator(9, fs.iter().flat_map(|f| f.iter().copied()));
        let w = &g * h;
        let sum_f: Vector3<f64> = fs.iter().sum();
        let sum_t: Vector3<f64> = ps.iter().zip(&fs).map(|(p, f)| p.cross(f)).sum();
        for k in 0..3 {
            assert!((w[k] - sum_f[k]).abs() < 1e-15);
            assert!((w[3 + k] - sum_t[k]).abs() < 1e-15);
        }
        let w2 = net_wrench(&ps, &fs);
        assert!((w2 - Vector6::from_column_slice(w.as_slice())).norm() < 1e-15);
    }

    #[test]
    fn torque_sign_is_p_cross_f() {
        // A +y force at +x turns the object positively about +z.
        let w = net_wrench(&[Vector3::x()], &[Vector3::y()]);
        assert_eq!(w, Vector6::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0));
    }

    #[test]
    fn normal_basis_is_orthonormal_and_right_handed() {
        for n in [
            Vector3::x(),
            -Vector3::z(),
            Vector3::new(0.3, -0.4, 0.8).normalize(),
            Vector3::new(1.0, 1.0, 1.0).normalize(),
        ] {
            let r = normal_basis(&n);
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
            assert!((r.determinant() - 1.0).abs() < 1e-12);
            assert!((r.column(0) - n).norm() < 1e-15);
        }
    }

    #[test]
    fn normal_tangential_split() {
        let (a, b) = normal_tangential(&Vector3::new(3.0, 4.0, 2.0), &Vector3::z());
        assert_eq!(a, 2.0);
        assert!((b - 5.0).abs() < 1e-12);
    }
}
