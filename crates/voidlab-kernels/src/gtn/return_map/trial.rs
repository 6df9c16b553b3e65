//! The input and the result of one return: the elastic trial state and the plastic state.

/// The elastic trial state of a step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Trial {
    /// σ_m,tr.
    pub sm: f64,
    /// q_tr.
    pub q: f64,
    /// ε_M,n.
    pub em: f64,
    /// f_n.
    pub f: f64,
    /// Σ*_n, the history maximum of σ_y + σ_m (stress-controlled nucleation only).
    pub sigma_max: f64,
    /// e^{±x} at x = 3 q2 σ_m,tr/(2σ_y,n), where the elastic test evaluated them.
    pub exp_pair: Option<ExpPair>,
}

/// e^x and e^{−x} at one x: the return map steps e^{±x} from them along its iterates.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ExpPair {
    /// x.
    pub x: f64,
    /// e^x.
    pub exp_x: f64,
    /// e^{−x}.
    pub exp_minus_x: f64,
}

/// A converged plastic return.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Plastic {
    /// Δε_v.
    pub dev: f64,
    /// Δε_q.
    pub deq: f64,
    /// ε_M,n+1.
    pub em: f64,
    /// f_n+1.
    pub f: f64,
    /// σ_m,n+1.
    pub sm: f64,
    /// q_n+1.
    pub q: f64,
    /// σ_y(ε_M,n+1).
    pub sy: f64,
    /// f*(f_n+1).
    pub fs: f64,
    /// κ = df*/df at f_n+1.
    pub kappa: f64,
    /// Whether nucleation acted in this step (tensile steps only).
    pub nucleating: bool,
    /// Stress-controlled nucleation rate B(Σ_{n+1}) when Σ_{n+1} is the new history maximum
    /// (the rate the continuum tangent continues with), else 0.
    pub stress_rate: f64,
    /// `[[dΔε_v/dσ_m,tr, dΔε_v/dq_tr], [dΔε_q/dσ_m,tr, dΔε_q/dq_tr]]` (theory A.6), if requested.
    pub sensitivity: Option<[[f64; 2]; 2]>,
}

/// Result of the return map.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Return {
    /// A converged plastic state.
    Plastic(Plastic),
    /// The step drives f* beyond 0.985 f_u (or σ_y to zero): the point fails.
    Failed {
        /// ε_M reached when the failure was detected.
        em: f64,
    },
}
