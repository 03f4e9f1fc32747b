//! The filter's passes over the cloud, one loop each, written so that the compiler
//! vectorises them: the particles' values side by side in arrays, no branch in a loop
//! body (selects instead), table lookups as gathers, and sums kept in [`LANES`] partial
//! sums (particle i adds into lane i mod [`LANES`], the lanes folded in one fixed order
//! at the end, [`fold_lanes`]).
//!
//! The cloud is f32 (sixteen particles to an AVX-512 register; the error budget is in
//! [`super`]'s documentation); the estimate's sums are folded across lanes in f64.
//!
//! Each pass is compiled for the common SIMD extensions besides the baseline and chosen
//! at run time (`multiversion`). None of them reassociates or contracts floating-point
//! arithmetic (Rust never does without being asked), so every instruction set gives the
//! same bits: an FMU's results do not depend on the processor it runs on.

use super::grid::LevelGrid;
use super::likelihood::{
    exp_weight, likelihood_scale, ln_i0_locate, ln_i0_minus_x_fast, ln_i0_table, table_covers,
};
use super::REGULARISE_L;
use super::REGULARISE_MIN_RHO;
use crate::estimator::Estimate;

/// Partial sums per reduction: 16 floats fill one AVX-512 register (two AVX2 ones).
const LANES: usize = 16;

/// The particle arrays \[µm, µm/µs, 1/µs²\], borrowed for one pass.
pub(super) struct Arrays<'a> {
    pub y: &'a mut [f32],
    pub z: &'a mut [f32],
    pub vy: &'a mut [f32],
    pub vz: &'a mut [f32],
    pub accel: &'a mut [f32],
}

/// The same, read only.
pub(super) struct View<'a> {
    pub y: &'a [f32],
    pub z: &'a [f32],
    pub vy: &'a [f32],
    pub vz: &'a [f32],
    pub accel: &'a [f32],
}

/// `v` folded into [`LANES`] partial results by `add`, from `init`: element i into lane
/// i mod [`LANES`], in order (the one shape of every reduction here, so that each is
/// the same arithmetic on every instruction set).
#[inline(always)]
fn lanes(v: &[f32], init: f32, add: impl Fn(f32, f32) -> f32) -> [f32; LANES] {
    let mut lanes = [init; LANES];
    let mut chunks = v.chunks_exact(LANES);
    for c in &mut chunks {
        for j in 0..LANES {
            lanes[j] = add(lanes[j], c[j]);
        }
    }
    for (lane, &x) in lanes.iter_mut().zip(chunks.remainder()) {
        *lane = add(*lane, x);
    }
    lanes
}

/// The larger of two (the maximum is exact in any order).
#[inline(always)]
fn larger(a: f32, b: f32) -> f32 {
    if b > a {
        b
    } else {
        a
    }
}

/// max v (−∞ for none).
#[inline(always)]
fn lane_max(v: &[f32]) -> f32 {
    lanes(v, f32::NEG_INFINITY, larger)
        .into_iter()
        .fold(f32::NEG_INFINITY, larger)
}

/// a(ρ)/ρ at every particle's position on grid `g` (a drive switch, or the first sample).
pub(super) fn look_up_accel(p: Arrays, g: &LevelGrid) {
    let n = p.y.len();
    let (ys, zs, acc) = (&p.y[..n], &p.z[..n], &mut p.accel[..n]);
    for i in 0..n {
        let (cell, f) = g.at(ys[i] * ys[i] + zs[i] * zs[i]);
        acc[i] = cell[0] + f * cell[1];
    }
}

/// Per-particle lookup positions of a pass: a table index and the fraction of the way
/// to the next entry, and values computed beside them (working space).
#[derive(Debug, Clone, Default)]
pub(super) struct Lookups {
    index: Vec<u32>,
    fraction: Vec<f32>,
    value: Vec<f32>,
    entry: Vec<f32>,
}

impl Lookups {
    // Inlined, so that the passes know the slices' length is the cloud's: a bounds check
    // left in a loop keeps it scalar.
    #[inline(always)]
    fn resize(&mut self, n: usize) -> (&mut [u32], &mut [f32]) {
        let (index, fraction, _, _) = self.resize_with_values(n);
        (index, fraction)
    }

    #[inline(always)]
    fn resize_with_values(&mut self, n: usize) -> (&mut [u32], &mut [f32], &mut [f32], &mut [f32]) {
        self.index.resize(n, 0);
        self.fraction.resize(n, 0.0);
        self.value.resize(n, 0.0);
        self.entry.resize(n, 0.0);
        (
            &mut self.index[..n],
            &mut self.fraction[..n],
            &mut self.value[..n],
            &mut self.entry[..n],
        )
    }
}

vectorised! {
/// One kick–drift step of `h` \[µs\] (the kick's a(ρ)/ρ the one at the position the last
/// sample reached), then √T (into `sqrt_t`) and the next kick's a(ρ)/ρ at the new
/// position, from grid `g`, and with `diffusion` the square roots of the radial and
/// tangential diffusion rates there (the process noise's, from the same cell); `at` is working space. Two
/// loops: the arithmetic (which vectorises), then the table reads.
pub(super) fn advance(
    p: Arrays,
    g: &LevelGrid,
    h: f32,
    sqrt_t: &mut [f32],
    diffusion: Option<(&mut [f32], &mut [f32])>,
    at: &mut Lookups,
) {
    let n = p.y.len();
    let (ys, zs, vys, vzs, acc, st) = (
        &mut p.y[..n],
        &mut p.z[..n],
        &mut p.vy[..n],
        &mut p.vz[..n],
        &mut p.accel[..n],
        &mut sqrt_t[..n],
    );
    let (index, fraction) = at.resize(n);
    for i in 0..n {
        let a = acc[i];
        let vy = vys[i] + h * a * ys[i];
        let vz = vzs[i] + h * a * zs[i];
        let y = ys[i] + h * vy;
        let z = zs[i] + h * vz;
        (index[i], fraction[i]) = g.locate(y * y + z * z);
        (ys[i], zs[i], vys[i], vzs[i]) = (y, z, vy, vz);
    }
    // The table reads: whole rows, transposed (see `lerp_rows`), the same bits as
    // `cell[0] + f * cell[1]` and so on.
    let cells = g.cells();
    match diffusion {
        None => lerp_rows::lerp(cells, index, fraction, [acc, st]),
        Some((sd_r, sd_t)) => {
            lerp_rows::lerp(cells, index, fraction, [acc, st, &mut sd_r[..n], &mut sd_t[..n]])
        }
    }
}
}

vectorised! {
/// Adds ln p(t | T) of the detected `t` \[photons\] (k = κηΔt) to every log-weight, at
/// each particle's √T (`sqrt_t`; none above `sqrt_t_max`), then subtracts the largest;
/// `at` is working space.
pub(super) fn weigh(
    log_w: &mut [f32],
    sqrt_t: &[f32],
    t: f64,
    k: f64,
    sqrt_t_max: f32,
    at: &mut Lookups,
) {
    let tab = ln_i0_table();
    // ln p(t | T) = −2kT + x + (ln I₀(x) − x), x = c√T (see `ln_likelihood`).
    let c = likelihood_scale(t, k) as f32;
    let two_k = (2.0 * k) as f32;
    let n = log_w.len();
    let (lws, st) = (&mut log_w[..n], &sqrt_t[..n]);
    if table_covers(tab, c * sqrt_t_max) {
        let (index, fraction, rest, entry) = at.resize_with_values(n);
        for i in 0..n {
            let x = c * st[i];
            rest[i] = -two_k * st[i] * st[i] + x;
            (index[i], fraction[i]) = ln_i0_locate(tab, x);
        }
        // ln_i0_entry of each, by whole rows.
        lerp_rows::lerp(tab, index, fraction, [&mut *entry]);
        for i in 0..n {
            lws[i] += rest[i] + entry[i];
        }
    } else {
        // A sample bright beyond any real one: the series where the table ends.
        for i in 0..n {
            let x = c * st[i];
            lws[i] += -two_k * st[i] * st[i] + x + ln_i0_minus_x_fast(tab, x);
        }
    }
    let best = lane_max(lws);
    for lw in lws.iter_mut() {
        *lw -= best;
    }
}
}

/// One particle's terms of [`estimate`]'s sums: w, wρ, wρ̇, wρ̇², w|ℓ|, wρ̈ with
/// w = e^{log_w}, from its log-weight, position, velocity and a(ρ)/ρ.
#[inline(always)]
fn terms(log_w: f32, y: f32, z: f32, vy: f32, vz: f32, a: f32) -> [f32; 6] {
    let w = exp_weight(log_w);
    let rho = (y * y + z * z).sqrt().max(1e-9);
    // One division per particle.
    let inv_rho = 1.0 / rho;
    let rd = (y * vy + z * vz) * inv_rho;
    let l = y * vz - z * vy;
    [
        w,
        w * rho,
        w * rd,
        w * rd * rd,
        w * l.abs(),
        // ρ̈ = a(ρ) + ℓ²/ρ³ = (a/ρ)·ρ + ℓ²/ρ³.
        w * (a * rho + l * l * (inv_rho * inv_rho * inv_rho)),
    ]
}

vectorised! {
/// The weights e^{log_w} (into `w`) and the cloud's weighted means of ρ, ρ̇, |ℓ| and ρ̈
/// with the spread of ρ̇, SI units. The sums are kept in [`LANES`] partial sums
/// (particle i in lane i mod [`LANES`]), added as each particle's terms are computed (no
/// array of terms), the lanes folded by [`fold_lanes`] at the end.
pub(super) fn estimate(p: View, log_w: &[f32], w: &mut [f32]) -> Estimate {
    let n = p.y.len();
    let (ys, zs, vys, vzs, acc, lws, ws) = (
        &p.y[..n],
        &p.z[..n],
        &p.vy[..n],
        &p.vz[..n],
        &p.accel[..n],
        &log_w[..n],
        &mut w[..n],
    );
    // Σ w, Σ wρ, Σ wρ̇, Σ wρ̇², Σ w|ℓ|, Σ wρ̈, lane by lane.
    let mut sums = [[0.0f32; LANES]; 6];
    let whole = n - n % LANES;
    for c in (0..whole).step_by(LANES) {
        // Chunks of known length: no bounds checks inside, so the lanes vectorise.
        let r = c..c + LANES;
        let lane = |v: &[f32]| -> [f32; LANES] { v[r.clone()].try_into().expect("LANES") };
        let (lw, y, z, vy, vz, a) = (lane(lws), lane(ys), lane(zs), lane(vys), lane(vzs), lane(acc));
        let wc: &mut [f32; LANES] = (&mut ws[r.clone()]).try_into().expect("LANES");
        for j in 0..LANES {
            let t = terms(lw[j], y[j], z[j], vy[j], vz[j], a[j]);
            wc[j] = t[0];
            for q in 0..6 {
                sums[q][j] += t[q];
            }
        }
    }
    for i in whole..n {
        let t = terms(lws[i], ys[i], zs[i], vys[i], vzs[i], acc[i]);
        ws[i] = t[0];
        for q in 0..6 {
            sums[q][i - whole] += t[q];
        }
    }
    let [sw, srho, srd, srd2, sl, sa] = &sums;
    let (sum_w, rho, rd, rd2, l, a) = (
        fold_lanes(sw),
        fold_lanes(srho),
        fold_lanes(srd),
        fold_lanes(srd2),
        fold_lanes(sl),
        fold_lanes(sa),
    );
    // The largest weight is exp(0) = 1 in a valid cloud, so the sum is ≥ 1.
    let rho_dot = rd / sum_w;
    Estimate {
        rho: rho / sum_w * 1e-6,
        rho_dot,
        rho_dot_sd: (rd2 / sum_w - rho_dot * rho_dot).max(0.0).sqrt(),
        angular_momentum: l / sum_w * 1e-6,
        rho_ddot: a / sum_w * 1e6,
    }
}
}

/// The sum of [`LANES`] partial sums: lane j and j + 8, then j and j + 4, in f32 (a
/// vector addition each), the last four in order in f64.
#[inline(always)]
fn fold_lanes(l: &[f32; LANES]) -> f64 {
    let eight: [f32; 8] = std::array::from_fn(|j| l[j] + l[j + 8]);
    let four: [f32; 4] = std::array::from_fn(|j| eight[j] + eight[j + 4]);
    four.iter().fold(0.0f64, |s, &x| s + f64::from(x))
}

/// (Σ f(v), Σ f(v)²), each in [`LANES`] partial sums added as [`fold_lanes`] does.
#[inline(always)]
fn sum_and_sum_of_squares_inline(v: &[f32], f: impl Fn(f32) -> f32) -> (f64, f64) {
    (
        fold_lanes(&lanes(v, 0.0, |a, x| a + f(x))),
        fold_lanes(&lanes(v, 0.0, |a, x| a + f(x) * f(x))),
    )
}

vectorised! {
/// (Σ w, Σ w²).
pub(super) fn sum_and_sum_of_squares(w: &[f32]) -> (f64, f64) {
    sum_and_sum_of_squares_inline(w, |x| x)
}
}

vectorised! {
/// The process noise of `span` \[µs\] (already scaled): a velocity kick of variance
/// span·2D_ρρ/m² along r̂ and span·2D_tt/m² across it, from the square roots of each
/// particle's rates `sd_r`, `sd_t` (looked up by [`advance`] at its position) and 2n
/// standard normal draws (the radial ones first).
pub(super) fn kick(p: Arrays, span: f32, sd_r: &[f32], sd_t: &[f32], normals: &[f32]) {
    let n = p.y.len();
    let (ys, zs, vys, vzs) = (&p.y[..n], &p.z[..n], &mut p.vy[..n], &mut p.vz[..n]);
    let (n_r, n_t) = (&normals[..n], &normals[n..2 * n]);
    let (sd_r, sd_t) = (&sd_r[..n], &sd_t[..n]);
    let root_span = span.sqrt();
    for i in 0..n {
        let (y, z) = (ys[i], zs[i]);
        let rho = (y * y + z * z).sqrt();
        let inv_rho = 1.0 / rho;
        // On the axis, any direction.
        let on_axis = rho <= 0.0;
        let ey = if on_axis { 1.0 } else { y * inv_rho };
        let ez = if on_axis { 0.0 } else { z * inv_rho };
        let kr = root_span * sd_r[i] * n_r[i];
        let kt = root_span * sd_t[i] * n_t[i];
        vys[i] += kr * ey - kt * ez;
        vzs[i] += kr * ez + kt * ey;
    }
}
}

vectorised! {
/// After a resampling, the kernel shrinkage of Liu & West on |ℓ| (the angular momentum
/// changes only by the slow tangential diffusion, so resampling alone would collapse it
/// onto a few values): |ℓ|ᵢ → a|ℓ|ᵢ + (1 − a)·mean + h·sd·εᵢ with a = √(1 − h²), which
/// keeps the cloud's mean and variance of |ℓ|; ε are n standard normal draws. The sign
/// of ℓ and ρ, ρ̇ are kept; particles within [`REGULARISE_MIN_RHO`] of the axis are left
/// alone. `l` is working space.
pub(super) fn regularise_angular_momentum(p: Arrays, eps: &[f32], l: &mut Vec<f32>) {
    let n = p.y.len();
    l.resize(n, 0.0);
    let (ys, zs, vys, vzs, eps, ls) = (
        &p.y[..n],
        &p.z[..n],
        &mut p.vy[..n],
        &mut p.vz[..n],
        &eps[..n],
        &mut l[..n],
    );
    for i in 0..n {
        ls[i] = ys[i] * vzs[i] - zs[i] * vys[i];
    }
    let (sum, sum_sq) = sum_and_sum_of_squares_inline(ls, f32::abs);
    let mean = sum / n as f64;
    let sd = (sum_sq / n as f64 - mean * mean).max(0.0).sqrt();
    let h = REGULARISE_L;
    let a = (1.0 - h * h).sqrt();
    let (mean, sd, h, a) = (mean as f32, sd as f32, h as f32, a as f32);
    for i in 0..n {
        let (y, z, l) = (ys[i], zs[i], ls[i]);
        let m = l.abs();
        let rho = (y * y + z * z).sqrt();
        let target = (a * m + (1.0 - a) * mean + h * sd * eps[i]).abs();
        // v_t = ℓ/ρ along t̂ = (−z, y)/ρ.
        let dvt = (target - m) * l.signum() / rho;
        let keep = rho < REGULARISE_MIN_RHO as f32;
        let (dvy, dvz) = (dvt * z / rho, dvt * y / rho);
        vys[i] -= if keep { 0.0 } else { dvy };
        vzs[i] += if keep { 0.0 } else { dvz };
    }
}
}

vectorised! {
/// The picks of systematic resampling (into `pick`, working space `cumulative`): with
/// C_j the cumulative weights and offsets u_k = (u + k)·Σw/n, k < n, slot k takes the
/// particle j with C_{j−1} ≤ u_k < C_j (the last particle where rounding leaves a slot
/// past C_{n−1}). Without a data-dependent branch: particle j's slots end at
/// N_j = ⌈C_j·n/Σw − u⌉ (clamped to 0…n), each N_j counts one at its slot, and the
/// pick of slot k is the count up to k.
pub(super) fn systematic_picks(w: &[f32], u: f32, cumulative: &mut Vec<f32>, pick: &mut Vec<u32>) {
    let n = w.len();
    cumulative.clear();
    let mut acc = 0.0;
    cumulative.extend(w.iter().map(|&x| {
        acc += x;
        acc
    }));
    let scale = n as f32 / acc;
    pick.clear();
    pick.resize(n + 1, 0);
    for &c in cumulative.iter() {
        let end = (c * scale - u).ceil().clamp(0.0, n as f32) as usize;
        pick[end] += 1;
    }
    let mut count = 0;
    for p in pick.iter_mut() {
        count += *p;
        *p = count.min(n as u32 - 1);
    }
    pick.truncate(n);
}
}
