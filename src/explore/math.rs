//! Pure math of the exploration (paper Sec. IV-B): slip detection (eq. 5), the normal from a slip (eq. 2),
//! the stage-2 rotation (eq. 3) and binary search (eq. 4), and the friction coefficient of a cone angle.

use nalgebra::{Point3, Rotation3, Unit, Vector3};

/// Thumb-relative displacement of every contact (eq. 5 with the thumb as reference):
/// `v_i = (p'_i - p'_thumb) - (p_i - p_thumb)`. The thumb's own entry is zero.
///
/// The expected position of a contact is its initial offset from the thumb tip, so a rigid translation of
/// the object (all contacts moving together) is not taken for a slip (Sec. IV-B3).
pub fn relative_displacements(
    reference: &[Point3<f64>],
    current: &[Point3<f64>],
    thumb: usize,
) -> Vec<Vector3<f64>> {
    let r0 = reference[thumb];
    let r1 = current[thumb];
    reference
        .iter()
        .zip(current)
        .map(|(p0, p1)| (p1 - r1) - (p0 - r0))
        .collect()
}

/// Smallest lever arm (m) over which [`rigid_residual`] fits a rotation of the anchors.
pub const MIN_LEVER: f64 = 5e-3;

/// Displacement of `finger` not explained by a rigid motion of the object fitted to the `anchors` (eq. 5
/// with a rigid reference; an extension of the paper's thumb reference).
///
/// The object's small motion from `reference` to `current` is fitted to the anchors' displacements,
/// `p'_j - p_j = t + w x (p_j - c)` (`c` their centroid), by linear least squares with the minimum-norm
/// solution (one anchor: a pure translation, the paper's thumb-relative displacement; two, or collinear
/// ones: the rotation about their line is not observed and taken as zero; rotations seen over lever arms
/// below [`MIN_LEVER`] are not fitted). The finger's displacement minus the fitted motion
/// at its point is returned. A rotation of the object (which the thumb reference takes for a slip of the
/// far fingers: 1.3 mm at 70 mm is 1.1 deg) is thus not a slip. The linearisation error is
/// `|w|^2 r / 2` (0.03 mm for 2 deg at 70 mm). Anchors equal to `finger` or out of range are ignored;
/// without any anchor the plain displacement is returned.
pub fn rigid_residual(
    reference: &[Point3<f64>],
    current: &[Point3<f64>],
    finger: usize,
    anchors: &[usize],
) -> Vector3<f64> {
    let refs: Vec<usize> = anchors
        .iter()
        .copied()
        .filter(|&j| j != finger && j < reference.len() && j < current.len())
        .collect();
    let d_i = current[finger] - reference[finger];
    match refs.len() {
        0 => d_i,
        1 => {
            let j = refs[0];
            d_i - (current[j] - reference[j])
        }
        m => {
            let c = refs
                .iter()
                .fold(Vector3::zeros(), |a, &j| a + reference[j].coords)
                / m as f64;
            // rows: d_j = t + w x r_j = t - [r_j]x w
            let mut a = nalgebra::DMatrix::<f64>::zeros(3 * m, 6);
            let mut b = nalgebra::DVector::<f64>::zeros(3 * m);
            for (k, &j) in refs.iter().enumerate() {
                let r = reference[j].coords - c;
                let d = current[j] - reference[j];
                let sk = r.cross_matrix();
                for row in 0..3 {
                    a[(3 * k + row, row)] = 1.0;
                    for col in 0..3 {
                        a[(3 * k + row, 3 + col)] = -sk[(row, col)];
                    }
                    b[3 * k + row] = d[row];
                }
            }
            // a rotation seen only over lever arms below MIN_LEVER (e.g. about the line of collinear
            // anchors) is not fitted: it would turn sensor noise into large motions far from the anchors
            let svd = a.svd(true, true);
            let x = match svd.solve(&b, MIN_LEVER * (m as f64).sqrt()) {
                Ok(x) => x,
                Err(_) => return d_i - (current[refs[0]] - reference[refs[0]]),
            };
            let t = Vector3::new(x[0], x[1], x[2]);
            let w = Vector3::new(x[3], x[4], x[5]);
            let r_i = reference[finger].coords - c;
            d_i - (t + w.cross(&r_i))
        }
    }
}

/// Balanced forces (eq. 6) with a lower bound per finger: the smallest-squeeze minimiser of the net wrench
/// `[sum f; sum p x f]` over `low_i <= c_i <= up` (as [`crate::grasp::balance`], whose uniform lower bound
/// it generalises: `minimise 1/2 ||G F c||^2 + (eps/2) ||c - low||^2`, eps =
/// [`crate::grasp::BALANCE_REGULARISER`] times the mean diagonal). Exact: every active set (each
/// coefficient at its lower bound, its upper bound or free) is solved and the best feasible one kept
/// (3^n small systems; n is the finger count, 4-5). `positions` relative to the wrench's reference point.
///
/// Why per finger: a finger pressing along its surface normal (after its slip) does not need the force
/// that makes a trial direction slip (Coulomb's cone is scale-invariant), only enough to stay in touch;
/// its force usually does not pass through the grasp centre, so with the others centre-bound its torque
/// is a couple that no balance can cancel and that turns the object (obj1: 0.037 N m at 1 N, the object
/// turns ~1.8 deg and the far fingers seem to slip). A lower bound for it shrinks that couple.
pub fn balance_bounded(
    directions: &[Vector3<f64>],
    positions: &[Vector3<f64>],
    low: &[f64],
    up: f64,
) -> Option<Vec<Vector3<f64>>> {
    let n = directions.len();
    if n == 0 || positions.len() != n || low.len() != n || n > 8 {
        return None;
    }
    let mut cols = Vec::with_capacity(n);
    let mut units = Vec::with_capacity(n);
    for (d, p) in directions.iter().zip(positions) {
        let u = d.try_normalize(1e-12)?;
        let t = p.cross(&u);
        cols.push(nalgebra::Vector6::new(u.x, u.y, u.z, t.x, t.y, t.z));
        units.push(u);
    }
    let mut h = nalgebra::DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            h[(i, j)] = cols[i].dot(&cols[j]);
        }
    }
    let mean = (0..n).map(|i| h[(i, i)]).sum::<f64>() / n as f64;
    h /= mean.max(f64::MIN_POSITIVE);
    let eps = crate::grasp::BALANCE_REGULARISER;
    for i in 0..n {
        h[(i, i)] += eps;
    }
    let g: Vec<f64> = low.iter().map(|l| -eps * l).collect();
    let objective = |c: &[f64]| {
        let mut f = 0.0;
        for i in 0..n {
            let hc: f64 = (0..n).map(|j| h[(i, j)] * c[j]).sum();
            f += 0.5 * c[i] * hc + g[i] * c[i];
        }
        f
    };
    let mut best: Option<(f64, Vec<f64>)> = None;
    let total = 3usize.pow(n as u32);
    for code in 0..total {
        // state per coefficient: 0 lower bound, 1 upper bound, 2 free
        let mut k = code;
        let mut state = vec![0u8; n];
        for s in state.iter_mut() {
            *s = (k % 3) as u8;
            k /= 3;
        }
        let mut c: Vec<f64> = (0..n)
            .map(|i| if state[i] == 1 { up } else { low[i] })
            .collect();
        let free: Vec<usize> = (0..n).filter(|&i| state[i] == 2).collect();
        if !free.is_empty() {
            let m = free.len();
            let mut a = nalgebra::DMatrix::<f64>::zeros(m, m);
            let mut b = nalgebra::DVector::<f64>::zeros(m);
            for (r, &i) in free.iter().enumerate() {
                b[r] = -g[i];
                for j in 0..n {
                    if state[j] != 2 {
                        b[r] -= h[(i, j)] * c[j];
                    }
                }
                for (q, &j) in free.iter().enumerate() {
                    a[(r, q)] = h[(i, j)];
                }
            }
            let Some(x) = a.cholesky().map(|ch| ch.solve(&b)) else {
                continue;
            };
            let mut ok = true;
            for (r, &i) in free.iter().enumerate() {
                if !(x[r] >= low[i] && x[r] <= up) {
                    ok = false;
                }
                c[i] = x[r];
            }
            if !ok {
                continue;
            }
        }
        let f = objective(&c);
        if best.as_ref().is_none_or(|(bf, _)| f < *bf) {
            best = Some((f, c));
        }
    }
    let (_, c) = best?;
    Some(units.iter().zip(&c).map(|(u, k)| u * *k).collect())
}

/// The paper's slip threshold a_slip of eq. 5 (m).
pub const DEFAULT_SLIP_THRESHOLD: f64 = 1.3e-3;

/// Slip test of eq. 5: `H(||v|| > a_slip)` on a thumb-relative displacement.
pub fn is_slip(displacement: &Vector3<f64>, a_slip: f64) -> bool {
    displacement.norm() > a_slip
}

/// Surface normal estimate from a slip (eq. 2): the part of the applied force direction `f_c` perpendicular
/// to the slip vector `v_s`, normalised. It points the way the finger presses (into the object).
///
/// Returns `None` if the slip vector is zero or parallel to the force (no normal can be told apart).
pub fn normal_from_slip(force: &Vector3<f64>, slip: &Vector3<f64>) -> Option<Vector3<f64>> {
    let s = slip.try_normalize(1e-12)?;
    let v_n = force - s * force.dot(&s);
    v_n.try_normalize(1e-9 * force.norm().max(1e-300))
}

/// Angle between two vectors (rad, in `[0, pi]`), robust near 0 and pi (atan2 of cross and dot).
pub fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Stage-2 search direction (eq. 3): the unit force at angle `alpha` from the normal `v_n`, in the plane of
/// `v_n` and the initial force `f_c`, on the side of `f_c`. With `v_R = v_n x f_c` this is
/// `R(v_R, alpha - theta_0) f_c = R(v_R, alpha) v_n`, where `theta_0 = angle(f_c, v_n)`.
///
/// If `f_c` is parallel to `v_n` there is no plane: returns `v_n`.
pub fn search_direction(v_n: &Vector3<f64>, f_c: &Vector3<f64>, alpha: f64) -> Vector3<f64> {
    let n = v_n.normalize();
    match Unit::try_new(n.cross(f_c), 1e-12) {
        Some(axis) => Rotation3::from_axis_angle(&axis, alpha) * n,
        None => n,
    }
}

/// Next binary-search rotation of eq. 4: `-|theta|/2` after a slip, `+|theta|/2` otherwise.
pub fn next_theta(theta: f64, slipped: bool) -> f64 {
    if slipped {
        -theta.abs() / 2.0
    } else {
        theta.abs() / 2.0
    }
}

/// The force/normal angles the binary search visits (eq. 3-4), given the slip outcome of each visit.
///
/// `theta_0` is the stage-1 angle (which slipped); the first visit is at `theta_0 + theta_1` with
/// `theta_1 = -theta_0/2`; each outcome halves the step and sets its sign (eq. 4). `outcomes[k]` is the slip
/// of visit `k`; the returned vector has one more entry than `outcomes` (the next angle to visit), up to `steps`.
pub fn search_angles(theta_0: f64, outcomes: &[bool], steps: usize) -> Vec<f64> {
    let mut angles = Vec::with_capacity(steps);
    let mut theta = -theta_0 / 2.0;
    let mut a = theta_0;
    for k in 0..steps {
        a += theta;
        angles.push(a);
        match outcomes.get(k) {
            Some(&s) => theta = next_theta(theta, s),
            None => break,
        }
    }
    angles
}

/// The minimum slipping angle `alpha_mu` (Alg. 2): the smallest force/normal angle that slipped, among the
/// stage-1 angle `theta_0` (which slipped, or the finger would not be searched) and the stage-2 visits.
///
/// If no stage-2 visit slipped, `alpha_mu = theta_0`: the only slipping angle seen is the stage-1 one.
pub fn min_slip_angle(theta_0: f64, history: &[(f64, bool)]) -> f64 {
    history
        .iter()
        .filter(|(_, s)| *s)
        .map(|(a, _)| *a)
        .fold(theta_0, f64::min)
}

/// The lower median of `values` (the lower middle one for an even count); `None` if empty.
pub fn median_lower(values: &[f64]) -> Option<f64> {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    v.get(v.len().checked_sub(1)? / 2).copied()
}

/// The value at `x = 0` of the least-squares line `y = a + b x` through the points `(x_k, y_k)`; `None` for
/// fewer than two points or points with no spread in `x` (the slope is then not determined).
pub fn line_intercept(points: &[(f64, f64)]) -> Option<f64> {
    let n = points.len() as f64;
    if points.len() < 2 {
        return None;
    }
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
    let (sxx, sxy) = points.iter().fold((0.0, 0.0), |(a, b), (x, y)| {
        (a + (x - mx) * (x - mx), b + (x - mx) * (y - my))
    });
    (sxx > 1e-12 * n * (mx * mx).max(1e-18)).then(|| my - sxy / sxx * mx)
}

/// Friction coefficient of a cone half-angle: `mu = tan(alpha_mu)`.
///
/// The paper writes `mu = arctan(alpha_mu)`; that is a slip: the Coulomb cone `|f_t| <= mu |f_n|` has
/// half-angle `atan(mu)`, so the coefficient is the tangent of the angle.
pub fn mu_of_angle(alpha_mu: f64) -> f64 {
    alpha_mu.tan()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn object_translation_is_not_a_slip() {
        let p0 = vec![
            Point3::new(0.0, 0.03, 0.0),
            Point3::new(0.02, 0.03, 0.0),
            Point3::new(0.0, -0.03, 0.0),
        ];
        let shift = Vector3::new(0.004, -0.002, 0.003);
        let p1: Vec<_> = p0.iter().map(|p| p + shift).collect();
        let d = relative_displacements(&p0, &p1, 2);
        assert!(d.iter().all(|v| v.norm() < 1e-15));
        let mut p2 = p1.clone();
        p2[1] += Vector3::new(0.0014, 0.0, 0.0);
        let d = relative_displacements(&p0, &p2, 2);
        assert!(is_slip(&d[1], 0.0013));
        assert!(!is_slip(&d[0], 0.0013));
    }

    #[test]
    fn object_rotation_is_not_a_slip_with_a_rigid_reference() {
        // four contacts 60-70 mm apart; the object turns 2 deg about a vertical axis and shifts 1 mm
        let p0 = vec![
            Point3::new(0.035, 0.028, 0.0),
            Point3::new(0.036, 0.0, 0.0),
            Point3::new(0.027, -0.028, 0.0),
            Point3::new(-0.035, 0.0, 0.0),
        ];
        let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), 2f64.to_radians());
        let shift = Vector3::new(0.001, -0.0005, 0.0002);
        let c = Point3::new(0.01, 0.0, 0.0);
        let p1: Vec<_> = p0.iter().map(|p| c + rot * (p - c) + shift).collect();
        // the thumb reference sees a slip of the index (about 2.2 mm)
        let thumb_rel = rigid_residual(&p0, &p1, 0, &[3]);
        assert!(is_slip(&thumb_rel, 0.0013), "{}", thumb_rel.norm());
        // two or three anchors in the plane of the rotation explain it
        for anchors in [vec![2, 3], vec![1, 2, 3], vec![1, 3]] {
            let r = rigid_residual(&p0, &p1, 0, &anchors);
            assert!(r.norm() < 1e-4, "{anchors:?}: {}", r.norm());
        }
        // a true slip of the index on top of the rotation is seen in full
        let mut p2 = p1.clone();
        let slip = Vector3::new(0.0, -0.0015, 0.0005);
        p2[0] += slip;
        let r = rigid_residual(&p0, &p2, 0, &[1, 2, 3]);
        assert!((r - slip).norm() < 1e-4, "{r:?}");
        // three (nearly) collinear anchors: sensor noise is not turned into a roll about their line
        let row = vec![
            Point3::new(0.0287, 0.016, -0.008),
            Point3::new(0.0287, 0.0, -0.0081),
            Point3::new(0.0288, -0.016, -0.008),
            Point3::new(-0.028, 0.0, -0.006),
        ];
        let mut noisy = row.clone();
        noisy[0] += Vector3::new(0.0, 0.0, 5e-5);
        noisy[2] += Vector3::new(-5e-5, 0.0, -5e-5);
        let r = rigid_residual(&row, &noisy, 3, &[0, 1, 2]);
        assert!(
            r.norm() < 3e-4,
            "thumb 'slip' from noise: {} mm",
            r.norm() * 1e3
        );
        // one anchor is the thumb-relative displacement of eq. 5; the finger itself is no anchor
        let d = relative_displacements(&p0, &p2, 3);
        assert!((rigid_residual(&p0, &p2, 0, &[3]) - d[0]).norm() < 1e-15);
        assert!((rigid_residual(&p0, &p2, 0, &[0, 3]) - d[0]).norm() < 1e-15);
    }

    #[test]
    fn bounded_balance_matches_eq6_and_shrinks_the_couple_of_a_low_finger() {
        // obj1-like grasp in the palm's y-z plane: three centre-bound fingers and one along its normal
        let rel = vec![
            Vector3::new(0.0, 0.034, 0.034),
            Vector3::new(0.0, 0.001, 0.036),
            Vector3::new(0.0, -0.034, 0.024),
            Vector3::new(0.0, 0.001, -0.037),
        ];
        let mut dirs: Vec<Vector3<f64>> = rel.iter().map(|r| -r.normalize()).collect();
        let uniform = balance_bounded(&dirs, &rel, &[1.0; 4], 4.0).unwrap();
        let reference = crate::grasp::balance(&dirs, &rel, 1.0, 4.0).unwrap().forces;
        for (a, b) in uniform.iter().zip(&reference) {
            assert!((a - b).norm() < 1e-6, "{a:?} vs {b:?}");
        }
        dirs[0] = Vector3::new(0.0, -0.09, -1.0).normalize();
        let couple = |f: &[Vector3<f64>]| {
            f.iter()
                .zip(&rel)
                .fold(Vector3::zeros(), |a, (f, r)| a + r.cross(f))
                .norm()
        };
        let one = balance_bounded(&dirs, &rel, &[1.0; 4], 4.0).unwrap();
        let low = balance_bounded(&dirs, &rel, &[0.3, 1.0, 1.0, 1.0], 4.0).unwrap();
        // unweighted (N m against N) the force balance wins: the low bound changes little
        assert!(couple(&low) <= couple(&one) + 1e-9);
        // with the torque weighed at the lever arm, the low finger's couple shrinks
        let l = (rel.iter().map(|r| r.norm_squared()).sum::<f64>() / 4.0).sqrt();
        let scaled: Vec<Vector3<f64>> = rel.iter().map(|r| r / l).collect();
        let one_w = balance_bounded(&dirs, &scaled, &[1.0; 4], 4.0).unwrap();
        let low_w = balance_bounded(&dirs, &scaled, &[0.3, 1.0, 1.0, 1.0], 4.0).unwrap();
        // weighted: the couple is smaller than unweighted, and smaller again with the low bound
        assert!(couple(&one_w) < 0.5 * couple(&one));
        assert!(couple(&low_w) < 0.4 * couple(&one_w), "{}", couple(&low_w));
        assert!((low_w[0].norm() - 0.3).abs() < 1e-9);
        assert!(low_w
            .iter()
            .skip(1)
            .all(|f| f.norm() >= 1.0 - 1e-9 && f.norm() <= 4.0 + 1e-9));
        assert!(balance_bounded(&dirs, &rel, &[1.0; 3], 4.0).is_none());
    }

    #[test]
    fn normal_from_slip_is_perpendicular_and_coplanar() {
        let n = Vector3::new(0.0, 0.0, -1.0);
        let f = Vector3::new(0.5, 0.2, -1.0);
        let slip = Vector3::new(0.5, 0.2, 0.0) * 0.003; // sliding along the tangential part
        let v = normal_from_slip(&f, &slip).unwrap();
        assert!((v - n).norm() < 1e-12);
        assert!(v.dot(&slip).abs() < 1e-12);
        assert!(v.dot(&f.cross(&slip)).abs() < 1e-12);
        assert!(normal_from_slip(&f, &Vector3::zeros()).is_none());
        assert!(normal_from_slip(&f, &f).is_none());
    }

    #[test]
    fn search_direction_spans_normal_to_force() {
        let n = Vector3::new(0.0, 0.0, -1.0);
        let f = Vector3::new(1.0, 0.0, -1.0).normalize();
        let t0 = angle_between(&f, &n);
        assert!((search_direction(&n, &f, t0) - f).norm() < 1e-12);
        assert!((search_direction(&n, &f, 0.0) - n).norm() < 1e-12);
        let m = search_direction(&n, &f, t0 / 2.0);
        assert!((angle_between(&m, &n) - t0 / 2.0).abs() < 1e-12);
        assert!((angle_between(&m, &f) - t0 / 2.0).abs() < 1e-12);
    }

    #[test]
    fn binary_search_brackets_the_cone() {
        // A cone of half-angle 0.5 rad searched from theta_0 = 1.0: slip iff angle > 0.5.
        let cone = 0.5;
        let t0 = 1.0;
        let mut outcomes = vec![];
        let mut history = vec![];
        for _ in 0..5 {
            let a = *search_angles(t0, &outcomes, 5).last().unwrap();
            let s = a > cone;
            history.push((a, s));
            outcomes.push(s);
        }
        assert_eq!(history.len(), 5);
        assert!((history[0].0 - 0.5).abs() < 1e-15);
        let alpha = min_slip_angle(t0, &history);
        let stick = history
            .iter()
            .filter(|h| !h.1)
            .map(|h| h.0)
            .fold(0.0, f64::max);
        assert!(alpha > cone && stick <= cone);
        assert!(alpha - stick <= t0 / 32.0 + 1e-12);
        assert_eq!(search_angles(t0, &outcomes, 5).len(), 5);
    }

    #[test]
    fn line_intercept_extrapolates_to_zero() {
        let pts: Vec<(f64, f64)> = (1..=10)
            .map(|k| (k as f64 * 0.1, 0.7 - 0.02 * k as f64 * 0.1))
            .collect();
        assert!((line_intercept(&pts).unwrap() - 0.7).abs() < 1e-12);
        assert_eq!(line_intercept(&pts[..1]), None);
        assert_eq!(line_intercept(&[(0.5, 1.0), (0.5, 2.0)]), None);
    }

    #[test]
    fn median_lower_takes_the_lower_middle() {
        assert_eq!(median_lower(&[]), None);
        assert_eq!(median_lower(&[3.0]), Some(3.0));
        assert_eq!(median_lower(&[4.0, 1.0]), Some(1.0));
        assert_eq!(median_lower(&[5.0, 1.0, 3.0]), Some(3.0));
        assert_eq!(median_lower(&[5.0, 1.0, 3.0, 2.0]), Some(2.0));
    }

    #[test]
    fn no_slip_in_stage2_keeps_stage1_angle() {
        let h = [(0.5, false), (0.75, false), (0.875, false)];
        assert_eq!(min_slip_angle(1.0, &h), 1.0);
    }

    #[test]
    fn mu_is_tangent_not_arctangent() {
        let alpha = 0.5f64.atan();
        assert!((mu_of_angle(alpha) - 0.5).abs() < 1e-15);
        assert!((mu_of_angle(alpha) - alpha.atan()).abs() > 0.05);
    }
}
