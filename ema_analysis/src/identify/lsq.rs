//! Linear least squares `min ‖A x − y‖²` with nalgebra.
//!
//! The normal equations `AᵀA x = Aᵀy` are scaled to a unit diagonal (the
//! regressors of the identification span many decades: A, rad/s, rad/s²,
//! N·m) and solved by SVD with a rank threshold, so an unexcited (zero)
//! column gives a zero coefficient instead of a failure, and the rank is
//! reported. The residual is computed explicitly from the rows.

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// A least-squares solution.
#[derive(Debug, Clone, PartialEq)]
pub struct LsqFit {
    /// Coefficients `x`, one per column.
    pub x: Vec<f64>,
    /// Residual sum of squares `‖A x − y‖²`.
    pub rss: f64,
    /// Numerical rank of the scaled `A`.
    pub rank: usize,
    /// Standard error of each coefficient, `√(s² [(AᵀA)⁻¹]_ii)` with
    /// `s² = rss/(rows − cols)` (white, independent residuals assumed).
    pub std_err: Vec<f64>,
    /// Number of rows.
    pub rows: usize,
}

impl LsqFit {
    /// Root-mean-square residual.
    pub fn rms(&self) -> f64 {
        (self.rss / self.rows.max(1) as f64).sqrt()
    }
}

/// Row-wise builder of a least-squares problem with `cols` unknowns. The
/// rows are kept, so extra columns can be tried against the same fixed
/// columns cheaply ([`Lsq::solve_with`], separable least squares).
#[derive(Debug, Clone)]
pub struct Lsq {
    cols: usize,
    a: Vec<f64>,
    y: Vec<f64>,
}

/// Gram matrix `AᵀA`, `Aᵀy`, `yᵀy` of the fixed columns.
struct Gram {
    ata: DMatrix<f64>,
    aty: DVector<f64>,
}

impl Lsq {
    /// An empty problem with `cols` unknowns.
    pub fn new(cols: usize) -> Self {
        Self {
            cols,
            a: Vec::new(),
            y: Vec::new(),
        }
    }

    /// Appends the equation `row · x = y`. Rows with a non-finite entry are
    /// skipped (returns false).
    pub fn push(&mut self, row: &[f64], y: f64) -> bool {
        assert_eq!(
            row.len(),
            self.cols,
            "row length must equal the column count"
        );
        if !y.is_finite() || row.iter().any(|v| !v.is_finite()) {
            return false;
        }
        self.a.extend_from_slice(row);
        self.y.push(y);
        true
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.y.len()
    }

    /// The right-hand sides.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    fn gram(&self) -> Gram {
        let p = self.cols;
        let mut ata = DMatrix::zeros(p, p);
        let mut aty = DVector::zeros(p);
        for (row, &y) in self.a.chunks_exact(p).zip(&self.y) {
            for i in 0..p {
                let ri = row[i];
                if ri == 0.0 {
                    continue;
                }
                aty[i] += ri * y;
                for j in i..p {
                    ata[(i, j)] += ri * row[j];
                }
            }
        }
        for i in 0..p {
            for j in 0..i {
                ata[(i, j)] = ata[(j, i)];
            }
        }
        Gram { ata, aty }
    }

    /// Solves; `None` with fewer rows than unknowns.
    pub fn solve(&self) -> Option<LsqFit> {
        self.solve_with(&[])
    }

    /// Solves with the fixed columns plus `extra` columns (each of length
    /// [`Lsq::rows`]); the coefficients of the extra columns come last.
    pub fn solve_with(&self, extra: &[&[f64]]) -> Option<LsqFit> {
        let g = self.gram();
        self.solve_gram(&g, extra)
    }

    /// A closure that solves with extra columns, the Gram matrix of the fixed
    /// columns computed once.
    pub fn separable(&self) -> impl Fn(&[&[f64]]) -> Option<LsqFit> + '_ {
        let g = self.gram();
        move |extra| self.solve_gram(&g, extra)
    }

    fn solve_gram(&self, g: &Gram, extra: &[&[f64]]) -> Option<LsqFit> {
        let n = self.rows();
        let p0 = self.cols;
        let p = p0 + extra.len();
        if n < p || p == 0 || extra.iter().any(|c| c.len() != n) {
            return None;
        }
        let mut m = DMatrix::zeros(p, p);
        let mut b = DVector::zeros(p);
        m.view_mut((0, 0), (p0, p0)).copy_from(&g.ata);
        b.rows_mut(0, p0).copy_from(&g.aty);
        for (e, col) in extra.iter().enumerate() {
            let je = p0 + e;
            for (k, (row, &y)) in self.a.chunks_exact(p0).zip(&self.y).enumerate() {
                let c = col[k];
                for i in 0..p0 {
                    m[(i, je)] += row[i] * c;
                }
                b[je] += c * y;
            }
            for (f, col2) in extra.iter().enumerate().skip(e) {
                let s: f64 = col.iter().zip(col2.iter()).map(|(u, v)| u * v).sum();
                m[(je, p0 + f)] = s;
                m[(p0 + f, je)] = s;
            }
            for i in 0..p0 {
                m[(je, i)] = m[(i, je)];
            }
        }
        // Jacobi scaling: unit diagonal.
        let d: Vec<f64> = (0..p)
            .map(|i| {
                let v = m[(i, i)];
                if v > 0.0 && v.is_finite() {
                    1.0 / v.sqrt()
                } else {
                    0.0
                }
            })
            .collect();
        for i in 0..p {
            b[i] *= d[i];
            for j in 0..p {
                m[(i, j)] *= d[i] * d[j];
            }
        }
        let svd = m.svd(true, true);
        let smax = svd.singular_values.max();
        let eps = smax * 1e-13 * p as f64;
        let rank = svd.singular_values.iter().filter(|&&s| s > eps).count();
        let xs = svd.solve(&b, eps).ok()?;
        let x: Vec<f64> = xs.iter().zip(&d).map(|(v, s)| v * s).collect();
        // diag of the pseudo-inverse of the scaled normal matrix.
        let v_t = svd.v_t.as_ref()?;
        let inv_diag: Vec<f64> = (0..p)
            .map(|i| {
                let mut acc = 0.0;
                for (k, &sv) in svd.singular_values.iter().enumerate() {
                    if sv > eps {
                        acc += v_t[(k, i)] * v_t[(k, i)] / sv;
                    }
                }
                acc * d[i] * d[i]
            })
            .collect();
        // Residual computed explicitly (no cancellation).
        let mut rss = 0.0;
        for (k, (row, &y)) in self.a.chunks_exact(p0).zip(&self.y).enumerate() {
            let mut r = -y;
            for i in 0..p0 {
                r += row[i] * x[i];
            }
            for (e, col) in extra.iter().enumerate() {
                r += col[k] * x[p0 + e];
            }
            rss += r * r;
        }
        let s2 = rss / (n.saturating_sub(p)).max(1) as f64;
        let std_err = inv_diag.iter().map(|v| (s2 * v).sqrt()).collect();
        Some(LsqFit {
            x,
            rss,
            rank,
            std_err,
            rows: n,
        })
    }
}

/// Minimises a scalar function of one variable on `[lo, hi]` by a
/// logarithmic grid of `grid` points followed by golden-section refinement
/// around the best grid point (in `ln x`). Returns `(x, f(x))`.
/// `lo` and `hi` must be positive. The grid is evaluated in parallel.
pub fn minimize_log<F: Fn(f64) -> f64 + Sync>(lo: f64, hi: f64, grid: usize, f: F) -> (f64, f64) {
    let (l0, l1) = (lo.ln(), hi.ln());
    let g = grid.max(3);
    let pts: Vec<f64> = (0..g)
        .map(|i| l0 + (l1 - l0) * i as f64 / (g - 1) as f64)
        .collect();
    let vals: Vec<f64> = pts.par_iter().map(|&u| f(u.exp())).collect();
    let ib = vals
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, _)| i)
        .unwrap_or(0);
    let (mut a, mut b) = (pts[ib.saturating_sub(1)], pts[(ib + 1).min(g - 1)]);
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - phi * (b - a);
    let mut d = a + phi * (b - a);
    let (mut fc, mut fd) = (f(c.exp()), f(d.exp()));
    for _ in 0..60 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - phi * (b - a);
            fc = f(c.exp());
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + phi * (b - a);
            fd = f(d.exp());
        }
        if (b - a).abs() < 1e-7 {
            break;
        }
    }
    let (u, fu) = if fc < fd { (c, fc) } else { (d, fd) };
    if vals[ib] < fu {
        (pts[ib].exp(), vals[ib])
    } else {
        (u.exp(), fu)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_line_is_recovered() {
        let mut l = Lsq::new(2);
        for k in 0..50 {
            let x = k as f64 * 1e-3;
            l.push(&[x, 1.0], 3.0e4 * x - 2.0);
        }
        let f = l.solve().unwrap();
        assert!(
            (f.x[0] - 3.0e4).abs() < 1e-6 && (f.x[1] + 2.0).abs() < 1e-9,
            "{f:?}"
        );
        assert_eq!(f.rank, 2);
    }

    #[test]
    fn log_minimum_found() {
        let (x, _) = minimize_log(1e-4, 1e2, 25, |x| (x.ln() - 0.3f64.ln()).powi(2));
        assert!((x / 0.3 - 1.0).abs() < 1e-5, "{x}");
    }
}
