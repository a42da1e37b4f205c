//! The hybrid force/position manipulation controller (paper Sec. IV-E, eq. 8): `u_c = u_f + u_p + u_g`.
//!
//! - `u_f = J_h^T h_c`: the grasp forces `h_c` come every control tick from the GFO (eq. 7, [`GraspForces::Gfo`])
//!   informed by the contact model — normals and friction found by exploration, carried along with the
//!   virtual object frame, the object's weight as external wrench once lifted — or from the virtual springs
//!   (eq. 9, [`GraspForces::Vsf`]) for the baseline. The hand maps them to torques (`Command::tip_forces`).
//! - `u_p`: position control of the fingertip trajectories obtained by moving the initial fingertip offsets
//!   with the desired object trajectory ([`tip_targets`]; the no-slip/no-roll assumption) and per-finger IK in
//!   the hand (`Command::tip_targets`).
//! - `u_g`: gravity compensation of the fingers (`Command::gravity_compensation`).
//!
//! The pure law is here; [`run`] drives any [`crate::hand::Hand`] through lift and task and logs the run.

pub mod run;

use crate::error::{Error, Result};
use crate::explore::ContactModel;
use crate::grasp::{Contact, GfoBounds, GfoFallback, GfoSolver, GfoStatus, VirtualSprings};
use nalgebra::{Isometry3, Point3, Rotation3, Vector3, Vector6};

/// Fingertip targets that keep the contacts fixed on the object (no slip, no roll): each contact keeps its
/// offset in the object frame, `p_i(t) = X_des(t) X_s^-1 p_i(s)`.
pub fn tip_targets(
    frame_start: &Isometry3<f64>,
    tips_start: &[Point3<f64>],
    frame_desired: &Isometry3<f64>,
) -> Vec<Point3<f64>> {
    let carry = frame_desired * frame_start.inverse();
    tips_start.iter().map(|p| carry * p).collect()
}

/// Normals carried along with the object frame: `n_i(t) = R_o(t) n_i^o` for normals `n_i^o` expressed in the
/// object (virtual) frame.
pub fn carry_normals(
    frame_now: &Rotation3<f64>,
    normals_object: &[Vector3<f64>],
) -> Vec<Vector3<f64>> {
    normals_object.iter().map(|n| frame_now * n).collect()
}

/// The external wrench of the object's weight at the virtual frame origin (the centre of mass is unknown):
/// `[m g; 0]`, `g` the gravity vector in the palm frame (m/s^2).
pub fn weight_wrench(mass: f64, gravity_palm: &Vector3<f64>) -> Vector6<f64> {
    let f = gravity_palm * mass;
    Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0)
}

/// Grasp forces of one tick and how they were obtained.
#[derive(Debug, Clone, PartialEq)]
pub struct TickForces {
    /// Force per finger on the object (N, palm frame).
    pub forces: Vec<Vector3<f64>>,
    /// `solved`, `infeasible-relaxed`, `failed-relaxed` (least-violation fallback), `infeasible-fallback`,
    /// `failed-fallback` (centre-bound fallback; see `hx::grasp::GfoFallback`) or `vsf`.
    pub status: &'static str,
    /// Solver time (s), 0 for the VSF.
    pub solve_time_s: f64,
}

/// Where the grasp forces come from.
pub enum GraspForces {
    /// The method: GFO informed by the explored contact model.
    Gfo {
        /// The solver, its structure reused every tick.
        solver: Box<GfoSolver>,
        /// Inward normals in the object (virtual) frame of the exploration.
        normals_object: Vec<Vector3<f64>>,
        /// Friction coefficient per contact.
        mu: Vec<f64>,
        /// Force bounds.
        bounds: GfoBounds,
    },
    /// The baseline: virtual springs toward the virtual frame origin.
    Vsf(VirtualSprings),
}

/// Friction coefficient used for a contact whose model has none (no finger slipped in stage 1).
pub const DEFAULT_MU: f64 = 0.3;

impl GraspForces {
    /// The method's forces from a contact model with `fingers` fingers.
    pub fn from_model(
        model: &ContactModel,
        source: &str,
        fingers: &[String],
        bounds: GfoBounds,
    ) -> Result<Self> {
        if model.fingers.len() != fingers.len() {
            return Err(Error::invalid_found(
                source,
                "fingers",
                format!("{} fingers, one per finger of the hand", fingers.len()),
                model.fingers.len(),
            ));
        }
        for (i, (m, name)) in model.fingers.iter().zip(fingers).enumerate() {
            if &m.name != name {
                return Err(Error::invalid_found(
                    source,
                    format!("fingers[{i}].name"),
                    format!("\"{name}\" (the hand's finger order)"),
                    format!("\"{}\"", m.name),
                ));
            }
        }
        let normals_object = model
            .fingers
            .iter()
            .map(|f| Vector3::from(f.normal_object).normalize())
            .collect();
        let overall = model.mu.unwrap_or(DEFAULT_MU);
        // One surface, one mu (the paper's uniform-surface assumption): every contact takes the overall
        // estimate, the lower median of the per-finger ones (`hx::explore::overall_mu`).
        let mu = vec![overall; fingers.len()];
        Ok(GraspForces::Gfo {
            solver: Box::new(GfoSolver::new(fingers.len())?),
            normals_object,
            mu,
            bounds,
        })
    }

    /// The forces for the current contacts `tips`, virtual frame `frame` and external wrench `w_ext`.
    pub fn forces(
        &mut self,
        tips: &[Point3<f64>],
        frame: &Isometry3<f64>,
        w_ext: &Vector6<f64>,
    ) -> Result<TickForces> {
        let origin = frame.translation.vector;
        match self {
            GraspForces::Gfo {
                solver,
                normals_object,
                mu,
                bounds,
            } => {
                let r = frame.rotation.to_rotation_matrix();
                let normals = carry_normals(&r, normals_object);
                let contacts: Vec<Contact> = tips
                    .iter()
                    .zip(normals.iter().zip(mu.iter()))
                    .map(|(p, (n, m))| Contact::new(p.coords - origin, *n, *m))
                    .collect();
                let res = solver.solve(&contacts, bounds, w_ext)?;
                let status = match (res.status, res.fallback_kind) {
                    (GfoStatus::Solved, _) => "solved",
                    (GfoStatus::Infeasible, Some(GfoFallback::LeastViolation)) => {
                        "infeasible-relaxed"
                    }
                    (GfoStatus::Infeasible, _) => "infeasible-fallback",
                    (GfoStatus::Failed, Some(GfoFallback::LeastViolation)) => "failed-relaxed",
                    (GfoStatus::Failed, _) => "failed-fallback",
                };
                Ok(TickForces {
                    forces: res.forces,
                    status,
                    solve_time_s: res.solve_time.as_secs_f64(),
                })
            }
            GraspForces::Vsf(springs) => {
                let pts: Vec<Vector3<f64>> = tips.iter().map(|p| p.coords).collect();
                Ok(TickForces {
                    forces: springs.forces(&pts, &origin)?,
                    status: "vsf",
                    solve_time_s: 0.0,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn tip_targets_move_rigidly_with_the_object() {
        let x0 =
            Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.1), UnitQuaternion::identity());
        let tips = vec![Point3::new(0.03, 0.0, 0.1), Point3::new(-0.03, 0.0, 0.1)];
        let xd = Isometry3::from_parts(
            Translation3::new(0.0, 0.01, 0.12),
            UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2),
        );
        let t = tip_targets(&x0, &tips, &xd);
        assert!((t[0] - Point3::new(0.0, 0.04, 0.12)).norm() < 1e-12);
        assert!((t[1] - Point3::new(0.0, -0.02, 0.12)).norm() < 1e-12);
        // distances between contacts are kept
        assert!(((t[0] - t[1]).norm() - 0.06).abs() < 1e-12);
    }

    #[test]
    fn weight_wrench_is_a_pure_force() {
        let w = weight_wrench(0.1, &Vector3::new(0.0, 0.0, -9.81));
        assert!((w[2] + 0.981).abs() < 1e-12);
        assert_eq!(w.fixed_rows::<3>(3).norm(), 0.0);
    }
}
