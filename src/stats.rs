//! Statistics over independent samples (the seeds of a sweep point): mean, standard deviation
//! and standard error, the standard deviation's confidence interval, Welch's t-test of two
//! means with its confidence interval, the two one-sided tests of their equivalence within a
//! margin and the smallest difference the test detects, and the F-test of one common
//! least-squares curve against one curve per group.
//!
//! The distributions are `statrs`'s (Student's t, chi-squared, Fisher-Snedecor F); the
//! least-squares fit is solved by `nalgebra`'s SVD.

use statrs::distribution::{ChiSquared, ContinuousCDF, FisherSnedecor, StudentsT};

/// Mean, sample standard deviation (n - 1 in the denominator) and standard error of the mean
/// of `n` samples; the deviation and the error are NaN for fewer than 2 samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
    pub n: usize,
    pub mean: f64,
    pub std: f64,
    pub se: f64,
}

impl Stats {
    /// The statistics of `x` (all NaN when empty).
    pub fn of(x: &[f64]) -> Stats {
        let n = x.len();
        let mean = x.iter().sum::<f64>() / n as f64;
        let std = match n {
            0 | 1 => f64::NAN,
            _ => (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt(),
        };
        Stats {
            n,
            mean,
            std,
            se: std / (n as f64).sqrt(),
        }
    }
}

/// Welch's two-sample t-test of equal means: the difference `a - b`, its standard error
/// sqrt(se_a^2 + se_b^2), t = difference / error, the Welch-Satterthwaite degrees of freedom and
/// the two-sided p-value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Welch {
    pub difference: f64,
    pub se: f64,
    pub t: f64,
    pub dof: f64,
    pub p: f64,
}

/// [`Welch`] of the samples behind `a` and `b` (each with at least 2 samples; else NaN).
pub fn welch(a: &Stats, b: &Stats) -> Welch {
    let (va, vb) = (a.se * a.se, b.se * b.se);
    let se = (va + vb).sqrt();
    let difference = a.mean - b.mean;
    let t = difference / se;
    let dof = (va + vb).powi(2) / (va * va / (a.n as f64 - 1.0) + vb * vb / (b.n as f64 - 1.0));
    let p = match StudentsT::new(0.0, 1.0, dof) {
        Ok(d) if t.is_finite() => 2.0 * d.sf(t.abs()),
        _ => f64::NAN,
    };
    Welch {
        difference,
        se,
        t,
        dof,
        p,
    }
}

/// Student's t quantile: P(T <= t) = `q` at `dof` degrees of freedom (NaN when undefined).
pub fn t_quantile(q: f64, dof: f64) -> f64 {
    match StudentsT::new(0.0, 1.0, dof) {
        Ok(d) => d.inverse_cdf(q),
        Err(_) => f64::NAN,
    }
}

impl Welch {
    /// The two-sided confidence interval of the difference at `level` (0.95: 95%):
    /// difference -+ t_{(1 + level)/2, dof} se.
    pub fn interval(&self, level: f64) -> (f64, f64) {
        let half = t_quantile(0.5 * (1.0 + level), self.dof) * self.se;
        (self.difference - half, self.difference + half)
    }

    /// The two one-sided tests (TOST) of equivalence within `margin` at 5% each: the
    /// difference is shown to lie inside (-margin, margin) when the 90% interval does.
    pub fn equivalent_within(&self, margin: f64) -> bool {
        let (lo, hi) = self.interval(0.90);
        lo > -margin && hi < margin
    }

    /// The smallest true difference this comparison detects with probability `power` in the
    /// two-sided test at 5%: (t_{0.975} + t_{power}) se at its degrees of freedom.
    pub fn detectable(&self, power: f64) -> f64 {
        (t_quantile(0.975, self.dof) + t_quantile(power, self.dof)) * self.se
    }
}

/// The two-sided confidence interval at `level` of a normal population's standard deviation
/// from an estimate `std` with `dof` degrees of freedom (n - 1 for one sample; the sum of the
/// groups' n - 1 for a pooled estimate): (std sqrt(dof / chi2_{(1+level)/2}), std sqrt(dof /
/// chi2_{(1-level)/2})); NaN for fewer than 1 degree of freedom.
pub fn std_interval(std: f64, dof: f64, level: f64) -> (f64, f64) {
    match ChiSquared::new(dof) {
        Ok(c) if dof >= 1.0 => {
            let hi_q = c.inverse_cdf(0.5 * (1.0 + level));
            let lo_q = c.inverse_cdf(0.5 * (1.0 - level));
            (std * (dof / hi_q).sqrt(), std * (dof / lo_q).sqrt())
        }
        _ => (f64::NAN, f64::NAN),
    }
}

/// The F-test of nested least-squares models: one polynomial of degree `degree` in x through
/// all points (the common curve) against one such polynomial per group (the separate curves).
/// F = ((RSS_common - RSS_separate) / (p_separate - p_common)) / (RSS_separate / (n -
/// p_separate)), p = P(F' > F) for F' ~ F(p_separate - p_common, n - p_separate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NestedF {
    pub rss_common: f64,
    pub rss_separate: f64,
    pub f: f64,
    pub dof_numerator: usize,
    pub dof_denominator: usize,
    pub p: f64,
}

/// A point `(x, y, group)` of [`common_curve_test`].
pub type Sample = (f64, f64, usize);

/// [`NestedF`] of the points `(x, y, group)`; `None` when a group has no more points than
/// parameters or no residual degrees of freedom are left.
pub fn common_curve_test(points: &[Sample], degree: usize) -> Option<NestedF> {
    let groups = points.iter().map(|p| p.2).max()? + 1;
    let per = degree + 1;
    let n = points.len();
    let p_sep = per * groups;
    if groups < 2 || n <= p_sep {
        return None;
    }
    for g in 0..groups {
        if points.iter().filter(|p| p.2 == g).count() <= per {
            return None;
        }
    }
    let rss =
        |columns: usize, row: &dyn Fn(&Sample, &mut [f64])| least_squares_rss(points, columns, row);
    let rss_common = rss(per, &|p, r| powers(p.0, r))?;
    let rss_separate = rss(p_sep, &|p, r| {
        powers(p.0, &mut r[p.2 * per..(p.2 + 1) * per])
    })?;
    let (d1, d2) = (p_sep - per, n - p_sep);
    let f = ((rss_common - rss_separate) / d1 as f64) / (rss_separate / d2 as f64);
    let p = match FisherSnedecor::new(d1 as f64, d2 as f64) {
        Ok(d) if f.is_finite() => d.sf(f.max(0.0)),
        _ => f64::NAN,
    };
    Some(NestedF {
        rss_common,
        rss_separate,
        f,
        dof_numerator: d1,
        dof_denominator: d2,
        p,
    })
}

/// The residual standard deviation sqrt(RSS / (n - p)) of one least-squares polynomial of
/// degree `degree` through the points `(x, y, _)` (NaN when n <= p).
pub fn residual_std(points: &[Sample], degree: usize) -> f64 {
    let p = degree + 1;
    let common: Vec<Sample> = points.iter().map(|s| (s.0, s.1, 0)).collect();
    match least_squares_rss(&common, p, &|s, r| powers(s.0, r)) {
        Some(rss) if points.len() > p => (rss / (points.len() - p) as f64).sqrt(),
        _ => f64::NAN,
    }
}

/// 1, x, x^2, ... into `out`.
fn powers(x: f64, out: &mut [f64]) {
    let mut v = 1.0;
    for o in out.iter_mut() {
        *o = v;
        v *= x;
    }
}

/// The residual sum of squares of the least-squares fit of y on the `columns` regressors that
/// `row` writes for each point.
fn least_squares_rss(
    points: &[Sample],
    columns: usize,
    row: &dyn Fn(&Sample, &mut [f64]),
) -> Option<f64> {
    let n = points.len();
    let mut a = nalgebra::DMatrix::<f64>::zeros(n, columns);
    let b = nalgebra::DVector::from_iterator(n, points.iter().map(|p| p.1));
    let mut r = vec![0.0; columns];
    for (i, p) in points.iter().enumerate() {
        r.iter_mut().for_each(|v| *v = 0.0);
        row(p, &mut r);
        for (j, v) in r.iter().enumerate() {
            a[(i, j)] = *v;
        }
    }
    let coef = a.clone().svd(true, true).solve(&b, 1e-12).ok()?;
    Some((a * coef - b).norm_squared())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn stats_of_samples() {
        let s = Stats::of(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(s.n, 4);
        assert_relative_eq!(s.mean, 2.5);
        assert_relative_eq!(s.std, (5.0f64 / 3.0).sqrt(), max_relative = 1e-15);
        assert_relative_eq!(s.se, s.std / 2.0);
        let one = Stats::of(&[7.0]);
        assert_eq!(one.mean, 7.0);
        assert!(one.std.is_nan() && one.se.is_nan());
    }

    /// Welch's test against the textbook values for these samples (R's `t.test`: t = -2,
    /// df = 8, p = 0.0805).
    #[test]
    fn welch_matches_the_textbook_case() {
        let a = Stats::of(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        let b = Stats::of(&[3.0, 4.0, 5.0, 6.0, 7.0]);
        let w = welch(&a, &b);
        assert_relative_eq!(w.difference, -2.0);
        assert_relative_eq!(w.t, -2.0, max_relative = 1e-12);
        assert_relative_eq!(w.dof, 8.0, max_relative = 1e-12);
        assert!((w.p - 0.0805).abs() < 1e-3, "{}", w.p);
    }

    /// Welch's interval, the equivalence test and the detectable difference against the
    /// textbook case above (R: t.test(a, b)$conf.int = (-4.306, 0.306) at 95%; at 90%
    /// -2 -+ 1.860 * 1; power.t.test gives about 2.6 sd units at 8 dof for 80% power).
    #[test]
    fn welch_interval_equivalence_and_detectable_difference() {
        let a = Stats::of(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        let b = Stats::of(&[3.0, 4.0, 5.0, 6.0, 7.0]);
        let w = welch(&a, &b);
        let (lo, hi) = w.interval(0.95);
        assert!(
            (lo + 4.306).abs() < 1e-3 && (hi - 0.306).abs() < 1e-3,
            "{lo} {hi}"
        );
        let (lo, hi) = w.interval(0.90);
        assert!(
            (lo + 3.860).abs() < 1e-3 && (hi + 0.140).abs() < 1e-3,
            "{lo} {hi}"
        );
        // Within 4.5 the 90% interval (-3.86, -0.14) lies inside; within 3.5 it does not.
        assert!(w.equivalent_within(4.5) && !w.equivalent_within(3.5));
        // (t_0.975 + t_0.8) at 8 dof = 2.306 + 0.889, times se = 1.
        assert!(
            (w.detectable(0.8) - 3.195).abs() < 2e-3,
            "{}",
            w.detectable(0.8)
        );
    }

    /// The standard deviation's interval against the chi-squared table: n = 10, s = 1, 95%:
    /// (sqrt(9 / 19.023), sqrt(9 / 2.700)) = (0.688, 1.826).
    #[test]
    fn std_interval_matches_the_chi_squared_table() {
        let x: Vec<f64> = (0..10).map(|k| k as f64).collect();
        let s = Stats::of(&x);
        let (lo, hi) = std_interval(s.std, 9.0, 0.95);
        assert!((lo / s.std - 0.688).abs() < 1e-3, "{}", lo / s.std);
        assert!((hi / s.std - 1.826).abs() < 1e-3, "{}", hi / s.std);
        assert!(std_interval(1.0, 0.0, 0.95).0.is_nan());
    }

    /// Two groups on one line: no evidence against one curve; two groups on lines of different
    /// offset: the test rejects one curve.
    #[test]
    fn common_curve_test_tells_one_curve_from_two() {
        let noise = |k: usize| ((k * 7919) % 13) as f64 / 13.0 - 0.5;
        let mut same = vec![];
        let mut apart = vec![];
        for k in 0..40 {
            let x = (k % 10) as f64 / 10.0;
            let g = k / 20;
            same.push((x, 1.0 + 2.0 * x + 0.01 * noise(k), g));
            apart.push((x, 1.0 + 2.0 * x + 0.5 * g as f64 + 0.01 * noise(k), g));
        }
        let s = common_curve_test(&same, 2).unwrap();
        let a = common_curve_test(&apart, 2).unwrap();
        assert_eq!((s.dof_numerator, s.dof_denominator), (3, 34));
        assert!(s.p > 0.01, "{s:?}");
        assert!(a.p < 1e-10, "{a:?}");
        // Too few points per group for the degree: no test.
        assert!(common_curve_test(&same[..6], 2).is_none());
        // The residual spread about one curve: small for one line, the offset's half for two.
        assert!(residual_std(&same, 2) < 0.01);
        assert!(
            (residual_std(&apart, 2) - 0.25).abs() < 0.02,
            "{}",
            residual_std(&apart, 2)
        );
    }
}
