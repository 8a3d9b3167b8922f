//! Small Gaussian helpers of the filter's update: 3 x 3 Cholesky factors, draws and densities,
//! weighted moments, the effective sample size, and 5 x 5 products.

use khepera_protocol::motion::wrap_angle;
use rand::RngExt as _;
use rand_distr::StandardNormal;
use rand_pcg::Pcg64Mcg;

/// The filter's state size: pose (x mm, y mm, θ rad), wheel base factor, diameter ratio.
pub(crate) const N: usize = 5;
/// A state.
pub(crate) type Vector = [f64; N];
/// A state covariance.
pub(crate) type Matrix = [[f64; N]; N];

/// The lower Cholesky factor of a 3 x 3 covariance (a tiny jitter keeps it positive).
pub(crate) fn chol3(a: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut l = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                l[i][i] = (a[i][i] + 1e-12 - s).max(1e-12).sqrt();
            } else {
                l[i][j] = (a[i][j] - s) / l[j][j];
            }
        }
    }
    l
}

/// A draw from N(mu, L Lᵀ).
pub(crate) fn draw3(mu: &[f64; 3], l: &[[f64; 3]; 3], rng: &mut Pcg64Mcg) -> [f64; 3] {
    let g: [f64; 3] = core::array::from_fn(|_| rng.sample::<f64, _>(StandardNormal));
    core::array::from_fn(|i| mu[i] + (0..=i).map(|k| l[i][k] * g[k]).sum::<f64>())
}

/// Log density of N(mu, L Lᵀ) at `x`, up to the `2π` factor both densities compared share.
pub(crate) fn log_gauss3(x: &[f64; 3], mu: &[f64; 3], l: &[[f64; 3]; 3]) -> f64 {
    // Solve L y = x - mu.
    let d = [x[0] - mu[0], x[1] - mu[1], wrap_angle(x[2] - mu[2])];
    let mut y = [0.0; 3];
    for i in 0..3 {
        let s: f64 = (0..i).map(|k| l[i][k] * y[k]).sum();
        y[i] = (d[i] - s) / l[i][i];
    }
    let logdet: f64 = (0..3).map(|i| l[i][i].ln()).sum();
    -0.5 * y.iter().map(|v| v * v).sum::<f64>() - logdet
}

/// The inverse of a symmetric 3 x 3 matrix.
pub(crate) fn inv3(a: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let c = |i: usize, j: usize| {
        let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
        let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
        a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0]
    };
    let det: f64 = (0..3).map(|j| a[0][j] * c(0, j)).sum();
    let det = if det.abs() < 1e-300 { 1e-300 } else { det };
    core::array::from_fn(|i| core::array::from_fn(|j| c(j, i) / det))
}

/// The effective sample size of log-weights `lw`: `(Σ w)² / Σ w²`.
pub(crate) fn effective_size(lw: &[f64]) -> f64 {
    let max = lw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (s, s2) = lw.iter().fold((0.0, 0.0), |(s, s2), l| {
        let w = (l - max).exp();
        (s + w, s2 + w * w)
    });
    if s2 > 0.0 {
        s * s / s2
    } else {
        0.0
    }
}

/// Weighted mean and covariance of `draws` with log-weights `lw` (headings around `centre`).
pub(crate) fn moments(
    draws: &[[f64; 3]],
    lw: &[f64],
    centre: &[f64; 3],
) -> ([f64; 3], [[f64; 3]; 3]) {
    let max = lw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let w: Vec<f64> = lw.iter().map(|l| (l - max).exp()).collect();
    let sum: f64 = w.iter().sum();
    let rel = |x: &[f64; 3]| [x[0], x[1], centre[2] + wrap_angle(x[2] - centre[2])];
    let mut mu = [0.0; 3];
    for (x, wi) in draws.iter().zip(&w) {
        let x = rel(x);
        for i in 0..3 {
            mu[i] += wi * x[i] / sum;
        }
    }
    let mut p = [[0.0; 3]; 3];
    for (x, wi) in draws.iter().zip(&w) {
        let x = rel(x);
        for i in 0..3 {
            for j in 0..3 {
                p[i][j] += wi * (x[i] - mu[i]) * (x[j] - mu[j]) / sum;
            }
        }
    }
    (mu, p)
}

pub(crate) fn mul(a: &Matrix, b: &Matrix) -> Matrix {
    let mut c = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            c[i][j] = (0..N).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

pub(crate) fn transpose(a: &Matrix) -> Matrix {
    let mut t = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            t[i][j] = a[j][i];
        }
    }
    t
}
