//! The linear part of the plant: exact discretisation by matrix exponential.
//!
//! `dx/dt = A x + B u` with `u = [i_ref (or v), tau]` held over a step `h`
//! becomes `x[k+1] = Phi x[k] + Gamma u[k]`, `Phi = exp(A h)`,
//! `Gamma = int_0^h exp(A s) ds B`, both read off the exponential of the
//! block matrix `[[A, B], [0, 0]] h`.

use nalgebra::SMatrix;

/// Number of plant states: `[theta, omega, i, int(i_ref - i)]`.
pub(super) const N: usize = 4;

/// `x[k+1] = phi*x[k] + gamma*[i_ref, tau]` over one substep, for the
/// leading `D` plant states (2: ideal source, 3: current lag, 4: voltage).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Discrete<const D: usize> {
    phi: [[f64; D]; D],
    gamma: [[f64; 2]; D],
}

impl<const D: usize> Discrete<D> {
    /// Exact discretisation of `dx/dt = a x + b u` over `h` via the exponential
    /// of the block matrix `[[a, b], [0, 0]] * h`. States beyond `D` must not
    /// feed the first `D` (true for each electrical model).
    #[allow(clippy::indexing_slicing)] // constant-bounded indices into fixed-size matrices
    pub(super) fn exact(a: &SMatrix<f64, N, N>, b: &SMatrix<f64, N, 2>, h: f64) -> Self {
        let mut m = SMatrix::<f64, 6, 6>::zeros();
        m.fixed_view_mut::<N, N>(0, 0).copy_from(&(a * h));
        m.fixed_view_mut::<N, 2>(0, N).copy_from(&(b * h));
        let e = expm(&m);
        let mut phi = [[0.0; D]; D];
        let mut gamma = [[0.0; 2]; D];
        for (r, (pr, gr)) in phi.iter_mut().zip(gamma.iter_mut()).enumerate() {
            for (c, v) in pr.iter_mut().enumerate() {
                *v = e[(r, c)];
            }
            for (c, v) in gr.iter_mut().enumerate() {
                *v = e[(r, N + c)];
            }
        }
        Self { phi, gamma }
    }

    /// `gamma*u`.
    #[inline(always)]
    pub(super) fn input(&self, u: [f64; 2]) -> [f64; D] {
        self.gamma.map(|g| g[0] * u[0] + g[1] * u[1])
    }

    /// `phi*x + gamma_u`.
    #[inline(always)]
    pub(super) fn apply_with(&self, x: &[f64; D], gamma_u: &[f64; D]) -> [f64; D] {
        let mut next = *gamma_u;
        for (n, pr) in next.iter_mut().zip(&self.phi) {
            for (p, xv) in pr.iter().zip(x) {
                *n += p * xv;
            }
        }
        next
    }

    /// `phi*x + gamma*u`.
    #[inline(always)]
    pub(super) fn apply(&self, x: &[f64; D], u: [f64; 2]) -> [f64; D] {
        self.apply_with(x, &self.input(u))
    }

    /// `(phi, gamma)`, read-only (for [`super::MotorConfig::ideal_period`]).
    pub(super) fn parts(&self) -> ([[f64; D]; D], [[f64; 2]; D]) {
        (self.phi, self.gamma)
    }
}

/// One discretisation for `omega >= 0` and one for `omega < 0`: the viscous
/// coefficient may differ per direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Linear<const D: usize> {
    pub(super) forward: Discrete<D>,
    pub(super) backward: Discrete<D>,
    /// The same over a whole control period (all substeps at once).
    pub(super) forward_period: Discrete<D>,
    pub(super) backward_period: Discrete<D>,
}

impl<const D: usize> Linear<D> {
    pub(super) fn new(
        forward: &SMatrix<f64, N, N>,
        backward: &SMatrix<f64, N, N>,
        b: &SMatrix<f64, N, 2>,
        h: f64,
        substeps: u32,
    ) -> Self {
        let period = h * substeps as f64;
        let (forward_step, forward_period) = (
            Discrete::exact(forward, b, h),
            Discrete::exact(forward, b, period),
        );
        // The same friction both ways (the usual case) needs one pair of
        // exponentials, not two: config builds dominate short batch runs.
        let (backward_step, backward_period) = if backward == forward {
            (forward_step, forward_period)
        } else {
            (
                Discrete::exact(backward, b, h),
                Discrete::exact(backward, b, period),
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
fn expm(m: &SMatrix<f64, 6, 6>) -> SMatrix<f64, 6, 6> {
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
    let mut term = SMatrix::<f64, 6, 6>::identity();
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
