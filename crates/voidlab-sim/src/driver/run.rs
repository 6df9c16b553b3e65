//! Integration of a material point along a loading path, with sub-stepping and onset location.
//!
//! Each step solves the mixed-control equilibrium ([`super::mixed`]). A step that fails is
//! halved recursively (up to `max_cuts` times); the ledger books every accepted sub-step.
//! When a probe's indicator (e.g. `det_a_ratio`) changes sign inside a step, the onset time is
//! located inside that step by the Illinois (regula falsi) method on the step fraction,
//! re-solving the step from its start state each time.

use super::ledger::EnergyLedger;
use super::mixed::{solve_step, SolverSettings, StepFailure, StepStart};
use super::path::LoadingPath;
use super::probe::{ProbeStep, StepProbe};
use std::convert::Infallible;
use std::ops::ControlFlow;
use voidlab_kernels::error::MaterialError;
use voidlab_kernels::material::{Behaviour, Increment};
use voidlab_kernels::solvers::{illinois_keeping, Bracket};
use voidlab_kernels::tensor::Mandel;

/// The relative width in step time to which an onset is located.
///
/// ```text
/// |t_onset − t_located| ≤ ONSET_TIME_TOLERANCE · (t_{n+1} − t_n)
/// ```
pub const ONSET_TIME_TOLERANCE: f64 = 1e-9;

/// The converged state at the end of one recorded step.
#[derive(Debug, Clone)]
pub struct PointRecord<S, P> {
    /// Time.
    pub time: f64,
    /// Total strain (Mandel).
    pub strain: Mandel,
    /// Stress (Mandel).
    pub stress: Mandel,
    /// The behaviour state (its variables: porosity, crack opening, STATEV, …).
    pub state: S,
    /// Energies up to this time.
    pub ledger: EnergyLedger,
    /// The probe's sample (e.g. the localization result).
    pub sample: P,
    /// The point carries no stress any more (failed bulk or fully separated crack).
    pub failed: bool,
    /// The behaviour's reason if the point failed as a material (the run ends here).
    pub failure: Option<&'static str>,
    /// The onset was located inside the step that ends at this record.
    pub onset_in_step: bool,
}

/// An onset located inside a step.
#[derive(Debug, Clone)]
pub struct Onset<S, P> {
    /// The record at the onset time.
    pub record: PointRecord<S, P>,
    /// Index of the step (1-based, as in the history) inside which the onset lies.
    pub step: usize,
    /// Width of the final bracket in time.
    pub time_bracket: f64,
}

/// A material failure that ended a run: the point reached its failure state (GTN: f reached
/// f_F, the voids coalesced) and carries no stress any more, so nothing after it is physics.
#[derive(Debug, Clone, PartialEq)]
pub struct FailureEvent {
    /// Step (1-based, as in the history) at whose end the point had failed.
    pub step: usize,
    /// Its time.
    pub time: f64,
    /// Total strain at failure (Mandel).
    pub strain: Mandel,
    /// The behaviour's reason.
    pub reason: &'static str,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunEnd {
    /// The path was followed to its end (or to the onset, with `stop_at_onset`).
    Completed,
    /// The material point failed; the last record is the failed state.
    MaterialFailure(FailureEvent),
    /// The observer asked the run to stop (a time limit); the last record is the last step.
    Stopped,
    /// A step did not converge after all its cuts; the last record is the last converged step.
    Incomplete(RunError),
}

/// A run, finished or not. The records themselves went to the observer as they were made;
/// the run keeps only the last one and the onset, so its memory does not grow with the steps.
#[derive(Debug, Clone)]
pub struct PointRun<S, P> {
    /// The last converged record (the initial state if no step converged).
    pub last: PointRecord<S, P>,
    /// Records handed to the observer (steps + 1).
    pub records: usize,
    /// The first onset (sign change of the probe indicator), if any.
    pub onset: Option<Onset<S, P>>,
    /// Why the run ended.
    pub end: RunEnd,
    /// Sub-steps taken beyond the requested steps (step cuts).
    pub extra_substeps: usize,
    /// Total Newton iterations.
    pub iterations: usize,
}

impl<S, P> PointRun<S, P> {
    /// The run if it did not stop on a numerical failure, else that failure.
    pub fn into_result(self) -> Result<Self, RunError> {
        match self.end {
            RunEnd::Incomplete(e) => Err(e),
            _ => Ok(self),
        }
    }

    /// The failure event, if the material failed.
    pub fn failure(&self) -> Option<&FailureEvent> {
        match &self.end {
            RunEnd::MaterialFailure(f) => Some(f),
            _ => None,
        }
    }
}

/// A step that could not be completed.
#[derive(Debug, Clone, PartialEq)]
pub struct RunError {
    /// Step (1-based) that failed.
    pub step: usize,
    /// Its end time.
    pub time: f64,
    /// Why.
    pub failure: StepFailure,
    /// How many times the step was halved before giving up.
    pub cuts: usize,
    /// The time the run had reached: the end of the last converged (sub-)step.
    pub last_converged_time: f64,
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "step {} (t = {:e}) failed after {} step cuts: {}",
            self.step, self.time, self.cuts, self.failure
        )
    }
}

impl std::error::Error for RunError {}

struct Ctx<'a, B: Behaviour, P: StepProbe<B>> {
    behaviour: &'a B,
    path: &'a LoadingPath,
    settings: &'a SolverSettings,
    probe: &'a P,
}

/// The point state carried between steps.
struct Cursor<S> {
    time: f64,
    strain: Mandel,
    state: S,
    ledger: EnergyLedger,
    /// Mean strain rate of the last sub-step, for the initial guess of the next one.
    rate: Mandel,
    /// Change of the mean rate per unit time between the last two sub-steps.
    rate_slope: Mandel,
    /// Length of the last sub-step (0 before the first).
    last_dt: f64,
}

impl<B: Behaviour, P: StepProbe<B>> Ctx<'_, B, P> {
    /// Advances `cur` to `t_end`, halving on failure. Returns the last update's probe sample.
    fn advance(
        &self,
        cur: &mut Cursor<B::State>,
        t_end: f64,
        depth: usize,
        stats: &mut (usize, usize),
    ) -> Result<P::Sample, (StepFailure, usize)> {
        let dt = t_end - cur.time;
        // Quadratic predictor: the mean rates of the last two sub-steps sit at their
        // midpoints; extrapolated to the midpoint of this one. It leaves a first residual of
        // ~2 tolerances instead of ~2,000, so a quarter of the steps of a smooth path converge
        // with the first update (10,000-step MFront case).
        let rate = cur.rate + cur.rate_slope * (0.5 * (cur.last_dt + dt));
        let guess = cur.strain + rate * dt;
        let targets = self.path.targets(t_end);
        let start = StepStart {
            state: &cur.state,
            strain: &cur.strain,
            time: cur.time,
        };
        match solve_step(
            self.behaviour,
            &start,
            &guess,
            &targets,
            dt,
            self.settings,
            P::REQUEST,
        ) {
            Ok(sol) => {
                let de = sol.strain - cur.strain;
                let stress_n = self.behaviour.stress(&cur.state);
                let stress = self.behaviour.stress(&sol.update.state);
                cur.ledger.book(
                    &stress_n,
                    &stress,
                    &de,
                    self.behaviour.stored_energy(&sol.update.state),
                    &sol.update,
                );
                stats.1 += sol.iterations;
                let step = ProbeStep {
                    start: &cur.state,
                    increment: Increment::new(de, cur.time, dt),
                };
                let sample = self
                    .probe
                    .sample(self.behaviour, &step, &sol.update, &sol.tangents);
                if dt > 0.0 {
                    let rate = de / dt;
                    cur.rate_slope = if cur.last_dt > 0.0 {
                        (rate - cur.rate) / (0.5 * (cur.last_dt + dt))
                    } else {
                        Mandel::zeros()
                    };
                    cur.rate = rate;
                    cur.last_dt = dt;
                }
                cur.time = t_end;
                cur.strain = sol.strain;
                cur.state = sol.update.state;
                Ok(sample)
            }
            // Cutting the step cannot cure bad parameters or a local snap-back.
            Err(
                failure @ StepFailure::Material(
                    MaterialError::SnapBack { .. } | MaterialError::Parameter(_),
                ),
            ) => Err((failure, depth)),
            Err(failure) if depth >= self.settings.max_cuts => Err((failure, depth)),
            Err(_) => {
                let mid = cur.time + 0.5 * dt;
                stats.0 += 1;
                self.advance(cur, mid, depth + 1, stats)?;
                self.advance(cur, t_end, depth + 1, stats)
            }
        }
    }

    fn record(
        &self,
        cur: &Cursor<B::State>,
        sample: P::Sample,
    ) -> PointRecord<B::State, P::Sample> {
        let b = self.behaviour;
        PointRecord {
            time: cur.time,
            strain: cur.strain,
            stress: b.stress(&cur.state),
            ledger: cur.ledger,
            sample,
            failed: b.failed(&cur.state),
            failure: b.failure(&cur.state),
            onset_in_step: false,
            state: cur.state.clone(),
        }
    }
}

/// A callback that sees each record of a run as soon as it is final; `Break` ends the run
/// after that record ([`RunEnd::Stopped`]).
pub type RecordObserver<'a, S, P> = dyn FnMut(&PointRecord<S, P>) -> ControlFlow<()> + 'a;

/// Integrates `behaviour` along `path`, sampling every step with `probe`, without looking at
/// the records (they are dropped as they are made; see [`run_path_observed`]).
///
/// `initial_sample` is the probe's value for the virgin state (the first history row).
pub fn run_path<B: Behaviour, P: StepProbe<B>>(
    behaviour: &B,
    path: &LoadingPath,
    settings: &SolverSettings,
    probe: &P,
    initial_sample: P::Sample,
) -> PointRun<B::State, P::Sample> {
    run_path_observed(
        behaviour,
        path,
        settings,
        probe,
        initial_sample,
        &mut |_| ControlFlow::Continue(()),
    )
}

/// [`run_path`] that hands every record to `observe` as soon as it is final, in order (the
/// initial record first), so that output is produced while the run goes on and nothing is
/// kept. The run ends early when the material fails (the failed record is the last one), when
/// a step does not converge after all its cuts, or when `observe` breaks.
pub fn run_path_observed<B: Behaviour, P: StepProbe<B>>(
    behaviour: &B,
    path: &LoadingPath,
    settings: &SolverSettings,
    probe: &P,
    initial_sample: P::Sample,
    observe: &mut RecordObserver<'_, B::State, P::Sample>,
) -> PointRun<B::State, P::Sample> {
    let ctx = Ctx {
        behaviour,
        path,
        settings,
        probe,
    };
    let mut cur = Cursor {
        time: path.times[0],
        strain: Mandel::zeros(),
        state: behaviour.initial_state(),
        ledger: EnergyLedger::default(),
        rate: Mandel::zeros(),
        rate_slope: Mandel::zeros(),
        last_dt: 0.0,
    };
    let mut last = ctx.record(&cur, initial_sample);
    let mut records = 1;
    let mut end = match observe(&last) {
        ControlFlow::Break(()) => Some(RunEnd::Stopped),
        ControlFlow::Continue(()) => None,
    };
    let mut onset = None;
    let mut stats = (0usize, 0usize);
    let mut step_times = path.step_times_iter().enumerate();
    while end.is_none() {
        let Some((k, t)) = step_times.next() else {
            break;
        };
        // The start of the step is rebuilt from its record only if an onset must be located.
        let rate_n = cur.rate;
        let sample = match ctx.advance(&mut cur, t, 0, &mut stats) {
            Ok(s) => s,
            Err((failure, cuts)) => {
                end = Some(RunEnd::Incomplete(RunError {
                    step: k + 1,
                    time: t,
                    failure,
                    cuts,
                    last_converged_time: last.time,
                }));
                break;
            }
        };
        let mut onset_in_step = false;
        if onset.is_none() {
            if let (Some(g0), Some(g1)) = (P::indicator(&last.sample), P::indicator(&sample)) {
                if g0 > 0.0 && g1 <= 0.0 {
                    let start = Cursor {
                        time: last.time,
                        strain: last.strain,
                        state: last.state.clone(),
                        ledger: last.ledger,
                        rate: rate_n,
                        rate_slope: Mandel::zeros(),
                        last_dt: 0.0,
                    };
                    onset = Some(locate_onset(&ctx, &start, t, g0, g1, k + 1, &mut stats));
                    onset_in_step = true;
                }
            }
        }
        last = ctx.record(&cur, sample);
        last.onset_in_step = onset_in_step;
        records += 1;
        let stop = observe(&last).is_break();
        if let Some(reason) = last.failure {
            end = Some(RunEnd::MaterialFailure(FailureEvent {
                step: k + 1,
                time: cur.time,
                strain: cur.strain,
                reason,
            }));
        } else if stop {
            end = Some(RunEnd::Stopped);
        } else if settings.stop_at_onset && onset.is_some() {
            break;
        }
    }
    PointRun {
        last,
        records,
        onset,
        end: end.unwrap_or(RunEnd::Completed),
        extra_substeps: stats.0,
        iterations: stats.1,
    }
}

/// Illinois regula falsi on the step fraction for the zero of the probe indicator.
fn locate_onset<B: Behaviour, P: StepProbe<B>>(
    ctx: &Ctx<'_, B, P>,
    start: &Cursor<B::State>,
    t_end: f64,
    g_start: f64,
    g_end: f64,
    step: usize,
    stats: &mut (usize, usize),
) -> Onset<B::State, P::Sample> {
    let t0 = start.time;
    let dt = t_end - t0;
    let solve_at = |t: f64, stats: &mut (usize, usize)| {
        let mut c = Cursor {
            time: start.time,
            strain: start.strain,
            state: start.state.clone(),
            ledger: start.ledger,
            rate: start.rate,
            rate_slope: start.rate_slope,
            last_dt: start.last_dt,
        };
        let s = ctx.advance(&mut c, t, 0, stats).ok()?;
        let g = P::indicator(&s)?;
        Some((c, s, g))
    };
    let mut best: Option<(Cursor<B::State>, P::Sample)> = None;
    let search = illinois_keeping(
        |t| Ok::<_, Infallible>(solve_at(t, stats).map(|(c, s, g)| (g, (c, s)))),
        Bracket {
            a: t0,
            ga: g_start,
            b: t_end,
            gb: g_end,
        },
        |r| (r.b - r.a) <= ONSET_TIME_TOLERANCE * dt,
        200,
        // no early exit on a tiny |g|: the reported bracket is the guarantee, and Illinois
        // keeps shrinking it when g sits at rounding level
        |sample, _| {
            if sample.g <= 0.0 {
                best = Some(sample.state);
            }
            ControlFlow::Continue(())
        },
    );
    let Bracket { a, b, .. } = match search {
        Ok(s) => s.bracket,
        Err(never) => match never {},
    };
    let (c, s) = match best {
        Some(x) => x,
        None => solve_at(b, stats)
            .map(|(c, s, _)| (c, s))
            .expect("the step end converged before"),
    };
    Onset {
        record: ctx.record(&c, s),
        step,
        time_bracket: b - a,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::driver::path::Control;
    use crate::driver::probe::NoProbe;
    use approx::assert_relative_eq;
    use voidlab_kernels::elastic::Elastic;
    use voidlab_kernels::elasticity::IsotropicElasticity;
    use voidlab_kernels::material::{TangentRequest, TangentStore, Update};

    fn uniaxial(steps: usize) -> LoadingPath {
        let free = || Control::Stress(vec![0.0, 0.0]);
        LoadingPath {
            times: vec![0.0, 1.0],
            steps: vec![steps],
            controls: [
                Control::Strain(vec![0.0, 2e-3]),
                free(),
                free(),
                free(),
                free(),
                free(),
            ],
        }
    }

    #[test]
    fn run_path_works() {
        let b = Elastic::new(IsotropicElasticity::new(200e9, 0.25).unwrap());
        let run = run_path(&b, &uniaxial(4), &SolverSettings::default(), &NoProbe, ());
        assert_eq!(run.records, 5);
        assert_eq!(run.end, RunEnd::Completed);
        let last = &run.last;
        assert_relative_eq!(last.stress[0], 400e6, max_relative = 1e-10);
        assert_relative_eq!(last.strain[1], -0.5e-3, max_relative = 1e-10);
        assert_relative_eq!(
            last.ledger.external_work,
            0.5 * 400e6 * 2e-3,
            max_relative = 1e-10
        );
        assert!(last.ledger.relative_residual() < 1e-10);
        assert!(run.onset.is_none());
    }

    /// A probe whose indicator is `1 − σ11/σ*`: the onset must be found at σ11 = σ*.
    struct Threshold(f64);
    impl StepProbe<Elastic> for Threshold {
        type Sample = f64;
        const REQUEST: TangentRequest = TangentRequest::NONE;
        const TRACKS_ONSET: bool = true;
        fn sample(
            &self,
            _: &Elastic,
            _: &ProbeStep<'_, Mandel>,
            u: &Update<Mandel>,
            _: &TangentStore,
        ) -> f64 {
            1.0 - u.state[0] / self.0
        }
        fn indicator(s: &f64) -> Option<f64> {
            Some(*s)
        }
    }

    #[test]
    fn run_path_observed_works() {
        let b = Elastic::new(IsotropicElasticity::new(200e9, 0.25).unwrap());
        let mut seen = Vec::new();
        let run = run_path_observed(
            &b,
            &uniaxial(4),
            &SolverSettings::default(),
            &NoProbe,
            (),
            &mut |r| {
                seen.push((r.time, r.stress[0]));
                ControlFlow::Continue(())
            },
        );
        // every record, in order, with its final values
        assert_eq!(seen.len(), 5);
        assert!(seen.windows(2).all(|w| w[0].0 < w[1].0));
        assert_eq!(*seen.last().unwrap(), (run.last.time, run.last.stress[0]));
        // an observer that breaks ends the run after that record
        let mut n = 0;
        let run = run_path_observed(
            &b,
            &uniaxial(4),
            &SolverSettings::default(),
            &NoProbe,
            (),
            &mut |_| {
                n += 1;
                if n == 3 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            },
        );
        assert_eq!((run.records, run.end), (3, RunEnd::Stopped));
    }

    #[test]
    fn locate_onset_works() {
        let b = Elastic::new(IsotropicElasticity::new(200e9, 0.25).unwrap());
        let run = run_path(
            &b,
            &uniaxial(3),
            &SolverSettings::default(),
            &Threshold(123e6),
            1.0,
        );
        let onset = run.onset.expect("onset inside step 1");
        assert_eq!(onset.step, 1);
        assert_relative_eq!(onset.record.stress[0], 123e6, max_relative = 1e-8);
        assert_relative_eq!(onset.record.time, 123e6 / 400e6, max_relative = 1e-8);
    }

    #[test]
    fn run_path_handles_errors() {
        let b = Elastic::new(IsotropicElasticity::new(200e9, 0.25).unwrap());
        let mut p = uniaxial(2);
        p.controls[0] = Control::Strain(vec![0.0, f64::INFINITY]);
        let e = run_path(
            &b,
            &p,
            &SolverSettings {
                max_cuts: 2,
                ..Default::default()
            },
            &NoProbe,
            (),
        )
        .into_result()
        .unwrap_err();
        assert_eq!(e.step, 1);
        assert_eq!(e.cuts, 2);
        assert_eq!(e.last_converged_time, 0.0);
        assert!(e.to_string().contains("step 1"));
    }
}
