//! The EKF's 4×4 algebra: products of the state-sized matrices.

pub(crate) type M4 = [[f64; 4]; 4];

/// √(a² + b²) for the µm-scale coordinates here (no overflow or underflow to guard
/// against, so not the slower `f64::hypot`).
#[inline]
pub(crate) fn norm(a: f64, b: f64) -> f64 {
    (a * a + b * b).sqrt()
}

#[inline]
pub(crate) fn mul(a: &M4, b: &M4) -> M4 {
    let mut c = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j] + a[i][3] * b[3][j];
        }
    }
    c
}

#[inline]
pub(crate) fn mul_t(a: &M4, b: &M4) -> M4 {
    // a · bᵀ
    let mut c = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            c[i][j] = a[i][0] * b[j][0] + a[i][1] * b[j][1] + a[i][2] * b[j][2] + a[i][3] * b[j][3];
        }
    }
    c
}
