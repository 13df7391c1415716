//! The Gauss–Newton normal equations `(JᵀWJ + λD) δ = −JᵀWe`, accumulated row by row and
//! solved by an in-place Cholesky factorisation, in buffers sized once.

use super::dofs::MAX_DOFS;

/// `JᵀWJ`, `JᵀWe` and `½·eᵀWe` of the residuals added so far.
#[derive(Clone, Debug)]
pub struct NormalEquations {
    n: usize,
    h: Vec<f64>,
    g: Vec<f64>,
    energy: f64,
    factor: Vec<f64>,
    step: Vec<f64>,
    /// Only the energy is summed: a linearisation that compares poses needs no step.
    energy_only: bool,
}

impl NormalEquations {
    /// Room for `n ≤ MAX_DOFS` parameters.
    pub fn new(n: usize) -> NormalEquations {
        assert!(n <= MAX_DOFS, "{n} parameters, at most {MAX_DOFS}");
        NormalEquations {
            n,
            h: vec![0.0; n * n],
            g: vec![0.0; n],
            energy: 0.0,
            factor: vec![0.0; n * n],
            step: vec![0.0; n],
            energy_only: false,
        }
    }

    /// Forgets every residual.
    pub fn clear(&mut self) {
        self.h.fill(0.0);
        self.g.fill(0.0);
        self.energy = 0.0;
    }

    /// Forgets every residual; from now on, with `energy_only`, sums only their energy (the
    /// same sum, to the last bit, as with the rest), and the system is not to be solved
    /// until the next [`NormalEquations::clear_for`] without it.
    pub fn clear_for(&mut self, energy_only: bool) {
        self.energy_only = energy_only;
        if energy_only {
            self.energy = 0.0;
        } else {
            self.clear();
        }
    }

    /// Whether only the energy is being summed (see [`NormalEquations::clear_for`]).
    pub fn energy_only(&self) -> bool {
        self.energy_only
    }

    /// Takes `other`'s residuals in place of its own (the same size; no allocation).
    pub fn copy_from(&mut self, other: &NormalEquations) {
        self.h.copy_from_slice(&other.h);
        self.g.copy_from_slice(&other.g);
        self.energy = other.energy;
        self.energy_only = other.energy_only;
    }

    /// Adds residual `e` with weight `w` whose derivative is `row[i]` for parameter
    /// `index[i]` (zero for every other parameter).
    pub fn add(&mut self, index: &[usize], row: &[f64], e: f64, w: f64) {
        if self.energy_only {
            self.energy += 0.5 * w * e * e;
            return;
        }
        let n = self.n;
        for (a, (&i, &ri)) in index.iter().zip(row).enumerate() {
            let wri = w * ri;
            self.g[i] += wri * e;
            for (&j, &rj) in index[..=a].iter().zip(row) {
                self.h[i * n + j] += wri * rj;
            }
        }
        self.energy += 0.5 * w * e * e;
    }

    /// Adds a block of residuals summed elsewhere: `h(i, j)` is the `JᵀWJ` entry of
    /// parameters `index[i]`, `index[j]` (read for `j ≤ i`), `g[i]` the `JᵀWe` entry of
    /// `index[i]`. Their energy is added by [`NormalEquations::add_energy`].
    pub fn add_block(&mut self, index: &[usize], h: impl Fn(usize, usize) -> f64, g: &[f64]) {
        if self.energy_only {
            return;
        }
        let n = self.n;
        for (a, &i) in index.iter().enumerate() {
            self.g[i] += g[a];
            for (c, &j) in index[..=a].iter().enumerate() {
                self.h[i * n + j] += h(a, c);
            }
        }
    }

    /// Adds `energy` to the energy of the residuals (see [`NormalEquations::add_block`]).
    pub fn add_energy(&mut self, energy: f64) {
        self.energy += energy;
    }

    /// Adds a residual on one parameter: `e` with derivative `d` for parameter `k`.
    pub fn add_one(&mut self, k: usize, d: f64, e: f64, w: f64) {
        self.add(&[k], &[d], e, w);
    }

    /// Holds parameter `k` where it is: its row and column are cleared, so the next
    /// [`NormalEquations::solve`] gives it a zero step and the others a step that does not
    /// count on it moving (a parameter pinned at a joint limit).
    pub fn fix(&mut self, k: usize) {
        let n = self.n;
        for j in 0..n {
            self.h[k * n + j] = 0.0;
            self.h[j * n + k] = 0.0;
        }
        self.h[k * n + k] = 1.0;
        self.g[k] = 0.0;
    }

    /// `½·Σ w·e²` of the residuals added.
    pub fn energy(&self) -> f64 {
        self.energy
    }

    /// `JᵀWe` of the residuals added: the energy's gradient.
    pub fn gradient(&self) -> &[f64] {
        &self.g
    }

    /// The last step solved for.
    pub fn step(&self) -> &[f64] {
        &self.step
    }

    /// The step `δ` of `(H + λ·diag(H) + μ·I) δ = −g` (Levenberg–Marquardt with a floor `μ`
    /// so that parameters no residual touches stay put); `None` if the system is not positive
    /// definite (non-finite input).
    pub fn solve(&mut self, lambda: f64, mu: f64) -> Option<&[f64]> {
        debug_assert!(
            !self.energy_only,
            "an energy-only linearisation has no step"
        );
        let n = self.n;
        // Only the lower triangle was accumulated; the factorisation reads only that.
        for i in 0..n {
            for j in 0..=i {
                let mut v = self.h[i * n + j];
                if i == j {
                    v += lambda * v + mu;
                }
                self.factor[i * n + j] = v;
            }
        }
        // Row slices rather than indices, so that the inner loops carry no bounds checks;
        // every sum runs in the same order as written, so the step is the same to the bit.
        let l = &mut self.factor;
        for j in 0..n {
            let (above, rest) = l.split_at_mut((j + 1) * n);
            let row_j = &mut above[j * n..];
            let d = row_j[..j].iter().fold(row_j[j], |d, a| d - a * a);
            if !(d > 0.0 && d.is_finite()) {
                return None;
            }
            let d = d.sqrt();
            row_j[j] = d;
            let row_j = &row_j[..j];
            for row_i in rest.chunks_exact_mut(n) {
                let s = row_i[..j]
                    .iter()
                    .zip(row_j)
                    .fold(row_i[j], |s, (a, b)| s - a * b);
                row_i[j] = s / d;
            }
        }
        // L y = −g, then Lᵀ δ = y.
        let x = &mut self.step;
        for (i, row) in l.chunks_exact(n).enumerate() {
            let s = row[..i]
                .iter()
                .zip(&x[..i])
                .fold(-self.g[i], |s, (a, b)| s - a * b);
            x[i] = s / row[i];
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for k in i + 1..n {
                s -= l[k * n + i] * x[k];
            }
            x[i] = s / l[i * n + i];
        }
        Some(&self.step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small least-squares problem solves to its known answer in one step.
    #[test]
    fn solves_a_linear_least_squares_problem() {
        // Residuals e_i = a_i · x − b_i at x = 0 with x* = (1, −2, 0.5).
        let truth = [1.0, -2.0, 0.5];
        let rows = [
            [1.0, 0.0, 2.0],
            [0.0, 1.0, 1.0],
            [3.0, 1.0, 0.0],
            [1.0, 1.0, 1.0],
        ];
        let mut ne = NormalEquations::new(3);
        for r in rows {
            let b: f64 = r.iter().zip(truth).map(|(a, x)| a * x).sum();
            ne.add(&[0, 1, 2], &r, -b, 1.0);
        }
        let step = ne.solve(0.0, 0.0).expect("positive definite");
        for (s, t) in step.iter().zip(truth) {
            assert!((s - t).abs() < 1e-9, "{s} vs {t}");
        }
        // A parameter no residual touches is held by the floor, not left undefined.
        let mut ne = NormalEquations::new(2);
        ne.add(&[0], &[2.0], -4.0, 1.0);
        let step = ne.solve(0.0, 1e-6).expect("floored");
        assert!((step[0] - 2.0).abs() < 1e-5 && step[1] == 0.0);
    }
}
