//! The RC low-pass on the transmission (paper section IV: "an RC low-pass filter on T at
//! 100 kHz", an IIR filter with a small delay, τ = 1/(2π f_c) ≈ 1.6 µs). The controller
//! runs two: the estimator's at `lowpass_cutoff` (T_f → ρ_est) and the trigger's at
//! `trigger_cutoff` (10 kHz, τ ≈ 16 µs; T_trig → the trigger test), discretised and
//! started alike.
//!
//! Discretisation: exact for an input held constant over each sample interval (the
//! zero-order-hold step-invariant form of dy/dt = (u − y)/τ):
//!
//! ```text
//! y_k = α u_k + (1 − α) y_{k−1},   α = 1 − exp(−2π f_c Δt)
//! ```
//!
//! α is computed as `-expm1(-2π f_c Δt)` (accurate when f_c Δt is small) and 1 − α as
//! `exp(-2π f_c Δt)`; the update is evaluated literally as `α*u + β*y` with β = 1 − α, the
//! same two products and one sum that `scipy.signal.lfilter` evaluates, so the two agree to
//! an ulp or so.
//!
//! Initial condition: the filter starts at rest, y₋₁ = 0. Why: before the trigger only the
//! rise of the trigger filter's output matters, and starting from 0 gives a rising
//! transient towards the empty-cavity level (≈ 0.0016 photons at exlo), which cannot cross
//! the trigger threshold; starting from the first input instead would pass that first,
//! unfiltered noisy sample straight to the trigger comparator. It is also lfilter's default, so the cross-test is
//!
//! ```python
//! alpha = -np.expm1(-2*np.pi*fc*dt)
//! y = scipy.signal.lfilter([alpha], [1.0, -np.exp(-2*np.pi*fc*dt)], T)   # zi=None: at rest
//! ```

/// First-order IIR low-pass, state = the previous output.
#[derive(Debug, Clone, PartialEq)]
pub struct RcLowPass {
    alpha: f64,
    beta: f64,
    y: f64,
}

impl RcLowPass {
    /// A filter with cut-off `cutoff` \[Hz\] sampled every `dt` \[s\], at rest (y₋₁ = 0).
    pub fn new(cutoff: f64, dt: f64) -> Self {
        let x = -2.0 * std::f64::consts::PI * cutoff * dt;
        RcLowPass {
            alpha: -x.exp_m1(),
            beta: x.exp(),
            y: 0.0,
        }
    }

    /// The gain α = 1 − exp(−2π f_c Δt) on the new sample.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// The previous output (the filter state).
    pub fn output(&self) -> f64 {
        self.y
    }

    /// Sets the filter state (the previous output), for restoring a saved state.
    pub fn set_output(&mut self, y: f64) {
        self.y = y;
    }

    /// Filters one sample and returns the new output.
    #[inline]
    pub fn push(&mut self, u: f64) -> f64 {
        self.y = self.alpha * u + self.beta * self.y;
        self.y
    }
}
