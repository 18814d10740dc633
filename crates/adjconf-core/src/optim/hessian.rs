//! The model Hessian `B ≈ ∇²ₓₓL` of the QP: damped BFGS, or the user's
//! Hessian made positive definite.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

/// Damped BFGS (Powell 1978) on the Hessian of the Lagrangian, with its
/// buffers so that an update allocates nothing.
pub(crate) struct DampedBfgs {
    bs: DVector<f64>,
    r: DVector<f64>,
    scaled: bool,
}

impl DampedBfgs {
    pub fn new(n: usize) -> Self {
        DampedBfgs {
            bs: DVector::zeros(n),
            r: DVector::zeros(n),
            scaled: false,
        }
    }

    /// Updates `b` with the step `s = x_{k+1} − x_k` and
    /// `y = ∇L(x_{k+1}, λ_{k+1}) − ∇L(x_k, λ_{k+1})`; returns whether it did.
    ///
    /// The Lagrangian's curvature along `s` may be negative, which plain BFGS
    /// cannot represent; Powell's damping replaces `y` by
    /// `r = θ y + (1 − θ) B s` with `θ` chosen so that `sᵀr ≥ 0.2 sᵀBs`,
    /// which keeps `B` positive definite.
    pub fn update(&mut self, b: &mut DMatrix<f64>, s: &DVector<f64>, y: &DVector<f64>) -> bool {
        let s_norm = s.amax();
        if s_norm <= 1e-14 || !s_norm.is_finite() {
            return false;
        }
        let sy = s.dot(y);
        if !self.scaled {
            // Shanno–Phua: size B₀ = (yᵀy / sᵀy) I to the curvature seen on the
            // first step, before the first update.
            self.scaled = true;
            let yy = y.dot(y);
            if sy > 1e-12 * yy.sqrt() * s.norm() && yy > 0.0 {
                b.fill_with_identity();
                *b *= yy / sy;
            }
        }
        b.mul_to(s, &mut self.bs);
        let sbs = s.dot(&self.bs);
        if sbs <= 1e-300 || !sbs.is_finite() {
            return false;
        }
        let theta = if sy >= 0.2 * sbs {
            1.0
        } else {
            0.8 * sbs / (sbs - sy)
        };
        self.r.copy_from(y);
        self.r *= theta;
        self.r.axpy(1.0 - theta, &self.bs, 1.0);
        let sr = s.dot(&self.r);
        if sr <= 1e-300 || !sr.is_finite() {
            return false;
        }
        b.ger(-1.0 / sbs, &self.bs, &self.bs, 1.0);
        b.ger(1.0 / sr, &self.r, &self.r, 1.0);
        // keep B exactly symmetric against round-off
        let n = b.nrows();
        for i in 0..n {
            for j in (i + 1)..n {
                let m = 0.5 * (b[(i, j)] + b[(j, i)]);
                b[(i, j)] = m;
                b[(j, i)] = m;
            }
        }
        true
    }
}

/// Makes a user Hessian usable as the QP's `P`: symmetrises it and, when its
/// smallest eigenvalue is below `δ = 1e-8 · max(1, ‖H‖)`, shifts the whole
/// spectrum up to `δ` (Clarabel needs a convex QP; an indefinite exact
/// Hessian away from the solution would make it non-convex). A positive
/// semidefinite Hessian with a well-separated smallest eigenvalue is left
/// untouched, so a QP given its exact `P` stays that QP.
pub(crate) fn convexify(h: &mut DMatrix<f64>) {
    let n = h.nrows();
    for i in 0..n {
        for j in (i + 1)..n {
            let m = 0.5 * (h[(i, j)] + h[(j, i)]);
            h[(i, j)] = m;
            h[(j, i)] = m;
        }
    }
    if n == 0 {
        return;
    }
    let scale = h.amax().max(1.0);
    let min_eig = SymmetricEigen::new(h.clone()).eigenvalues.min();
    let delta = 1e-8 * scale;
    if min_eig < delta {
        for i in 0..n {
            h[(i, i)] += delta - min_eig;
        }
    }
}
