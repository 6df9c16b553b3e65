//! `[scene]` of an MPM case as written (docs/interface.md "MPM runs", docs/cases.md).
//!
//! Keys fixed by the interface: `flyer_thickness`, `target_thickness`, `impact_velocity`,
//! `end_time`, `particles_per_cell`, `cell_sizes`, `cfl`. Added keys: `impact_velocities`
//! (a velocity sweep, replacing `impact_velocity`), `shape_function` (`"gimp"`, the default,
//! or `"linear"`), `viscosity_linear` and `viscosity_quadratic` (artificial bulk viscosity,
//! default 0 = off). The values are validated by [`Scene::validate`] of the MPM.

use serde::Deserialize;

use voidlab_sim::mpm::{Scene, ShapeFunction};

/// `[scene] shape_function`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum ShapeFunctionConfig {
    /// Linear hat functions.
    Linear,
    /// GIMP (the default).
    #[default]
    Gimp,
}

/// `[scene]` as written.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// Flyer thickness h_f (m).
    pub flyer_thickness: f64,
    /// Target thickness h_t (m).
    pub target_thickness: f64,
    /// Flyer velocity at impact (m/s).
    #[serde(default)]
    pub impact_velocity: Option<f64>,
    /// A velocity sweep, used instead of `impact_velocity` (m/s).
    #[serde(default)]
    pub impact_velocities: Option<Vec<f64>>,
    /// Simulated time after impact (s).
    pub end_time: f64,
    /// Particles per cell.
    pub particles_per_cell: usize,
    /// Cell sizes (m); more than one is a mesh study.
    pub cell_sizes: Vec<f64>,
    /// Courant number.
    pub cfl: f64,
    /// Shape function (default GIMP).
    #[serde(default)]
    pub shape_function: ShapeFunctionConfig,
    /// Linear artificial-viscosity coefficient c1 (default 0).
    #[serde(default)]
    pub viscosity_linear: f64,
    /// Quadratic artificial-viscosity coefficient c2 (default 0).
    #[serde(default)]
    pub viscosity_quadratic: f64,
}

impl SceneConfig {
    /// The MPM's scene (not yet validated).
    pub fn scene(&self) -> Scene {
        Scene {
            flyer_thickness: self.flyer_thickness,
            target_thickness: self.target_thickness,
            impact_velocity: self.impact_velocity,
            impact_velocities: self.impact_velocities.clone(),
            end_time: self.end_time,
            particles_per_cell: self.particles_per_cell,
            cell_sizes: self.cell_sizes.clone(),
            cfl: self.cfl,
            shape_function: match self.shape_function {
                ShapeFunctionConfig::Linear => ShapeFunction::Linear,
                ShapeFunctionConfig::Gimp => ShapeFunction::Gimp,
            },
            viscosity_linear: self.viscosity_linear,
            viscosity_quadratic: self.viscosity_quadratic,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"
        flyer_thickness = 0.005
        target_thickness = 0.01
        impact_velocity = 500
        end_time = 5e-6
        particles_per_cell = 3
        cell_sizes = [1e-3, 5e-4]
        cfl = 0.5
    "#;

    #[test]
    fn scene_config_works() {
        let s: SceneConfig = toml::from_str(TEXT).unwrap();
        let scene = s.scene();
        scene.validate().unwrap();
        assert_eq!(scene.shape_function, ShapeFunction::Gimp);
        let l: SceneConfig =
            toml::from_str(&format!("{TEXT}\nshape_function = \"linear\"")).unwrap();
        assert_eq!(l.scene().shape_function, ShapeFunction::Linear);
    }

    #[test]
    fn scene_config_handles_errors() {
        let e = toml::from_str::<SceneConfig>(&format!("{TEXT}\nflyer_speed = 3"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("flyer_speed"), "{e}");
        assert!(
            toml::from_str::<SceneConfig>(&format!("{TEXT}\nshape_function = \"cubic\"")).is_err()
        );
    }
}
