//! Scene descriptions, the built-in scenes, and `--set` overrides.

use crate::render::RenderSettings;
use crate::SceneError;
use serde::{Deserialize, Serialize};
use springsph_fluid::FluidParams;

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
    /// Reference scene for comparing speed with other SPH codes: a 27,000-particle block dropped
    /// into a closed box at a fixed time step (fluid metrics only).
    BoxDrop,
}

/// Layout of a body's particles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FixedParticles {
    /// None.
    None,
    /// A sheet's outer rim (all four edges, every layer).
    SheetRim,
    /// Every particle: the body is a fixed obstacle the fluid flows round.
    All,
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
    /// Spring stiffness k (N/m).
    pub stiffness: f32,
    /// Spring damping d (N·s/m).
    pub damping: f32,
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
}

impl Default for CouplingSettings {
    fn default() -> Self {
        Self {
            body_volumes: BodyVolumeModel::Akinci,
            length_ratio_threshold: true,
            min_length_ratio_density: 0.125,
            max_length_ratio_density: 1.0,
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
    /// A body, if the scene has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<BodySettings>,
    /// Coupling switches (used when there is a body).
    #[serde(default)]
    pub coupling: CouplingSettings,
}

/// Names of the built-in scenes.
pub fn builtin_names() -> &'static [&'static str] {
    &[
        "box-drop",
        "box-drop-iisph",
        "dam-break",
        "falling-box",
        "hydrostatic",
        "jellyfish",
        "membrane",
    ]
}

/// The built-in scene `name`.
pub fn builtin(name: &str) -> Result<Scene, SceneError> {
    let mut scene = builtin_without_pictures(name)?;
    let mut render = RenderSettings::looking_at(scene.tank.min, scene.tank.max);
    render.pictures = 6;
    render.color_by = if scene.body.is_some() {
        crate::render::ColorBy::Stretch
    } else {
        crate::render::ColorBy::Pressure
    };
    scene.output.render = Some(render);
    Ok(scene)
}

fn builtin_without_pictures(name: &str) -> Result<Scene, SceneError> {
    match name {
        "box-drop" => Ok(box_drop()),
        "box-drop-iisph" => Ok(box_drop_iisph()),
        "dam-break" => Ok(dam_break()),
        "hydrostatic" => Ok(hydrostatic()),
        "membrane" => Ok(membrane()),
        "falling-box" => Ok(falling_box()),
        "jellyfish" => Ok(jellyfish()),
        _ => Err(SceneError::UnknownScene {
            name: name.to_string(),
            known: builtin_names().join(", "),
        }),
    }
}

/// A scene by built-in name, or from a TOML file when `name_or_path` names one (ends in
/// `.toml` or is an existing file). Errors name the file, and toml's message gives the line,
/// column and key.
pub fn load_scene(name_or_path: &str) -> Result<Scene, SceneError> {
    let path = std::path::Path::new(name_or_path);
    let is_file = path.extension().is_some_and(|e| e == "toml") || path.is_file();
    if !is_file {
        return builtin(name_or_path);
    }
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::io(path, e))?;
    Scene::from_toml(&text, &path.display().to_string())
}

/// `box-drop` with the incompressible solver, as the speed comparison asks: IISPH at a 0.05 %
/// mean density error, fixed dt = 4 ms (SPlisHSPlasH's DFSPH takes 56–73 ms a step here).
fn box_drop_iisph() -> Scene {
    let mut scene = box_drop();
    scene.name = "box-drop-iisph".into();
    scene.description =
        "box-drop with the incompressible solver (IISPH, 0.05 % mean density error), dt = 4 ms"
            .into();
    scene.fluid.solver = springsph_fluid::PressureSolver::Iisph {
        max_density_error: 0.0005,
        max_iterations: 100,
        relaxation: 0.5,
        spectral_radius: springsph_fluid::DEFAULT_SPECTRAL_RADIUS,
    };
    scene.fluid.time_step = springsph_fluid::TimeStepPolicy::Fixed { dt: 0.004 };
    // Not applied by IISPH (see `PressureSolver::Iisph`); zero says so in the file.
    scene.fluid.wall_contact_stiffness = 0.0;
    // 4 ms steps move particles past a useful skin every step or two: measured over 0.25 s,
    // 6.8 ms of search a step without one, 7.3-7.7 ms with 0.1-0.5 h.
    scene.fluid.search_skin = 0.0;
    scene
}

/// The reference scene for speed comparisons with other SPH implementations (SPlisHSPlasH's
/// WCSPH takes 26.7 ms per step on this machine class): a 30 × 30 × 30 block of water (27,000
/// particles, spacing 0.05 m, support radius 0.1 m) against the left wall of a closed box
/// x ∈ [−1.5, 1.5], y ∈ [0, 2], z ∈ [−0.775, 0.775] m, released 0.25 m above the floor; two
/// layers of wall particles (contact stiffness 4); fixed dt = 0.5 ms (sound speed 40 m/s: CFL
/// number c dt/d = 0.4); 1 s.
fn box_drop() -> Scene {
    let d = 0.05;
    let mut fluid = FluidParams::water(d);
    fluid.sound_speed = 40.0;
    fluid.time_step = springsph_fluid::TimeStepPolicy::Fixed { dt: 0.0005 };
    // The block hits the floor at about 6 m/s; at the default 1.0, 1 to 5 of 27,000
    // particles got through the two wall layers (measured), at 4.0 none.
    fluid.wall_contact_stiffness = 4.0;
    Scene {
        name: "box-drop".into(),
        kind: SceneKind::BoxDrop,
        description: "reference for speed comparisons: a 30^3 block (27,000 particles) dropped in a closed 3 x 2 x 1.55 m box, dt = 0.5 ms".into(),
        duration: 1.0,
        settle_time: 0.0,
        settle_damping: 0.0,
        output: OutputSettings {
            fps: 20.0,
            frames: true,
            ply: false,
            render: None,
        },
        fluid,
        tank: TankSettings {
            min: [-1.5, 0.0, -0.775],
            max: [1.5, 2.0, 0.775],
            wall_layers: 2,
            open_top: false,
            floor_friction: 1.0,
            side_friction: 1.0,
        },
        water: BlockSettings {
            min: [-1.5, 0.25, -0.75],
            max: [0.0, 1.75, 0.75],
        },
        body: None,
        coupling: CouplingSettings::default(),
    }
}

/// Koshizuka & Oka 1996: a column of width L = 0.146 m and height 2L against the left wall of a
/// 4L-long tank, released at t = 0. A slab 6 particles deep between free-slip walls stands in
/// for the experiments' two-dimensional flow: its floor is no-slip (boundary viscosity = the
/// fluid's), its side walls free-slip, so they do not slow the slab as they would not slow a
/// wide channel.
fn dam_break() -> Scene {
    let l = 0.146f32;
    let d = l / 20.0;
    let mut fluid = FluidParams::water(d);
    fluid.sound_speed = 30.0;
    fluid.viscosity = 1.0;
    fluid.boundary_viscosity = 1.0;
    let depth = 6.0 * d;
    Scene {
        name: "dam-break".into(),
        kind: SceneKind::DamBreak,
        description: "collapsing water column (L = 0.146 m, 2L high) vs Koshizuka & Oka 1996 and Martin & Moyce 1952".into(),
        duration: 0.28,
        settle_time: 0.0,
        settle_damping: 0.0,
        output: OutputSettings {
            fps: 100.0,
            frames: true,
            ply: false,
            render: None,
        },
        fluid,
        tank: TankSettings {
            min: [0.0, 0.0, 0.0],
            max: [4.0 * l, 0.4, depth],
            wall_layers: 2,
            open_top: false,
            floor_friction: 1.0,
            side_friction: 0.0,
        },
        water: BlockSettings {
            min: [0.0, 0.0, 0.0],
            max: [l, 2.0 * l, depth],
        },
        body: None,
        coupling: CouplingSettings::default(),
    }
}

/// Still water 0.2 m deep in a 0.1 m × 0.1 m tank, started from the hydrostatically compressed
/// lattice and settled for 0.4 s with velocity damping (the free surface's first adjustment
/// otherwise rings the column's undamped acoustic mode, period ≈ 4H/c); measured after that.
fn hydrostatic() -> Scene {
    let d = 0.01;
    let mut fluid = FluidParams::water(d);
    fluid.viscosity = 1.5;
    fluid.sound_speed = 50.0;
    Scene {
        name: "hydrostatic".into(),
        kind: SceneKind::Hydrostatic,
        description: "still water 0.2 m deep: bottom pressure vs rho0 g H".into(),
        duration: 1.0,
        settle_time: 0.4,
        settle_damping: 30.0,
        output: OutputSettings {
            fps: 20.0,
            frames: true,
            ply: false,
            render: None,
        },
        fluid,
        tank: TankSettings::closed([0.1, 0.3, 0.1]),
        water: BlockSettings {
            min: [0.0, 0.0, 0.0],
            max: [0.1, 0.2, 0.1],
        },
        body: None,
        coupling: CouplingSettings::default(),
    }
}

/// The paper's Fig. 2: a rubber membrane (s = 1.1, k = 30 N/m, d = 10 N·s/m, h_spr = 2.1 l0,
/// l0 = half the fluid spacing) spanning a 0.1 m × 0.1 m tank at 0.1 m height with its rim
/// fixed, and a 0.1 m × 0.13 m × 0.1 m block of water dropped onto it from 2 cm above.
/// Penetrated fluid particles are those below the membrane (see the crate docs).
fn membrane() -> Scene {
    let d = 0.01f32;
    let l0 = 0.5 * d;
    let mut fluid = FluidParams::water(d);
    fluid.sound_speed = 30.0;
    let width = 0.1f32;
    let n = (width / l0).round() as usize;
    Scene {
        name: "membrane".into(),
        kind: SceneKind::Membrane,
        description: "paper Fig. 2: water dropped on a rubber membrane with a fixed rim (penetration with/without the length-ratio threshold)".into(),
        duration: 0.8,
        settle_time: 0.0,
        settle_damping: 0.0,
        output: OutputSettings {
            fps: 50.0,
            frames: true,
            ply: false,
            render: None,
        },
        fluid,
        tank: TankSettings::closed([width, 0.35, width]),
        water: BlockSettings {
            min: [0.0, 0.12, 0.0],
            max: [width, 0.25, width],
        },
        body: Some(BodySettings {
            shape: BodyShape::Sheet {
                min: [0.5 * l0, 0.1, 0.5 * l0],
                nx: n,
                nz: n,
                layers: 1,
            },
            spacing: l0,
            specific_gravity: 1.1,
            stiffness: 30.0,
            damping: 10.0,
            connection_radius: 2.1,
            fixed: FixedParticles::SheetRim,
            integrator: BodyIntegrator::Implicit,
            pulse: None,
        }),
        coupling: CouplingSettings::default(),
    }
}

/// The paper's Fig. 3: an elastic box (s = 0.7, k = 10 N/m, d = 15 N·s/m, h_spr = 2.4 l0,
/// l0 = half the fluid spacing) of 8 × 6 × 8 particles (4 cm × 3 cm × 4 cm) dropped from 3 cm
/// above still water 9 cm deep in a 0.2 m × 0.2 m tank. It floats at the depth where the
/// water it displaces weighs what it weighs: `submerged_fraction` ≈ s. With
/// `body.specific_gravity` above 1 it sinks to the floor.
fn falling_box() -> Scene {
    let d = 0.01f32;
    let l0 = 0.5 * d;
    let mut fluid = FluidParams::water(d);
    fluid.sound_speed = 20.0;
    fluid.viscosity = 1.0;
    let width = 0.2f32;
    let depth = 0.09f32;
    let counts = [8usize, 6, 8];
    let size = |n: usize| n as f32 * l0;
    Scene {
        name: "falling-box".into(),
        kind: SceneKind::FallingBox,
        description: "paper Fig. 3: an elastic box (s = 0.7) falls into water and floats".into(),
        duration: 2.0,
        settle_time: 0.0,
        settle_damping: 0.0,
        output: OutputSettings {
            fps: 50.0,
            frames: true,
            ply: false,
            render: None,
        },
        fluid,
        tank: TankSettings::closed([width, 0.2, width]),
        water: BlockSettings {
            min: [0.0, 0.0, 0.0],
            max: [width, depth, width],
        },
        body: Some(BodySettings {
            shape: BodyShape::Box {
                min: [
                    0.5 * (width - size(counts[0])) + 0.5 * l0,
                    depth + 0.03 + 0.5 * l0,
                    0.5 * (width - size(counts[2])) + 0.5 * l0,
                ],
                counts,
            },
            spacing: l0,
            specific_gravity: 0.7,
            stiffness: 10.0,
            damping: 15.0,
            connection_radius: 2.4,
            fixed: FixedParticles::None,
            integrator: BodyIntegrator::Implicit,
            pulse: None,
        }),
        coupling: CouplingSettings {
            body_volumes: BodyVolumeModel::Lattice,
            ..CouplingSettings::default()
        },
    }
}

/// The paper's Figs. 4–5: a jellyfish bell, a hemispherical membrane of radius 4 cm
/// (s = 1.1, k = 50 N/m, d = 10 N·s/m, h_spr = 4.1 l0, l0 = half the fluid spacing), opening
/// down, in a closed tank of water. Its ring springs contract quickly and relax slowly (see
/// [`PulseSettings`]); each stroke pushes water out of the bell and drives it up its axis
/// (+y). Water on both sides of the bell: its particles count as lattice volumes l0³ (a
/// sheet of matter l0 thick between the two sides, see `BodyVolumeModel`); Akinci volumes,
/// made for fluid on one side, make the water beside the bell read too dense (measured:
/// 6 % compression and 3 m/s spurious speeds within 0.02 s). The water carved around the bell settles
/// with damping for 0.3 s before the first pulse.
fn jellyfish() -> Scene {
    let d = 0.01f32;
    let l0 = 0.5 * d;
    let mut fluid = FluidParams::water(d);
    fluid.sound_speed = 20.0;
    fluid.viscosity = 0.5;
    let width = 0.18f32;
    let height = 0.26f32;
    Scene {
        name: "jellyfish".into(),
        kind: SceneKind::Jellyfish,
        description: "paper Figs. 4-5: a pulsing bell-shaped membrane swims up through water"
            .into(),
        duration: 2.8,
        settle_time: 0.3,
        settle_damping: 30.0,
        output: OutputSettings {
            fps: 50.0,
            frames: true,
            ply: false,
            render: None,
        },
        fluid,
        tank: TankSettings::closed([width, height, width]),
        water: BlockSettings {
            min: [0.0, 0.0, 0.0],
            max: [width, height, width],
        },
        body: Some(BodySettings {
            shape: BodyShape::Bell {
                centre: [0.5 * width, 0.08, 0.5 * width],
                radius: 0.04,
            },
            spacing: l0,
            specific_gravity: 1.1,
            stiffness: 50.0,
            damping: 10.0,
            connection_radius: 4.1,
            fixed: FixedParticles::None,
            integrator: BodyIntegrator::Implicit,
            pulse: Some(PulseSettings {
                period: 0.5,
                contraction: 0.45,
                contract_fraction: 0.2,
            }),
        }),
        coupling: CouplingSettings {
            body_volumes: BodyVolumeModel::Lattice,
            ..CouplingSettings::default()
        },
    }
}

impl Scene {
    /// The scene as TOML.
    pub fn to_toml(&self) -> Result<String, SceneError> {
        toml::to_string(self).map_err(|e| SceneError::Invalid(e.to_string()))
    }

    /// Parses a scene from TOML text; `origin` names the source in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, SceneError> {
        toml::from_str(text).map_err(|e| {
            let message = e.to_string();
            let hint = typo_hint(e.message()).unwrap_or_default();
            SceneError::Invalid(format!("{origin}: {message}{hint}"))
        })
    }

    /// A copy with `key.path=value` applied. The key must exist; the value is parsed as TOML
    /// (a bare word that is not valid TOML is taken as a string), and integers are accepted
    /// where a float is expected. One assignment per call.
    pub fn with_override(&self, assignment: &str) -> Result<Self, SceneError> {
        let (key, raw) = assignment
            .split_once('=')
            .map(|(k, v)| (k.trim(), v.trim()))
            .filter(|(k, v)| !k.is_empty() && !v.is_empty())
            .ok_or_else(|| SceneError::MalformedOverride(assignment.to_string()))?;
        let mut root =
            toml::Value::try_from(self).map_err(|e| SceneError::Invalid(e.to_string()))?;
        let all_keys = key_paths(&root, "");
        let mut node = &mut root;
        for part in key.split('.') {
            node = node
                .as_table_mut()
                .and_then(|t| t.get_mut(part))
                .ok_or_else(|| SceneError::UnknownKey {
                    key: key.to_string(),
                    suggestion: nearest(key, &all_keys),
                })?;
        }
        let mut value = parse_value(raw);
        if let (toml::Value::Float(_), toml::Value::Integer(i)) = (&*node, &value) {
            value = toml::Value::Float(*i as f64);
        }
        *node = value;
        root.try_into().map_err(|e: toml::de::Error| {
            SceneError::Invalid(format!("--set {key}: {}", e.message()))
        })
    }
}

fn parse_value(raw: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()))
}

/// Every key path of a TOML tree (tables and leaves).
fn key_paths(value: &toml::Value, prefix: &str) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(table) = value.as_table() {
        for (k, v) in table {
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            out.extend(key_paths(v, &path));
            out.push(path);
        }
    }
    out
}

/// For serde's "unknown field `x`, expected one of `a`, `b`" messages: the nearest valid key.
fn typo_hint(message: &str) -> Option<String> {
    let rest = message.strip_prefix("unknown field `")?;
    let (field, rest) = rest.split_once('`')?;
    let candidates: Vec<String> = rest
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect();
    nearest(field, &candidates).map(|n| format!("did you mean `{n}`?"))
}

fn nearest(key: &str, candidates: &[String]) -> Option<String> {
    candidates
        .iter()
        .map(|c| (strsim::levenshtein(key, c), c))
        .filter(|(d, c)| *d <= (c.len() / 3).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scene_files_load_and_bad_ones_name_the_file_and_key() {
        let dir = std::env::temp_dir().join(format!("springsph-scene-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("mine.toml");
        let text = builtin("hydrostatic").unwrap().to_toml().unwrap();
        std::fs::write(&good, text.replace("duration = 1.0", "duration = 0.25")).unwrap();
        let scene = load_scene(good.to_str().unwrap()).unwrap();
        assert_eq!(scene.duration, 0.25);
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, text.replace("sound_speed", "sound_sped")).unwrap();
        let message = load_scene(bad.to_str().unwrap()).unwrap_err().to_string();
        assert!(
            message.contains("bad.toml") && message.contains("sound_sped"),
            "{message}"
        );
        assert!(message.contains("line"), "{message}");
        assert!(message.contains("did you mean `sound_speed`?"), "{message}");
        assert!(load_scene(dir.join("missing.toml").to_str().unwrap()).is_err());
        assert!(load_scene("no-such-scene").is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn every_builtin_round_trips_through_toml() {
        for name in builtin_names() {
            let scene = builtin(name).unwrap();
            let text = scene.to_toml().unwrap();
            assert_eq!(Scene::from_toml(&text, name).unwrap(), scene);
        }
    }

    #[test]
    fn overrides_change_values_and_reject_typos() {
        let s = builtin("dam-break").unwrap();
        let t = s.with_override("fluid.sound_speed=40").unwrap();
        assert_eq!(t.fluid.sound_speed, 40.0);
        let t = s
            .with_override("fluid.time_step={ fixed = { dt = 1e-4 } }")
            .unwrap();
        assert!(matches!(
            t.fluid.time_step,
            springsph_fluid::TimeStepPolicy::Fixed { .. }
        ));
        match s.with_override("fluid.sound_sped=40") {
            Err(SceneError::UnknownKey { suggestion, .. }) => {
                assert_eq!(suggestion.as_deref(), Some("fluid.sound_speed"))
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            s.with_override("fluid.sound_speed=fast"),
            Err(SceneError::Invalid(_))
        ));
        assert!(matches!(
            s.with_override("duration"),
            Err(SceneError::MalformedOverride(_))
        ));
        assert!(Scene::from_toml("name = 1", "x").is_err());
    }
}
