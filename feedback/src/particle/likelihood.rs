//! The detector's exact likelihood of one sample (the noncentral χ² of the module
//! documentation of [`super`]) and the exponential of the weights: exact in f64 for the
//! tables and the tests, from an f32 table in the filter's passes.

use std::sync::OnceLock;

/// Entries of the ln I₀ table (a power of two: lookups mask their index); it reaches
/// x = 256 − 1/32, beyond it the asymptotic series.
const LN_I0_ENTRIES: usize = 8192;
/// Points per unit of x in the ln I₀ table.
const LN_I0_PER_UNIT: f32 = 32.0;

/// The ln I₀ table: ln I₀(x) − x at x = j / [`LN_I0_PER_UNIT`], each value with its
/// increment to the next (both computed in f64 and rounded once).
pub(super) type LnI0Table = [[f32; 2]; LN_I0_ENTRIES];

/// The ln I₀ table, built once.
pub(super) fn ln_i0_table() -> &'static LnI0Table {
    static T: OnceLock<Box<LnI0Table>> = OnceLock::new();
    T.get_or_init(|| {
        let v = |j: usize| ln_i0_minus_x(j as f64 / f64::from(LN_I0_PER_UNIT));
        let rows: Vec<[f32; 2]> = (0..LN_I0_ENTRIES)
            .map(|j| [v(j) as f32, (v(j + 1) - v(j)) as f32])
            .collect();
        rows.try_into().expect("LN_I0_ENTRIES rows")
    })
}

/// ln I₀(x) − x for x ≥ 0: the power series up to x = 50 (its largest term ≈ e^x / √x, no
/// overflow), the asymptotic series beyond (its first omitted term < 1e-12 there).
pub fn ln_i0_minus_x(x: f64) -> f64 {
    if x <= 50.0 {
        let q = x * x / 4.0;
        let (mut term, mut sum, mut j) = (1.0f64, 1.0f64, 1.0f64);
        while term > 1e-17 * sum {
            term *= q / (j * j);
            sum += term;
            j += 1.0;
        }
        sum.ln() - x
    } else {
        let r = 1.0 / (8.0 * x);
        // I₀(x) ≈ e^x / √(2πx) · Σ_j ((2j − 1)!!)² r^j / j!.
        let series = 1.0
            + r * (1.0
                + r * (4.5 + r * (37.5 + r * (459.375 + r * (7441.875 + r * 150_077.812_5)))));
        series.ln() - 0.5 * (2.0 * std::f64::consts::PI * x).ln()
    }
}

/// c = √(8k(2kt + 1)) of a detected sample `t` \[photons\] with k = κηΔt, so that
/// x = c√T in [`ln_likelihood`]. w = |I|² ≥ 0 makes 2kt + 1 ≥ 0 for a real detector; a
/// value below is taken as w = 0.
#[inline(always)]
pub(super) fn likelihood_scale(t: f64, k: f64) -> f64 {
    (8.0 * k * (2.0 * k * t + 1.0).max(0.0)).sqrt()
}

/// ln p(t | T) of one detected sample `t` at true transmission `transmission` \[photons\],
/// k = κηΔt, up to a term in t alone (the module's documentation): what the filter's
/// weights use, here with ln I₀ computed rather than from the table.
pub fn ln_likelihood(t: f64, transmission: f64, k: f64) -> f64 {
    let st = transmission.max(0.0).sqrt();
    let x = likelihood_scale(t, k) * st;
    -2.0 * k * st * st + x + ln_i0_minus_x(x)
}

/// Whether every x ≤ `x_max` falls inside the ln I₀ table (then the branch-free
/// [`ln_i0_minus_x_table`] serves the whole cloud).
#[inline(always)]
pub(super) fn table_covers(tab: &LnI0Table, x_max: f32) -> bool {
    x_max * LN_I0_PER_UNIT < (tab.len() - 2) as f32
}

#[cfg(test)]
/// ln I₀(x) − x from the table, for 0 ≤ x inside it ([`table_covers`]; beyond, the last
/// entry's line): [`ln_i0_entry`] of [`ln_i0_locate`].
#[inline(always)]
pub(super) fn ln_i0_minus_x_table(tab: &LnI0Table, x: f32) -> f32 {
    let (i, f) = ln_i0_locate(tab, x);
    ln_i0_entry(tab, i, f)
}

/// The table entry of x ≥ 0 and the fraction of the way to the next: the arithmetic
/// half of a lookup, without a branch, so that loops over particles vectorise.
#[inline(always)]
pub(super) fn ln_i0_locate(tab: &LnI0Table, x: f32) -> (u32, f32) {
    super::grid::split((x * LN_I0_PER_UNIT).clamp(0.0, (tab.len() - 1) as f32))
}

/// The table's line at entry `i` (modulo the table, which [`ln_i0_locate`]'s indices
/// are inside: a mask, not a bounds check), fraction `f` of the way to the next.
#[inline(always)]
#[cfg(test)]
pub(super) fn ln_i0_entry(tab: &LnI0Table, i: u32, f: f32) -> f32 {
    const { assert!(LN_I0_ENTRIES.is_power_of_two()) };
    let [v, d] = tab[i as usize & (LN_I0_ENTRIES - 1)];
    v + f * d
}

/// ln I₀(x) − x from the table where it reaches, computed beyond (x ≥ 0).
#[inline(always)]
pub(super) fn ln_i0_minus_x_fast(tab: &LnI0Table, x: f32) -> f32 {
    let u = x * LN_I0_PER_UNIT;
    let i = u as usize;
    match tab.get(i) {
        Some(&[v, d]) => v + (u - i as f32) * d,
        None => ln_i0_minus_x(f64::from(x)) as f32,
    }
}

/// e^x for the weights, −87 ≤ x ≤ 88 (0 below): 2ⁿ·e^r with n = round(x/ln 2) and
/// |r| ≤ ln 2 / 2, e^r by its Taylor polynomial of degree 7 (truncation < 1e-8 relative,
/// with f32 rounding < 5e-7, against the 1e-6 the weights need). The rounding and 2ⁿ are
/// bit operations on x/ln 2 + 1.5·2²³ (baseline x86-64 has no rounding instruction, and
/// `as` casts saturate), and x < −87 (where 2ⁿ would leave the normal numbers) is a
/// select, not a branch: the loops over particles vectorise.
#[inline(always)]
pub fn exp_weight(x: f32) -> f32 {
    // ln 2 in two parts, the first with 11 significant bits (n·LN2_HI is exact).
    const LN2_HI: f32 = 355.0 / 512.0;
    const LN2_LO: f32 = -2.121_944_4e-4;
    const SHIFT: f32 = 12_582_912.0; // 1.5·2²³
                                     // Clamped first so that 2ⁿ below is a normal number in every lane.
    let xc = x.max(-87.0);
    let shifted = xc * std::f32::consts::LOG2_E + SHIFT;
    let n = shifted - SHIFT;
    // The low bits of `shifted` are n in two's complement.
    let n_int = shifted.to_bits().wrapping_sub(SHIFT.to_bits()) as i32;
    let r = (xc - n * LN2_HI) - n * LN2_LO;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0
                    + r * (1.0 / 24.0
                        + r * (1.0 / 120.0 + r * (1.0 / 720.0 + r * (1.0 / 5040.0)))))));
    let e = p * f32::from_bits(((n_int + 127) as u32) << 23);
    if x < -87.0 {
        0.0
    } else {
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_likelihood_is_scipys_noncentral_chi2() {
        // scipy.stats.ncx2.logpdf(w, 2, 4kT₁) − ncx2.logpdf(w, 2, 4kT₂) with
        // w = 2(2kt + 1), k = 26.77: the detector's |I|² in units of its noise.
        let k = 26.77;
        for (t, t1, t2, want) in [
            (0.1, 0.1, 0.05, 0.561_379_389_520_832_6),
            (0.0, 0.02, 0.18, 5.040_354_329_499_65),
            (0.3, 0.15, 0.08, 2.407_132_902_607_634),
            (-0.01, 0.09, 0.01, -2.938_783_450_731_749_6),
        ] {
            let got = ln_likelihood(t, t1, k) - ln_likelihood(t, t2, k);
            assert!((got - want).abs() < 1e-9, "t = {t}: {got} vs {want}");
            // The hot loop's forms, ln I₀ from the table.
            let c = likelihood_scale(t, k);
            let tab = ln_i0_table();
            assert!(table_covers(tab, c as f32));
            // In f32, as the filter's pass computes it.
            let fast = |tt: f64, f: fn(&LnI0Table, f32) -> f32| {
                let (st, c, k) = ((tt as f32).sqrt(), c as f32, k as f32);
                let x = c * st;
                f64::from(-2.0 * k * st * st + x + f(tab, x))
            };
            for f in [ln_i0_minus_x_fast, ln_i0_minus_x_table] {
                assert!((fast(t1, f) - fast(t2, f) - want).abs() < 1e-4, "t = {t}");
            }
        }
    }

    #[test]
    fn exp_weight_is_exp_to_5e_7() {
        let mut worst = 0.0f64;
        for j in 0..=175_000 {
            let x = -87.0 + j as f32 * 0.001;
            // Against the f64 exponential of the same f32 argument.
            let (got, want) = (f64::from(exp_weight(x)), f64::from(x).exp());
            worst = worst.max((got - want).abs() / want);
        }
        assert!(worst <= 5e-7, "worst relative error {worst:e}");
        assert_eq!(exp_weight(0.0), 1.0);
        assert_eq!(exp_weight(-87.000_01), 0.0);
        assert_eq!(exp_weight(-800.0), 0.0);
        assert_eq!(exp_weight(f32::NEG_INFINITY), 0.0);
    }

    #[test]
    fn ln_i0_matches_scipy_on_both_sides_of_the_series_switch() {
        // numpy.log(scipy.special.i0e(x)) = ln I₀(x) − x.
        for (x, want) in [
            (1.0, -0.764_085_641_492_821_3),
            (10.0, -2.057_027_916_881_304_4),
            (30.0, -2.615_298_566_828_064),
            (31.0, -2.631_832_537_633_586_7),
            (50.0, -2.872_424_498_128_195_7),
            (51.0, -2.882_375_833_509_921),
            (100.0, -3.220_267_310_057_416_4),
        ] {
            assert!(
                (ln_i0_minus_x(x) - want).abs() < 1e-10,
                "{x}: {}",
                ln_i0_minus_x(x)
            );
        }
        let tab = ln_i0_table();
        for x in [0.0f32, 0.3, 2.7, 11.1, 47.0, 255.9, 300.0] {
            let exact = ln_i0_minus_x(f64::from(x));
            assert!(
                (f64::from(ln_i0_minus_x_fast(tab, x)) - exact).abs() < 2e-4,
                "{x}"
            );
        }
        for x in [0.0f32, 0.3, 2.7, 11.1, 47.0, 255.9] {
            assert_eq!(
                ln_i0_minus_x_table(tab, x),
                ln_i0_minus_x_fast(tab, x),
                "{x}"
            );
        }
    }
}
