//! The scene model: plain data (serde, `deny_unknown_fields`), every field a parameter that
//! an override can change.

use crate::mesh::TriangleMesh;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use springsph_fluid::FluidParams;
use std::collections::BTreeMap;

/// Which metrics a scene computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SceneKind {
    /// Still water: bottom pressure, density error, settling.
    Hydrostatic,
    /// Collapsing water column: surge front against experiments.
    DamBreak,
    /// The paper's Fig. 2: fluid poured on a membrane with fixed edges; penetration.
    Membrane,
    /// The paper's Fig. 3: an elastic box falls into a tank; flotation (Archimedes).
    FallingBox,
    /// The paper's Figs. 4–5: a pulsing bell swims.
    Jellyfish,
    /// Soft boxes piled up in water: contact between bodies.
    BodyPile,
    /// A dam break through an elastic rubber gate (Antoci et al. 2007): the gate's free end
    /// against the experiment.
    ElasticGate,
    /// A dam break's pressure on the downstream wall against Lobovsky et al. 2014 (its first
    /// pressure probe is the sensor).
    Lobovsky,
    /// A scene of the user's own: the fluid's metrics, the bodies' and the probes', nothing a
    /// scene kind adds.
    Custom,
    /// Reference scene for comparing speed with other SPH codes: a 27,000-particle block dropped
    /// into a closed box at a fixed time step (fluid metrics only).
    BoxDrop,
}

/// Layout of a body's particles. In TOML one of `shape.sheet = { … }`, `shape.box = { … }`,
/// `shape.bell = { … }`, or `shape = { mesh = "F.obj", fill = "solid" }` with optional
/// `scale` and `translation`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ShapeKeys", into = "ShapeKeys")]
pub enum BodyShape {
    /// A horizontal sheet of `nx × nz` particles and `layers` layers from corner `min`.
    Sheet {
        /// Corner (m).
        min: [f32; 3],
        /// Particles along x.
        nx: usize,
        /// Particles along z.
        nz: usize,
        /// Layers along y.
        layers: usize,
    },
    /// A solid rectangular lattice of `counts[0] × counts[1] × counts[2]` particles from
    /// corner `min` (the particle centres; the body's volume reaches `l0/2` beyond them).
    Box {
        /// Corner particle (m).
        min: [f32; 3],
        /// Particles along x, y, z.
        counts: [usize; 3],
    },
    /// A hemispherical shell (jellyfish bell) of radius `radius` around `centre`, dome up, the
    /// rim at the centre's height.
    Bell {
        /// Centre of the sphere (m).
        centre: [f32; 3],
        /// Radius (m).
        radius: f32,
    },
    /// A body from a triangle mesh (`.obj` or `.stl`), scaled by `scale` about the origin
    /// and then moved by `translation`, filled as `fill` says.
    Mesh {
        /// The mesh file, relative to the scene file (its triangles are read into
        /// [`Scene::meshes`] by `springsph_io::load_meshes`).
        mesh: String,
        /// Solid lattice or surface sheet.
        fill: MeshFill,
        /// Scale factor of the mesh's coordinates.
        scale: f32,
        /// Offset added after scaling (m).
        translation: [f32; 3],
    },
}

/// How a mesh body is filled with particles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeshFill {
    /// The body's cubic lattice at its spacing, every lattice point inside the surface (the
    /// generalised winding number above 1/2, which tolerates small gaps and a few flipped
    /// triangles); the mesh must be closed.
    Solid,
    /// The surface sampled into a sheet one particle thick, neighbours about one spacing
    /// apart (a maximal Poisson-disk sampling); the mesh may be open.
    Shell,
}

/// The TOML form of [`BodyShape`]: exactly one of `sheet`, `box`, `bell` and `mesh`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ShapeKeys {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    sheet: Option<SheetKeys>,
    #[serde(default, rename = "box", skip_serializing_if = "Option::is_none")]
    lattice: Option<BoxKeys>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    bell: Option<BellKeys>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mesh: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fill: Option<MeshFill>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    scale: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    translation: Option<[f32; 3]>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SheetKeys {
    min: [f32; 3],
    nx: usize,
    nz: usize,
    layers: usize,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BoxKeys {
    min: [f32; 3],
    counts: [usize; 3],
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BellKeys {
    centre: [f32; 3],
    radius: f32,
}

impl TryFrom<ShapeKeys> for BodyShape {
    type Error = String;

    fn try_from(keys: ShapeKeys) -> Result<Self, String> {
        let mesh_keys = keys.fill.is_some() || keys.scale.is_some() || keys.translation.is_some();
        let shape = match (keys.sheet, keys.lattice, keys.bell, keys.mesh) {
            (Some(s), None, None, None) if !mesh_keys => BodyShape::Sheet {
                min: s.min,
                nx: s.nx,
                nz: s.nz,
                layers: s.layers,
            },
            (None, Some(b), None, None) if !mesh_keys => BodyShape::Box {
                min: b.min,
                counts: b.counts,
            },
            (None, None, Some(b), None) if !mesh_keys => BodyShape::Bell {
                centre: b.centre,
                radius: b.radius,
            },
            (None, None, None, Some(mesh)) => BodyShape::Mesh {
                mesh,
                fill: keys.fill.ok_or(
                    "shape: a mesh body needs fill = \"solid\" or fill = \"shell\"".to_string(),
                )?,
                scale: keys.scale.unwrap_or(1.0),
                translation: keys.translation.unwrap_or([0.0; 3]),
            },
            (None, None, None, None) => {
                return Err("shape: needs one of sheet, box, bell or mesh = \"FILE\"".to_string())
            }
            (_, _, _, None) if mesh_keys => {
                return Err("shape: fill, scale and translation belong to mesh = \"FILE\"".into())
            }
            _ => return Err("shape: give only one of sheet, box, bell and mesh".into()),
        };
        Ok(shape)
    }
}

impl From<BodyShape> for ShapeKeys {
    fn from(shape: BodyShape) -> Self {
        match shape {
            BodyShape::Sheet {
                min,
                nx,
                nz,
                layers,
            } => ShapeKeys {
                sheet: Some(SheetKeys {
                    min,
                    nx,
                    nz,
                    layers,
                }),
                ..Default::default()
            },
            BodyShape::Box { min, counts } => ShapeKeys {
                lattice: Some(BoxKeys { min, counts }),
                ..Default::default()
            },
            BodyShape::Bell { centre, radius } => ShapeKeys {
                bell: Some(BellKeys { centre, radius }),
                ..Default::default()
            },
            BodyShape::Mesh {
                mesh,
                fill,
                scale,
                translation,
            } => ShapeKeys {
                mesh: Some(mesh),
                fill: Some(fill),
                scale: Some(scale),
                translation: Some(translation),
                ..Default::default()
            },
        }
    }
}

/// Periodic contraction of a bell: each spring's rest length is
/// `r0 (1 − contraction · w(t) · a²)`, with `a` the cosine between the spring and the
/// circumferential direction at its midpoint (ring muscles shorten the bell's circumference,
/// not its meridians) and `w(t)` a pulse of period `period`: it rises from 0 to 1 over the
/// first `contract_fraction` of the period (smoothly, half a cosine) and relaxes back over the
/// rest, so a quick stroke is followed by a slow recovery.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PulseSettings {
    /// Pulse period (s).
    pub period: f64,
    /// Largest relative shortening of a circumferential spring (0–1).
    pub contraction: f32,
    /// Share of the period spent contracting (0–1, exclusive).
    pub contract_fraction: f64,
}

/// Which body particles are fixed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FixedParticles {
    /// None.
    None,
    /// A sheet's outer rim (all four edges, every layer).
    SheetRim,
    /// Every particle: the body is a fixed obstacle the fluid flows round.
    All,
    /// Every particle whose centre is at or above this height (m): `fixed = { above = 0.079 }`
    /// clamps a hanging gate along its top and makes the part above it a rigid wall.
    Above(f32),
}

/// A body's springs from an elastic material instead of `stiffness` and `damping` (see
/// `springsph_softbody::Material`): only for a box or sheet, whose particles lie on a cubic
/// lattice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSettings {
    /// Young's modulus E (Pa).
    pub youngs_modulus: f64,
    /// Poisson ratio ν in `[0, 0.5)`, used with `plane_strain`.
    pub poisson_ratio: f64,
    /// Each spring's damping as a ratio of critical, `d = 2 ζ √(k m/2)`.
    pub damping_ratio: f64,
    /// The body is a slice of a wider plate (a gate across a narrow tank): it moves in the
    /// x–y plane only and its springs match the plate modulus `E/(1 − ν²)`; needs the
    /// explicit integrator.
    pub plane_strain: bool,
}

/// Which integrator the body uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BodyIntegrator {
    /// Linearly implicit backward Euler (stable at the fluid's step).
    Implicit,
    /// Symplectic Euler with automatic sub-steps.
    Explicit,
}

/// A mass-spring body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySettings {
    /// Particle layout.
    pub shape: BodyShape,
    /// Particle spacing l0 (m); the paper uses half the fluid spacing.
    pub spacing: f32,
    /// Specific gravity s: particle mass s · 1000 kg/m³ · l0³.
    pub specific_gravity: f32,
    /// Spring stiffness k (N/m); left out (0) with a `material`.
    #[serde(default)]
    pub stiffness: f32,
    /// Spring damping d (N·s/m); left out (0) with a `material`.
    #[serde(default)]
    pub damping: f32,
    /// Springs from an elastic material instead of `stiffness` and `damping`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<MaterialSettings>,
    /// Spring connection radius h_spr as a multiple of l0.
    pub connection_radius: f32,
    /// Fixed particles.
    pub fixed: FixedParticles,
    /// Integrator.
    pub integrator: BodyIntegrator,
    /// Pulsing of a bell (jellyfish), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pulse: Option<PulseSettings>,
}

/// How body particles' SPH volumes are chosen (see `springsph_coupling::BodyVolumes`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BodyVolumeModel {
    /// Akinci et al. 2012: for thin bodies with fluid on one side (a membrane under a load).
    Akinci,
    /// `l0³` each: for solid bodies filled with particles, and for thin ones with fluid on
    /// both sides (a submerged bell).
    Lattice,
}

/// Coupling switches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingSettings {
    /// SPH volumes of body particles.
    pub body_volumes: BodyVolumeModel,
    /// The paper's length-ratio density threshold (eqs. 8–10).
    pub length_ratio_threshold: bool,
    /// Lower clamp of L_dens.
    pub min_length_ratio_density: f32,
    /// Upper clamp of L_dens.
    pub max_length_ratio_density: f32,
    /// Contact between body particles that no spring joins, within a body and between
    /// bodies (the spring-aware search decides which pairs may touch).
    #[serde(default = "default_body_contact")]
    pub body_contact: bool,
    /// Strength of that contact (dimensionless; see `springsph_coupling::CouplingParams`).
    #[serde(default = "default_contact_stiffness")]
    pub contact_stiffness: f32,
    /// The paper's spring-aware search (Fig. 1): spring partners are no collision candidates
    /// of each other. `false` lets them collide too (to measure what the filter does).
    #[serde(default = "default_true")]
    pub spring_aware_search: bool,
    /// Search body particles among themselves even without contact (for the closest-contact
    /// metric); `false` saves that search where nothing needs it (a body much finer than the
    /// fluid). Contact searches them anyway.
    #[serde(default = "default_true")]
    pub search_body_pairs: bool,
}

fn default_body_contact() -> bool {
    true
}

fn default_true() -> bool {
    true
}

fn default_contact_stiffness() -> f32 {
    1.0
}

impl Default for CouplingSettings {
    fn default() -> Self {
        Self {
            body_volumes: BodyVolumeModel::Akinci,
            length_ratio_threshold: true,
            min_length_ratio_density: 0.125,
            max_length_ratio_density: 1.0,
            body_contact: true,
            contact_stiffness: 1.0,
            spring_aware_search: true,
            search_body_pairs: true,
        }
    }
}

/// Output cadence and content.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSettings {
    /// Output frames (metrics rows and particle files) per simulated second.
    pub fps: f64,
    /// Write particle frames (`frames/*.vtu` + `frames.pvd`).
    pub frames: bool,
    /// Also write each frame as binary PLY (`frames/*.ply`, for Blender or Houdini).
    #[serde(default)]
    pub ply: bool,
    /// PNG pictures of the run (`renders/*.png` and `contact_sheet.png`), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub render: Option<RenderSettings>,
    /// Also write the fluid's surface per frame as a triangle mesh (`frames/surface_*.obj`,
    /// splashsurf's marching cubes; with `frames`).
    #[serde(default)]
    pub surface: bool,
    /// Probe samples per simulated second (`probes.csv`; see `[[probes]]`).
    #[serde(default = "default_probe_rate")]
    pub probe_rate: f64,
}

fn default_probe_rate() -> f64 {
    1000.0
}

/// A static obstacle (`[[obstacles]]`), sampled into wall particles like the tank: a hollow
/// shell `tank.wall_layers` particles thick inside its surface, at the fluid's spacing, cut to
/// the tank (it may touch or cross the tank's walls). The water it overlaps is removed. Exactly
/// one of `box` and `mesh`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSettings {
    /// What the obstacle is called (in messages).
    pub name: String,
    /// A box `{ min, max }` (m).
    #[serde(rename = "box", default, skip_serializing_if = "Option::is_none")]
    pub bounds: Option<BlockSettings>,
    /// A closed triangle mesh, `.obj` or `.stl`, its path relative to the scene file (read by
    /// `springsph_io::load_meshes` into [`Scene::meshes`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<String>,
    /// Scale of the mesh's coordinates (to m), about its origin.
    #[serde(default = "default_one")]
    pub scale: f32,
    /// Where the mesh's origin goes after scaling (m).
    #[serde(default)]
    pub translation: [f32; 3],
    /// Multiplier (0–1) of `fluid.boundary_viscosity` on its faces (1: no-slip).
    #[serde(default = "default_one")]
    pub friction: f32,
}

fn default_one() -> f32 {
    1.0
}

/// A water-height gauge: the vertical line at `(x, z)` (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeightGauge {
    /// x of the line (m).
    pub x: f32,
    /// z of the line (m).
    pub z: f32,
}

/// A pressure sensor at a point (m), normally on a wall's or an obstacle's face.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressureSensor {
    /// Where it measures (m).
    pub position: [f32; 3],
}

/// A probe (`[[probes]]`): a named gauge sampled `output.probe_rate` times per simulated
/// second into `probes.csv`. Exactly one of `height` and `pressure`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeSettings {
    /// Its column in `probes.csv`.
    pub name: String,
    /// A water-height gauge (m above the tank floor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<HeightGauge>,
    /// A pressure sensor (Pa).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<PressureSensor>,
}

/// A closed (or open-topped) box tank of wall particles around `[min, max]` (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TankSettings {
    /// Inner minimum corner (m).
    pub min: [f32; 3],
    /// Inner maximum corner (m).
    pub max: [f32; 3],
    /// Layers of wall particles.
    pub wall_layers: u32,
    /// No lid.
    pub open_top: bool,
    /// Multiplier (0–1) of `fluid.boundary_viscosity` on the floor (the −y face).
    pub floor_friction: f32,
    /// Multiplier (0–1) of `fluid.boundary_viscosity` on the other faces.
    pub side_friction: f32,
}

impl TankSettings {
    /// A closed tank from the origin to `max` (m), two wall layers, no-slip everywhere.
    pub fn closed(max: [f32; 3]) -> Self {
        Self {
            min: [0.0; 3],
            max,
            wall_layers: 2,
            open_top: false,
            floor_friction: 1.0,
            side_friction: 1.0,
        }
    }
}

/// A block of fluid particles filling `[min, max]` (m) at the fluid's spacing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlockSettings {
    /// Minimum corner (m).
    pub min: [f32; 3],
    /// Maximum corner (m).
    pub max: [f32; 3],
}

/// A nozzle that pours fluid into the scene: from `start` to `stop` it adds, every
/// `particle_spacing / speed` seconds, one layer of fluid particles on a square lattice at the
/// fluid's spacing over a disc of radius `radius` about `position`, across `direction`, all
/// moving at `speed` along `direction`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmitterSettings {
    /// Centre of the nozzle's outlet (m).
    pub position: [f32; 3],
    /// Direction of the jet (any length but zero).
    pub direction: [f32; 3],
    /// Speed of the emitted fluid (m/s).
    pub speed: f32,
    /// Radius of the nozzle (m).
    pub radius: f32,
    /// When pouring starts (s).
    pub start: f64,
    /// When it stops (s).
    pub stop: f64,
}

/// A complete scene. Every field is a parameter that `--set` can change.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Name, used for the default output folder.
    pub name: String,
    /// Which metrics apply.
    pub kind: SceneKind,
    /// One line saying what the scene shows.
    pub description: String,
    /// Simulated duration (s).
    pub duration: f64,
    /// Settling phase (s) at the start of the run during which velocities are damped.
    pub settle_time: f64,
    /// Velocity damping during the settling phase (1/s).
    pub settle_damping: f32,
    /// Output settings.
    pub output: OutputSettings,
    /// Fluid parameters.
    pub fluid: FluidParams,
    /// The tank.
    pub tank: TankSettings,
    /// The initial water.
    pub water: BlockSettings,
    /// The bodies (`[[bodies]]` tables), each a mass-spring network of its own.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bodies: Vec<BodySettings>,
    /// Nozzles that pour fluid in (`[[emitters]]`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub emitters: Vec<EmitterSettings>,
    /// Coupling switches (used when there are bodies).
    #[serde(default)]
    pub coupling: CouplingSettings,
    /// Static obstacles (`[[obstacles]]`), wall particles like the tank.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<ObstacleSettings>,
    /// Gauges that measure water height and pressure (`[[probes]]`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub probes: Vec<ProbeSettings>,
    /// The meshes the obstacles and bodies name, by the path as written (not part of the TOML: filled by
    /// `springsph_io::load_meshes`, kept in checkpoints).
    #[serde(skip)]
    pub meshes: BTreeMap<String, TriangleMesh>,
}

/// What colours the particles in pictures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ColorBy {
    /// Fluid blue, bodies orange.
    Kind,
    /// Fluid by pressure (dark to light blue over [0, max]); bodies orange.
    Pressure,
    /// Bodies by stretch |r|/r0 over [1, 2] (orange to red); fluid blue.
    Stretch,
}

/// Camera and picture settings of a scene (`output.render`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderSettings {
    /// Pictures to render, spread evenly over the run's output frames (0: none).
    pub pictures: u32,
    /// Camera position (m).
    pub eye: [f32; 3],
    /// Point looked at (m).
    pub target: [f32; 3],
    /// Vertical field of view (degrees).
    pub fov_deg: f32,
    /// Picture width (pixels).
    pub width: u32,
    /// Picture height (pixels).
    pub height: u32,
    /// Colouring.
    pub color_by: ColorBy,
}

impl RenderSettings {
    /// A view from the front-right, above, of a tank `[min, max]`, no pictures yet.
    pub fn looking_at(min: [f32; 3], max: [f32; 3]) -> Self {
        let (lo, hi) = (Vec3::from_array(min), Vec3::from_array(max));
        let centre = 0.5 * (lo + hi);
        let size = (hi - lo).length();
        let eye = centre + Vec3::new(0.9, 0.7, 1.6).normalize() * (1.6 * size);
        Self {
            pictures: 0,
            eye: eye.to_array(),
            target: centre.to_array(),
            fov_deg: 35.0,
            width: 480,
            height: 360,
            color_by: ColorBy::Kind,
        }
    }
}
