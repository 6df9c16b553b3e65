//! Piecewise-linear loading paths with per-component strain, stress or ratio control.
//!
//! ```text
//! knots t_0 < t_1 < … < t_K, n_k steps in segment k, value(t) linear between knots
//! component i:  ε_i(t) imposed | σ_i(t) imposed | σ_i = 0 (stress-free) | σ_i = factor · σ_j (ratio)
//! ```
//! Values are tensor components (ε12, σ12), converted to Mandel slots internally.

use voidlab_kernels::tensor::MANDEL_WEIGHTS;

/// Control of one tensor component along the path.
#[derive(Debug, Clone, PartialEq)]
pub enum Control {
    /// Imposed strain component, one value per knot.
    Strain(Vec<f64>),
    /// Imposed stress component (Pa), one value per knot.
    Stress(Vec<f64>),
    /// `σ_i = factor · σ_of` (a constant stress ratio).
    Ratio {
        /// Mandel slot of the reference component.
        of: usize,
        /// The ratio.
        factor: f64,
    },
}

/// A validated loading path.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadingPath {
    /// Knot times, strictly increasing.
    pub times: Vec<f64>,
    /// Steps per segment (`times.len() − 1` entries, each ≥ 1).
    pub steps: Vec<usize>,
    /// Control of the six components in Mandel slot order (11, 22, 33, 23, 13, 12).
    pub controls: [Control; 6],
}

/// What a step must satisfy in each Mandel slot at the end of the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// Mandel strain value.
    Strain(f64),
    /// Mandel stress value.
    Stress(f64),
    /// `σ_M[i] − factor · (w_i / w_of) σ_M[of] = 0` in Mandel form.
    Ratio { of: usize, factor: f64 },
}

impl LoadingPath {
    /// Total number of steps.
    pub fn total_steps(&self) -> usize {
        self.steps.iter().sum()
    }

    /// A copy with every segment's step count multiplied by `factor` (≥ 1 step per segment).
    pub fn scaled_steps(&self, factor: f64) -> Self {
        let mut p = self.clone();
        for s in &mut p.steps {
            *s = ((*s as f64 * factor).round() as usize).max(1);
        }
        p
    }

    /// The step end times, in order (the start time excluded).
    pub fn step_times(&self) -> Vec<f64> {
        self.step_times_iter().collect()
    }

    /// The end times of every step, in order, without storing them (a run's memory must not
    /// grow with its step count).
    pub fn step_times_iter(&self) -> impl Iterator<Item = f64> + '_ {
        self.steps.iter().enumerate().flat_map(move |(k, &n)| {
            let (a, b) = (self.times[k], self.times[k + 1]);
            (1..=n).map(move |i| {
                if i == n {
                    b
                } else {
                    a + (b - a) * i as f64 / n as f64
                }
            })
        })
    }

    fn interpolate(&self, values: &[f64], t: f64) -> f64 {
        let k = match self.times.iter().rposition(|&tk| tk <= t) {
            Some(k) if k + 1 < self.times.len() => k,
            Some(k) => return values[k],
            None => return values[0],
        };
        let (a, b) = (self.times[k], self.times[k + 1]);
        let u = (t - a) / (b - a);
        values[k] + u * (values[k + 1] - values[k])
    }

    /// The targets at time `t` in Mandel form.
    pub fn targets(&self, t: f64) -> [Target; 6] {
        std::array::from_fn(|i| match &self.controls[i] {
            Control::Strain(v) => Target::Strain(MANDEL_WEIGHTS[i] * self.interpolate(v, t)),
            Control::Stress(v) => Target::Stress(MANDEL_WEIGHTS[i] * self.interpolate(v, t)),
            Control::Ratio { of, factor } => Target::Ratio {
                of: *of,
                factor: factor * MANDEL_WEIGHTS[i] / MANDEL_WEIGHTS[*of],
            },
        })
    }

    /// True if every component is strain controlled (no equilibrium iterations needed).
    pub fn fully_strain_controlled(&self) -> bool {
        self.controls
            .iter()
            .all(|c| matches!(c, Control::Strain(_)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path() -> LoadingPath {
        LoadingPath {
            times: vec![0.0, 1.0, 3.0],
            steps: vec![2, 4],
            controls: [
                Control::Strain(vec![0.0, 0.1, 0.0]),
                Control::Stress(vec![0.0, 0.0, 0.0]),
                Control::Ratio { of: 0, factor: 0.5 },
                Control::Stress(vec![0.0, 0.0, 0.0]),
                Control::Stress(vec![0.0, 0.0, 0.0]),
                Control::Strain(vec![0.0, 0.01, 0.02]),
            ],
        }
    }

    #[test]
    fn targets_work() {
        let p = path();
        assert_eq!(p.total_steps(), 6);
        assert_eq!(p.step_times(), vec![0.5, 1.0, 1.5, 2.0, 2.5, 3.0]);
        let t = p.targets(2.0);
        assert_eq!(t[0], Target::Strain(0.05));
        match t[5] {
            Target::Strain(v) => assert!((v - 0.015 * std::f64::consts::SQRT_2).abs() < 1e-15),
            _ => panic!(),
        }
        assert_eq!(t[2], Target::Ratio { of: 0, factor: 0.5 });
        assert!(!p.fully_strain_controlled());
        assert_eq!(p.scaled_steps(10.0).total_steps(), 60);
    }
}
