//! One material point: the state the interfaces hand over (stress argument + STATEV), its
//! mapping onto the kernel's [`GtnState`], and one increment through the kernel's update.
//!
//! # STATEV (NSTATV ≥ 9)
//! ```text
//! 1  f      porosity                  2  ε_M   matrix equivalent plastic strain
//! 3–8 ε_p   plastic strain, order 11, 22, 33, 12, 13, 23, engineering shears γ = 2 ε
//! 9  status 0 not yet initialised, 1 active, 2 failed
//! ```
//! The kernel's state is (σ, ε_M, f, failed): σ comes from the stress argument, the rest from
//! STATEV 1, 2 and 9, so a restart needs nothing else. The plastic strain is not a kernel
//! variable (the kernel recovers it as ε − C⁻¹:σ); it is carried for output as
//!
//! ```text
//! ε_p,n+1 = ε_p,n + Δε − C⁻¹:(σ_{n+1} − σ_n)
//! ```
//! A point of status 0 starts from f = f0, ε_M = 0, ε_p = 0 (and the stress it is given).
//! Status 2 is set when the kernel declares the point failed (f* reached 0.985 f_u, f close
//! to f_F); a failed point carries no tension and no shear, stays failed, and resists
//! compression only once its opening has closed (the kernel's "after failure" rule).

use voidlab_kernels::error::MaterialError;
use voidlab_kernels::gtn::{CoalescenceLaw, Gtn, GtnState, HardeningLaw, NucleationLaw};
use voidlab_kernels::material::substep::{update_with_substeps, Substepping};
use voidlab_kernels::material::{Behaviour, Increment, Tangents};
use voidlab_kernels::tensor::{Mandel, Mandel4};

use crate::components::UMAT_3D;
use crate::input::InputError;

/// The smallest NSTATV.
pub const NSTATV: usize = 9;

/// The life stage of a point (STATEV 9).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// 0: the first call initialises the state variables.
    Uninitialised,
    /// 1: integrating.
    Active,
    /// 2: failed (no tension, no shear); stays failed.
    Failed,
}

impl Status {
    /// The STATEV code of the status.
    pub fn code(self) -> f64 {
        match self {
            Status::Uninitialised => 0.0,
            Status::Active => 1.0,
            Status::Failed => 2.0,
        }
    }

    /// The status of a STATEV code.
    ///
    /// # Errors
    /// A code other than 0, 1 or 2.
    pub fn from_code(code: f64) -> Result<Self, InputError> {
        if code == 0.0 {
            Ok(Status::Uninitialised)
        } else if code == 1.0 {
            Ok(Status::Active)
        } else if code == 2.0 {
            Ok(Status::Failed)
        } else {
            Err(InputError(format!(
                "STATEV(9) (status) = {code} is not one of 0 (not yet initialised), \
                 1 (active), 2 (failed)"
            )))
        }
    }
}

/// A material point as the interface arguments hold it, in Mandel notation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Stress σ (the STRESS argument).
    pub stress: Mandel,
    /// Porosity f (STATEV 1).
    pub porosity: f64,
    /// Matrix equivalent plastic strain ε_M (STATEV 2).
    pub matrix_plastic_strain: f64,
    /// Plastic strain ε_p (STATEV 3–8).
    pub plastic_strain: Mandel,
    /// Status (STATEV 9).
    pub status: Status,
}

impl Point {
    /// The point of a stress and a STATEV array.
    ///
    /// # Errors
    /// NSTATV below 9, a status that is not 0, 1 or 2, or (for an initialised point) a
    /// porosity outside [0, 1) or a negative or non-finite ε_M.
    pub fn read(stress: Mandel, statev: &[f64]) -> Result<Self, InputError> {
        check_nstatv(statev.len())?;
        let status = Status::from_code(statev[8])?;
        if status != Status::Uninitialised {
            if !(0.0..1.0).contains(&statev[0]) {
                return Err(InputError(format!(
                    "STATEV(1) (porosity) = {} is outside the allowed range [0, 1)",
                    statev[0]
                )));
            }
            if !(statev[1].is_finite() && statev[1] >= 0.0) {
                return Err(InputError(format!(
                    "STATEV(2) (matrix plastic strain) = {} is outside the allowed range \
                     [0, inf)",
                    statev[1]
                )));
            }
        }
        Ok(Self {
            stress,
            porosity: statev[0],
            matrix_plastic_strain: statev[1],
            plastic_strain: UMAT_3D.engineering_strain_to_mandel(&statev[2..8]),
            status,
        })
    }

    /// Writes STATEV 1–9 (the rest is left alone).
    pub fn write(&self, statev: &mut [f64]) {
        statev[0] = self.porosity;
        statev[1] = self.matrix_plastic_strain;
        UMAT_3D.engineering_strain_from_mandel(&self.plastic_strain, &mut statev[2..8]);
        statev[8] = self.status.code();
    }
}

/// Refuses fewer than 9 state variables.
///
/// # Errors
/// NSTATV below 9.
pub fn check_nstatv(nstatv: usize) -> Result<(), InputError> {
    if nstatv < NSTATV {
        return Err(InputError(format!(
            "NSTATV = {nstatv} is too small: the GTN UMAT needs at least {NSTATV} state \
             variables (*DEPVAR 9: porosity, matrix plastic strain, 6 plastic strains, status)"
        )));
    }
    Ok(())
}

/// How an increment is integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integration {
    /// One kernel update (UMAT: a failed return asks the host for a smaller increment).
    Single,
    /// The kernel's substepping on failure (VUMAT: an explicit code cannot cut its step).
    Substepped,
}

/// The end of an increment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The point at the end of the increment.
    pub point: Point,
    /// Plastic dissipation of the increment per unit volume, σ_{n+1}:Δε_p (J/m³).
    pub dissipation: f64,
    /// Elastic energy per unit volume at the end, ½ σ:C⁻¹:σ (J/m³).
    pub stored_energy: f64,
}

/// Integrates `increment` from `point` with the kernel's GTN update, writing the consistent
/// tangent `dσ_M/dε_M` into `tangent` when given.
///
/// # Errors
/// The kernel's error when its return map fails.
pub fn integrate<H, C, N>(
    gtn: &Gtn<H, C, N>,
    point: &Point,
    increment: &Increment,
    tangent: Option<&mut Mandel4>,
    integration: Integration,
) -> Result<Step, MaterialError>
where
    H: HardeningLaw,
    C: CoalescenceLaw,
    N: NucleationLaw,
{
    let start = match point.status {
        Status::Uninitialised => Point {
            porosity: gtn.parameters().porosity,
            matrix_plastic_strain: 0.0,
            plastic_strain: Mandel::zeros(),
            status: Status::Active,
            ..*point
        },
        _ => *point,
    };
    let state = GtnState {
        stress: start.stress,
        matrix_plastic_strain: start.matrix_plastic_strain,
        porosity: start.porosity,
        failed: start.status == Status::Failed,
        // the UMAT's nucleation is strain-controlled: the stress history is not used
        nucleation_stress: gtn.parameters().yield_stress,
    };
    let tangents = match tangent {
        Some(d) => Tangents::consistent(d),
        None => Tangents::NONE,
    };
    let update = match integration {
        Integration::Single => gtn.update(&state, increment, tangents)?,
        Integration::Substepped => {
            update_with_substeps(gtn, &state, increment, &Substepping::on_failure(), tangents)?.0
        }
    };
    let end = update.state;
    let elasticity = gtn.elasticity();
    let plastic_strain =
        start.plastic_strain + increment.strain - elasticity.strain(&(end.stress - start.stress));
    Ok(Step {
        point: Point {
            stress: end.stress,
            porosity: end.porosity,
            matrix_plastic_strain: end.matrix_plastic_strain,
            plastic_strain,
            status: if end.failed {
                Status::Failed
            } else {
                Status::Active
            },
        },
        dissipation: update.plastic_dissipation,
        stored_energy: gtn.stored_energy(&end),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_works() {
        for s in [Status::Uninitialised, Status::Active, Status::Failed] {
            assert_eq!(Status::from_code(s.code()).unwrap(), s);
        }
        assert!(Status::from_code(3.0).unwrap_err().0.contains("STATEV(9)"));
        assert!(Status::from_code(f64::NAN).is_err());
    }

    #[test]
    fn point_read_write_works() {
        let statev = [0.02, 0.1, 1e-3, -5e-4, -5e-4, 2e-3, 0.0, 4e-3, 1.0, 7.0];
        let p = Point::read(Mandel::zeros(), &statev).unwrap();
        assert_eq!(p.status, Status::Active);
        // γ12 = 2e-3 is ε12 = 1e-3, Mandel slot 5 holds √2 ε12
        assert!((p.plastic_strain[5] - 2f64.sqrt() * 1e-3).abs() < 1e-18);
        let mut out = [0.0; 10];
        out[9] = 7.0;
        p.write(&mut out);
        for (a, b) in out.iter().zip(&statev) {
            assert!((a - b).abs() < 1e-18);
        }
    }

    #[test]
    fn point_read_handles_errors() {
        let z = Mandel::zeros();
        assert!(Point::read(z, &[0.0; 8])
            .unwrap_err()
            .0
            .contains("NSTATV = 8"));
        let mut s = [0.0; 9];
        s[8] = 1.0;
        s[0] = 1.0;
        assert!(Point::read(z, &s).unwrap_err().0.contains("STATEV(1)"));
        s[0] = 0.01;
        s[1] = -1.0;
        assert!(Point::read(z, &s).unwrap_err().0.contains("STATEV(2)"));
        // an uninitialised point is not checked: its variables are set by the first call
        s[8] = 0.0;
        assert!(Point::read(z, &s).is_ok());
    }
}
