//! What a run measures: one [`Metric`] per concern, each in its own file, sampled at every
//! output frame into the run's [`MetricsTable`] (`metrics.csv`) and reported once at the end
//! as typed fields of `summary.json` ([`SceneReport`]).
//!
//! Every scene has [`FluidMetrics`]; a scene with a body adds [`BodyMetrics`]; the scene kind
//! adds its own: [`DamBreakMetrics`], [`HydrostaticMetrics`], [`FallingBoxMetrics`],
//! [`JellyfishMetrics`], [`MembraneMetrics`], [`ElasticGateMetrics`] (`box-drop` needs none of
//! its own).

mod body;
mod crossings;
mod dam_break;
mod elastic_gate;
mod falling_box;
mod fluid;
mod hydrostatic;
mod jellyfish;
mod lobovsky;
mod membrane;
mod metric;
mod probes;

pub use body::{centroid_column, BodyMetrics, BodyReport, CENTROID_COLUMNS};
pub use dam_break::{DamBreakMetrics, DamBreakReport};
pub use elastic_gate::{
    measured_gate_peak, ElasticGateMetrics, ElasticGateReport, GateCrossings,
    CROSSING_CHECK_INTERVAL, GATE_SAMPLE_INTERVAL,
};
pub use falling_box::{
    free_surface_height, inside_solid, settle_time, submerged_fraction, FallingBoxMetrics,
    FallingBoxReport,
};
pub use fluid::{FluidMetrics, FluidReport};
pub use hydrostatic::{bottom_pressure, HydrostaticMetrics, HydrostaticReport};
pub use jellyfish::{BellCrossings, JellyfishMetrics, JellyfishReport};
pub use lobovsky::{
    LobovskyMetrics, LobovskyReport, IMPACT_P_STAR, MEAN_FROM_T_STAR, MEAN_TO_T_STAR,
};
pub use membrane::{below_membrane, MembraneMetrics, MembraneReport};
pub use metric::{FrameRow, Metric, MetricsTable};
pub use probes::{
    probe_pressure, water_height, ProbeKind, ProbeMetrics, ProbeReport, MIN_SENSOR_FILL,
};

use crate::model::{Scene, SceneKind};
use crate::simulation::Simulation;
use serde::{Deserialize, Serialize};

/// The metrics of a scene's kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum KindMetrics {
    /// `dam-break`.
    DamBreak(DamBreakMetrics),
    /// `hydrostatic`.
    Hydrostatic(HydrostaticMetrics),
    /// `falling-box` (with a body).
    FallingBox(FallingBoxMetrics),
    /// `jellyfish` (with a pulsing bell).
    Jellyfish(JellyfishMetrics),
    /// `membrane` (with a body).
    Membrane(MembraneMetrics),
    /// `elastic-gate` (with a body).
    ElasticGate(ElasticGateMetrics),
    /// `lobovsky` (with a pressure probe): read from the probes at the end.
    Lobovsky(LobovskyMetrics),
    /// None of its own.
    None,
}

/// The report of a scene's kind, its fields merged into `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum KindReport {
    /// `dam-break`.
    DamBreak(DamBreakReport),
    /// `hydrostatic`.
    Hydrostatic(HydrostaticReport),
    /// `falling-box`.
    FallingBox(FallingBoxReport),
    /// `jellyfish`.
    Jellyfish(JellyfishReport),
    /// `membrane`.
    Membrane(MembraneReport),
    /// `elastic-gate`.
    ElasticGate(ElasticGateReport),
    /// `lobovsky`.
    Lobovsky(LobovskyReport),
}

/// Everything a run reports at its end: the typed fields of `summary.json` besides its counts
/// and timings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneReport {
    /// The scene's one-line description.
    pub description: String,
    /// The fluid.
    #[serde(flatten)]
    pub fluid: FluidReport,
    /// The bodies, if the scene has any.
    #[serde(flatten)]
    pub body: Option<BodyReport>,
    /// The scene kind's own.
    #[serde(flatten)]
    pub kind: Option<KindReport>,
    /// The probes, if the scene has any.
    #[serde(flatten)]
    pub probes: Option<ProbeReport>,
}

impl SceneReport {
    /// The report as a JSON object, its keys in alphabetical order (as `summary.json` lists
    /// them; values as `serde_json` gives them, `f32` widened to `f64`).
    pub fn to_json(&self) -> serde_json::Map<String, serde_json::Value> {
        match serde_json::to_value(self) {
            Ok(serde_json::Value::Object(map)) => map,
            // A struct of numbers, strings and arrays always serialises to an object.
            _ => serde_json::Map::new(),
        }
    }

    /// The value of the field `key` as a number, if the report has it and it is one.
    pub fn number(&self, key: &str) -> Option<f64> {
        self.to_json().get(key).and_then(serde_json::Value::as_f64)
    }
}

/// All the metrics of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneMetrics {
    fluid: FluidMetrics,
    kind: KindMetrics,
    body: Option<BodyMetrics>,
    probes: Option<ProbeMetrics>,
}

impl SceneMetrics {
    /// The metrics `scene` asks for, for its simulation as built.
    pub fn new(scene: &Scene, sim: &Simulation) -> Self {
        let kind = match scene.kind {
            SceneKind::DamBreak => KindMetrics::DamBreak(DamBreakMetrics::default()),
            SceneKind::Hydrostatic => KindMetrics::Hydrostatic(HydrostaticMetrics::default()),
            SceneKind::FallingBox if !sim.bodies().is_empty() => {
                KindMetrics::FallingBox(FallingBoxMetrics)
            }
            SceneKind::Jellyfish if sim.pulse(0).is_some() => {
                KindMetrics::Jellyfish(JellyfishMetrics)
            }
            SceneKind::Membrane if !sim.bodies().is_empty() => {
                KindMetrics::Membrane(MembraneMetrics::new(scene.duration))
            }
            SceneKind::ElasticGate if !sim.bodies().is_empty() => {
                KindMetrics::ElasticGate(ElasticGateMetrics::new(sim))
            }
            SceneKind::Lobovsky => LobovskyMetrics::new(scene)
                .map(KindMetrics::Lobovsky)
                .unwrap_or(KindMetrics::None),
            _ => KindMetrics::None,
        };
        Self {
            fluid: FluidMetrics::default(),
            kind,
            body: (!sim.bodies().is_empty()).then(|| BodyMetrics::new(sim)),
            probes: ProbeMetrics::new(scene),
        }
    }

    /// The `lobovsky` metric, if the scene is one.
    pub fn lobovsky(&self) -> Option<&LobovskyMetrics> {
        match &self.kind {
            KindMetrics::Lobovsky(m) => Some(m),
            _ => None,
        }
    }

    /// The probes' samples, if the scene has probes.
    pub fn probes(&self) -> Option<&ProbeMetrics> {
        self.probes.as_ref()
    }

    /// At an output frame: the fluid's columns, the kind's, the body's.
    pub fn at_frame(&mut self, sim: &Simulation, time: f64, row: &mut FrameRow) {
        self.fluid.at_frame(sim, time, row);
        match &mut self.kind {
            KindMetrics::DamBreak(m) => m.at_frame(sim, time, row),
            KindMetrics::Hydrostatic(m) => m.at_frame(sim, time, row),
            KindMetrics::FallingBox(m) => m.at_frame(sim, time, row),
            KindMetrics::Jellyfish(m) => m.at_frame(sim, time, row),
            KindMetrics::Membrane(m) => m.at_frame(sim, time, row),
            KindMetrics::ElasticGate(m) => m.at_frame(sim, time, row),
            KindMetrics::Lobovsky(_) | KindMetrics::None => {}
        }
        if let Some(b) = &mut self.body {
            b.at_frame(sim, time, row);
        }
        if let Some(p) = &mut self.probes {
            p.at_frame(sim, time, row);
        }
    }

    /// After every step.
    pub fn after_step(&mut self, sim: &Simulation, dt: f32) {
        self.fluid.after_step(sim, dt);
        match &mut self.kind {
            KindMetrics::DamBreak(m) => m.after_step(sim, dt),
            KindMetrics::Hydrostatic(m) => m.after_step(sim, dt),
            KindMetrics::FallingBox(m) => m.after_step(sim, dt),
            KindMetrics::Jellyfish(m) => m.after_step(sim, dt),
            KindMetrics::Membrane(m) => m.after_step(sim, dt),
            KindMetrics::ElasticGate(m) => m.after_step(sim, dt),
            KindMetrics::Lobovsky(_) | KindMetrics::None => {}
        }
        if let Some(b) = &mut self.body {
            b.after_step(sim, dt);
        }
        if let Some(p) = &mut self.probes {
            p.after_step(sim, dt);
        }
    }

    /// The report at the end of the run.
    pub fn report(&self, scene: &Scene, sim: &Simulation, table: &MetricsTable) -> SceneReport {
        let kind = match &self.kind {
            KindMetrics::DamBreak(m) => Some(KindReport::DamBreak(m.report(sim, table))),
            KindMetrics::Hydrostatic(m) => Some(KindReport::Hydrostatic(m.report(sim, table))),
            KindMetrics::FallingBox(m) => Some(KindReport::FallingBox(m.report(sim, table))),
            KindMetrics::Jellyfish(m) => Some(KindReport::Jellyfish(m.report(sim, table))),
            KindMetrics::Membrane(m) => Some(KindReport::Membrane(m.report(sim, table))),
            KindMetrics::ElasticGate(m) => Some(KindReport::ElasticGate(m.report(sim, table))),
            KindMetrics::Lobovsky(m) => Some(KindReport::Lobovsky(m.report(self.probes.as_ref()))),
            KindMetrics::None => None,
        };
        SceneReport {
            description: scene.description.clone(),
            fluid: self.fluid.report(sim, table),
            body: self.body.as_ref().map(|b| b.report(sim, table)),
            kind,
            probes: self.probes.as_ref().map(|p| p.report(sim, table)),
        }
    }
}
