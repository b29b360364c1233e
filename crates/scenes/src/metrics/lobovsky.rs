//! `lobovsky`: the pressure a dam break puts on the downstream wall, against the percentile
//! curves of Lobovsky et al. 2014 (see [`crate::experiments::lobovsky_sensor2`]).

use super::probes::{ProbeKind, ProbeMetrics};
use crate::experiments::{first_exceedance, lobovsky_sensor2, window_mean};
use crate::model::Scene;
use serde::{Deserialize, Serialize};

/// The scene's wall sensor read in the experiment's units: `t* = t √(g/H)`,
/// `p* = p/(ρ0 g H)` with H the initial water height.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LobovskyMetrics {
    /// The pressure probe that stands for the experiment's sensor (the scene's first).
    sensor: String,
    /// ρ0 g H (Pa).
    pressure_scale: f64,
    /// √(g/H) (1/s).
    rate: f64,
}

/// Start of the window of the mean pressure (t*), after the impact's first peak.
pub const MEAN_FROM_T_STAR: f64 = 3.5;
/// Its end (t*), before the reflected wave returns.
pub const MEAN_TO_T_STAR: f64 = 5.5;
/// `p*` whose first exceedance marks the impact.
pub const IMPACT_P_STAR: f64 = 0.2;

/// The sensor against the experiment (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LobovskyReport {
    /// The probe read.
    pub lobovsky_sensor: String,
    /// First t* with p* > 0.2 (NaN if the sensor never gets there).
    pub impact_t_star: f64,
    /// The same of the experiment's median curve.
    pub experiment_impact_t_star: f64,
    /// Mean p* over t* in [3.5, 5.5] (NaN if the run ends before).
    pub mean_p_star: f64,
    /// The same of the experiment's median curve.
    pub experiment_mean_p_star: f64,
    /// `(mean_p_star − experiment_mean_p_star) / experiment_mean_p_star`.
    pub mean_p_star_relative_error: f64,
}

impl LobovskyMetrics {
    /// The metric of `scene`, if it has a pressure probe.
    pub fn new(scene: &Scene) -> Option<Self> {
        let sensor = scene.probes.iter().find(|p| p.pressure.is_some())?;
        let depth = f64::from(scene.water.max[1] - scene.water.min[1]);
        let g = f64::from(glam::Vec3::from_array(scene.fluid.gravity).length());
        Some(Self {
            sensor: sensor.name.clone(),
            pressure_scale: f64::from(scene.fluid.rest_density) * g * depth,
            rate: (g / depth).sqrt(),
        })
    }

    /// The sensor's `(t*, p*)` curve from the probes' samples.
    pub fn p_star_curve(&self, probes: &ProbeMetrics) -> Vec<(f64, f64)> {
        let is_pressure = probes
            .probes()
            .any(|(name, kind)| name == self.sensor && matches!(kind, ProbeKind::Pressure { .. }));
        if !is_pressure {
            return Vec::new();
        }
        probes
            .series(&self.sensor)
            .unwrap_or_default()
            .into_iter()
            .map(|(t, p)| (t * self.rate, p / self.pressure_scale))
            .collect()
    }

    /// The report, from the run's probes.
    pub fn report(&self, probes: Option<&ProbeMetrics>) -> LobovskyReport {
        let curve = probes.map(|p| self.p_star_curve(p)).unwrap_or_default();
        let median: Vec<(f64, f64)> = lobovsky_sensor2()
            .iter()
            .map(|b| (b.t_star, b.median))
            .collect();
        let experiment_mean =
            window_mean(&median, MEAN_FROM_T_STAR, MEAN_TO_T_STAR).unwrap_or(f64::NAN);
        let mean = window_mean(&curve, MEAN_FROM_T_STAR, MEAN_TO_T_STAR).unwrap_or(f64::NAN);
        LobovskyReport {
            lobovsky_sensor: self.sensor.clone(),
            impact_t_star: first_exceedance(&curve, IMPACT_P_STAR).unwrap_or(f64::NAN),
            experiment_impact_t_star: first_exceedance(&median, IMPACT_P_STAR).unwrap_or(f64::NAN),
            mean_p_star: mean,
            experiment_mean_p_star: experiment_mean,
            mean_p_star_relative_error: (mean - experiment_mean) / experiment_mean,
        }
    }
}
