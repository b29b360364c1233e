//! Checks a scene before anything is built: every rule names the scene key it is about, so a
//! user sees `fluid.particle_spacing = -1: must be finite and > 0`, not a solver's internal
//! name. The solvers check their inputs again (typed errors, never a panic); this layer makes
//! the message point at the file.

use crate::error::SceneError;
use crate::model::{
    BodySettings, BodyShape, CouplingSettings, EmitterSettings, FixedParticles, MeshFill,
    RenderSettings, Scene, TankSettings,
};
use glam::Vec3;
use springsph_fluid::{FluidError, TimeStepPolicy};

/// Most particles (fluid, walls and body together) a scene may ask for: about 6 GB of state
/// and neighbour lists, a quarter of this project's 24 GB machines.
pub const MAX_PARTICLES: u64 = 20_000_000;

fn invalid(key: &str, value: impl std::fmt::Display, rule: &str) -> SceneError {
    SceneError::InvalidValue {
        key: key.to_string(),
        value: value.to_string(),
        rule: rule.to_string(),
    }
}

fn positive(key: &str, value: f64) -> Result<(), SceneError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(key, value, "must be finite and > 0"))
    }
}

fn non_negative(key: &str, value: f64) -> Result<(), SceneError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(invalid(key, value, "must be finite and >= 0"))
    }
}

fn finite3(key: &str, v: [f32; 3]) -> Result<(), SceneError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(invalid(key, format!("{v:?}"), "must be finite"))
    }
}

/// A box `[min, max]` with `min < max` on every axis.
fn ordered_box(key: &str, min: [f32; 3], max: [f32; 3]) -> Result<(), SceneError> {
    finite3(&format!("{key}.min"), min)?;
    finite3(&format!("{key}.max"), max)?;
    if (0..3).all(|k| min[k] < max[k]) {
        Ok(())
    } else {
        Err(invalid(
            &format!("{key}.max"),
            format!("{max:?}"),
            &format!("must exceed {key}.min = {min:?} on every axis"),
        ))
    }
}

/// `[lo, hi]` lies inside `[min, max]`.
fn inside(lo: [f32; 3], hi: [f32; 3], min: [f32; 3], max: [f32; 3]) -> bool {
    (0..3).all(|k| lo[k] >= min[k] && hi[k] <= max[k])
}

/// The fluid parameters' own check, with its names turned into scene keys.
fn fluid_key(e: FluidError, scene: &Scene) -> SceneError {
    match e {
        FluidError::InvalidParameter { name, value, rule } => {
            let key = match (name, scene.fluid.time_step) {
                ("time_step.dt", _) => "fluid.time_step.fixed.dt".to_string(),
                (n, TimeStepPolicy::Adaptive { .. }) if n.starts_with("time_step.") => {
                    format!("fluid.time_step.adaptive.{}", &n["time_step.".len()..])
                }
                (n, _) => format!("fluid.{n}"),
            };
            invalid(&key, value, rule)
        }
        other => other.into(),
    }
}

impl Scene {
    /// Checks every value against its rule (positive spacings, masses, densities and times;
    /// support radius at least the spacing; water and body inside the tank; at most
    /// [`MAX_PARTICLES`] particles; …). The error names the key, the value and the rule.
    pub fn validate(&self) -> Result<(), SceneError> {
        positive("duration", self.duration)?;
        non_negative("settle_time", self.settle_time)?;
        non_negative("settle_damping", f64::from(self.settle_damping))?;
        positive("output.fps", self.output.fps)?;
        if let Some(r) = &self.output.render {
            validate_render(r)?;
        }
        self.fluid.validate().map_err(|e| fluid_key(e, self))?;
        let d = self.fluid.particle_spacing;
        // Each particle has about 4.2 (h/d)³ neighbours: at 5 d, some 520.
        if self.fluid.support_radius > 5.0 * d {
            return Err(invalid(
                "fluid.support_radius",
                self.fluid.support_radius,
                "must be at most 5 × fluid.particle_spacing (2 × is usual; neighbour lists grow with its cube)",
            ));
        }
        let mut total = validate_tank_and_water(self)?;
        for (k, body) in self.bodies.iter().enumerate() {
            total += validate_body(self, body, &format!("bodies.{k}"))?;
        }
        for (k, emitter) in self.emitters.iter().enumerate() {
            total += validate_emitter(emitter, &self.tank, d, &format!("emitters.{k}"))?;
        }
        validate_coupling(&self.coupling)?;
        validate_probes(self)?;
        total += validate_obstacles(self)?;
        if total > MAX_PARTICLES as f64 {
            return Err(invalid(
                "fluid.particle_spacing",
                d,
                &format!(
                    "the scene would hold about {total:.2e} particles, more than the {MAX_PARTICLES} allowed: use a larger spacing or a smaller tank"
                ),
            ));
        }
        Ok(())
    }
}

/// The obstacles: named, ordered boxes with a friction factor in [0, 1]; returns about how
/// many wall particles they make.
fn validate_obstacles(scene: &Scene) -> Result<f64, SceneError> {
    let d = f64::from(scene.fluid.particle_spacing);
    let layers = f64::from(scene.tank.wall_layers);
    let mut total = 0.0;
    for (k, obstacle) in scene.obstacles.iter().enumerate() {
        let key = format!("obstacles.{k}");
        if obstacle.name.trim().is_empty() {
            return Err(invalid(&format!("{key}.name"), "\"\"", "must not be empty"));
        }
        if scene.obstacles[..k].iter().any(|o| o.name == obstacle.name) {
            return Err(invalid(
                &format!("{key}.name"),
                format!("{:?}", obstacle.name),
                "must differ from every other obstacle's name",
            ));
        }
        let f = obstacle.friction;
        if !(0.0..=1.0).contains(&f) {
            return Err(invalid(&format!("{key}.friction"), f, "must be in [0, 1]"));
        }
        let (min, max) = match (&obstacle.bounds, &obstacle.mesh) {
            (Some(b), None) => {
                ordered_box(&format!("{key}.box"), b.min, b.max)?;
                (b.min, b.max)
            }
            (None, Some(_)) => {
                positive(&format!("{key}.scale"), f64::from(obstacle.scale))?;
                finite3(&format!("{key}.translation"), obstacle.translation)?;
                // Its size is known once the mesh is read; counted as the tank's.
                (scene.tank.min, scene.tank.max)
            }
            _ => {
                return Err(invalid(
                    &key,
                    format!("{:?}", obstacle.name),
                    "needs exactly one of box = { min, max } and mesh = \"FILE\"",
                ))
            }
        };
        let [a, b, c] = [0, 1, 2].map(|i| f64::from(max[i] - min[i]));
        total += 2.0 * (a * b + b * c + c * a) * layers / (d * d);
    }
    Ok(total)
}

/// The probes: unique names that suit a CSV header, one kind each, inside the tank.
fn validate_probes(scene: &Scene) -> Result<(), SceneError> {
    positive("output.probe_rate", scene.output.probe_rate)?;
    let (lo, hi) = (scene.tank.min, scene.tank.max);
    for (k, probe) in scene.probes.iter().enumerate() {
        let key = format!("probes.{k}");
        let name = &probe.name;
        let plain = |c: char| c.is_ascii_alphanumeric() || "_-.".contains(c);
        if name.is_empty() || !name.chars().all(plain) || name == "t_s" {
            return Err(invalid(
                &format!("{key}.name"),
                format!("{name:?}"),
                "must be letters, digits, '_', '-' or '.' (a column of probes.csv), not \"t_s\"",
            ));
        }
        if scene.probes[..k].iter().any(|other| &other.name == name) {
            return Err(invalid(
                &format!("{key}.name"),
                format!("{name:?}"),
                "must differ from every other probe's name",
            ));
        }
        match (probe.height, probe.pressure) {
            (Some(h), None) => {
                let within = |v: f32, a: f32, b: f32| v.is_finite() && v >= a && v <= b;
                if !(within(h.x, lo[0], hi[0]) && within(h.z, lo[2], hi[2])) {
                    return Err(invalid(
                        &format!("{key}.height"),
                        format!("{{ x = {}, z = {} }}", h.x, h.z),
                        &format!(
                            "must lie inside the tank: x in [{}, {}], z in [{}, {}]",
                            lo[0], hi[0], lo[2], hi[2]
                        ),
                    ));
                }
            }
            (None, Some(p)) => {
                finite3(&format!("{key}.pressure.position"), p.position)?;
                if !inside(p.position, p.position, lo, hi) {
                    return Err(invalid(
                        &format!("{key}.pressure.position"),
                        format!("{:?}", p.position),
                        &format!(
                            "must lie inside the tank {lo:?}..{hi:?} (its faces included, where wall sensors sit)"
                        ),
                    ));
                }
            }
            _ => {
                return Err(invalid(
                    &key,
                    format!("{name:?}"),
                    "needs exactly one of height = { x, z } and pressure = { position }",
                ))
            }
        }
    }
    Ok(())
}

/// The picture settings: a sane picture size, field of view and camera.
fn validate_render(r: &RenderSettings) -> Result<(), SceneError> {
    let ok = r.width > 0
        && r.height > 0
        && r.width <= 8192
        && r.height <= 8192
        && r.fov_deg > 1.0
        && r.fov_deg < 170.0
        && Vec3::from_array(r.eye).is_finite()
        && Vec3::from_array(r.target).is_finite()
        && Vec3::from_array(r.eye) != Vec3::from_array(r.target);
    if ok {
        Ok(())
    } else {
        Err(SceneError::Invalid(
            "output.render: width and height 1–8192, fov_deg in (1, 170), eye ≠ target".into(),
        ))
    }
}

/// The tank and the water in it; returns about how many fluid and wall particles they make.
fn validate_tank_and_water(scene: &Scene) -> Result<f64, SceneError> {
    let d = scene.fluid.particle_spacing;
    let tank = &scene.tank;
    ordered_box("tank", tank.min, tank.max)?;
    if tank.wall_layers == 0 {
        return Err(invalid(
            "tank.wall_layers",
            0,
            "must be at least 1 (the walls hold the water)",
        ));
    }
    non_negative("tank.floor_friction", f64::from(tank.floor_friction))?;
    non_negative("tank.side_friction", f64::from(tank.side_friction))?;
    let water = &scene.water;
    ordered_box("water", water.min, water.max)?;
    if !inside(water.min, water.max, tank.min, tank.max) {
        return Err(invalid(
            "water",
            format!("{:?}..{:?}", water.min, water.max),
            &format!("must lie inside the tank {:?}..{:?}", tank.min, tank.max),
        ));
    }
    let extent = |lo: [f32; 3], hi: [f32; 3], k: usize| f64::from(hi[k] - lo[k]);
    let d64 = f64::from(d);
    let water_count: f64 = (0..3)
        .map(|k| (extent(water.min, water.max, k) / d64).floor())
        .product();
    if water_count < 1.0 {
        return Err(invalid(
            "water",
            format!("{:?}..{:?}", water.min, water.max),
            "holds no fluid particle at fluid.particle_spacing: make it at least one spacing on every axis",
        ));
    }
    let [a, b, c] = [0, 1, 2].map(|k| extent(tank.min, tank.max, k));
    let wall_count = 2.0 * (a * b + b * c + c * a) * f64::from(tank.wall_layers) / (d64 * d64);
    Ok(water_count + wall_count)
}

/// The body at scene key `key` (`bodies.K`): its own values, its extent inside the tank and its
/// pulse; returns about how many particles it has.
fn validate_body(scene: &Scene, body: &BodySettings, key: &str) -> Result<f64, SceneError> {
    let tank = &scene.tank;
    let k = |name: &str| format!("{key}.{name}");
    positive(&k("spacing"), f64::from(body.spacing))?;
    positive(&k("specific_gravity"), f64::from(body.specific_gravity))?;
    non_negative(&k("stiffness"), f64::from(body.stiffness))?;
    non_negative(&k("damping"), f64::from(body.damping))?;
    positive(&k("connection_radius"), f64::from(body.connection_radius))?;
    // A multiple of the spacing: below 1 no spring joins neighbours, and the springs
    // per particle grow with its cube.
    if !(1.0..=8.0).contains(&body.connection_radius) {
        return Err(invalid(
            &k("connection_radius"),
            body.connection_radius,
            "must be in [1, 8] (a multiple of the body's spacing)",
        ));
    }
    validate_material(body, key)?;
    if let FixedParticles::Above(height) = body.fixed {
        if !height.is_finite() {
            return Err(invalid(&k("fixed.above"), height, "must be finite (m)"));
        }
    }
    let (lo, hi, count) = body_extent(scene, &body.shape, body.spacing, key)?;
    if !inside(lo, hi, tank.min, tank.max) {
        return Err(invalid(
            &k("shape"),
            format!("{lo:?}..{hi:?}"),
            &format!(
                "the body must lie inside the tank {:?}..{:?}",
                tank.min, tank.max
            ),
        ));
    }
    if let Some(p) = &body.pulse {
        positive(&k("pulse.period"), p.period)?;
        if !(p.contraction.is_finite() && (0.0..1.0).contains(&p.contraction)) {
            return Err(invalid(
                &k("pulse.contraction"),
                p.contraction,
                "must be in [0, 1): the share of the rest length taken away",
            ));
        }
        if !(p.contract_fraction.is_finite()
            && p.contract_fraction > 0.0
            && p.contract_fraction < 1.0)
        {
            return Err(invalid(
                &k("pulse.contract_fraction"),
                p.contract_fraction,
                "must be in (0, 1): the share of the period spent contracting",
            ));
        }
    }
    Ok(count)
}

/// The bounding box of a body's particle centres and about how many particles it has.
fn body_extent(
    scene: &Scene,
    shape: &BodyShape,
    l0: f32,
    key: &str,
) -> Result<([f32; 3], [f32; 3], f64), SceneError> {
    let k = |name: &str| format!("{key}.{name}");
    match shape {
        BodyShape::Sheet {
            min,
            nx,
            nz,
            layers,
        } => {
            finite3(&k("shape.sheet.min"), *min)?;
            if *nx < 2 || *nz < 2 || *layers < 1 {
                return Err(invalid(
                    &k("shape.sheet"),
                    format!("nx = {nx}, nz = {nz}, layers = {layers}"),
                    "needs nx, nz >= 2 and layers >= 1",
                ));
            }
            let size = |n: usize| (n - 1) as f32 * l0;
            let hi = [
                min[0] + size(*nx),
                min[1] + size(*layers),
                min[2] + size(*nz),
            ];
            let count = (*nx as f64) * (*nz as f64) * (*layers as f64);
            Ok((*min, hi, count))
        }
        BodyShape::Box { min, counts } => {
            finite3(&k("shape.box.min"), *min)?;
            if counts.iter().any(|&n| n < 2) {
                return Err(invalid(
                    &k("shape.box.counts"),
                    format!("{counts:?}"),
                    "needs at least 2 particles on every axis",
                ));
            }
            let hi = [0, 1, 2].map(|k| min[k] + (counts[k] - 1) as f32 * l0);
            let count = counts.iter().map(|&n| n as f64).product();
            Ok((*min, hi, count))
        }
        BodyShape::Bell { centre, radius } => {
            finite3(&k("shape.bell.centre"), *centre)?;
            positive(&k("shape.bell.radius"), f64::from(*radius))?;
            if *radius < 2.0 * l0 {
                return Err(invalid(
                    &k("shape.bell.radius"),
                    radius,
                    "must be at least 2 × the body's spacing",
                ));
            }
            let lo = [centre[0] - radius, centre[1], centre[2] - radius];
            let hi = [centre[0] + radius, centre[1] + radius, centre[2] + radius];
            let r = f64::from(*radius / l0);
            Ok((lo, hi, 2.0 * std::f64::consts::PI * r * r))
        }
        BodyShape::Mesh {
            mesh,
            fill,
            scale,
            translation,
        } => {
            if mesh.trim().is_empty() {
                return Err(invalid(
                    &k("shape.mesh"),
                    "\"\"",
                    "must name an .obj or .stl file",
                ));
            }
            positive(&k("shape.scale"), f64::from(*scale))?;
            finite3(&k("shape.translation"), *translation)?;
            // Its size is known once the mesh is read (building refuses an unread one).
            let Some(loaded) = scene.meshes.get(mesh) else {
                return Ok((scene.tank.min, scene.tank.max, 0.0));
            };
            let (lo, hi) = loaded
                .transformed(*scale, Vec3::from_array(*translation))
                .bounds();
            let size = (hi - lo) / l0 + Vec3::ONE;
            let count = match fill {
                MeshFill::Solid => f64::from(size.x) * f64::from(size.y) * f64::from(size.z),
                MeshFill::Shell => {
                    2.0 * f64::from(size.x * size.y + size.y * size.z + size.z * size.x)
                }
            };
            Ok((lo.to_array(), hi.to_array(), count))
        }
    }
}

/// The emitter at scene key `key`: inside the tank, pouring somewhere at a positive speed for
/// a positive time; returns about how many particles it pours.
fn validate_emitter(
    e: &EmitterSettings,
    tank: &TankSettings,
    d: f32,
    key: &str,
) -> Result<f64, SceneError> {
    let k = |name: &str| format!("{key}.{name}");
    finite3(&k("position"), e.position)?;
    if !inside(e.position, e.position, tank.min, tank.max) {
        return Err(invalid(
            &k("position"),
            format!("{:?}", e.position),
            &format!("must lie inside the tank {:?}..{:?}", tank.min, tank.max),
        ));
    }
    finite3(&k("direction"), e.direction)?;
    if Vec3::from_array(e.direction).length() == 0.0 {
        return Err(invalid(&k("direction"), "[0, 0, 0]", "must not be zero"));
    }
    positive(&k("speed"), f64::from(e.speed))?;
    positive(&k("radius"), f64::from(e.radius))?;
    non_negative(&k("start"), e.start)?;
    if !(e.stop.is_finite() && e.stop > e.start) {
        return Err(invalid(
            &k("stop"),
            e.stop,
            "must be finite and after start",
        ));
    }
    let (d, r) = (f64::from(d), f64::from(e.radius));
    let layer = std::f64::consts::PI * (r / d + 1.0).powi(2);
    Ok(layer * ((e.stop - e.start) * f64::from(e.speed) / d + 1.0))
}

/// The clamps of the length-ratio density.
fn validate_coupling(coupling: &CouplingSettings) -> Result<(), SceneError> {
    positive(
        "coupling.min_length_ratio_density",
        f64::from(coupling.min_length_ratio_density),
    )?;
    positive(
        "coupling.max_length_ratio_density",
        f64::from(coupling.max_length_ratio_density),
    )?;
    non_negative(
        "coupling.contact_stiffness",
        f64::from(coupling.contact_stiffness),
    )?;
    if coupling.min_length_ratio_density > coupling.max_length_ratio_density {
        return Err(invalid(
            "coupling.min_length_ratio_density",
            coupling.min_length_ratio_density,
            "must not exceed coupling.max_length_ratio_density",
        ));
    }
    Ok(())
}

/// A body's `material`: its own ranges, a lattice shape, and no `stiffness` or `damping`
/// beside it (they would be silently replaced).
fn validate_material(body: &BodySettings, key: &str) -> Result<(), SceneError> {
    let Some(m) = &body.material else {
        return Ok(());
    };
    let k = |name: &str| format!("{key}.{name}");
    for (name, value) in [("stiffness", body.stiffness), ("damping", body.damping)] {
        if value != 0.0 {
            return Err(invalid(
                &k(name),
                value,
                &format!("must be left out when {key}.material gives the springs"),
            ));
        }
    }
    let lattice = match &body.shape {
        BodyShape::Bell { .. } => false,
        BodyShape::Mesh { fill, .. } => *fill == MeshFill::Solid,
        BodyShape::Sheet { .. } | BodyShape::Box { .. } => true,
    };
    if !lattice {
        return Err(invalid(
            &k("material"),
            "a material",
            "needs a box, a sheet or a solid mesh (a cubic lattice): a bell's or a shell's springs take stiffness and damping",
        ));
    }
    positive(&k("material.youngs_modulus"), m.youngs_modulus)?;
    if !(0.0..0.5).contains(&m.poisson_ratio) {
        return Err(invalid(
            &k("material.poisson_ratio"),
            m.poisson_ratio,
            "must be in [0, 0.5)",
        ));
    }
    non_negative(&k("material.damping_ratio"), m.damping_ratio)?;
    springsph_softbody::CubicLattice::new(f64::from(body.connection_radius)).map_err(|e| {
        invalid(
            &k("connection_radius"),
            body.connection_radius,
            &format!("does not suit a material's lattice: {e}"),
        )
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::builtin::{builtin, builtin_names};

    fn error(name: &str, set: &str) -> String {
        let scene = builtin(name).unwrap().with_override(set).unwrap();
        scene.validate().unwrap_err().to_string()
    }

    #[test]
    fn every_builtin_scene_is_valid() {
        for name in builtin_names() {
            builtin(name).unwrap().validate().unwrap();
        }
    }

    #[test]
    fn bad_values_name_their_key_and_rule() {
        for (scene, set, key, rule) in [
            (
                "membrane",
                "fluid.particle_spacing=-1",
                "fluid.particle_spacing",
                "> 0",
            ),
            (
                "membrane",
                "fluid.support_radius=1e9",
                "fluid.support_radius",
                "at most",
            ),
            (
                "membrane",
                "fluid.support_radius=0.08",
                "fluid.support_radius",
                "at most 5",
            ),
            (
                "membrane",
                "fluid.particle_spacing=0",
                "fluid.particle_spacing",
                "> 0",
            ),
            (
                "membrane",
                "fluid.support_radius=0.001",
                "fluid.support_radius",
                "particle_spacing",
            ),
            (
                "membrane",
                "fluid.rest_density=0",
                "fluid.rest_density",
                "> 0",
            ),
            (
                "membrane",
                "fluid.time_step={fixed={dt=0}}",
                "fluid.time_step.fixed.dt",
                "> 0",
            ),
            (
                "membrane",
                "fluid.time_step.adaptive.cfl=-1",
                "fluid.time_step.adaptive.cfl",
                "> 0",
            ),
            (
                "membrane",
                "bodies.0.specific_gravity=0",
                "bodies.0.specific_gravity",
                "> 0",
            ),
            (
                "membrane",
                "bodies.0.spacing=-0.01",
                "bodies.0.spacing",
                "> 0",
            ),
            (
                "membrane",
                "bodies.0.connection_radius=0.9",
                "bodies.0.connection_radius",
                "[1, 8]",
            ),
            ("membrane", "duration=0", "duration", "> 0"),
            ("membrane", "water.max=[5,5,5]", "water", "inside the tank"),
            (
                "membrane",
                "bodies.0.shape={sheet={min=[5,5,5],nx=3,nz=3,layers=1}}",
                "bodies.0.shape",
                "inside the tank",
            ),
            (
                "membrane",
                "tank.max=[1000,1000,1000]",
                "fluid.particle_spacing",
                "particles",
            ),
            (
                "falling-box",
                "bodies.0.shape.box.counts=[1,4,4]",
                "bodies.0.shape.box.counts",
                "at least 2",
            ),
            (
                "jellyfish",
                "bodies.0.pulse.contraction=1.5",
                "bodies.0.pulse.contraction",
                "[0, 1)",
            ),
            (
                "dam-break",
                "tank.wall_layers=0",
                "tank.wall_layers",
                "at least 1",
            ),
            (
                "dam-break",
                "coupling.min_length_ratio_density=2",
                "coupling.min_length_ratio_density",
                "max_length_ratio_density",
            ),
        ] {
            let message = error(scene, set);
            assert!(
                message.contains(&format!("`{key}`")) && message.contains(rule),
                "{scene} --set {set}: {message}"
            );
        }
    }
}
