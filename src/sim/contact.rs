//! The fingertip contact model: a rigid point (rapier's sphere contact as it is) or a contact patch like the
//! OptoForce OMD's silicone dome, whose Coulomb friction resists a twist about the contact normal.
//!
//! The patch is built from rapier's own contacts through its `modify_solver_contacts` hook: each fingertip
//! carries `points` copies of its sphere collider (the first is the tip's own, the others massless), so each
//! tip-object pair gives `points` one-point manifolds at the same place; the hook moves the contact point of
//! copy `k` (both anchors, the separation unchanged) by `radius` in the contact plane, at the angle
//! `2 pi k / points`. The solver then sees `points` contacts on a ring of that radius, each with the pair's
//! friction cone: a translation slides at arctan(mu) as one point does, and a twist about the normal is held
//! up to `mu N radius` (N the tip's normal force). One manifold per copy is needed because rapier keeps the
//! solver's lever arms per manifold point, not per solver contact (rapier3d 0.36.1
//! `src/geometry/narrow_phase/pair_update.rs` line 680-690 writes them to `manifold.points[contact_id]`): extra
//! solver contacts added to a sphere's one-point manifold would all share one lever arm.
//!
//! The dome ([`TipContact::Dome`]) is the patch on a compliant mount: the tip sphere and its ring copies sit
//! on a body of their own ([`DomeCompliance::mass`]), a prismatic multibody link of the finger whose axis
//! follows the contact normal, pulled back to the sphere's place by an explicit spring and the link's
//! implicit damping (`World::make_fingertip`). The spring is the dome's Hertz contact
//! ([`DomeCompliance::omd_dome`]): under a steady load it passes the contact force to the finger unchanged,
//! and the sphere gives way along the normal by `force / stiffness`.

use rapier3d::prelude::*;

/// How a fingertip touches: a rigid point, or a patch with torsional friction.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum TipContact {
    /// rapier's sphere contact: one point, no resistance to a twist about the normal.
    #[default]
    Point,
    /// A ring of contact points around the sphere's contact point (see the module docs).
    Patch(PatchContact),
    /// The patch on the dome's compliant mount (see the module docs).
    Dome(PatchContact, DomeCompliance),
}

impl TipContact {
    /// The contact patch, if the tip has one (the patch and the dome).
    pub fn patch(&self) -> Option<PatchContact> {
        match self {
            TipContact::Point => None,
            TipContact::Patch(p) | TipContact::Dome(p, _) => Some(*p),
        }
    }

    /// The dome's compliance, if the tip has one.
    pub fn compliance(&self) -> Option<DomeCompliance> {
        match self {
            TipContact::Dome(_, d) => Some(*d),
            _ => None,
        }
    }

    /// How a report names it: `point`, or the patch's ring and the dome's spring.
    pub fn describe(&self) -> String {
        let ring = |p: &PatchContact| format!("ring radius {} m, {} points", p.radius, p.points);
        match self {
            TipContact::Point => "point".into(),
            TipContact::Patch(p) => format!("patch ({})", ring(p)),
            TipContact::Dome(p, d) => format!(
                "dome ({}; spring {} N/m, damping {} N s/m, mass {} kg)",
                ring(p),
                d.stiffness,
                d.damping,
                d.mass
            ),
        }
    }
}

/// The fingertip contact model by name, as the command line chooses it (`--tip-contact`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum TipContactModel {
    /// The rigid sphere's point contact (`TipContact::Point`).
    #[default]
    Point,
    /// The OMD dome's contact patch (`TipContact::Patch`, `PatchContact::omd_dome`).
    Patch,
    /// The patch on the dome's compliance (`TipContact::Dome`, `DomeCompliance::omd_dome`).
    Dome,
}

impl TipContactModel {
    /// The contact of a fingertip sphere of radius `tip_radius`.
    pub fn for_tip(self, tip_radius: f64) -> TipContact {
        match self {
            TipContactModel::Point => TipContact::Point,
            TipContactModel::Patch => TipContact::Patch(PatchContact::omd_dome(tip_radius)),
            TipContactModel::Dome => TipContact::Dome(
                PatchContact::omd_dome(tip_radius),
                DomeCompliance::omd_dome(tip_radius),
            ),
        }
    }

    /// Its name on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            TipContactModel::Point => "point",
            TipContactModel::Patch => "patch",
            TipContactModel::Dome => "dome",
        }
    }
}

/// The parameters of the patch contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchContact {
    /// Radius of the ring of contact points (m): the patch's torsional friction radius, so that a twist is
    /// held up to `mu N radius`.
    pub radius: f64,
    /// Number of contact points on the ring (at least 3).
    pub points: usize,
}

/// Young's modulus of the OMD dome's silicone (Pa): a stated assumption (range 0.5-3 MPa, `data/setup.json`).
pub const DOME_YOUNGS_MODULUS: f64 = 1.0e6;
/// Poisson's ratio of the silicone (rubber: nearly incompressible).
pub const DOME_POISSON_RATIO: f64 = 0.5;
/// The normal force the patch radius is computed for (N): the default grasp force held after the pre-grasp.
pub const PATCH_REFERENCE_FORCE: f64 = super::config::HOLD_FORCE;
/// Contact points on the patch's ring.
pub const PATCH_POINTS: usize = 4;

/// Hertz contact of an elastic sphere (radius `r`, modulus `e`, Poisson's ratio `nu`) pressed with `force`
/// on a rigid flat: the radius of the contact circle, `a = (3 F r / (4 E*))^(1/3)`, `E* = E / (1 - nu^2)`.
pub fn hertz_contact_radius(force: f64, r: f64, e: f64, nu: f64) -> f64 {
    let e_star = e / (1.0 - nu * nu);
    (3.0 * force * r / (4.0 * e_star)).cbrt()
}

/// Mass on the dome's spring where no hand model gives it (kg): the force sensor's, the URDF's tip link
/// (`data/hands/allegro_right.urdf`, 16.8 g). The articulated hand puts its own tip link's mass there. (The
/// dome alone, a silicone shell of 11 mm radius, about 2 mm thick, weighs about 2 g; a sphere that light
/// does not hold the patch's twist in rapier's solver: `docs/sim.md` "Fingertip contact".)
pub const DOME_MASS: f64 = 0.0168;

/// The OMD dome's compliance: a linear spring-damper holding the tip sphere at its place on the finger.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DomeCompliance {
    /// Stiffness of the spring along the contact normal (N/m).
    pub stiffness: f64,
    /// Damping of the spring (N s/m).
    pub damping: f64,
    /// Mass of the sphere's body (kg): what rides on the spring.
    pub mass: f64,
}

impl DomeCompliance {
    /// The dome as a Hertz contact of an elastic sphere of radius `tip_radius` on a rigid flat at
    /// [`PATCH_REFERENCE_FORCE`]: the spring is the secant stiffness `F / delta` at that force (`delta = a^2 /
    /// r`, so the sphere sinks by Hertz's indentation there; the tangent stiffness `2 E* a` is 1.5 times it).
    /// At Poisson's ratio 0.5 the secant `4/3 E* a` equals Mindlin's initial tangential stiffness `8 G a /
    /// (2 - nu)` of the same contact (the dome in shear; the simulated sphere gives way along the normal
    /// only, `World::make_fingertip`). Damping is critical for [`DOME_MASS`] on the spring (no loss factor
    /// of the silicone is published: a stated assumption).
    pub fn omd_dome(tip_radius: f64) -> DomeCompliance {
        let stiffness = hertz_secant_stiffness(
            PATCH_REFERENCE_FORCE,
            tip_radius,
            DOME_YOUNGS_MODULUS,
            DOME_POISSON_RATIO,
        );
        DomeCompliance {
            stiffness,
            damping: 0.0,
            mass: 0.0,
        }
        .with_mass(DOME_MASS)
    }

    /// The same spring carrying `mass` (kg), critically damped for it.
    pub fn with_mass(self, mass: f64) -> DomeCompliance {
        DomeCompliance {
            damping: 2.0 * (self.stiffness * mass).sqrt(),
            mass,
            ..self
        }
    }
}

/// Hertz indentation (m) of an elastic sphere (radius `r`, modulus `e`, Poisson's ratio `nu`) pressed with
/// `force` on a rigid flat: `delta = a^2 / r`.
pub fn hertz_indentation(force: f64, r: f64, e: f64, nu: f64) -> f64 {
    let a = hertz_contact_radius(force, r, e, nu);
    a * a / r
}

/// Secant stiffness `F / delta` (N/m) of a Hertz contact at `force` (`4/3 E* a`).
pub fn hertz_secant_stiffness(force: f64, r: f64, e: f64, nu: f64) -> f64 {
    force / hertz_indentation(force, r, e, nu)
}

/// Hertz contact stiffness `dF/d delta = 2 E* a` (N/m) at contact radius `a`.
pub fn hertz_stiffness(a: f64, e: f64, nu: f64) -> f64 {
    2.0 * e / (1.0 - nu * nu) * a
}

/// The torsional friction radius of a Hertz contact of radius `a`: the Hertz pressure
/// `p(rho) ~ sqrt(1 - rho^2 / a^2)` with Coulomb friction everywhere gives a largest twist torque
/// `3 pi / 16 mu N a`.
pub fn hertz_torsion_radius(a: f64) -> f64 {
    3.0 * std::f64::consts::PI / 16.0 * a
}

impl PatchContact {
    /// The OMD dome as a Hertz contact: a silicone sphere of the fingertip's radius `tip_radius` pressed with
    /// [`PATCH_REFERENCE_FORCE`] on a rigid object; the ring at its torsional friction radius.
    pub fn omd_dome(tip_radius: f64) -> PatchContact {
        let a = hertz_contact_radius(
            PATCH_REFERENCE_FORCE,
            tip_radius,
            DOME_YOUNGS_MODULUS,
            DOME_POISSON_RATIO,
        );
        PatchContact {
            radius: hertz_torsion_radius(a),
            points: PATCH_POINTS,
        }
    }

    /// Offset (world) of ring point `k` in the contact plane of `normal` (unit).
    pub(crate) fn offset(&self, normal: Vector, k: usize) -> Vector {
        let t1 = orthonormal_vector(normal);
        let t2 = normal.cross(t1);
        let angle = std::f32::consts::TAU * k as f32 / self.points.max(1) as f32;
        (t1 * angle.cos() + t2 * angle.sin()) * self.radius as f32
    }
}

/// Marks a fingertip collider as ring point `k` of its patch in its `user_data` (the high 64 bits a tag, the
/// low bits `k`).
pub(crate) const PATCH_TAG: u128 = 0x5041_5443_4800_0000 << 64;

/// The ring index of a collider's `user_data`, if it is a patch collider.
pub(crate) fn patch_index(user_data: u128) -> Option<usize> {
    (user_data >> 64 << 64 == PATCH_TAG).then_some((user_data & u128::from(u64::MAX)) as usize)
}

/// rapier's hook that moves each patch collider's contact point onto its place on the ring.
pub(crate) struct PatchHooks {
    /// The patch.
    pub patch: PatchContact,
}

impl PhysicsHooks for PatchHooks {
    fn modify_solver_contacts(&self, ctx: &mut ContactModificationContext) {
        let k = patch_index(ctx.colliders[ctx.collider1].user_data)
            .or_else(|| patch_index(ctx.colliders[ctx.collider2].user_data));
        let Some(k) = k else {
            return;
        };
        let Some(m) = ctx.rigid_mut() else {
            return;
        };
        let s = self.patch.offset(*m.normal, k);
        for c in m.solver_contacts.iter_mut() {
            c.anchor1 += s;
            c.anchor2 += s;
        }
    }
}

/// rapier's deterministic tangent of a unit vector (Pixar's orthonormal basis), as its solver builds it.
pub(crate) fn orthonormal_vector(v: Vector) -> Vector {
    let sign = 1.0f32.copysign(v.z);
    let a = -1.0 / (sign + v.z);
    let b = v.x * v.y * a;
    Vector::new(b, sign + v.y * v.y * a, -v.y)
}

/// Twist torque (N m) about the normal a patch can hold for a normal force `normal_force` and friction `mu`.
pub fn patch_twist_capacity(patch: &PatchContact, mu: f64, normal_force: f64) -> f64 {
    mu * normal_force * patch.radius
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::conv::vec_from_rapier;

    #[test]
    fn omd_dome_patch_is_the_hertz_estimate() {
        // 1 N on a 12 mm sphere of E = 1 MPa, nu = 0.5: E* = 4/3 MPa, a = (3 * 0.012 / (16/3 * 1e6))^(1/3).
        let a = hertz_contact_radius(1.0, 0.012, 1.0e6, 0.5);
        assert!((a - 1.8899e-3).abs() < 1e-6, "a = {a}");
        // a scales with the force's cube root, and the stiffness 2 E* a with it
        let a8 = hertz_contact_radius(8.0, 0.012, 1.0e6, 0.5);
        assert!((a8 / a - 2.0).abs() < 1e-9);
        assert!((hertz_stiffness(a, 1.0e6, 0.5) - 8.0 / 3.0 * 1.0e6 * a).abs() < 1e-6);
        let p = PatchContact::omd_dome(0.012);
        assert!((p.radius - 3.0 * std::f64::consts::PI / 16.0 * a).abs() < 1e-12);
        assert_eq!(p.points, PATCH_POINTS);
        assert!((patch_twist_capacity(&p, 0.5, 2.0) - p.radius).abs() < 1e-15);
    }

    #[test]
    fn ring_offsets_lie_in_the_contact_plane_around_the_point() {
        let p = PatchContact {
            radius: 1e-3,
            points: 4,
        };
        let n = Vector::new(0.3, -0.5, 0.8).normalize();
        let mut sum = Vector::ZERO;
        for k in 0..4 {
            let s = p.offset(n, k);
            assert!(s.dot(n).abs() < 1e-9, "offset {k} leaves the plane");
            assert!((s.length() - 1e-3).abs() < 1e-8);
            sum += s;
        }
        assert!(vec_from_rapier(sum).norm() < 1e-9, "ring not centred");
        // neighbours a quarter turn apart
        assert!(p.offset(n, 0).dot(p.offset(n, 1)).abs() < 1e-10);
    }

    #[test]
    fn patch_index_reads_only_tagged_colliders() {
        assert_eq!(patch_index(PATCH_TAG | 3), Some(3));
        assert_eq!(patch_index(0), None);
        assert_eq!(patch_index(3), None);
    }
}
