//! The linear part of the plant: exact discretisation by matrix exponential.
//!
//! `dx/dt = A x + B u` with `u = [i_ref (or v), tau]` held over a step `h`
//! becomes `x[k+1] = Phi x[k] + Gamma u[k]`, `Phi = exp(A h)`,
//! `Gamma = int_0^h exp(A s) ds B`, both read off the exponential of the
//! block matrix `[[A, B], [0, 0]] h`.

use nalgebra::SMatrix;

use crate::lanes::Lanes;
use crate::scalar::Number;

/// Number of plant states: `[theta, omega, i, int(i_ref - i)]`.
pub(super) const N: usize = 4;

/// `x[k+1] = phi*x[k] + gamma*[i_ref, tau]` over one substep, for the
/// leading `D` plant states (2: ideal source, 3: current lag, 4: voltage);
/// built in `f64`, applied in `f64` or lanes ([`Discrete::lanes`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Discrete<const D: usize, T = f64> {
    phi: [[T; D]; D],
    gamma: [[T; 2]; D],
}

impl<const D: usize> Discrete<D> {
    /// Exact discretisation of `dx/dt = a x + b u` over `h` via the exponential
    /// of the block matrix `[[a_D, b_D], [0, 0]] * h` of the leading `D`
    /// states, `M = D + 2` square. States beyond `D` must not feed the first
    /// `D` (true for each electrical model), and none of their rows may
    /// outweigh the leading ones' (the norm that sets the squarings; the
    /// models' are zero): then this is the exponential of the full `N + 2`
    /// matrix's leading block, its terms the same but for products with
    /// zeros, at a fraction of the cost (64 multiplications a product for
    /// the ideal source's, against 216).
    #[allow(clippy::indexing_slicing)] // constant-bounded indices into fixed-size matrices
    pub(super) fn exact<const M: usize>(
        a: &SMatrix<f64, N, N>,
        b: &SMatrix<f64, N, 2>,
        h: f64,
    ) -> Self {
        const { assert!(M == D + 2 && D <= N) };
        let mut m = SMatrix::<f64, M, M>::zeros();
        m.fixed_view_mut::<D, D>(0, 0)
            .copy_from(&(a.fixed_view::<D, D>(0, 0) * h));
        m.fixed_view_mut::<D, 2>(0, D)
            .copy_from(&(b.fixed_view::<D, 2>(0, 0) * h));
        let e = expm(&m);
        let mut phi = [[0.0; D]; D];
        let mut gamma = [[0.0; 2]; D];
        for (r, (pr, gr)) in phi.iter_mut().zip(gamma.iter_mut()).enumerate() {
            for (c, v) in pr.iter_mut().enumerate() {
                *v = e[(r, c)];
            }
            for (c, v) in gr.iter_mut().enumerate() {
                *v = e[(r, D + c)];
            }
        }
        Self { phi, gamma }
    }

    /// `(phi, gamma)`, read-only (for [`super::MotorConfig::ideal_period`]).
    pub(super) fn parts(&self) -> ([[f64; D]; D], [[f64; 2]; D]) {
        (self.phi, self.gamma)
    }
}

impl<const D: usize, T: Number> Discrete<D, T> {
    /// `gamma*u`.
    #[inline(always)]
    pub(super) fn input(&self, u: [T; 2]) -> [T; D] {
        self.gamma.map(|g| g[0] * u[0] + g[1] * u[1])
    }

    /// `phi*x + gamma_u`, each row summed left to right.
    #[inline(always)]
    pub(super) fn apply_with(&self, x: &[T; D], gamma_u: &[T; D]) -> [T; D] {
        let mut next = *gamma_u;
        for (n, pr) in next.iter_mut().zip(&self.phi) {
            for (p, xv) in pr.iter().zip(x) {
                *n = *n + *p * *xv;
            }
        }
        next
    }

    /// `phi*x + gamma*u`.
    #[inline(always)]
    pub(super) fn apply(&self, x: &[T; D], u: [T; 2]) -> [T; D] {
        self.apply_with(x, &self.input(u))
    }

    /// `a` where `m`, else `b`, entry by entry (a scalar reads only the chosen one).
    #[inline(always)]
    pub(super) fn pick(m: T::Mask, a: &Self, b: &Self) -> Self {
        let mut lanewise = *b;
        for (l, a) in lanewise.entries_mut().zip(a.entries()) {
            *l = T::select(m, a, *l);
        }
        T::pick(m, a, b, lanewise)
    }

    /// Every entry of `phi`, then of `gamma`, row by row.
    #[inline(always)]
    fn entries(&self) -> impl Iterator<Item = T> + '_ {
        let phi = self.phi.iter().flatten();
        phi.chain(self.gamma.iter().flatten()).copied()
    }

    /// [`Self::entries`], to write.
    #[inline(always)]
    fn entries_mut(&mut self) -> impl Iterator<Item = &mut T> {
        let phi = self.phi.iter_mut().flatten();
        phi.chain(self.gamma.iter_mut().flatten())
    }
}

impl<const D: usize, const N: usize> Discrete<D, Lanes<N>> {
    /// `N` discretisations side by side, lane `l` that of `each[l]`.
    fn lanes(each: &[&Discrete<D>; N]) -> Self {
        let mut out = Self {
            phi: [[Lanes::ZERO; D]; D],
            gamma: [[Lanes::ZERO; 2]; D],
        };
        for (lane, d) in each.iter().enumerate() {
            for (o, v) in out.entries_mut().zip(d.entries()) {
                if let Some(slot) = o.0.get_mut(lane) {
                    *slot = v;
                }
            }
        }
        out
    }
}

/// One discretisation for `omega >= 0` and one for `omega < 0`: the viscous
/// coefficient may differ per direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Linear<const D: usize, T = f64> {
    pub(super) forward: Discrete<D, T>,
    pub(super) backward: Discrete<D, T>,
    /// The same over a whole control period (all substeps at once).
    pub(super) forward_period: Discrete<D, T>,
    pub(super) backward_period: Discrete<D, T>,
}

impl<const D: usize, const N: usize> Linear<D, Lanes<N>> {
    /// `N` plants' linear parts side by side, lane `l` that of `each[l]`.
    pub(super) fn lanes(each: &[&Linear<D>; N]) -> Self {
        let gather = |d: fn(&Linear<D>) -> &Discrete<D>| Discrete::lanes(&each.map(d));
        Self {
            forward: gather(|l| &l.forward),
            backward: gather(|l| &l.backward),
            forward_period: gather(|l| &l.forward_period),
            backward_period: gather(|l| &l.backward_period),
        }
    }
}

impl<const D: usize> Linear<D> {
    /// `M = D + 2` (see [`Discrete::exact`]).
    pub(super) fn new<const M: usize>(
        forward: &SMatrix<f64, N, N>,
        backward: &SMatrix<f64, N, N>,
        b: &SMatrix<f64, N, 2>,
        h: f64,
        substeps: u32,
    ) -> Self {
        let period = h * substeps as f64;
        let (forward_step, forward_period) = (
            Discrete::exact::<M>(forward, b, h),
            Discrete::exact::<M>(forward, b, period),
        );
        // The same friction both ways (the usual case) needs one pair of
        // exponentials, not two: config builds dominate short batch runs.
        let (backward_step, backward_period) = if backward == forward {
            (forward_step, forward_period)
        } else {
            (
                Discrete::exact::<M>(backward, b, h),
                Discrete::exact::<M>(backward, b, period),
            )
        };
        Self {
            forward: forward_step,
            backward: backward_step,
            forward_period,
            backward_period,
        }
    }
}

/// Matrix exponential by scaling and squaring of a Taylor series.
///
/// nalgebra's `exp` needs `std`; this core is `no_std`. After scaling to a
/// norm <= 1/2, 20 Taylor terms leave a truncation error below 1e-25, so the
/// result is exact to rounding for the small `A*h` of a substep.
fn expm<const M: usize>(m: &SMatrix<f64, M, M>) -> SMatrix<f64, M, M> {
    let norm = m
        .row_iter()
        .map(|r| r.iter().map(|v| libm::fabs(*v)).sum::<f64>())
        .fold(0.0, f64::max);
    let mut squarings = 0;
    let mut scale = 1.0;
    while norm * scale > 0.5 && squarings < 64 {
        scale *= 0.5;
        squarings += 1;
    }
    let a = m * scale;
    let mut term = SMatrix::<f64, M, M>::identity();
    let mut sum = term;
    for k in 1..=20 {
        term = term * a / k as f64;
        sum += term;
    }
    for _ in 0..squarings {
        sum = sum * sum;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The full `N + 2` exponential's leading block, as `exact` computed it
    /// before it took the leading states alone.
    fn full<const D: usize>(a: &SMatrix<f64, N, N>, b: &SMatrix<f64, N, 2>, h: f64) -> Discrete<D> {
        let mut m = SMatrix::<f64, 6, 6>::zeros();
        m.fixed_view_mut::<N, N>(0, 0).copy_from(&(a * h));
        m.fixed_view_mut::<N, 2>(0, N).copy_from(&(b * h));
        let e = expm(&m);
        Discrete {
            phi: core::array::from_fn(|r| core::array::from_fn(|c| e[(r, c)])),
            gamma: core::array::from_fn(|r| core::array::from_fn(|c| e[(r, N + c)])),
        }
    }

    /// The leading-states exponential equals the full one, value for value
    /// (`==`: a zero may differ in sign), for the ideal source and the
    /// current lag over inertias, viscous terms, lags and step lengths of
    /// five decades each (the squarings differ among them).
    #[test]
    fn the_leading_block_is_the_full_exponential() {
        let mut cases = 0;
        for j in [1e-6, 9.1e-5, 1e-3, 0.1] {
            for viscous in [0.0, 2e-5, 1e-2, 3.0] {
                for tc in [1e-5, 1e-4, 3e-3] {
                    for h in [1e-5, 1e-4, 1e-3, 1e-1] {
                        let kt = 0.134;
                        let mut a = SMatrix::<f64, N, N>::zeros();
                        a[(0, 1)] = 1.0;
                        a[(1, 1)] = -viscous / j;
                        let mut b = SMatrix::<f64, N, 2>::zeros();
                        b[(1, 1)] = 1.0 / j;
                        b[(1, 0)] = kt / j;
                        assert_eq!(Discrete::<2>::exact::<4>(&a, &b, h), full::<2>(&a, &b, h));
                        b[(1, 0)] = 0.0;
                        a[(1, 2)] = kt / j;
                        a[(2, 2)] = -1.0 / tc;
                        b[(2, 0)] = 1.0 / tc;
                        assert_eq!(Discrete::<3>::exact::<5>(&a, &b, h), full::<3>(&a, &b, h));
                        cases += 1;
                    }
                }
            }
        }
        assert_eq!(cases, 192);
    }
}
