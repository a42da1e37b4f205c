//! Descriptive statistics, Welch's unequal-variances t-test (the paper's significance test, Sec. V-E) and
//! Fisher's exact test of failure counts (beyond the paper: it compares methods where one of them fails so
//! often that no t-test is defined).

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Significance level of the paper: p < .05.
pub const ALPHA: f64 = 0.05;

/// Mean and sample standard deviation of a set of values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Number of values.
    pub n: usize,
    /// Mean; `None` when `n == 0`.
    pub mean: Option<f64>,
    /// Sample standard deviation (divisor `n - 1`); `None` when `n < 2`.
    pub std: Option<f64>,
}

/// Mean and sample standard deviation (n - 1) of `xs`.
pub fn summarize(xs: &[f64]) -> Summary {
    let n = xs.len();
    let mean = (n > 0).then(|| xs.iter().sum::<f64>() / n as f64);
    let std = match mean {
        Some(m) if n >= 2 => Some(sample_variance(xs, m).sqrt()),
        _ => None,
    };
    Summary { n, mean, std }
}

fn sample_variance(xs: &[f64], mean: f64) -> f64 {
    xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (xs.len() - 1) as f64
}

/// Result of Welch's t-test of `a` against `b`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WelchTest {
    /// t statistic `(mean_a - mean_b) / sqrt(s_a^2/n_a + s_b^2/n_b)`.
    pub t: f64,
    /// Welch-Satterthwaite degrees of freedom
    /// `(s_a^2/n_a + s_b^2/n_b)^2 / ((s_a^2/n_a)^2/(n_a-1) + (s_b^2/n_b)^2/(n_b-1))`.
    pub df: f64,
    /// Two-sided p-value `2 P(T_df < -|t|)`.
    pub p: f64,
}

impl WelchTest {
    /// p < [`ALPHA`].
    pub fn significant(&self) -> bool {
        self.p < ALPHA
    }
}

/// Welch's t-test (two-sided) of sample `a` against sample `b`. `None` (p undefined) when either sample has
/// fewer than 2 values, a value is not finite, or both samples have zero variance (the t statistic is 0/0 or
/// infinite).
pub fn welch_t_test(a: &[f64], b: &[f64]) -> Option<WelchTest> {
    if a.len() < 2 || b.len() < 2 || a.iter().chain(b).any(|x| !x.is_finite()) {
        return None;
    }
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let ma = a.iter().sum::<f64>() / na;
    let mb = b.iter().sum::<f64>() / nb;
    welch_from_moments(
        (ma, sample_variance(a, ma).sqrt(), a.len()),
        (mb, sample_variance(b, mb).sqrt(), b.len()),
    )
}

/// Welch's t-test from summary statistics `(mean, sample std, n)` of each sample (e.g. a published table's
/// "mean +- std"). `None` under the same conditions as [`welch_t_test`].
pub fn welch_from_moments(a: (f64, f64, usize), b: (f64, f64, usize)) -> Option<WelchTest> {
    let ((ma, sa, na), (mb, sb, nb)) = (a, b);
    if na < 2 || nb < 2 || [ma, sa, mb, sb].iter().any(|x| !x.is_finite()) {
        return None;
    }
    let (na, nb) = (na as f64, nb as f64);
    let va = sa * sa / na;
    let vb = sb * sb / nb;
    let se2 = va + vb;
    if se2 <= 0.0 || !se2.is_finite() {
        return None;
    }
    let t = (ma - mb) / se2.sqrt();
    let df = se2 * se2 / (va * va / (na - 1.0) + vb * vb / (nb - 1.0));
    let dist = StudentsT::new(0.0, 1.0, df).ok()?;
    let p = (2.0 * dist.cdf(-t.abs())).clamp(0.0, 1.0);
    (t.is_finite() && df.is_finite() && p.is_finite()).then_some(WelchTest { t, df, p })
}

/// Fisher's exact test (two-sided) of failure counts: `a_failed` of `a_runs` against `b_failed` of
/// `b_runs`. The p-value is the total hypergeometric probability (margins fixed) of every 2 x 2 table at most
/// as probable as the observed one (relative tolerance 1e-7, as R's `fisher.test`). `None` when a count
/// exceeds its runs or either side has no runs.
pub fn fisher_exact(a_failed: usize, a_runs: usize, b_failed: usize, b_runs: usize) -> Option<f64> {
    if a_runs == 0 || b_runs == 0 || a_failed > a_runs || b_failed > b_runs {
        return None;
    }
    let failed = a_failed + b_failed;
    let total = a_runs + b_runs;
    let ln_choose = |n: usize, k: usize| -> f64 {
        statrs::function::factorial::ln_binomial(n as u64, k as u64)
    };
    // P(X = x): x failures among the a_runs of side a.
    let ln_p = |x: usize| -> f64 {
        ln_choose(a_runs, x) + ln_choose(b_runs, failed - x) - ln_choose(total, failed)
    };
    let lo = failed.saturating_sub(b_runs);
    let hi = failed.min(a_runs);
    let observed = ln_p(a_failed);
    let p: f64 = (lo..=hi)
        .map(ln_p)
        .filter(|&l| l <= observed + 1e-7_f64.ln_1p())
        .map(f64::exp)
        .sum();
    Some(p.clamp(0.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fisher_exact_matches_published_values() {
        // Fisher's tea tasting (3 of 4 cups right each way): two-sided p = 34/70 (R: 0.4857).
        assert!((fisher_exact(3, 4, 1, 4).unwrap() - 34.0 / 70.0).abs() < 1e-12);
        // 0 of 10 against 10 of 10: p = 2 / C(20, 10) (R: 1.083e-05).
        assert!((fisher_exact(0, 10, 10, 10).unwrap() - 2.0 / 184_756.0).abs() < 1e-15);
        // R: fisher.test(matrix(c(1, 9, 11, 3), 2)) p-value = 0.002759 (the classic textbook table).
        assert!((fisher_exact(1, 10, 11, 14).unwrap() - 0.002_759_456).abs() < 1e-8);
        // Identical counts: nothing is less probable than the observed table's complement; p = 1.
        assert!((fisher_exact(2, 10, 2, 10).unwrap() - 1.0).abs() < 1e-12);
        assert!(fisher_exact(0, 0, 1, 2).is_none());
        assert!(fisher_exact(3, 2, 1, 2).is_none());
    }

    #[test]
    fn summary_edge_cases() {
        assert_eq!(
            summarize(&[]),
            Summary {
                n: 0,
                mean: None,
                std: None
            }
        );
        assert_eq!(
            summarize(&[2.0]),
            Summary {
                n: 1,
                mean: Some(2.0),
                std: None
            }
        );
        let s = summarize(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(s.mean, Some(2.5));
        assert!((s.std.unwrap() - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn welch_undefined_cases() {
        assert!(welch_t_test(&[1.0], &[1.0, 2.0]).is_none());
        assert!(welch_t_test(&[1.0, 1.0], &[2.0, 2.0]).is_none());
        assert!(welch_t_test(&[1.0, f64::NAN], &[2.0, 3.0]).is_none());
        // one zero-variance side is fine: df = n_b - 1
        let w = welch_t_test(&[0.0, 0.0, 0.0], &[1.0, 2.0, 3.0]).unwrap();
        assert!((w.df - 2.0).abs() < 1e-12);
        assert!((w.t + 2.0 / (1.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }
}
