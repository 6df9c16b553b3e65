//! Mixed strain/stress control of one step: Newton on the consistent tangent.
//!
//! ```text
//! unknowns: ε_{n+1}[u] for every slot u that is stress or ratio controlled
//! residual: r_u = σ_u(ε_{n+1}) − σ̂_u            (imposed stress, 0 when stress-free)
//!           r_u = σ_u − k σ_of                   (ratio control)
//! Newton:   J δε = −r,  J_uk = D_uk − k D_of,k,   D = dσ_{n+1}/dε_{n+1} (consistent tangent)
//! converged when max_u |r_u| ≤ tol · σ_scale
//! ```
//! A backtracking line search on |r| keeps the iteration stable on softening branches.

use nalgebra::Matrix6;

use super::path::Target;
use voidlab_kernels::error::MaterialError;
use voidlab_kernels::material::{Behaviour, Increment, TangentRequest, TangentStore, Update};
use voidlab_kernels::tensor::Mandel;

/// Equilibrium solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// Stress tolerance relative to the behaviour's stress scale (yield stress).
    pub tolerance: f64,
    /// Newton iterations per attempt.
    pub max_iterations: usize,
    /// How many times a step may be halved (2^max_cuts sub-steps at most).
    pub max_cuts: usize,
    /// End the run at the first located onset (onset maps need nothing after it).
    pub stop_at_onset: bool,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            max_iterations: 30,
            max_cuts: 12,
            stop_at_onset: false,
        }
    }
}

/// A converged step.
#[derive(Debug, Clone)]
pub struct StepSolution<S> {
    /// Total strain at the end of the step.
    pub strain: Mandel,
    /// The constitutive update at that strain.
    pub update: Update<S>,
    /// The tangents of that update: the consistent one when the step had unknowns or the
    /// caller asked for it, the continuum one when asked for.
    pub tangents: TangentStore,
    /// Newton iterations used.
    pub iterations: usize,
}

/// Why a step did not converge.
#[derive(Debug, Clone, PartialEq)]
pub enum StepFailure {
    /// The behaviour returned an error.
    Material(MaterialError),
    /// Newton did not reach the tolerance.
    NotConverged {
        /// Final scaled residual.
        residual: f64,
    },
    /// The tangent restricted to the unknown components is singular.
    SingularTangent,
}

impl std::fmt::Display for StepFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepFailure::Material(e) => write!(f, "{e}"),
            StepFailure::NotConverged { residual } => {
                write!(
                    f,
                    "equilibrium iterations did not converge (scaled residual {residual:.3e})"
                )
            }
            StepFailure::SingularTangent => write!(
                f,
                "the tangent of the stress-controlled components is singular"
            ),
        }
    }
}

fn residual(targets: &[Target; 6], stress: &Mandel) -> Mandel {
    Mandel::from_fn(|i, _| match targets[i] {
        Target::Strain(_) => 0.0,
        Target::Stress(v) => stress[i] - v,
        Target::Ratio { of, factor } => stress[i] - factor * stress[of],
    })
}

fn jacobian(targets: &[Target; 6], tangent: &Matrix6<f64>) -> Matrix6<f64> {
    let unknown: [bool; 6] = std::array::from_fn(|i| !matches!(targets[i], Target::Strain(_)));
    Matrix6::from_fn(|i, k| match targets[i] {
        Target::Strain(_) => f64::from(u8::from(i == k)),
        Target::Stress(_) if unknown[k] => tangent[(i, k)],
        Target::Ratio { of, factor } if unknown[k] => tangent[(i, k)] - factor * tangent[(of, k)],
        _ => 0.0,
    })
}

/// Where a step starts: the behaviour state, the total strain and the time.
#[derive(Debug, Clone, Copy)]
pub struct StepStart<'a, S> {
    /// Behaviour state at the start of the step.
    pub state: &'a S,
    /// Total strain at the start of the step.
    pub strain: &'a Mandel,
    /// Time at the start of the step.
    pub time: f64,
}

/// Solves one step of duration `dt` from `start` to the end-of-step `targets`.
///
/// `guess` is the initial total strain at the end of the step; its strain-controlled slots
/// are overwritten by the targets. The behaviour receives each trial increment with the
/// step's times. `extra` asks for tangents beyond the consistent one.
pub fn solve_step<B: Behaviour>(
    behaviour: &B,
    start: &StepStart<'_, B::State>,
    guess: &Mandel,
    targets: &[Target; 6],
    dt: f64,
    settings: &SolverSettings,
    extra: TangentRequest,
) -> Result<StepSolution<B::State>, StepFailure> {
    let (state, strain_n, time) = (start.state, start.strain, start.time);
    let mut strain = *guess;
    let mut any_unknown = false;
    for (i, t) in targets.iter().enumerate() {
        match t {
            Target::Strain(v) => strain[i] = *v,
            _ => any_unknown = true,
        }
    }
    let request = TangentRequest {
        consistent: any_unknown || extra.consistent,
        continuum: extra.continuum,
    };
    let update_with = |eps: &Mandel, request: TangentRequest, store: &mut TangentStore| {
        behaviour
            .update(
                state,
                &Increment::new(eps - strain_n, time, dt),
                store.slots(request),
            )
            .map_err(StepFailure::Material)
    };
    // Newton trials skip the consistent tangent unless the caller wants it at the end: most
    // trials converge, and a tangent is then assembled only for the few that do not.
    let trial_request = TangentRequest {
        consistent: extra.consistent,
        ..request
    };
    let mut tangents = TangentStore::default();
    let mut current = update_with(&strain, request, &mut tangents)?;
    if !any_unknown {
        return Ok(StepSolution {
            strain,
            update: current,
            tangents,
            iterations: 0,
        });
    }
    let scale = behaviour.stress_scale();
    let tol = settings.tolerance * scale;
    let mut r = residual(targets, &behaviour.stress(&current.state));
    let mut rnorm = r.amax();
    let mut trial_tangents = TangentStore::default();
    for iteration in 0..settings.max_iterations {
        if rnorm <= tol {
            return Ok(StepSolution {
                strain,
                update: current,
                tangents,
                iterations: iteration,
            });
        }
        if tangents.consistent.is_none() {
            // the same update again, now with the tangent (its state is the one we hold)
            update_with(&strain, request, &mut tangents)?;
        }
        let tangent = tangents.consistent.ok_or(StepFailure::SingularTangent)?;
        let delta = jacobian(targets, &tangent)
            .lu()
            .solve(&(-r))
            .ok_or(StepFailure::SingularTangent)?;
        if !delta.iter().all(|v| v.is_finite()) {
            return Err(StepFailure::SingularTangent);
        }
        // Backtracking: accept the first step length that reduces the residual.
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..10 {
            let trial = strain + alpha * delta;
            if let Ok(u) = update_with(&trial, trial_request, &mut trial_tangents) {
                let rt = residual(targets, &behaviour.stress(&u.state));
                if rt.amax() < rnorm || rt.amax() <= tol {
                    accepted = Some((trial, u, rt));
                    break;
                }
            }
            alpha *= 0.5;
        }
        let Some((trial, u, rt)) = accepted else {
            return Err(StepFailure::NotConverged {
                residual: rnorm / scale,
            });
        };
        strain = trial;
        current = u;
        std::mem::swap(&mut tangents, &mut trial_tangents);
        r = rt;
        rnorm = r.amax();
    }
    if rnorm <= tol {
        return Ok(StepSolution {
            strain,
            update: current,
            tangents,
            iterations: settings.max_iterations,
        });
    }
    Err(StepFailure::NotConverged {
        residual: rnorm / scale,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use voidlab_kernels::elastic::Elastic;
    use voidlab_kernels::elasticity::IsotropicElasticity;

    #[test]
    fn solve_step_uniaxial_stress_works() {
        let b = Elastic::new(IsotropicElasticity::new(200e9, 0.3).unwrap());
        let targets = [
            Target::Strain(1e-3),
            Target::Stress(0.0),
            Target::Stress(0.0),
            Target::Stress(0.0),
            Target::Stress(0.0),
            Target::Stress(0.0),
        ];
        let s = solve_step(
            &b,
            &StepStart {
                state: &b.initial_state(),
                strain: &Mandel::zeros(),
                time: 0.0,
            },
            &Mandel::zeros(),
            &targets,
            1.0,
            &SolverSettings::default(),
            TangentRequest::NONE,
        )
        .unwrap();
        assert_relative_eq!(s.update.state[0], 200e6, max_relative = 1e-12);
        assert_relative_eq!(s.strain[1], -0.3e-3, max_relative = 1e-12);
        assert!(s.iterations <= 2);
    }

    #[test]
    fn solve_step_ratio_works() {
        let b = Elastic::new(IsotropicElasticity::new(200e9, 0.3).unwrap());
        let targets = [
            Target::Strain(1e-3),
            Target::Ratio { of: 0, factor: 0.4 },
            Target::Ratio { of: 0, factor: 0.4 },
            Target::Stress(0.0),
            Target::Stress(0.0),
            Target::Stress(0.0),
        ];
        let s = solve_step(
            &b,
            &StepStart {
                state: &b.initial_state(),
                strain: &Mandel::zeros(),
                time: 0.0,
            },
            &Mandel::zeros(),
            &targets,
            1.0,
            &SolverSettings::default(),
            TangentRequest::NONE,
        )
        .unwrap();
        assert_relative_eq!(
            s.update.state[1],
            0.4 * s.update.state[0],
            max_relative = 1e-12
        );
    }

    #[test]
    fn solve_step_handles_errors() {
        let b = Elastic::new(IsotropicElasticity::new(200e9, 0.3).unwrap());
        let targets = [
            Target::Strain(f64::NAN),
            Target::Stress(0.0),
            Target::Stress(0.0),
            Target::Stress(0.0),
            Target::Stress(0.0),
            Target::Stress(0.0),
        ];
        let e = solve_step(
            &b,
            &StepStart {
                state: &b.initial_state(),
                strain: &Mandel::zeros(),
                time: 0.0,
            },
            &Mandel::zeros(),
            &targets,
            1.0,
            &SolverSettings::default(),
            TangentRequest::NONE,
        );
        assert!(matches!(e, Err(StepFailure::Material(_))));
    }
}
