//! Banded complex LU with partial pivoting, bordered by one dense row and one column.
//!
//! The steady-state problem is `L ρ = 0` with `Tr ρ = 1`, and the derived quantities
//! need the traceless solution of `L x = Y` for traceless `Y`. Both are one bordered
//! system,
//!
//! ```text
//!     \[ L    e_r \] \[ x \]   \[ y \]
//!     \[ 1ᵀ   0   \] \[ λ \] = \[ c \]
//! ```
//!
//! where `1ᵀ` is the trace functional and `e_r` the unit vector of one diagonal element
//! of ρ. It is nonsingular because `e_r` (trace 1) is not in the range of `L` (the
//! traceless operators), and `λ = 0` at the solution whenever `y` is traceless or zero.
//! `L` itself is banded (the Liouvillian of a nearest-neighbour ladder, ordered row-major),
//! so elimination costs O(n·kl·(kl+ku)) instead of O(n³): this is what makes a steady
//! state take well under a millisecond at N = 8 (d² = 256).
//!
//! The unknown whose column carries `e_r` must be the last one of `L` (index n−1): the
//! leading n−1 columns of `L` then have full column rank (the null vector ρ_ss has a
//! nonzero last component), so partial pivoting among the band rows always finds a
//! nonzero pivot, and the singular direction ends up in the final 2×2 block with the
//! border.

use num_complex::Complex64 as C64;

/// A bordered banded matrix under construction, then its LU factors.
#[derive(Clone, Debug)]
pub struct BorderedBand {
    n: usize,
    kl: usize,
    ku: usize,
    /// Row stride: each row stores columns `i − kl ..= i + kl + ku` (room for pivoting fill).
    w: usize,
    /// Row-major windows of the band rows of `L`.
    a: Vec<C64>,
    /// Rightmost column that may be nonzero in each row (tracks fill, so the elimination
    /// never sweeps columns that are still zero).
    ext: Vec<usize>,
    /// The border column (the coefficient of λ in each band row).
    col: Vec<C64>,
    /// The border row over columns `0..n` of `L`, then `row\[n\]` for λ.
    row: Vec<C64>,
    /// Gauss multipliers of column j, for rows j+1 ..= j+kl.
    mult: Vec<C64>,
    /// Multiplier of the border row at column j.
    mult_row: Vec<C64>,
    /// Row exchanged with row j at step j.
    piv: Vec<usize>,
    /// The final 2×2 block (rows n−1 and the border; columns n−1 and λ), factored.
    last: [[C64; 2]; 2],
    last_swapped: bool,
}

impl BorderedBand {
    /// An all-zero system with `n` band unknowns and lower/upper bandwidths `kl`, `ku`.
    pub fn new(n: usize, kl: usize, ku: usize) -> Self {
        let w = 2 * kl + ku + 1;
        Self {
            n,
            kl,
            ku,
            w,
            a: vec![C64::new(0.0, 0.0); n * w],
            ext: vec![0; n],
            col: vec![C64::new(0.0, 0.0); n],
            row: vec![C64::new(0.0, 0.0); n + 1],
            mult: vec![C64::new(0.0, 0.0); n * kl],
            mult_row: vec![C64::new(0.0, 0.0); n],
            piv: vec![0; n],
            last: [[C64::new(0.0, 0.0); 2]; 2],
            last_swapped: false,
        }
    }

    /// Clears every entry, keeping the shape (for reuse without reallocating).
    pub fn clear(&mut self) {
        self.a.fill(C64::new(0.0, 0.0));
        self.col.fill(C64::new(0.0, 0.0));
        self.row.fill(C64::new(0.0, 0.0));
        for (i, e) in self.ext.iter_mut().enumerate() {
            *e = i;
        }
    }

    #[inline]
    fn at(&self, i: usize, c: usize) -> usize {
        debug_assert!(c + self.kl >= i && c <= i + self.kl + self.ku);
        i * self.w + (c + self.kl - i)
    }

    /// Adds `v` to entry (i, c) of `L`; panics (a programming error) outside the band.
    pub fn add(&mut self, i: usize, c: usize, v: C64) {
        assert!(
            c + self.kl >= i && c <= i + self.ku,
            "entry ({i},{c}) outside the band"
        );
        let k = self.at(i, c);
        self.a[k] += v;
        self.ext[i] = self.ext[i].max(c);
    }

    /// Sets the border column entry of band row `i` (the coefficient of λ).
    pub fn set_border_col(&mut self, i: usize, v: C64) {
        self.col[i] = v;
    }

    /// Sets the border row entry at column `c` (`c == n` is the λ entry).
    pub fn set_border_row(&mut self, c: usize, v: C64) {
        self.row[c] = v;
    }

    /// Factorises in place. Fails if a pivot vanishes (the system is singular).
    pub fn factor(&mut self) -> Result<(), SingularError> {
        let (n, kl) = (self.n, self.kl);
        for j in 0..n - 1 {
            let last_row = (j + kl).min(n - 1);
            // Partial pivoting among the band rows (the border row never pivots: it is
            // dense, and the leading columns have full rank without it).
            let mut p = j;
            let mut best = self.a[self.at(j, j)].norm_sqr();
            for r in j + 1..=last_row {
                let v = self.a[self.at(r, j)].norm_sqr();
                if v > best {
                    best = v;
                    p = r;
                }
            }
            if best == 0.0 || !best.is_finite() {
                return Err(SingularError { column: j });
            }
            self.piv[j] = p;
            if p != j {
                let end = self.ext[j].max(self.ext[p]);
                for c in j..=end {
                    let (x, y) = (self.at(j, c), self.at(p, c));
                    self.a.swap(x, y);
                }
                self.ext.swap(j, p);
                self.col.swap(j, p);
            }
            let pivot = self.a[self.at(j, j)];
            let inv = 1.0 / pivot;
            let end = self.ext[j];
            let base_j = self.at(j, j);
            let col_j = self.col[j];
            for r in j + 1..=last_row {
                let arj = self.a[self.at(r, j)];
                let m = arj * inv;
                self.mult[j * kl + (r - j - 1)] = m;
                if m == C64::new(0.0, 0.0) {
                    continue;
                }
                let base_r = self.at(r, j);
                // Row r lies after row j in storage, so the two windows can be split apart.
                let (head, tail) = self.a.split_at_mut(base_r);
                let pivot_row = &head[base_j + 1..=base_j + end - j];
                let target = &mut tail[1..=end - j];
                axpy_neg(m, pivot_row, target);
                self.ext[r] = self.ext[r].max(end);
                self.col[r] -= m * col_j;
            }
            let m = self.row[j] * inv;
            self.mult_row[j] = m;
            if m != C64::new(0.0, 0.0) {
                axpy_neg(
                    m,
                    &self.a[base_j + 1..=base_j + end - j],
                    &mut self.row[j + 1..=end],
                );
                self.row[n] -= m * col_j;
            }
        }
        // The final 2×2 block: [a(n−1,n−1)  col(n−1); row(n−1)  row(n)].
        let mut blk = [
            [self.a[self.at(n - 1, n - 1)], self.col[n - 1]],
            [self.row[n - 1], self.row[n]],
        ];
        self.last_swapped = blk[1][0].norm_sqr() > blk[0][0].norm_sqr();
        if self.last_swapped {
            blk.swap(0, 1);
        }
        if blk[0][0] == C64::new(0.0, 0.0) {
            return Err(SingularError { column: n - 1 });
        }
        let m = blk[1][0] / blk[0][0];
        blk[1][0] = m;
        blk[1][1] -= m * blk[0][1];
        if blk[1][1] == C64::new(0.0, 0.0) {
            return Err(SingularError { column: n });
        }
        self.last = blk;
        Ok(())
    }

    /// Solves the factored system for right-hand side `(b, beta)` (`b` for the band rows,
    /// `beta` for the border row). Returns λ; `b` is overwritten with x.
    pub fn solve(&self, b: &mut [C64], mut beta: C64) -> C64 {
        let (n, kl) = (self.n, self.kl);
        assert_eq!(b.len(), n);
        for j in 0..n - 1 {
            let p = self.piv[j];
            if p != j {
                b.swap(j, p);
            }
            let bj = b[j];
            if bj != C64::new(0.0, 0.0) {
                let last_row = (j + kl).min(n - 1);
                for r in j + 1..=last_row {
                    b[r] -= self.mult[j * kl + (r - j - 1)] * bj;
                }
                beta -= self.mult_row[j] * bj;
            }
        }
        let mut y = [b[n - 1], beta];
        if self.last_swapped {
            y.swap(0, 1);
        }
        let blk = &self.last;
        y[1] -= blk[1][0] * y[0];
        let lambda = y[1] / blk[1][1];
        let x_last = (y[0] - blk[0][1] * lambda) / blk[0][0];
        b[n - 1] = x_last;
        for j in (0..n - 1).rev() {
            let base = self.at(j, j);
            let end = self.ext[j];
            let s = b[j]
                - self.col[j] * lambda
                - dot(&self.a[base + 1..=base + end - j], &b[j + 1..=end]);
            b[j] = s / self.a[base];
        }
        lambda
    }
}

/// y ← y − m·x, written on separate real and imaginary parts so that it vectorises.
#[inline]
fn axpy_neg(m: C64, x: &[C64], y: &mut [C64]) {
    for (yk, xk) in y.iter_mut().zip(x) {
        let re = m.re * xk.re - m.im * xk.im;
        let im = m.re * xk.im + m.im * xk.re;
        yk.re -= re;
        yk.im -= im;
    }
}

/// Σ xₖ yₖ (no conjugation).
#[inline]
fn dot(x: &[C64], y: &[C64]) -> C64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        re += a.re * b.re - a.im * b.im;
        im += a.re * b.im + a.im * b.re;
    }
    C64::new(re, im)
}

/// A zero pivot: the bordered system is singular at this column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SingularError {
    /// The elimination column whose pivot vanished.
    pub column: usize,
}

impl std::fmt::Display for SingularError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the steady-state system is singular (zero pivot at column {})",
            self.column
        )
    }
}

impl std::error::Error for SingularError {}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// A small deterministic pseudo-random stream for test matrices.
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
    }

    #[test]
    fn matches_dense_lu_on_a_random_bordered_band() {
        let (n, kl, ku) = (40, 5, 4);
        let mut s = 7u64;
        let mut band = BorderedBand::new(n, kl, ku);
        band.clear();
        let mut dense = DMatrix::<C64>::zeros(n + 1, n + 1);
        for i in 0..n {
            for c in i.saturating_sub(kl)..=(i + ku).min(n - 1) {
                // Small diagonal: pivoting must happen for the result to be right.
                let v = C64::new(lcg(&mut s), lcg(&mut s)) * if c == i { 0.01 } else { 1.0 };
                band.add(i, c, v);
                dense[(i, c)] = v;
            }
        }
        let cv = C64::new(0.3, -0.2);
        band.set_border_col(n - 1, cv);
        dense[(n - 1, n)] = cv;
        for c in 0..=n {
            let v = C64::new(lcg(&mut s), 0.0);
            band.set_border_row(c, v);
            dense[(n, c)] = v;
        }
        let rhs: Vec<C64> = (0..=n)
            .map(|_| C64::new(lcg(&mut s), lcg(&mut s)))
            .collect();
        band.factor().unwrap();
        let mut b = rhs[..n].to_vec();
        let lambda = band.solve(&mut b, rhs[n]);
        let x = dense
            .lu()
            .solve(&nalgebra::DVector::from_vec(rhs.clone()))
            .unwrap();
        for i in 0..n {
            assert!(
                (b[i] - x[i]).norm() < 1e-10 * x.norm(),
                "row {i}: {} vs {}",
                b[i],
                x[i]
            );
        }
        assert!((lambda - x[n]).norm() < 1e-10 * x.norm());
    }
}
