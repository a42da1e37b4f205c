//! Force balancing of the exploration (eq. 6): scale the unit force directions so that the object wrench is
//! as small as the bounds allow. A small exact solver used by the exploration.

use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector, Point3, Vector3};

/// Bound-constrained least squares of eq. 6: `min_c 1/2 ||G h_c||^2`, `h_c = [c_i d_i]`,
/// `c_low <= c_i <= c_up`, with the point-contact grasp matrix about `centre` (force rows and torque rows
/// `(p_i - centre) x f_i`).
///
/// Exact: the optimum of a convex box QP has an active set (each coefficient at its lower bound, its upper
/// bound or free) for which the free coefficients solve the unconstrained least squares with full column
/// rank; every such set is tried (3^n of them, n <= 8) and the feasible one of least cost kept.
pub fn balance(
    points: &[Point3<f64>],
    directions: &[Vector3<f64>],
    centre: &Point3<f64>,
    c_low: f64,
    c_up: f64,
) -> Result<Vec<f64>> {
    let n = points.len();
    if n == 0 || n != directions.len() {
        return Err(Error::invalid_found(
            "force balancing",
            "directions",
            format!("one direction per contact ({n})"),
            directions.len(),
        ));
    }
    if n > 8 {
        return Err(Error::invalid_found(
            "force balancing",
            "contacts",
            "at most 8 contacts",
            n,
        ));
    }
    if !(c_low > 0.0 && c_up >= c_low && c_up.is_finite()) {
        return Err(Error::invalid_found(
            "force balancing",
            "bounds",
            "0 < c_low <= c_up < inf",
            format!("[{c_low}, {c_up}]"),
        ));
    }
    let mut a = DMatrix::<f64>::zeros(6, n);
    for i in 0..n {
        let d = directions[i];
        let t = (points[i] - centre).cross(&d);
        for k in 0..3 {
            a[(k, i)] = d[k];
            a[(k + 3, i)] = t[k];
        }
    }
    let cost = |c: &DVector<f64>| (&a * c).norm_squared();
    let mut best: Option<(f64, DVector<f64>)> = None;
    let combos = 3usize.pow(n as u32);
    for code in 0..combos {
        // state per coefficient: 0 low, 1 up, 2 free
        let mut s = code;
        let mut state = [0u8; 8];
        for st in state.iter_mut().take(n) {
            *st = (s % 3) as u8;
            s /= 3;
        }
        let free: Vec<usize> = (0..n).filter(|&i| state[i] == 2).collect();
        let mut c = DVector::<f64>::zeros(n);
        for i in 0..n {
            c[i] = match state[i] {
                0 => c_low,
                1 => c_up,
                _ => 0.0,
            };
        }
        if !free.is_empty() {
            let af = DMatrix::from_fn(6, free.len(), |r, k| a[(r, free[k])]);
            let rhs = -(&a * &c);
            let svd = af.clone().svd(true, true);
            let smax = svd.singular_values.max();
            if svd.singular_values.min() <= 1e-10 * smax.max(1e-300) {
                continue; // rank deficient: an equivalent optimum with more bounds active is enumerated
            }
            let Ok(x) = svd.solve(&rhs, 0.0) else {
                continue;
            };
            let tol = 1e-12 * c_up;
            if x.iter().any(|v| *v < c_low - tol || *v > c_up + tol) {
                continue;
            }
            for (k, &i) in free.iter().enumerate() {
                c[i] = x[k].clamp(c_low, c_up);
            }
        }
        let j = cost(&c);
        if best
            .as_ref()
            .is_none_or(|(bj, _)| j < *bj * (1.0 - 1e-12) - 1e-300)
        {
            best = Some((j, c));
        }
    }
    match best {
        Some((_, c)) => Ok(c.iter().copied().collect()),
        None => Err(Error::failed("force balancing (eq. 6) found no solution")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balances_an_asymmetric_grasp() {
        // three fingers on one side pushing -y, a thumb pushing +y: the thumb must carry the sum.
        let p = [
            Point3::new(-0.02, 0.03, 0.0),
            Point3::new(0.0, 0.03, 0.0),
            Point3::new(0.02, 0.03, 0.0),
            Point3::new(0.0, -0.03, 0.0),
        ];
        let d = [-Vector3::y(), -Vector3::y(), -Vector3::y(), Vector3::y()];
        let c = balance(&p, &d, &Point3::origin(), 0.5, 3.0).unwrap();
        let net: Vector3<f64> = (0..4).map(|i| d[i] * c[i]).sum();
        assert!(net.norm() < 1e-9, "net {net}");
        assert!((c[3] - (c[0] + c[1] + c[2])).abs() < 1e-9);
        assert!(c.iter().all(|v| *v >= 0.5 - 1e-12 && *v <= 3.0 + 1e-12));
    }

    #[test]
    fn bounds_are_respected_when_balance_is_impossible() {
        let p = [Point3::new(0.0, 0.03, 0.0), Point3::new(0.0, -0.03, 0.0)];
        let d = [-Vector3::y(), -Vector3::y()];
        let c = balance(&p, &d, &Point3::origin(), 0.5, 3.0).unwrap();
        assert_eq!(c, vec![0.5, 0.5]);
        assert!(balance(&p, &d, &Point3::origin(), 0.0, 3.0).is_err());
    }
}
