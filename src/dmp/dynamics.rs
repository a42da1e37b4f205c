//! The discrete DMP itself (Ijspeert et al. 2013): exponential canonical system, normalised Gaussian basis
//! forcing term, spring-damper transformation system, ridge-regression learning and a fixed-step rollout.
//! The Cartesian (per-dimension) system is here; the quaternion system (Ude et al. 2014) is in
//! [`super::pose`]. The exact formulation is written down in `docs/dmp.md`.

use serde::{Deserialize, Serialize};

/// The constants of the formulation (all dimensionless; time is normalised by `tau`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constants {
    /// Spring-damper gain `alpha_z` of the transformation system.
    pub alpha_z: f64,
    /// Spring gain `beta_z` (critically damped when `beta_z = alpha_z / 4`).
    pub beta_z: f64,
    /// Decay `alpha_s` of the canonical system `tau s' = -alpha_s s`; `s(tau) = exp(-alpha_s)`.
    pub alpha_s: f64,
    /// Basis width factor `k_h`: `h_i = k_h / (c_{i+1} - c_i)^2`.
    pub width: f64,
    /// Ridge factor `r`: `lambda = r * mean(diag(Phi^T Phi))`.
    pub ridge: f64,
}

impl Default for Constants {
    fn default() -> Self {
        Constants {
            alpha_z: 25.0,
            beta_z: 25.0 / 4.0,
            // s(tau) = 0.01
            alpha_s: 100f64.ln(),
            // neighbouring Gaussians cross near half height: exp(-h (dc/2)^2) = 1/2
            width: 4.0 * 2f64.ln(),
            ridge: 1e-9,
        }
    }
}

/// Most basis functions per dimension a DMP may have.
pub const MAX_BASIS: usize = 1000;
/// Largest regressor matrix (demonstration samples x basis functions) learning builds (8 bytes each).
pub const MAX_REGRESSORS: usize = 16_000_000;
/// Longest DMP duration tau (model files, tasks, `--duration`), seconds.
pub const MAX_DURATION: f64 = 1e4;

impl Constants {
    /// The range of each constant that keeps basis, phase and rollout finite: `alpha_s` at most 20
    /// (`s(tau) = exp(-alpha_s)` stays above 2e-9, so the basis centres stay apart), `alpha_z` and
    /// `beta_z` at most 200, `width` at most 100, `ridge` at most 1.
    pub const RANGES: [(&'static str, f64); 5] = [
        ("alpha_z", 200.0),
        ("beta_z", 200.0),
        ("alpha_s", 20.0),
        ("width", 100.0),
        ("ridge", 1.0),
    ];

    /// Checks that every constant is finite, positive and within [`Constants::RANGES`]; `source` names
    /// where they came from.
    pub fn validate(&self, source: &str) -> crate::Result<()> {
        let values = [
            self.alpha_z,
            self.beta_z,
            self.alpha_s,
            self.width,
            self.ridge,
        ];
        for ((name, max), v) in Self::RANGES.iter().zip(values) {
            if !(v.is_finite() && v > 0.0 && v <= *max) {
                return Err(crate::Error::invalid_found(
                    source,
                    format!("constants.{name}"),
                    format!("a number in (0, {max}]"),
                    v,
                ));
            }
        }
        Ok(())
    }
}

/// Canonical system (Ijspeert 2013 eq. 2): `s(t) = exp(-alpha_s t / tau)`, the solution of
/// `tau s' = -alpha_s s`, `s(0) = 1` (evaluated in closed form, never integrated).
pub fn phase(c: &Constants, t: f64, tau: f64) -> f64 {
    (-c.alpha_s * t / tau).exp()
}

/// Normalised Gaussian basis in the phase variable, centres spread uniformly in time.
#[derive(Clone, Debug, PartialEq)]
pub struct Basis {
    /// Centres `c_i = exp(-alpha_s i / (N - 1))` (phase at times `i tau / (N - 1)`).
    pub centres: Vec<f64>,
    /// Inverse widths `h_i = k_h / (c_{i+1} - c_i)^2` (the last uses the previous spacing).
    pub widths: Vec<f64>,
    /// `ln(c_0 / c_1) = alpha_s / (N - 1)`: phase-to-index scale of the centres.
    ln_ratio: f64,
}

/// Exponent beyond which a basis activation is dropped: `psi < 2.1e-9` while the best centre has
/// `psi >= 0.4`, so the relative effect on the forcing term is below `5.3e-9` (about 5 active functions).
pub const CUTOFF: f64 = 20.0;

impl Basis {
    /// Builds `n >= 2` basis functions for the constants `c`.
    pub fn new(c: &Constants, n: usize) -> Basis {
        let n = n.max(2);
        let centres: Vec<f64> = (0..n)
            .map(|i| (-c.alpha_s * i as f64 / (n - 1) as f64).exp())
            .collect();
        let widths = (0..n)
            .map(|i| {
                let d = if i + 1 < n {
                    centres[i] - centres[i + 1]
                } else {
                    centres[i - 1] - centres[i]
                };
                c.width / (d * d)
            })
            .collect();
        Basis {
            centres,
            widths,
            ln_ratio: c.alpha_s / (n - 1) as f64,
        }
    }

    /// Number of basis functions.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Always false (a basis has at least two functions).
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Forcing-term regressors (Ijspeert 2013 eq. 3 without weights): `phi_i(s) = s psi_i(s) / sum_j psi_j(s)`
    /// with `psi_i(s) = exp(-h_i (s - c_i)^2)`. Returns the index range of the active basis functions
    /// (exponent `<= CUTOFF`); only `out[range]` is written, every other regressor is zero.
    ///
    /// The exponent is unimodal in `i` (distances grow faster than spacings away from `s`), so the active
    /// set is contiguous around the best centre: found by starting at the centre nearest in time and
    /// walking downhill, then widened while the exponent stays under the cut-off.
    pub fn regressors(&self, s: f64, out: &mut [f64]) -> std::ops::Range<usize> {
        // centre nearest in time: c_i = exp(-alpha_s i / (N - 1))  =>  i = ln(1/s) / ln(c_0 / c_1)
        let guess = if s > 0.0 {
            -s.ln() / self.ln_ratio
        } else {
            f64::INFINITY
        };
        self.regressors_near(s, guess, out)
    }

    /// [`Basis::regressors`] with a guess of the best index (`(N - 1) t / tau`, any real number): saves the
    /// logarithm when the time is known. The result does not depend on the guess.
    pub fn regressors_near(&self, s: f64, guess: f64, out: &mut [f64]) -> std::ops::Range<usize> {
        let n = self.centres.len();
        let e = |i: usize| {
            let d = s - self.centres[i];
            self.widths[i] * d * d
        };
        let g = guess.round();
        let mut best = if g.is_finite() {
            (g.max(0.0) as usize).min(n - 1)
        } else {
            n - 1
        };
        while best > 0 && e(best - 1) < e(best) {
            best -= 1;
        }
        while best + 1 < n && e(best + 1) < e(best) {
            best += 1;
        }
        if e(best) > CUTOFF {
            return 0..0;
        }
        let (mut lo, mut hi) = (best, best + 1);
        while lo > 0 && e(lo - 1) <= CUTOFF {
            lo -= 1;
        }
        while hi < n && e(hi) <= CUTOFF {
            hi += 1;
        }
        let mut sum = 0.0;
        for (i, o) in out[lo..hi].iter_mut().enumerate() {
            *o = (-e(lo + i)).exp();
            sum += *o;
        }
        let k = s / sum;
        for o in &mut out[lo..hi] {
            *o *= k;
        }
        lo..hi
    }
}

/// Least-squares fit shared by all dimensions: solves `(Phi^T Phi + lambda I) w_d = Phi^T f_d` for every
/// column `f_d` of `targets` (rows = samples). `phi` holds one regressor row per sample.
/// `ranges[k]` is the non-zero range of row `k` (from [`Basis::regressors`]).
pub fn ridge_fit(
    c: &Constants,
    phi: &[Vec<f64>],
    ranges: &[std::ops::Range<usize>],
    targets: &[Vec<f64>],
    n: usize,
) -> Vec<Vec<f64>> {
    let dims = targets.first().map(|r| r.len()).unwrap_or(0);
    let mut a = nalgebra::DMatrix::<f64>::zeros(n, n);
    let mut b = nalgebra::DMatrix::<f64>::zeros(n, dims);
    for ((row, f), r) in phi.iter().zip(targets).zip(ranges) {
        for i in r.clone() {
            let ri = row[i];
            for j in i..r.end {
                a[(i, j)] += ri * row[j];
            }
            for d in 0..dims {
                b[(i, d)] += ri * f[d];
            }
        }
    }
    for i in 0..n {
        for j in 0..i {
            a[(i, j)] = a[(j, i)];
        }
    }
    let mean_diag = (0..n).map(|i| a[(i, i)]).sum::<f64>() / n as f64;
    let lambda = c.ridge * mean_diag.max(1e-12);
    for i in 0..n {
        a[(i, i)] += lambda;
    }
    let w = match a.clone().cholesky() {
        Some(ch) => ch.solve(&b),
        // lambda > 0 makes A positive definite; the LU fallback only guards against round-off.
        None => a
            .lu()
            .solve(&b)
            .unwrap_or_else(|| nalgebra::DMatrix::zeros(n, dims)),
    };
    (0..dims)
        .map(|d| (0..n).map(|i| w[(i, d)]).collect())
        .collect()
}

/// Forcing value `f(s) = sum_i w_i phi_i(s)` from precomputed regressors, non-zero in `range`.
pub fn forcing(phi: &[f64], w: &[f64], range: std::ops::Range<usize>) -> f64 {
    phi[range.clone()]
        .iter()
        .zip(&w[range])
        .map(|(a, b)| a * b)
        .sum()
}

/// Transformation-system acceleration in normalised form (eq. 1 of docs/dmp.md):
/// `tau z' = alpha_z (beta_z e - z) + f`, with `e = g - y` (Cartesian) or `2 log(g q^-1)` (orientation) and
/// `z = tau y'`. Returns `tau z'`.
pub fn transform(c: &Constants, e: f64, z: f64, f: f64) -> f64 {
    c.alpha_z * (c.beta_z * e - z) + f
}

/// Learning target (inverse of [`transform`]): `f = tau^2 y'' - alpha_z (beta_z e - tau y')`.
pub fn target(c: &Constants, e: f64, yd: f64, ydd: f64, tau: f64) -> f64 {
    tau * tau * ydd - c.alpha_z * (c.beta_z * e - tau * yd)
}

/// Central-difference first and second derivatives of samples `y` at (possibly non-uniform) times `t`;
/// one-sided at the ends (the end second derivative copies its neighbour).
pub fn derivatives(t: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = y.len();
    let mut yd = vec![0.0; n];
    let mut ydd = vec![0.0; n];
    if n < 3 {
        return (yd, ydd);
    }
    for k in 1..n - 1 {
        let (h0, h1) = (t[k] - t[k - 1], t[k + 1] - t[k]);
        let (s0, s1) = ((y[k] - y[k - 1]) / h0, (y[k + 1] - y[k]) / h1);
        yd[k] = (s0 * h1 + s1 * h0) / (h0 + h1);
        ydd[k] = 2.0 * (s1 - s0) / (h0 + h1);
    }
    yd[0] = (y[1] - y[0]) / (t[1] - t[0]);
    yd[n - 1] = (y[n - 1] - y[n - 2]) / (t[n - 1] - t[n - 2]);
    ydd[0] = ydd[1];
    ydd[n - 1] = ydd[n - 2];
    (yd, ydd)
}

/// Output sample times `k / rate`, `k = 0..=round(duration * rate)` (the last one clamped to `duration`),
/// and the number of inner integration steps per output step (inner step `<= max_step`).
pub fn sample_times(duration: f64, rate: f64, max_step: f64) -> (Vec<f64>, usize) {
    let n = (duration * rate).round().max(1.0) as usize;
    let dt = duration / n as f64;
    let inner = (dt / max_step - 1e-9).ceil().max(1.0) as usize;
    ((0..=n).map(|k| k as f64 * dt).collect(), inner)
}

/// Largest inner integration step of a rollout (1 ms).
pub const MAX_STEP: f64 = 1e-3;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_decays_to_one_percent() {
        let c = Constants::default();
        assert!((phase(&c, 0.0, 16.0) - 1.0).abs() < 1e-15);
        assert!((phase(&c, 16.0, 16.0) - 0.01).abs() < 1e-12);
        assert!((phase(&c, 32.0, 32.0) - 0.01).abs() < 1e-12);
    }

    #[test]
    fn regressors_sum_to_phase() {
        let c = Constants::default();
        let b = Basis::new(&c, 30);
        let mut phi = vec![0.0; 30];
        for k in 0..=100 {
            let s = phase(&c, k as f64 * 0.16, 16.0);
            let r = b.regressors(s, &mut phi);
            let sum: f64 = phi[r].iter().sum();
            assert!((sum - s).abs() < 1e-12 * s.max(1.0), "sum {sum} s {s}");
        }
        // centres at uniformly spaced times
        assert!((b.centres[0] - 1.0).abs() < 1e-15);
        assert!((b.centres[29] - 0.01).abs() < 1e-12);
    }

    #[test]
    fn windowed_regressors_match_full_evaluation() {
        let c = Constants::default();
        for n in [2, 3, 10, 40, 77] {
            let b = Basis::new(&c, n);
            let mut phi = vec![0.0; n];
            for k in 0..=400 {
                let s = phase(&c, k as f64 * 0.05, 16.0);
                phi.iter_mut().for_each(|p| *p = 0.0);
                let r = b.regressors(s, &mut phi);
                let mut other = vec![0.0; n];
                assert_eq!(b.regressors_near(s, k as f64 * 0.3 - 20.0, &mut other), r);
                assert_eq!(other[r.clone()], phi[r.clone()]);
                let psi: Vec<f64> = (0..n)
                    .map(|i| {
                        let e = b.widths[i] * (s - b.centres[i]).powi(2);
                        if e > CUTOFF {
                            0.0
                        } else {
                            (-e).exp()
                        }
                    })
                    .collect();
                let sum: f64 = psi.iter().sum();
                for i in 0..n {
                    let want = if sum > 0.0 { s * psi[i] / sum } else { 0.0 };
                    assert!((phi[i] - want).abs() < 1e-15, "n {n} k {k} i {i}");
                    assert_eq!(psi[i] > 0.0, r.contains(&i), "n {n} k {k} i {i}");
                }
            }
        }
    }

    #[test]
    fn derivatives_of_cubic_are_exact_inside() {
        let t: Vec<f64> = (0..20).map(|k| k as f64 * 0.1).collect();
        let y: Vec<f64> = t.iter().map(|t| t * t).collect();
        let (yd, ydd) = derivatives(&t, &y);
        for k in 1..19 {
            assert!((yd[k] - 2.0 * t[k]).abs() < 1e-12);
            assert!((ydd[k] - 2.0).abs() < 1e-9);
        }
    }

    #[test]
    fn sample_times_inner_steps() {
        let (t, inner) = sample_times(16.0, 100.0, MAX_STEP);
        assert_eq!(t.len(), 1601);
        assert_eq!(inner, 10);
        let (t, inner) = sample_times(16.0, 1000.0, MAX_STEP);
        assert_eq!(t.len(), 16001);
        assert_eq!(inner, 1);
        assert!((t[16000] - 16.0).abs() < 1e-12);
    }
}
