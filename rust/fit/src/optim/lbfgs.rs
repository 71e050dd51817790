//! L-BFGS with a strong-Wolfe line search, budgeted in energy evaluations —
//! the optimiser of HuMoR's stage 3 (`torch.optim.LBFGS(line_search_fn =
//! "strong_wolfe", lr = 1)`), which PhaseMP's test-time optimisation follows.
//!
//! * Direction: the two-loop recursion over the last `history` pairs
//!   `(s, y)` (Nocedal & Wright, Algorithm 7.4), the initial Hessian scaled
//!   by `sᵀy / yᵀy`; a pair with `sᵀy ≤ 1e-10` is skipped (curvature condition).
//! * First step length `min(1, 1 / |g|₁)`, then 1.
//! * Line search: bracketing, then zoom with cubic interpolation
//!   (Algorithms 3.5 and 3.6), `c₁ = 1e-4`, `c₂ = 0.9`. A trial point whose
//!   energy is not finite counts as too high, so the search steps back from
//!   it: an exploding rollout is never accepted.
//! * Stops when the evaluation budget is spent, the gradient's largest
//!   component is below `tolerance_grad`, or a step changes the energy or
//!   the variables by less than `tolerance_change`.
//!
//! The energy `f(x, g) -> Result<f64>` writes the gradient into `g`; an
//! `Err` (a cancelled fit) ends the run at once and is passed on. The best
//! point ever evaluated is what [`Lbfgs::minimize`] leaves in `x`.

use std::collections::VecDeque;

/// Settings of one L-BFGS run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lbfgs {
    /// Curvature pairs kept.
    pub history: usize,
    /// Energy evaluations at most (each with its gradient).
    pub max_evaluations: usize,
    pub tolerance_grad: f64,
    pub tolerance_change: f64,
    /// Line-search trials per iteration at most.
    pub max_line_search: usize,
}

impl Default for Lbfgs {
    /// torch's defaults but for the history (HuMoR keeps torch's 100; 20
    /// pairs of a clip's ~4,500 variables are what a 2-core machine affords).
    fn default() -> Lbfgs {
        Lbfgs {
            history: 20,
            max_evaluations: 100,
            tolerance_grad: 1e-7,
            tolerance_change: 1e-9,
            max_line_search: 25,
        }
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    Budget,
    Gradient,
    Change,
    /// The line search found no acceptable point (or the start was not finite).
    LineSearch,
}

/// What a run did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// The energy at the returned point (the best evaluated).
    pub value: f64,
    pub evaluations: usize,
    pub iterations: usize,
    pub stop: Stop,
}

const C1: f64 = 1e-4;
const C2: f64 = 0.9;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Counts evaluations and remembers the best point.
struct Counted<'a, F> {
    f: F,
    evaluations: usize,
    best_value: f64,
    best_x: &'a mut Vec<f64>,
}

impl<F, E> Counted<'_, F>
where
    F: FnMut(&[f64], &mut [f64]) -> Result<f64, E>,
{
    fn eval(&mut self, x: &[f64], g: &mut [f64]) -> Result<f64, E> {
        self.evaluations += 1;
        let v = (self.f)(x, g)?;
        let v = if v.is_finite() && g.iter().all(|d| d.is_finite()) {
            v
        } else {
            f64::INFINITY
        };
        if v < self.best_value {
            self.best_value = v;
            self.best_x.clear();
            self.best_x.extend_from_slice(x);
        }
        Ok(v)
    }
}

/// The minimiser of the cubic through `(a, fa, ga)` and `(b, fb, gb)` inside
/// `[min(a, b), max(a, b)]`, or the bisection where it has none.
fn cubic_min(a: f64, fa: f64, ga: f64, b: f64, fb: f64, gb: f64) -> f64 {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    if !(fa.is_finite() && fb.is_finite()) {
        return 0.5 * (a + b);
    }
    let d1 = ga + gb - 3.0 * (fa - fb) / (a - b);
    let d2sq = d1 * d1 - ga * gb;
    if d2sq >= 0.0 {
        let d2 = d2sq.sqrt() * (b - a).signum();
        let t = b - (b - a) * ((gb + d2 - d1) / (gb - ga + 2.0 * d2));
        if t.is_finite() {
            return t.clamp(lo, hi);
        }
    }
    0.5 * (lo + hi)
}

impl Lbfgs {
    /// Minimises `f` from `x`; leaves the best point evaluated in `x`.
    pub fn minimize<F, E>(&self, x: &mut [f64], f: F) -> Result<Outcome, E>
    where
        F: FnMut(&[f64], &mut [f64]) -> Result<f64, E>,
    {
        let n = x.len();
        let mut best = x.to_vec();
        let mut c = Counted {
            f,
            evaluations: 0,
            best_value: f64::INFINITY,
            best_x: &mut best,
        };
        let mut g = vec![0.0; n];
        let mut value = c.eval(x, &mut g)?;
        let mut iterations = 0;
        let mut pairs: VecDeque<(Vec<f64>, Vec<f64>, f64)> = VecDeque::new();
        let (mut d, mut xt, mut gt) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut alpha = vec![0.0; self.history.max(1)];
        let stop = loop {
            if !value.is_finite() {
                break Stop::LineSearch;
            }
            if g.iter().fold(0.0f64, |m, v| m.max(v.abs())) <= self.tolerance_grad {
                break Stop::Gradient;
            }
            if c.evaluations >= self.max_evaluations {
                break Stop::Budget;
            }
            // Two-loop recursion: d = −H·g.
            d.iter_mut().zip(&g).for_each(|(di, gi)| *di = -gi);
            for (k, (s, y, rho)) in pairs.iter().enumerate().rev() {
                alpha[k] = rho * dot(s, &d);
                d.iter_mut()
                    .zip(y)
                    .for_each(|(di, yi)| *di -= alpha[k] * yi);
            }
            if let Some((s, y, _)) = pairs.back() {
                let gamma = dot(s, y) / dot(y, y);
                d.iter_mut().for_each(|di| *di *= gamma);
            }
            for (k, (s, y, rho)) in pairs.iter().enumerate() {
                let beta = rho * dot(y, &d);
                d.iter_mut()
                    .zip(s)
                    .for_each(|(di, si)| *di += (alpha[k] - beta) * si);
            }
            let mut slope = dot(&g, &d);
            if !(slope < 0.0) {
                // Not a descent direction: restart from the gradient.
                pairs.clear();
                d.iter_mut().zip(&g).for_each(|(di, gi)| *di = -gi);
                slope = dot(&g, &d);
            }
            let t0 = if iterations == 0 {
                (1.0 / g.iter().map(|v| v.abs()).sum::<f64>()).min(1.0)
            } else {
                1.0
            };
            let budget = self.max_evaluations - c.evaluations;
            let found = self.line_search(
                &mut c,
                x,
                value,
                slope,
                &d,
                t0,
                budget.min(self.max_line_search),
                &mut xt,
                &mut gt,
            )?;
            iterations += 1;
            let Some((t, vt)) = found else {
                break Stop::LineSearch;
            };
            // s = t·d, y = g_new − g.
            let s: Vec<f64> = d.iter().map(|di| t * di).collect();
            let y: Vec<f64> = gt.iter().zip(&g).map(|(a, b)| a - b).collect();
            let sy = dot(&s, &y);
            let change = (value - vt).abs();
            x.copy_from_slice(&xt);
            g.copy_from_slice(&gt);
            value = vt;
            if sy > 1e-10 {
                if pairs.len() == self.history.max(1) {
                    pairs.pop_front();
                }
                pairs.push_back((s.clone(), y, 1.0 / sy));
            }
            if change < self.tolerance_change
                || s.iter().fold(0.0f64, |m, v| m.max(v.abs())) < self.tolerance_change
            {
                break Stop::Change;
            }
        };
        let (value, evaluations) = (c.best_value, c.evaluations);
        if value.is_finite() {
            x.copy_from_slice(&best);
        }
        Ok(Outcome {
            value,
            evaluations,
            iterations,
            stop,
        })
    }

    /// A step `t` along `d` from `x` (energy `f0`, slope `g0 = ∇f·d < 0`)
    /// meeting the strong Wolfe conditions; `xt`, `gt` hold the point and
    /// its gradient. `None` when `budget` evaluations find none that
    /// lowers the energy.
    #[allow(clippy::too_many_arguments)]
    fn line_search<F, E>(
        &self,
        c: &mut Counted<'_, F>,
        x: &[f64],
        f0: f64,
        g0: f64,
        d: &[f64],
        t0: f64,
        budget: usize,
        xt: &mut [f64],
        gt: &mut [f64],
    ) -> Result<Option<(f64, f64)>, E>
    where
        F: FnMut(&[f64], &mut [f64]) -> Result<f64, E>,
    {
        let trial = |c: &mut Counted<'_, F>, t: f64, xt: &mut [f64], gt: &mut [f64]| {
            xt.iter_mut()
                .zip(x.iter().zip(d))
                .for_each(|(v, (xi, di))| *v = xi + t * di);
            let v = c.eval(xt, gt)?;
            Ok::<(f64, f64), E>((v, if v.is_finite() { dot(gt, d) } else { f64::NAN }))
        };
        let mut used = 0;
        // The best point found that lowers the energy, as a fallback.
        let mut fallback: Option<(f64, f64)> = None;
        let (mut t_prev, mut f_prev, mut g_prev) = (0.0, f0, g0);
        let mut t = t0;
        // Bracket [lo, hi] once found: (t, f, slope) at each end.
        let mut bracket: Option<((f64, f64, f64), (f64, f64, f64))> = None;
        while used < budget {
            let (ft, gtd) = trial(c, t, xt, gt)?;
            used += 1;
            if ft.is_finite() && ft < f0 && fallback.is_none_or(|(_, fb)| ft < fb) {
                fallback = Some((t, ft));
            }
            if !ft.is_finite() || ft > f0 + C1 * t * g0 || (used > 1 && ft >= f_prev) {
                bracket = Some(((t_prev, f_prev, g_prev), (t, ft, gtd)));
                break;
            }
            if gtd.abs() <= -C2 * g0 {
                return Ok(Some((t, ft)));
            }
            if gtd >= 0.0 {
                bracket = Some(((t, ft, gtd), (t_prev, f_prev, g_prev)));
                break;
            }
            let next = cubic_min(t_prev, f_prev, g_prev, t, ft, gtd);
            // Extrapolate: at least 1.1×, at most 10× the current step.
            let next = if next > t { next } else { 10.0 * t }.clamp(1.1 * t, 10.0 * t);
            (t_prev, f_prev, g_prev) = (t, ft, gtd);
            t = next;
        }
        if let Some((mut lo, mut hi)) = bracket {
            while used < budget {
                let width = (hi.0 - lo.0).abs();
                let mut tz = cubic_min(lo.0, lo.1, lo.2, hi.0, hi.1, hi.2);
                // Keep the trial away from the ends (torch's 0.1 rule).
                let (a, b) = (lo.0.min(hi.0), lo.0.max(hi.0));
                let margin = 0.1 * width;
                if tz - a < margin || b - tz < margin {
                    tz = 0.5 * (a + b);
                }
                let (fz, gz) = trial(c, tz, xt, gt)?;
                used += 1;
                if fz.is_finite() && fz < f0 && fallback.is_none_or(|(_, fb)| fz < fb) {
                    fallback = Some((tz, fz));
                }
                if !fz.is_finite() || fz > f0 + C1 * tz * g0 || fz >= lo.1 {
                    hi = (tz, fz, gz);
                } else {
                    if gz.abs() <= -C2 * g0 {
                        return Ok(Some((tz, fz)));
                    }
                    if gz * (hi.0 - lo.0) >= 0.0 {
                        hi = lo;
                    }
                    lo = (tz, fz, gz);
                }
                if width < 1e-12 * lo.0.abs().max(1e-12) {
                    break;
                }
            }
        }
        // No strong-Wolfe point within the budget: the lowest trial that
        // lowered the energy (re-evaluated so that xt, gt belong to it).
        match fallback {
            Some((t, _)) if used < budget || c.evaluations < self.max_evaluations => {
                let (ft, _) = trial(c, t, xt, gt)?;
                Ok(ft.is_finite().then_some((t, ft)))
            }
            Some((t, ft)) => {
                // Budget spent: the best point is already remembered; report it.
                xt.iter_mut()
                    .zip(x.iter().zip(d))
                    .for_each(|(v, (xi, di))| *v = xi + t * di);
                Ok(Some((t, ft)))
            }
            None => Ok(None),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rosenbrock(x: &[f64], g: &mut [f64]) -> Result<f64, ()> {
        let n = x.len();
        let mut f = 0.0;
        g.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..n - 1 {
            let a = x[i + 1] - x[i] * x[i];
            let b = 1.0 - x[i];
            f += 100.0 * a * a + b * b;
            g[i] += -400.0 * a * x[i] - 2.0 * b;
            g[i + 1] += 200.0 * a;
        }
        Ok(f)
    }

    #[test]
    fn finds_the_minimum_of_rosenbrock() {
        let mut x = vec![-1.2, 1.0, -1.2, 1.0, 0.5, -0.3];
        let opt = Lbfgs {
            max_evaluations: 500,
            ..Lbfgs::default()
        };
        let out = opt.minimize(&mut x, rosenbrock).unwrap();
        assert!(out.value < 1e-10, "{out:?}");
        for v in &x {
            assert!((v - 1.0).abs() < 1e-4, "{x:?}");
        }
        assert!(out.evaluations <= 500);
    }

    #[test]
    fn a_quadratic_converges_in_few_evaluations_and_the_budget_holds() {
        // f = Σ k·(x_k − k)², condition number 20.
        let quad = |x: &[f64], g: &mut [f64]| -> Result<f64, ()> {
            let mut f = 0.0;
            for (k, (xi, gi)) in x.iter().zip(g.iter_mut()).enumerate() {
                let w = (k + 1) as f64;
                f += w * (xi - w).powi(2);
                *gi = 2.0 * w * (xi - w);
            }
            Ok(f)
        };
        let mut x = vec![0.0; 20];
        let out = Lbfgs::default().minimize(&mut x, quad).unwrap();
        assert!(out.value < 1e-8, "{out:?}");
        assert!(out.evaluations < 60, "{out:?}");
        let mut x = vec![0.0; 20];
        let tight = Lbfgs {
            max_evaluations: 5,
            ..Lbfgs::default()
        };
        let out = tight.minimize(&mut x, quad).unwrap();
        assert!(out.evaluations <= 5, "{out:?}");
        assert_eq!(out.stop, Stop::Budget);
        let start: f64 = (1..=20).map(|k| (k * k * k) as f64).sum();
        assert!(out.value < 0.5 * start);
    }

    #[test]
    fn non_finite_trial_points_are_stepped_back_from() {
        // f = (x − 5)² for x < 2.5, NaN beyond (a rollout that explodes):
        // the first step from x = 2 lands at 3, in the NaN region.
        let f = |x: &[f64], g: &mut [f64]| -> Result<f64, ()> {
            if x[0] >= 2.5 {
                g[0] = f64::NAN;
                return Ok(f64::NAN);
            }
            g[0] = 2.0 * (x[0] - 5.0);
            Ok((x[0] - 5.0).powi(2))
        };
        let mut x = vec![2.0];
        let opt = Lbfgs {
            max_evaluations: 40,
            ..Lbfgs::default()
        };
        let out = opt.minimize(&mut x, f).unwrap();
        assert!(out.value.is_finite(), "{out:?}");
        assert!(x[0] > 2.2 && x[0] < 2.5, "{x:?} {out:?}");
        assert!(out.value < 9.0);
    }

    #[test]
    fn an_error_of_the_energy_ends_the_run() {
        let mut calls = 0;
        let mut x = vec![3.0];
        let r = Lbfgs::default().minimize(&mut x, |x: &[f64], g: &mut [f64]| {
            calls += 1;
            if calls == 3 {
                return Err("cancelled");
            }
            g[0] = 2.0 * x[0];
            Ok(x[0] * x[0])
        });
        assert_eq!(r.unwrap_err(), "cancelled");
        assert_eq!(calls, 3);
    }
}
