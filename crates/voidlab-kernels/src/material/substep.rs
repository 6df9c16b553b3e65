//! Substepping: one constitutive increment integrated in adaptive pieces.
//!
//! The explicit MPM hands a kernel whatever strain increment its time step gives, and behind
//! a shock that can be too large for one implicit return (docs/notes/gtn.md). The point driver
//! chooses its steps, and may ask for the same control (`[solver] max_porosity_growth`).
//! Both use [`update_with_substeps`], directly or through the [`Substepped`] wrapper, so the
//! same material is integrated the same way by both drivers.

use crate::elasticity::IsotropicElasticity;
use crate::error::MaterialError;
use crate::material::{
    variable_index, AsIncrement, Behaviour, DissipationChannel, Increment, TangentStore, Tangents,
    Update,
};
use crate::tensor::Mandel;

/// When an increment is split.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Substepping {
    /// The largest growth factor of the porosity in one piece (∞: no bound).
    pub max_porosity_growth: f64,
    /// The index of the behaviour's `porosity` variable, if it has one.
    pub porosity: Option<usize>,
}

impl Substepping {
    /// The control the MPM uses: split on kernel non-convergence, on negative dissipation and
    /// when the porosity grows by more than [`MAX_POROSITY_GROWTH`] in a piece.
    pub fn bounded_growth<B: Behaviour>(behaviour: &B, max_porosity_growth: f64) -> Self {
        Self {
            max_porosity_growth,
            porosity: variable_index(behaviour, "porosity"),
        }
    }

    /// Split only on kernel non-convergence and negative dissipation.
    pub fn on_failure() -> Self {
        Self {
            max_porosity_growth: f64::INFINITY,
            porosity: None,
        }
    }
}

/// Deepest halving of a strain increment in [`update_with_substeps`] (a piece is at least
/// 2⁻¹⁰ of the increment).
pub const MAX_SUBSTEP_DEPTH: u32 = 10;

/// Largest growth factor of the porosity f_{k+1}/f_k accepted in one piece of an increment.
///
/// ```text
/// tiny f, one implicit piece:  f_{k+1} = f_k/(1 − c),   continuum:  f_{k+1} = f_k e^c,
/// c = (3/2) q1 q2 sinh(x) σ_y Δε_q/q,   f_{k+1}/f_k ≤ 1.1  ⇔  c ≤ 0.091  (ln-growth error ≤ 5 %)
/// ```
/// Why: behind the compaction wave the voids are nearly closed (f ~ 1e-35) and regrow in the
/// tensile pulse at a rate ∝ sinh x, i.e. e-fold within a few 10⁻⁴ of strain. One explicit
/// step then has c ≫ 1, where the implicit growth has no root near f_k and the return map's
/// only root is far away on the relaxed branch (docs/notes/gtn.md, "Tiny porosity in tension").
/// The bound keeps every piece on the branch that starts at f_k. Unlike a kernel error it is
/// an accuracy control: at [`MAX_SUBSTEP_DEPTH`] the piece is accepted as it is.
pub const MAX_POROSITY_GROWTH: f64 = 1.1;

/// Integrates `Δε` with the behaviour in pieces of 2^−d of it, refining d when the kernel's
/// local Newton solve does not converge or has no solution, when an update violates the
/// second law (`σ:Δε_p < −1e-9 σ_scale |Δε|`, a wrong root of the return map), or when the
/// porosity grows by more than [`MAX_POROSITY_GROWTH`] in a piece; returns the update and the
/// pieces used.
///
/// ```text
/// Δε = Σ_k Δε/2^{d_k}   (d_k = 0 … 10),   dissipation summed over the pieces
/// growth refused at f_{k+1}/f_k = r:  c = 1 − 1/r,  d += ⌈log2(c/(1 − 1/1.1))⌉
/// piece accepted with 2c ≤ 1 − 1/1.1 (or no growth):  d −= 1 where the pieces realign
/// ```
/// Why: behind the impact shock the strain increment of one explicit step can be several
/// 10⁻³ on a point whose voids have just closed (f ~ 1e-7), where a return map may stall;
/// cutting the increment is the standard remedy (MFront's substepping) and does not change
/// the converged answer. The regrowth of nearly closed voids needs hundreds of pieces, so the
/// piece size is adapted as the increment is crossed (each refused size is tried once, not
/// once per piece). Any other kernel error, or a failure at the finest piece, is returned.
pub fn update_with_substeps<B: Behaviour>(
    behaviour: &B,
    state: &B::State,
    increment: &Increment,
    substepping: &Substepping,
    mut tangents: Tangents<'_>,
) -> Result<(Update<B::State>, usize), MaterialError> {
    let strain_increment = &increment.strain;
    // Second law: σ_{n+1}:Δε_p ≥ 0 up to round-off of the stress work of the increment.
    let dissipation_tolerance = 1e-9 * behaviour.stress_scale() * strain_increment.norm();
    let request = tangents.request();
    let mut store = TangentStore::default();
    let check = Check {
        substepping,
        dissipation_tolerance,
    };
    // The common case: one piece, no clone of the state, the caller's tangents directly.
    let mut depth = match check.piece(behaviour, state, increment, 0, tangents.reborrow())? {
        Piece::Accepted(u, _) => return Ok((u, 1)),
        Piece::Refused(_, halvings) => halvings,
    };
    // position in the increment, in units of its finest piece
    let end = 1u64 << MAX_SUBSTEP_DEPTH;
    let mut position = 0u64;
    let mut total = Update::elastic(state.clone());
    let mut pieces = 0;
    while position < end {
        let split = f64::from(1u32 << depth);
        let piece = Increment::new(
            strain_increment / split,
            increment.time + increment.dt * (position as f64 / end as f64),
            increment.dt / split,
        );
        // the tangents of the last piece are the step's (exact for the continuum tangent at
        // the end of the step; an approximation of the consistent one)
        match check.piece(behaviour, &total.state, &piece, depth, store.slots(request))? {
            Piece::Accepted(u, coarsen) => {
                total.add_dissipation(&u);
                total.state = u.state;
                pieces += 1;
                position += 1 << (MAX_SUBSTEP_DEPTH - depth);
                if coarsen
                    && depth > 1
                    && position.is_multiple_of(1 << (MAX_SUBSTEP_DEPTH - depth + 1))
                {
                    depth -= 1;
                }
            }
            Piece::Refused(error, _) if depth == MAX_SUBSTEP_DEPTH => return Err(error),
            Piece::Refused(_, halvings) => depth = (depth + halvings).min(MAX_SUBSTEP_DEPTH),
        }
    }
    store.copy_to(&mut tangents);
    Ok((total, pieces))
}

/// Outcome of one piece of [`update_with_substeps`].
enum Piece<S> {
    /// Accepted; `true` if a piece twice as large would likely have been accepted too.
    Accepted(Update<S>, bool),
    /// Refused, with the reason and the halvings the next try needs.
    Refused(MaterialError, u32),
}

/// What decides whether a piece is accepted.
struct Check<'a> {
    substepping: &'a Substepping,
    dissipation_tolerance: f64,
}

impl Check<'_> {
    /// Integrates one piece at depth `depth` and decides whether it is accepted.
    fn piece<B: Behaviour>(
        &self,
        behaviour: &B,
        state: &B::State,
        increment: &Increment,
        depth: u32,
        tangents: Tangents<'_>,
    ) -> Result<Piece<B::State>, MaterialError> {
        let bound = 1.0 - 1.0 / self.substepping.max_porosity_growth;
        match behaviour.update(state, increment, tangents) {
            Ok(u) if u.plastic_dissipation < -self.dissipation_tolerance => Ok(Piece::Refused(
                MaterialError::NotConverged {
                    solver: "substep acceptance of the update (negative plastic dissipation)",
                    iterations: 1 << depth,
                    residual: u.plastic_dissipation,
                },
                1,
            )),
            Ok(u) => {
                let Some(index) = self.substepping.porosity else {
                    return Ok(Piece::Accepted(u, true));
                };
                let (f, grown) = (
                    behaviour.variable(state, index),
                    behaviour.variable(&u.state, index),
                );
                // growth from f = 0 is nucleation, which the bound does not limit
                if f == 0.0 || grown <= f {
                    return Ok(Piece::Accepted(u, true));
                }
                // f_{k+1}/f_k = 1/(1 − c) on the branch from f_k: c/N per piece meets the bound
                let c = 1.0 - f / grown;
                if depth == MAX_SUBSTEP_DEPTH || c <= bound {
                    return Ok(Piece::Accepted(u, 2.0 * c <= bound));
                }
                let halvings = ((c / bound).log2().ceil() as u32).max(1);
                Ok(Piece::Refused(
                    MaterialError::NotConverged {
                        solver: "substep porosity growth bound",
                        iterations: 1 << depth,
                        residual: grown / f,
                    },
                    halvings,
                ))
            }
            Err(e @ (MaterialError::NotConverged { .. } | MaterialError::NoSolution { .. })) => {
                Ok(Piece::Refused(e, 1))
            }
            Err(e) => Err(e),
        }
    }
}

/// A behaviour whose every update goes through [`update_with_substeps`].
#[derive(Debug, Clone)]
pub struct Substepped<B> {
    /// The behaviour integrated in pieces.
    pub inner: B,
    /// When an increment is split.
    pub substepping: Substepping,
}

impl<B: Behaviour> Substepped<B> {
    /// Wraps `inner` with the porosity-growth bound `max_porosity_growth`.
    pub fn new(inner: B, max_porosity_growth: f64) -> Self {
        let substepping = Substepping::bounded_growth(&inner, max_porosity_growth);
        Self { inner, substepping }
    }
}

impl<B: Behaviour> Behaviour for Substepped<B> {
    type State = B::State;

    fn elasticity(&self) -> &IsotropicElasticity {
        self.inner.elasticity()
    }

    fn stress_scale(&self) -> f64 {
        self.inner.stress_scale()
    }

    fn initial_state(&self) -> B::State {
        self.inner.initial_state()
    }

    fn update(
        &self,
        state: &B::State,
        increment: &impl AsIncrement,
        tangents: Tangents<'_>,
    ) -> Result<Update<B::State>, MaterialError> {
        update_with_substeps(
            &self.inner,
            state,
            &increment.as_increment(),
            &self.substepping,
            tangents,
        )
        .map(|(u, _)| u)
    }

    fn stress(&self, state: &B::State) -> Mandel {
        self.inner.stress(state)
    }

    fn variables(&self) -> Vec<String> {
        self.inner.variables()
    }

    fn variable_count(&self) -> usize {
        self.inner.variable_count()
    }

    fn variable(&self, state: &B::State, index: usize) -> f64 {
        self.inner.variable(state, index)
    }

    fn dissipation_channels(&self) -> &'static [DissipationChannel] {
        self.inner.dissipation_channels()
    }

    fn failed(&self, state: &B::State) -> bool {
        self.inner.failed(state)
    }

    fn failure(&self, state: &B::State) -> Option<&'static str> {
        self.inner.failure(state)
    }

    fn stored_energy(&self, state: &B::State) -> f64 {
        self.inner.stored_energy(state)
    }

    fn spall_wave_speed(&self, density: f64) -> f64 {
        self.inner.spall_wave_speed(density)
    }

    fn set_effective_length(&mut self, length: f64) {
        self.inner.set_effective_length(length);
    }

    fn effects(&self) -> Vec<&'static str> {
        let mut e = self.inner.effects();
        e.push("substepping");
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elastic::Elastic;
    use approx::assert_relative_eq;

    /// The MPM's substepping of one strain increment.
    fn substep<B: Behaviour>(
        b: &B,
        state: &B::State,
        de: &Mandel,
    ) -> Result<(Update<B::State>, usize), MaterialError> {
        let s = Substepping::bounded_growth(b, MAX_POROSITY_GROWTH);
        update_with_substeps(b, state, &de.as_increment(), &s, Tangents::NONE)
    }

    /// Elastic in σ11 only, refusing increments larger than `limit` (as a stalled Newton
    /// solve would), optionally reporting a negative dissipation.
    #[derive(Debug, Clone)]
    struct Picky {
        elastic: Elastic,
        limit: f64,
        dissipation: f64,
    }

    impl Behaviour for Picky {
        type State = Mandel;
        fn elasticity(&self) -> &IsotropicElasticity {
            &self.elastic.elasticity
        }
        fn stress_scale(&self) -> f64 {
            1e8
        }
        fn initial_state(&self) -> Mandel {
            Mandel::zeros()
        }
        fn update(
            &self,
            state: &Mandel,
            increment: &impl AsIncrement,
            tangents: Tangents<'_>,
        ) -> Result<Update<Mandel>, MaterialError> {
            let de = &increment.as_increment().strain;
            if de.norm() > self.limit {
                return Err(MaterialError::NotConverged {
                    solver: "picky",
                    iterations: 1,
                    residual: 1.0,
                });
            }
            let mut u = self.elastic.update(state, de, tangents)?;
            u.plastic_dissipation = self.dissipation * de.norm();
            Ok(u)
        }
        fn stress(&self, state: &Mandel) -> Mandel {
            *state
        }
    }

    #[test]
    fn update_with_substeps_works() {
        let elastic = Elastic::new(IsotropicElasticity::new(207e9, 0.3).unwrap());
        let b = Picky {
            elastic,
            limit: 1e-3,
            dissipation: 1e6,
        };
        let mut de = Mandel::zeros();
        de[0] = 3.5e-3;
        let (u, pieces) = substep(&b, &Mandel::zeros(), &de).unwrap();
        assert_eq!(pieces, 4);
        assert_relative_eq!(
            u.state[0],
            elastic.elasticity.p_wave() * 3.5e-3,
            max_relative = 1e-12
        );
        assert_relative_eq!(u.plastic_dissipation, 1e6 * 3.5e-3, max_relative = 1e-12);
        let (_, one) = substep(&elastic, &Mandel::zeros(), &de).unwrap();
        assert_eq!(one, 1);
    }

    #[test]
    fn update_with_substeps_handles_errors() {
        let elastic = Elastic::new(IsotropicElasticity::new(207e9, 0.3).unwrap());
        let mut de = Mandel::zeros();
        de[0] = 1e-2;
        // Still too large after 1024 pieces: the kernel's error is returned.
        let b = Picky {
            elastic,
            limit: 1e-6,
            dissipation: 0.0,
        };
        assert!(matches!(
            substep(&b, &Mandel::zeros(), &de),
            Err(MaterialError::NotConverged {
                solver: "picky",
                ..
            })
        ));
        // A negative dissipation (second-law violation) is never accepted.
        let b = Picky {
            elastic,
            limit: 1.0,
            dissipation: -1e6,
        };
        let e = substep(&b, &Mandel::zeros(), &de).unwrap_err();
        assert!(
            e.to_string().contains("negative plastic dissipation"),
            "{e}"
        );
        // Non-convergence is the only error that triggers substepping.
        de[0] = f64::NAN;
        assert!(matches!(
            substep(&elastic, &Mandel::zeros(), &de),
            Err(MaterialError::NonFinite(_))
        ));
    }

    /// Voids that grow as backward Euler does for tiny f: f_{n+1} = f_n/(1 − k|Δε|).
    struct Voids {
        elastic: Elastic,
        rate: f64,
    }

    impl Behaviour for Voids {
        type State = (Mandel, f64);
        fn elasticity(&self) -> &IsotropicElasticity {
            &self.elastic.elasticity
        }
        fn stress_scale(&self) -> f64 {
            1e8
        }
        fn initial_state(&self) -> (Mandel, f64) {
            (Mandel::zeros(), 0.0)
        }
        fn update(
            &self,
            state: &(Mandel, f64),
            increment: &impl AsIncrement,
            tangents: Tangents<'_>,
        ) -> Result<Update<(Mandel, f64)>, MaterialError> {
            let de = &increment.as_increment().strain;
            let c = self.rate * de.norm();
            // past the fold a far root: the voids jump to 0.5
            let f = if c < 1.0 { state.1 / (1.0 - c) } else { 0.5 };
            let u = self.elastic.update(&state.0, de, tangents)?;
            Ok(Update::elastic((u.state, f)))
        }
        fn stress(&self, state: &(Mandel, f64)) -> Mandel {
            state.0
        }
        fn variables(&self) -> Vec<String> {
            vec!["porosity".into()]
        }
        fn variable(&self, state: &(Mandel, f64), _: usize) -> f64 {
            state.1
        }
    }

    #[test]
    fn porosity_growth_bound_works() {
        // c = 3 in one increment: e^3 = 20.1 in the continuum, no root near f_n in one piece
        let b = Voids {
            elastic: Elastic::new(IsotropicElasticity::new(207e9, 0.3).unwrap()),
            rate: 300.0,
        };
        let mut de = Mandel::zeros();
        de[0] = 1e-2;
        let f0 = 1e-30;
        let (u, pieces) = substep(&b, &(Mandel::zeros(), f0), &de).unwrap();
        // every piece grows f by at most 1.1: c/N ≤ 1 − 1/1.1
        let c = 3.0;
        assert!(
            pieces as f64 >= c / (1.0 - 1.0 / MAX_POROSITY_GROWTH),
            "{pieces}"
        );
        // and the product of the pieces is backward Euler's at that N, within 5 % of e^c
        let n = pieces as f64;
        assert_relative_eq!(u.state.1, f0 / (1.0 - c / n).powf(n), max_relative = 1e-12);
        assert_relative_eq!(u.state.1 / f0, c.exp(), max_relative = 0.1);
        // growth from f = 0 (nucleation) is not limited: one piece, even to the far root
        let (u, one) = substep(&b, &(Mandel::zeros(), 0.0), &de).unwrap();
        assert_eq!((u.state.1, one), (0.5, 1));
    }

    #[test]
    fn porosity_growth_bound_handles_errors() {
        // growth faster than the deepest halving can bound is accepted, not an error: the
        // bound is an accuracy control
        let b = Voids {
            elastic: Elastic::new(IsotropicElasticity::new(207e9, 0.3).unwrap()),
            rate: 1e7,
        };
        let mut de = Mandel::zeros();
        de[0] = 1e-2;
        let (u, pieces) = substep(&b, &(Mandel::zeros(), 1e-30), &de).unwrap();
        // the first piece of the finest size reaches the far root; the others keep it
        assert_eq!(u.state.1, 0.5);
        assert!(pieces > 1 && pieces < 1 << MAX_SUBSTEP_DEPTH, "{pieces}");
    }

    #[test]
    fn substepped_works() {
        // The wrapper integrates as the free function does, with the tangent of the last piece.
        let elastic = Elastic::new(IsotropicElasticity::new(207e9, 0.3).unwrap());
        let b = Substepped::new(
            Picky {
                elastic,
                limit: 1e-3,
                dissipation: 1e6,
            },
            MAX_POROSITY_GROWTH,
        );
        let mut de = Mandel::zeros();
        de[0] = 3.5e-3;
        let mut d = crate::tensor::Mandel4::zeros();
        let u = b
            .update(&Mandel::zeros(), &de, Tangents::consistent(&mut d))
            .unwrap();
        assert_relative_eq!(u.plastic_dissipation, 1e6 * 3.5e-3, max_relative = 1e-12);
        assert_eq!(d, elastic.elasticity.stiffness());
        assert!(b.effects().contains(&"substepping"));
    }
}
