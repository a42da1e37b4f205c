//! Virtual object frame (paper Sec. IV-A, eq. 1): the approximate object pose computed from the fingertip
//! contact points alone.
//!
//! **Orientation.** The paper's eq. (1b) for four contacts reads
//! `r_x = unit(p1 - p3) + unit(p2 - p4)`, `r_z = (p1 - p3) x (p1 - p3)`, `r_y = r_z x r_x`. The printed `r_z` is
//! the cross product of a vector with itself, always zero. We use the physically meaningful form
//! `r_z = (p1 - p3) x (p2 - p4)`, the normal of the plane spanned by the two diagonals, which is orthogonal to
//! `r_x` by construction. For `n >= 3` contacts the generalisation is the polygon's **vector area**
//! `r_z = 1/2 sum_i p_i x p_(i+1)` (indices mod n): for four contacts it equals `1/2 (p1 - p3) x (p2 - p4)`
//! exactly, so both forms agree on the Allegro layout, and for coplanar contacts it is the normal of their
//! plane (the plane fit), oriented by the order of the contacts. The x axis generalises as
//! `r_x = sum_{i<=m} unit(p_i - p_(i+m))`, `m = floor(n/2)`, projected onto the plane orthogonal to `r_z`.
//!
//! **Position.** Eq. (1a) is the mean of the contacts; the paper replaces it by the *mid-range*
//! `(max + min)/2` per dimension, which is not biased toward the side with more fingers (three fingers vs one
//! thumb). The paper takes max/min along the palm's axes, which makes the centre depend on how the palm is
//! oriented. [`Centre::MidRange`] (the default) takes them along the **principal axes of the contacts** (the
//! eigenvectors of their covariance) instead, so the frame moves rigidly with the contacts; on an Allegro grasp
//! these are the opposition axis (thumb vs fingers), the finger row and the palm normal, i.e. the palm-aligned
//! axes the paper had in mind. (The virtual frame's own x axis is a diagonal of the grasp, along which a
//! mid-range would be biased again.) [`Centre::MidRangeAxisAligned`] is the paper's literal form.

use crate::error::{check_finite, Error, Result};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// Smallest distance (m) between two contacts for them not to count as coincident.
pub const MIN_CONTACT_DISTANCE: f64 = 1e-4;

/// How the frame's origin is computed from the contacts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Centre {
    /// Mid-range along the principal axes of the contacts (rigid-transform invariant; default).
    #[default]
    MidRange,
    /// Mid-range along the axes of the frame the contacts are given in (the paper's literal form).
    MidRangeAxisAligned,
    /// The mean of the contacts (eq. 1a).
    Mean,
}

/// Mean of the contacts (eq. 1a).
pub fn mean(contacts: &[Point3<f64>]) -> Point3<f64> {
    let sum = contacts.iter().fold(Vector3::zeros(), |a, p| a + p.coords);
    Point3::from(sum / contacts.len().max(1) as f64)
}

/// Mid-range of the contacts along the axes of `axes` (columns), expressed back in the input frame.
pub fn mid_range_in(contacts: &[Point3<f64>], axes: &Matrix3<f64>) -> Point3<f64> {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in contacts {
        let local = axes.transpose() * p.coords;
        lo = lo.inf(&local);
        hi = hi.sup(&local);
    }
    Point3::from(axes * ((lo + hi) * 0.5))
}

/// Principal axes of the contacts: eigenvectors (columns) of their covariance, by decreasing variance.
pub fn principal_axes(contacts: &[Point3<f64>]) -> Matrix3<f64> {
    let c = mean(contacts);
    let mut cov = Matrix3::zeros();
    for p in contacts {
        let d = p - c;
        cov += d * d.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    Matrix3::from_columns(&[
        eig.eigenvectors.column(order[0]).into_owned(),
        eig.eigenvectors.column(order[1]).into_owned(),
        eig.eigenvectors.column(order[2]).into_owned(),
    ])
}

/// At least 3 contacts, all finite: what the frame's origin needs.
fn check_contacts(contacts: &[Point3<f64>]) -> Result<()> {
    if contacts.len() < 3 {
        return Err(Error::invalid_found(
            "virtual frame",
            "contacts",
            "at least 3 contact points",
            contacts.len(),
        ));
    }
    for (i, p) in contacts.iter().enumerate() {
        check_finite(
            "virtual frame",
            &format!("contacts[{i}]"),
            p.coords.as_slice(),
        )?;
    }
    Ok(())
}

/// [`check_contacts`], and no two contacts closer than `MIN_CONTACT_DISTANCE`: what the orientation needs.
fn validate(contacts: &[Point3<f64>]) -> Result<()> {
    check_contacts(contacts)?;
    for i in 0..contacts.len() {
        for j in i + 1..contacts.len() {
            let d = (contacts[i] - contacts[j]).norm();
            if d < MIN_CONTACT_DISTANCE {
                return Err(Error::invalid_found(
                    "virtual frame",
                    format!("contacts[{i}], contacts[{j}]"),
                    format!("distinct contacts (at least {MIN_CONTACT_DISTANCE} m apart)"),
                    format!("{d:.2e} m apart"),
                ));
            }
        }
    }
    Ok(())
}

/// Orientation of the virtual frame (eq. 1b, corrected `r_z`; generalised to `n >= 3`, see the module docs).
pub fn orientation(contacts: &[Point3<f64>]) -> Result<Rotation3<f64>> {
    validate(contacts)?;
    let n = contacts.len();
    let c = mean(contacts);
    // Vector area of the contact polygon (about the mean, for conditioning).
    let mut area = Vector3::zeros();
    for i in 0..n {
        let a = contacts[i] - c;
        let b = contacts[(i + 1) % n] - c;
        area += a.cross(&b) * 0.5;
    }
    let scale = contacts.iter().map(|p| (p - c).norm()).fold(0.0, f64::max);
    if area.norm() < 1e-6 * scale * scale {
        return Err(Error::invalid(
            "virtual frame",
            "contacts",
            "contacts that span a plane (these are collinear)",
        ));
    }
    let z = area.normalize();
    let m = n / 2;
    let mut x = Vector3::zeros();
    for i in 0..m {
        x += (contacts[i] - contacts[i + m]).normalize();
    }
    let x = x - z * z.dot(&x);
    if x.norm() < 1e-9 {
        return Err(Error::invalid(
            "virtual frame",
            "contacts",
            "contact pairs (p_i, p_(i+n/2)) whose directions do not cancel",
        ));
    }
    let x = x.normalize();
    let y = z.cross(&x);
    Ok(Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
        x, y, z,
    ])))
}

/// The virtual object frame `x_o = (p_o, R_o)` of the contacts (eq. 1), with the origin per `centre`.
pub fn virtual_frame(contacts: &[Point3<f64>], centre: Centre) -> Result<Isometry3<f64>> {
    let r = orientation(contacts)?;
    let p = origin(contacts, centre)?;
    Ok(Isometry3::from_parts(
        Translation3::from(p.coords),
        UnitQuaternion::from_rotation_matrix(&r),
    ))
}

/// The virtual frame's origin alone (eq. 1a, or its mid-range form): defined for at least 3 finite contacts,
/// also where two of them coincide (two tips on either side of one convex edge), which leaves the orientation
/// undefined but not the origin.
pub fn origin(contacts: &[Point3<f64>], centre: Centre) -> Result<Point3<f64>> {
    check_contacts(contacts)?;
    Ok(match centre {
        Centre::Mean => mean(contacts),
        Centre::MidRange => mid_range_in(contacts, &principal_axes(contacts)),
        Centre::MidRangeAxisAligned => mid_range_in(contacts, &Matrix3::identity()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An Allegro-like layout: index, middle, ring on one side (y), thumb opposite.
    fn allegro() -> Vec<Point3<f64>> {
        vec![
            Point3::new(0.03, 0.04, 0.10),
            Point3::new(0.03, 0.0, 0.11),
            Point3::new(0.03, -0.04, 0.10),
            Point3::new(-0.04, 0.0, 0.09),
        ]
    }

    #[test]
    fn four_contact_form_is_eq_1b_with_corrected_rz() {
        let p = allegro();
        let r = orientation(&p).unwrap();
        let d1 = p[0] - p[2];
        let d2 = p[1] - p[3];
        let x = (d1.normalize() + d2.normalize()).normalize();
        let z = d1.cross(&d2).normalize();
        let m = r.matrix();
        assert!((m.column(0) - x).norm() < 1e-12);
        assert!((m.column(2) - z).norm() < 1e-12);
        assert!((m.column(1) - z.cross(&x)).norm() < 1e-12);
        assert!((m.transpose() * m - Matrix3::identity()).norm() < 1e-12);
        assert!((m.determinant() - 1.0).abs() < 1e-12);
    }
}
