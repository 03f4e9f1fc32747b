//! The heating of a radial oscillation at the antinode, term by term, against the paper's
//! "momentum diffusion gives a typical energy increase per radial oscillation time of
//! ΔE ~ 0.02 U0" (section VI). Prints the numbers for the report (run with
//! `--nocapture`).

use cavity_qed::{CoefficientTable, Parameters, Trap, K_B};

#[test]
fn heating_per_radial_oscillation_at_the_paper_levels() {
    let p = Parameters::default();
    // hi and exhi read on resonance, then the same levels read at the probe frequency
    // (n_res = n_probe (κ² + Δcp²)/κ²).
    let drives = [0.3, 0.6, 9.351775441380683, 18.703550882761366];
    let micro_kelvin = |e: f64| e / K_B * 1e6;
    eprintln!(
        "drive n_res | A/w0 | depth [uK] | 2pi/w_r [us] | P [us] | P/2 [us] | \
         dE/U0: dipole recoil friction total | dE [uK]: dipole recoil friction total"
    );
    for drive in drives {
        let table = CoefficientTable::new(&p, drive).unwrap();
        let trap = Trap::at_antinode(&p, &table);
        let harmonic = 1.0 / trap.radial_frequency.unwrap(); // 2π/ω_radial [s]
        for a in [0.25, 0.35] {
            let h = Trap::heating(&p, &table, a * p.waist);
            let terms = [h.dipole, h.recoil, h.friction, h.total()];
            let fraction = terms.map(|e| e / trap.depth);
            let kelvin = terms.map(micro_kelvin);
            eprintln!(
                "{drive:.4} | {a:.2} | {:.1} | {:.1} | {:.1} | {:.1} | \
                 {:.5} {:.5} {:+.5} {:.5} | {:.3} {:.3} {:+.3} {:.3}",
                micro_kelvin(trap.depth),
                harmonic * 1e6,
                h.period * 1e6,
                h.period / 2.0 * 1e6,
                fraction[0],
                fraction[1],
                fraction[2],
                fraction[3],
                kelvin[0],
                kelvin[1],
                kelvin[2],
                kelvin[3],
            );
            // Diffusion only ever heats; the period is the anharmonic one, within a
            // factor of the harmonic 2π/ω.
            assert!(h.dipole > 0.0 && h.recoil > 0.0 && h.friction.is_finite());
            assert!((0.5..2.0).contains(&(h.period / harmonic)), "{h:?}");
        }
    }
}
