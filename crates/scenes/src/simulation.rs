//! A built scene: the coupled simulation with what the scene adds around it (the settling
//! phase, the body's actuation) and the quantities its metrics and outputs need.

use crate::actuation::Pulse;
use crate::emitter::Emitter;
use glam::Vec3;
use springsph_coupling::{CoupledSimulation, CoupledSnapshot, CouplingError};
use springsph_fluid::FluidSolver;
use springsph_softbody::{SoftBody, Springs};

/// What the metrics need to know of a body's layout.
#[derive(Debug, Clone, PartialEq)]
pub enum BodyLayout {
    /// A solid lattice (a box, or a mesh with `fill = "solid"`): which particles are
    /// interior (all six lattice neighbours in the body).
    Box {
        /// Per particle: interior or not.
        interior: Vec<bool>,
    },
    /// A bell about `centre` of radius `radius`.
    Bell {
        /// Centre of the bell's sphere at rest (m).
        centre: Vec3,
        /// Its radius (m).
        radius: f32,
    },
    /// A sheet (membrane).
    Sheet,
    /// A mesh's surface sampled into a sheet (`fill = "shell"`): it has no lattice to tell
    /// inside from outside, so fluid on its wrong side is not counted.
    Surface,
}

/// Scene quantities fixed when the scene is built.
#[derive(Debug, Clone, PartialEq)]
pub struct Setup {
    /// Inner minimum corner of the tank (m).
    pub tank_min: Vec3,
    /// Inner maximum corner of the tank (m).
    pub tank_max: Vec3,
    /// Fluid particle spacing d (m).
    pub fluid_spacing: f32,
    /// SPH support radius h (m).
    pub support_radius: f32,
    /// Each body's particle spacing l0 (m).
    pub body_spacings: Vec<f32>,
    /// Rest density of the fluid (kg/m³).
    pub rest_density: f32,
    /// Magnitude of gravity (m/s²).
    pub gravity: f64,
    /// Volume of one fluid particle at rest, m/ρ0 (m³).
    pub fluid_particle_volume: f32,
    /// Width of the initial water block along x (m): the dam-break column width L.
    pub water_width: f32,
    /// Height of the initial water block (m): the hydrostatic depth H.
    pub water_height: f32,
    /// End of the settling phase (s).
    pub settle_time: f64,
    /// The tank has no lid.
    pub open_top: bool,
    /// The obstacles' wall particles (m), also among the fluid's boundary particles.
    pub obstacle_particles: Vec<Vec3>,
}

/// A scene ready to step. Build it with [`crate::build`].
#[derive(Debug)]
pub struct Simulation {
    pub(crate) coupled: CoupledSimulation,
    pub(crate) layouts: Vec<BodyLayout>,
    pub(crate) pulses: Vec<Option<Pulse>>,
    pub(crate) setup: Setup,
    pub(crate) settling: bool,
    pub(crate) emitters: Vec<Emitter>,
    /// Layers each emitter has poured.
    pub(crate) poured: Vec<u64>,
    /// Scratch for the particles poured in a step.
    pub(crate) pour: (Vec<Vec3>, Vec<Vec3>),
}

/// What carries a [`Simulation`] from one step to the next, for checkpoints and for falling
/// back after a failed step.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimulationSnapshot {
    /// The coupled simulation's state.
    pub coupled: CoupledSnapshot,
    /// Whether the settling phase is still on.
    pub settling: bool,
    /// Layers each emitter has poured.
    #[serde(default)]
    pub poured: Vec<u64>,
}

impl Simulation {
    /// The fluid.
    pub fn fluid(&self) -> &FluidSolver {
        self.coupled.fluid()
    }
    /// The bodies, in the scene's order.
    pub fn bodies(&self) -> &[SoftBody] {
        self.coupled.bodies()
    }
    /// The coupled simulation.
    pub fn coupled(&self) -> &CoupledSimulation {
        &self.coupled
    }
    /// Each body's layout.
    pub fn layouts(&self) -> &[BodyLayout] {
        &self.layouts
    }
    /// Body `k`'s pulse, if it has one.
    pub fn pulse(&self, k: usize) -> Option<&Pulse> {
        self.pulses.get(k).and_then(Option::as_ref)
    }
    /// The scene's fixed quantities.
    pub fn setup(&self) -> &Setup {
        &self.setup
    }
    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.fluid().time()
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.fluid().steps()
    }
    /// True while the settling phase damps the fluid's velocities.
    pub fn is_settling(&self) -> bool {
        self.settling
    }

    /// One step of the scene: ends the settling phase when its time has come, sets the body's
    /// actuation for this time (the bell rests through the settling phase and pulses from its
    /// end), and steps fluid and body together. Returns the time step (s).
    pub fn step(&mut self) -> Result<f32, CouplingError> {
        let time = self.time();
        if self.settling && time >= self.setup.settle_time {
            self.settling = false;
            self.coupled.fluid_mut().set_velocity_damping(0.0)?;
        }
        self.pour_due(time)?;
        for (pulse, body) in self.pulses.iter().zip(self.coupled.bodies_mut()) {
            if let Some(pulse) = pulse {
                pulse.apply(
                    (time - self.setup.settle_time).max(0.0),
                    body.springs_mut().rest_lengths_mut(),
                );
            }
        }
        self.coupled.step()
    }

    /// Adds the fluid layers the emitters owe at `time`.
    fn pour_due(&mut self, time: f64) -> Result<(), CouplingError> {
        let (positions, velocities) = &mut self.pour;
        positions.clear();
        velocities.clear();
        for (emitter, poured) in self.emitters.iter().zip(&mut self.poured) {
            emitter.due(time, *poured, positions, velocities);
            *poured = (*poured).max(emitter.layers_by(time));
        }
        if !positions.is_empty() {
            self.coupled
                .fluid_mut()
                .add_particles(positions, velocities)?;
        }
        Ok(())
    }

    /// Largest `|r|/r0` over each particle's springs (1 without springs), for every body
    /// particle, body after body (the order of the coupling's partner arrays).
    pub fn body_stretch(&self) -> Vec<f32> {
        self.bodies()
            .iter()
            .flat_map(|b| particle_stretch(b.springs(), b.state().positions()))
            .collect()
    }

    /// Body particles of all bodies together.
    pub fn body_particle_count(&self) -> usize {
        self.bodies().iter().map(|b| b.state().len()).sum()
    }

    /// Makes the fluid's next step search its neighbours from scratch, as a simulation built
    /// from a checkpoint does at its first step
    /// ([`FluidSolver::restart_neighbor_search`]).
    pub fn restart_neighbor_search(&mut self) {
        self.coupled.fluid_mut().restart_neighbor_search();
    }

    /// Copies the state that carries over between steps into `snapshot`, reusing its buffers.
    pub fn snapshot_into(&self, snapshot: &mut SimulationSnapshot) {
        self.coupled.snapshot_into(&mut snapshot.coupled);
        snapshot.settling = self.settling;
        snapshot.poured.clone_from(&self.poured);
    }

    /// A new [`SimulationSnapshot`].
    pub fn snapshot(&self) -> SimulationSnapshot {
        SimulationSnapshot {
            coupled: self.coupled.snapshot(),
            settling: self.settling,
            poured: self.poured.clone(),
        }
    }

    /// Puts a snapshot of a simulation built from the same scene back.
    pub fn restore(&mut self, snapshot: &SimulationSnapshot) -> Result<(), CouplingError> {
        self.coupled.restore(&snapshot.coupled)?;
        self.settling = snapshot.settling;
        if snapshot.poured.len() == self.poured.len() {
            self.poured.clone_from(&snapshot.poured);
        }
        Ok(())
    }
}

/// Largest `|r|/r0` over each particle's springs (1 without springs).
fn particle_stretch(springs: &Springs, positions: &[Vec3]) -> Vec<f32> {
    (0..springs.particle_count())
        .map(|i| {
            springs
                .partners(i)
                .iter()
                .zip(springs.spring_indices(i))
                .filter(|(_, &s)| springs.rest_lengths()[s as usize] > 0.0)
                .map(|(&q, &s)| {
                    (positions[i] - positions[q as usize]).length()
                        / springs.rest_lengths()[s as usize]
                })
                .fold(1.0, f32::max)
        })
        .collect()
}
