//! A small sparse matrix and restarted GMRES, for Lee et al.'s centralized law.

/// A square sparse matrix in compressed sparse row form.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SparseMatrix {
    n: usize,
    triplets: Vec<(usize, usize, f64)>,
    row_ptr: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
}

impl SparseMatrix {
    /// An empty `n × n` matrix.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            ..Self::default()
        }
    }

    /// Adds `v` at `(row, col)` (duplicates are summed by [`Self::finish`]).
    pub fn push(&mut self, row: usize, col: usize, v: f64) {
        if v != 0.0 && row < self.n && col < self.n {
            self.triplets.push((row, col, v));
        }
    }

    /// Compresses the entries pushed so far.
    pub fn finish(&mut self) {
        self.triplets.sort_unstable_by_key(|t| (t.0, t.1));
        self.row_ptr = vec![0; self.n + 1];
        self.cols.clear();
        self.vals.clear();
        let mut last: Option<(usize, usize)> = None;
        for &(r, c, v) in &self.triplets {
            if last == Some((r, c)) {
                if let Some(x) = self.vals.last_mut() {
                    *x += v;
                }
                continue;
            }
            self.cols.push(c);
            self.vals.push(v);
            self.row_ptr[r + 1] += 1;
            last = Some((r, c));
        }
        for r in 0..self.n {
            self.row_ptr[r + 1] += self.row_ptr[r];
        }
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Stored non-zeros.
    pub fn nnz(&self) -> usize {
        self.vals.len()
    }

    /// `‖A‖∞`, the largest absolute row sum (of the entries compressed by
    /// [`Self::finish`]).
    pub fn norm_inf(&self) -> f64 {
        (0..self.n)
            .map(|r| {
                self.vals[self.row_ptr[r]..self.row_ptr[r + 1]]
                    .iter()
                    .map(|v| v.abs())
                    .sum::<f64>()
            })
            .fold(0.0, f64::max)
    }

    /// `y = A x`.
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        for (r, yr) in y.iter_mut().enumerate().take(self.n) {
            let mut s = 0.0;
            for k in self.row_ptr[r]..self.row_ptr[r + 1] {
                s += self.vals[k] * x[self.cols[k]];
            }
            *yr = s;
        }
    }

    /// The dense form (for tests on small matrices).
    pub fn to_dense(&self) -> Vec<Vec<f64>> {
        let mut d = vec![vec![0.0; self.n]; self.n];
        for (r, row) in d.iter_mut().enumerate() {
            for k in self.row_ptr[r]..self.row_ptr[r + 1] {
                row[self.cols[k]] += self.vals[k];
            }
        }
        d
    }
}

/// How GMRES ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmresOutcome {
    /// The relative residual `||b - Ax|| / ||b||` reached.
    pub relative_residual: f64,
    /// The normwise backward error `||b - Ax|| / (||A|| ||x|| + ||b||)`
    /// (infinity norm for `A`, Euclidean for vectors): the relative size of
    /// the smallest change to `A` and `b` that makes `x` exact.
    pub backward_error: f64,
    /// Matrix-vector products used.
    pub iterations: usize,
    /// Whether the tolerance was reached by the relative residual or by the
    /// backward error. On an ill-conditioned system (`||x|| >> ||b||`)
    /// rounding keeps the residual above `tolerance · ||b||` however long
    /// GMRES runs, while the backward error says `x` is as good as double
    /// precision allows.
    pub converged: bool,
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// `r = b - A x`; returns `||r||`.
fn residual(a: &SparseMatrix, x: &[f64], b: &[f64], r: &mut [f64]) -> f64 {
    a.mul(x, r);
    for (ri, bi) in r.iter_mut().zip(b) {
        *ri = bi - *ri;
    }
    norm(r)
}

/// Solves `A x = b` by GMRES restarted every `restart` steps, at most
/// `max_restarts` times, from `x = 0`, with modified Gram–Schmidt and Givens
/// rotations. It stops once the true residual, checked at every restart, is
/// at most `tolerance · ||b||`, or after `max_restarts` cycles; it counts as
/// converged if then the relative residual or the backward error (see
/// [`GmresOutcome`]) is at most `tolerance`. Stopping on the residual alone
/// keeps iterating where rounding still lets the residual fall, so the
/// iterates (and every figure of Lee's law) do not depend on the backward
/// error, which only judges the result.
pub fn gmres(
    a: &SparseMatrix,
    b: &[f64],
    tolerance: f64,
    restart: usize,
    max_restarts: usize,
) -> (Vec<f64>, GmresOutcome) {
    let n = a.dim();
    let mut x = vec![0.0; n];
    let bnorm = norm(b);
    if n == 0 || bnorm == 0.0 {
        return (
            x,
            GmresOutcome {
                relative_residual: 0.0,
                backward_error: 0.0,
                iterations: 0,
                converged: true,
            },
        );
    }
    let m = restart.clamp(1, n);
    let a_norm = a.norm_inf();
    let mut iterations = 0;
    let mut r = vec![0.0; n];
    let backward_error = |x: &[f64], rn: f64| rn / (a_norm * norm(x) + bnorm);
    for _ in 0..max_restarts.max(1) {
        let beta = residual(a, &x, b, &mut r);
        let (rel, backward) = (beta / bnorm, backward_error(&x, beta));
        if rel <= tolerance {
            return (
                x,
                GmresOutcome {
                    relative_residual: rel,
                    backward_error: backward,
                    iterations,
                    converged: true,
                },
            );
        }
        let mut v: Vec<Vec<f64>> = vec![r.iter().map(|ri| ri / beta).collect()];
        let mut h = vec![vec![0.0; m]; m + 1];
        let mut cs = vec![0.0; m];
        let mut sn = vec![0.0; m];
        let mut g = vec![0.0; m + 1];
        g[0] = beta;
        let mut k_used = 0;
        for k in 0..m {
            let mut w = vec![0.0; n];
            a.mul(&v[k], &mut w);
            iterations += 1;
            for (i, vi) in v.iter().enumerate().take(k + 1) {
                let hik: f64 = w.iter().zip(vi).map(|(a, b)| a * b).sum();
                h[i][k] = hik;
                for (wj, vij) in w.iter_mut().zip(vi) {
                    *wj -= hik * vij;
                }
            }
            let wn = norm(&w);
            h[k + 1][k] = wn;
            for i in 0..k {
                let t = cs[i] * h[i][k] + sn[i] * h[i + 1][k];
                h[i + 1][k] = -sn[i] * h[i][k] + cs[i] * h[i + 1][k];
                h[i][k] = t;
            }
            let denom = h[k][k].hypot(h[k + 1][k]);
            if denom == 0.0 {
                k_used = k;
                break;
            }
            cs[k] = h[k][k] / denom;
            sn[k] = h[k + 1][k] / denom;
            h[k][k] = denom;
            h[k + 1][k] = 0.0;
            g[k + 1] = -sn[k] * g[k];
            g[k] *= cs[k];
            k_used = k + 1;
            if g[k + 1].abs() / bnorm <= tolerance || wn == 0.0 {
                break;
            }
            v.push(w.iter().map(|wi| wi / wn).collect());
        }
        // Back-substitute the k_used × k_used triangular system.
        let mut y = vec![0.0; k_used];
        for i in (0..k_used).rev() {
            let mut s = g[i];
            for j in i + 1..k_used {
                s -= h[i][j] * y[j];
            }
            y[i] = if h[i][i] != 0.0 { s / h[i][i] } else { 0.0 };
        }
        for (j, yj) in y.iter().enumerate() {
            for (xi, vji) in x.iter_mut().zip(&v[j]) {
                *xi += yj * vji;
            }
        }
    }
    let rn = residual(a, &x, b, &mut r);
    let (rel, backward) = (rn / bnorm, backward_error(&x, rn));
    (
        x,
        GmresOutcome {
            relative_residual: rel,
            backward_error: backward,
            iterations,
            converged: rel <= tolerance || backward <= tolerance,
        },
    )
}
