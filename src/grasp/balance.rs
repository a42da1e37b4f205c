//! Force balancing during exploration (paper Sec. IV-B4, eq. 6): scale fixed unit force directions by
//! coefficients `c_low <= c_i <= c_up` so that the net object wrench is as small as possible.
//!
//! Eq. 6 is degenerate: when an exact balance exists there is usually a whole segment of them (scaling all
//! forces of a balanced set keeps it balanced), and the paper does not say which one to apply. hx makes the
//! answer unique and the *smallest squeeze* by adding a tiny pull toward `c_low`:
//!
//! `minimise 1/2 ||G F c||^2 + (eps/2) ||c - c_low 1||^2,  c_low <= c_i <= c_up`
//!
//! with `F = blockdiag(f^_1, ..., f^_n)` and `eps = BALANCE_REGULARISER * mean(diag((GF)^T GF))`. The objective
//! is then strictly convex (unique minimiser), and among (near-)exact balances the one with the smallest
//! forces is returned. The perturbation of the wrench objective is of relative order `eps`, far below any
//! force-sensor noise. The problem is solved by a small projected-Newton active-set method on the n x n
//! problem (tested against clarabel).

use super::matrix::net_wrench;
use crate::error::{check_finite, Error, Result};
use nalgebra::{Vector3, Vector6};

/// Relative weight of the pull toward `c_low` that makes eq. 6 unique (see the module doc).
pub const BALANCE_REGULARISER: f64 = 1e-9;

const MAX_ITER: u32 = 100;

/// The outcome of [`balance`].
#[derive(Debug, Clone, PartialEq)]
pub struct BalanceResult {
    /// The coefficients `c_i` (newtons), `c_low <= c_i <= c_up`.
    pub coefficients: Vec<f64>,
    /// The forces `c_i f^_i` (newtons) applied on the object.
    pub forces: Vec<Vector3<f64>>,
    /// The remaining net object wrench `[sum f; sum p x f]` (N, N m): zero only when an exact balance exists.
    pub wrench: Vector6<f64>,
    /// Projected-Newton iterations used.
    pub iterations: u32,
}

impl BalanceResult {
    /// Euclidean norm of the remaining wrench (the square root of twice the eq. 6a objective).
    pub fn wrench_norm(&self) -> f64 {
        self.wrench.norm()
    }
}

/// Balances forces of fixed directions (eq. 6): returns the unique smallest-squeeze minimiser of the net
/// wrench norm (see the module doc). `directions` need not be unit (they are normalised) but must be nonzero;
/// `positions` are relative to the object frame origin (see [`super::grasp_matrix`]);
/// `0 <= c_low <= c_up` (the paper asks `c_low > 0` to avoid the all-zero solution).
pub fn balance(
    directions: &[Vector3<f64>],
    positions: &[Vector3<f64>],
    c_low: f64,
    c_up: f64,
) -> Result<BalanceResult> {
    const SRC: &str = "force balancing";
    let n = directions.len();
    if n == 0 {
        return Err(Error::invalid(
            SRC,
            "directions",
            "at least one force direction",
        ));
    }
    if positions.len() != n {
        return Err(Error::invalid_found(
            SRC,
            "positions",
            format!("one position per direction ({n})"),
            positions.len(),
        ));
    }
    check_finite(SRC, "c_low", &[c_low])?;
    check_finite(SRC, "c_up", &[c_up])?;
    if c_low < 0.0 || c_up < c_low || c_up <= 0.0 {
        return Err(Error::invalid_found(
            SRC,
            "c_low, c_up",
            "0 <= c_low <= c_up and c_up > 0",
            format!("c_low = {c_low}, c_up = {c_up}"),
        ));
    }
    // Columns a_i = G_i d^_i = [d^_i; p_i x d^_i] of the 6 x n matrix GF.
    let mut dirs = Vec::with_capacity(n);
    let mut cols = Vec::with_capacity(n);
    for (i, (d, p)) in directions.iter().zip(positions).enumerate() {
        // (field names are formatted only on error: this runs in the exploration loop)
        if !d.iter().all(|v| v.is_finite()) {
            check_finite(SRC, &format!("directions[{i}]"), d.as_slice())?;
        }
        if !p.iter().all(|v| v.is_finite()) {
            check_finite(SRC, &format!("positions[{i}]"), p.as_slice())?;
        }
        let norm = d.norm();
        if norm < 1e-12 {
            return Err(Error::invalid(
                SRC,
                format!("directions[{i}]"),
                "a nonzero force direction",
            ));
        }
        let u = d / norm;
        let t = p.cross(&u);
        dirs.push(u);
        cols.push(Vector6::new(u.x, u.y, u.z, t.x, t.y, t.z));
    }
    let (coefficients, iterations) = solve_box_qp(&cols, c_low, c_up);
    let forces: Vec<Vector3<f64>> = dirs
        .iter()
        .zip(&coefficients)
        .map(|(u, c)| u * *c)
        .collect();
    let wrench = net_wrench(positions, &forces);
    Ok(BalanceResult {
        coefficients,
        forces,
        wrench,
        iterations,
    })
}

/// Projected Newton (Bertsekas) on `1/2 c^T H c + g^T c`, `l <= c <= u`, with `H = A^T A + eps I` (scaled
/// to unit mean diagonal) and `g = -eps l 1`. Exact Newton steps on the free set, Armijo backtracking on
/// the projected path. Returns the coefficients and the iteration count.
fn solve_box_qp(cols: &[Vector6<f64>], l: f64, u: f64) -> (Vec<f64>, u32) {
    let n = cols.len();
    let mut h = vec![0.0; n * n];
    for i in 0..n {
        for j in i..n {
            let v = cols[i].dot(&cols[j]);
            h[i * n + j] = v;
            h[j * n + i] = v;
        }
    }
    let mean_diag = (0..n).map(|i| h[i * n + i]).sum::<f64>() / n as f64;
    // Scale so that the mean diagonal is 1 (cols are unit-ish, so mean_diag >= 1 and is never 0).
    let scale = 1.0 / mean_diag.max(f64::MIN_POSITIVE);
    for v in h.iter_mut() {
        *v *= scale;
    }
    let eps = BALANCE_REGULARISER;
    for i in 0..n {
        h[i * n + i] += eps;
    }
    let g_lin = -eps * l;
    let tol = 1e-13 * u.max(1.0);
    let objective = |c: &[f64]| -> f64 {
        let mut f = 0.0;
        for i in 0..n {
            let mut hc = 0.0;
            for j in 0..n {
                hc += h[i * n + j] * c[j];
            }
            f += 0.5 * c[i] * hc + g_lin * c[i];
        }
        f
    };

    let mut c = vec![l; n];
    let mut grad = vec![0.0; n];
    let mut free = vec![false; n];
    let mut d = vec![0.0; n];
    let mut trial = vec![0.0; n];
    let mut chol = vec![0.0; n * n];
    let mut idx = Vec::with_capacity(n);
    let mut rhs_buf = vec![0.0; n];
    let mut fc = objective(&c);
    let mut iter = 0;
    while iter < MAX_ITER {
        iter += 1;
        for i in 0..n {
            let mut s = g_lin;
            for j in 0..n {
                s += h[i * n + j] * c[j];
            }
            grad[i] = s;
        }
        // Optimality: projected gradient step is zero.
        let pg = (0..n)
            .map(|i| (c[i] - (c[i] - grad[i]).clamp(l, u)).abs())
            .fold(0.0, f64::max);
        if pg <= tol {
            break;
        }
        // epsilon-active set (Bertsekas): at a bound with the gradient pushing outward.
        let eps_act = pg.min(1e-9 * u.max(1.0));
        idx.clear();
        for i in 0..n {
            let at_low = c[i] - l <= eps_act && grad[i] > 0.0;
            let at_up = u - c[i] <= eps_act && grad[i] < 0.0;
            free[i] = !(at_low || at_up);
            if free[i] {
                idx.push(i);
            }
        }
        d.iter_mut().for_each(|v| *v = 0.0);
        if idx.is_empty() {
            // Every variable sits at a bound pushing outward but pg > tol: cannot happen (pg would be 0
            // for those); stop defensively.
            break;
        }
        // Newton step on the free set: H_FF d_F = -grad_F (Cholesky; H_FF is positive definite).
        let k = idx.len();
        for a in 0..k {
            for b in 0..k {
                chol[a * k + b] = h[idx[a] * n + idx[b]];
            }
        }
        if !cholesky_in_place(&mut chol, k) {
            // Numerically singular (cannot happen with eps > 0 unless the data is extreme): gradient step.
            for &i in &idx {
                d[i] = -grad[i];
            }
        } else {
            let rhs = &mut rhs_buf[..k];
            for (r, &i) in rhs.iter_mut().zip(&idx) {
                *r = -grad[i];
            }
            cholesky_solve(&chol, k, rhs);
            for (a, &i) in idx.iter().enumerate() {
                d[i] = rhs[a];
            }
        }
        // Projected Armijo line search.
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..60 {
            for i in 0..n {
                trial[i] = if free[i] {
                    (c[i] + alpha * d[i]).clamp(l, u)
                } else {
                    c[i]
                };
            }
            // For the active ones take a projected gradient step too (standard projected Newton).
            for i in 0..n {
                if !free[i] {
                    trial[i] = (c[i] - alpha * grad[i]).clamp(l, u);
                }
            }
            let ft = objective(&trial);
            let decrease: f64 = (0..n).map(|i| grad[i] * (c[i] - trial[i])).sum();
            if ft <= fc - 1e-4 * decrease.max(0.0) && ft <= fc {
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            break;
        }
        let moved = (0..n).map(|i| (trial[i] - c[i]).abs()).fold(0.0, f64::max);
        c.copy_from_slice(&trial);
        fc = objective(&c);
        if moved <= tol {
            break;
        }
    }
    (c, iter)
}

/// In-place Cholesky `M = L L^T` of a k x k row-major matrix (lower triangle holds L). False if not PD.
fn cholesky_in_place(m: &mut [f64], k: usize) -> bool {
    for j in 0..k {
        let mut s = m[j * k + j];
        for p in 0..j {
            s -= m[j * k + p] * m[j * k + p];
        }
        if s <= 0.0 || !s.is_finite() {
            return false;
        }
        let ljj = s.sqrt();
        m[j * k + j] = ljj;
        for i in (j + 1)..k {
            let mut s = m[i * k + j];
            for p in 0..j {
                s -= m[i * k + p] * m[j * k + p];
            }
            m[i * k + j] = s / ljj;
        }
    }
    true
}

/// Solves `L L^T x = b` in place with the factor from [`cholesky_in_place`].
fn cholesky_solve(l: &[f64], k: usize, b: &mut [f64]) {
    for i in 0..k {
        let mut s = b[i];
        for p in 0..i {
            s -= l[i * k + p] * b[p];
        }
        b[i] = s / l[i * k + i];
    }
    for i in (0..k).rev() {
        let mut s = b[i];
        for p in (i + 1)..k {
            s -= l[p * k + i] * b[p];
        }
        b[i] = s / l[i * k + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opposed_pair_is_balanced_with_the_smallest_squeeze() {
        let p = [Vector3::new(0.04, 0.0, 0.0), Vector3::new(-0.04, 0.0, 0.0)];
        let d = [-Vector3::x(), Vector3::x()];
        let r = balance(&d, &p, 1.0, 5.0).unwrap();
        assert!(r.wrench_norm() < 1e-9, "{:?}", r.wrench);
        for c in &r.coefficients {
            assert!((c - 1.0).abs() < 1e-6, "{:?}", r.coefficients);
        }
    }

    #[test]
    fn unbalanceable_set_minimises_but_leaves_a_wrench() {
        // Two forces both pushing +x: the best is both at c_low, wrench 2 c_low in x.
        let p = [Vector3::new(0.0, 0.01, 0.0), Vector3::new(0.0, -0.01, 0.0)];
        let d = [Vector3::x(), Vector3::x()];
        let r = balance(&d, &p, 0.5, 4.0).unwrap();
        assert!((r.wrench.x - 1.0).abs() < 1e-9);
        assert!(r.coefficients.iter().all(|c| (c - 0.5).abs() < 1e-9));
    }

    #[test]
    fn three_forces_find_the_interior_balance() {
        // Thumb opposing two fingers: thumb force must equal the sum of the other two (in x).
        let p = [
            Vector3::new(0.04, 0.0, 0.0),
            Vector3::new(-0.04, 0.02, 0.0),
            Vector3::new(-0.04, -0.02, 0.0),
        ];
        let d = [-Vector3::x(), Vector3::x(), Vector3::x()];
        let r = balance(&d, &p, 1.0, 10.0).unwrap();
        assert!(r.wrench_norm() < 1e-7, "{:?}", r);
        // Smallest squeeze: fingers at c_low, thumb at 2 c_low.
        assert!(
            (r.coefficients[0] - 2.0).abs() < 1e-5,
            "{:?}",
            r.coefficients
        );
        assert!((r.coefficients[1] - 1.0).abs() < 1e-5);
    }

    #[test]
    fn upper_bound_is_respected() {
        let p = [
            Vector3::new(0.04, 0.0, 0.0),
            Vector3::new(-0.04, 0.02, 0.0),
            Vector3::new(-0.04, -0.02, 0.0),
        ];
        let d = [-Vector3::x(), Vector3::x(), Vector3::x()];
        let r = balance(&d, &p, 3.0, 4.0).unwrap();
        assert!(r.coefficients.iter().all(|c| (3.0..=4.0).contains(c)));
        assert!((r.coefficients[0] - 4.0).abs() < 1e-9);
    }

    #[test]
    fn bad_input_is_rejected() {
        let p = [Vector3::zeros(), Vector3::x()];
        let d = [Vector3::x(), Vector3::zeros()];
        assert!(balance(&d, &p, 1.0, 2.0).is_err());
        assert!(balance(&d[..1], &p, 1.0, 2.0).is_err());
        assert!(balance(&[Vector3::x()], &[Vector3::zeros()], 3.0, 2.0).is_err());
        assert!(balance(&[Vector3::x()], &[Vector3::zeros()], f64::NAN, 2.0).is_err());
    }
}
