//! The fluid's surface as a triangle mesh (`output.surface`): splashsurf_lib's marching cubes
//! over the particles' SPH density, written per frame as Wavefront OBJ, which ParaView and
//! Blender both read.

use crate::atomic::write_bytes;
use crate::error::OutputError;
use glam::Vec3;
use splashsurf_lib::nalgebra::Vector3;
use splashsurf_lib::{reconstruct_surface, Parameters};
use springsph_scenes::TriangleMesh;
use std::fmt::Write as _;
use std::path::Path;

/// The reconstruction's settings, relative to the fluid's particle spacing `d`: each
/// particle a sphere of volume `d³` (radius `(3/(4π))^{1/3} d ≈ 0.62 d`), the kernel's support
/// four of those radii (splashsurf's usual), marching cubes of half a radius, and the surface
/// where the interpolated density falls to 0.6 of the rest density (splashsurf's default);
/// multi-threaded, with splashsurf's default spatial decomposition.
fn parameters(spacing: f32, rest_density: f32) -> Parameters<f32> {
    let radius = (3.0 / (4.0 * std::f32::consts::PI)).cbrt() * spacing;
    let mut parameters = Parameters::new(radius, 4.0 * radius, 0.5 * radius);
    parameters.rest_density = rest_density;
    parameters.iso_surface_threshold = 0.6;
    parameters
}

/// The closed surface around fluid particles at `positions` of lattice spacing `spacing` (m)
/// and rest density `rest_density` (kg/m³); `None` for no particles.
pub fn fluid_surface(
    positions: &[Vec3],
    spacing: f32,
    rest_density: f32,
) -> Result<Option<TriangleMesh>, OutputError> {
    if positions.is_empty() {
        return Ok(None);
    }
    let points: Vec<Vector3<f32>> = positions
        .iter()
        .map(|p| Vector3::new(p.x, p.y, p.z))
        .collect();
    let reconstruction =
        reconstruct_surface::<i64, f32>(&points, &parameters(spacing, rest_density))
            .map_err(|e| OutputError::Surface(format!("{e}")))?;
    let mesh = splashsurf_lib::mesh::TriMesh3d::from(reconstruction);
    let vertices = mesh
        .vertices
        .iter()
        .map(|v| Vec3::new(v.x, v.y, v.z))
        .collect();
    let triangles = mesh
        .triangles
        .iter()
        .map(|t| t.map(|i| i as u32))
        .collect::<Vec<_>>();
    if triangles.is_empty() {
        return Ok(None);
    }
    TriangleMesh::new(vertices, triangles)
        .map(Some)
        .map_err(OutputError::Surface)
}

/// Writes `mesh` to `path` as Wavefront OBJ (vertices in m, triangles 1-based), atomically.
pub fn write_obj(path: &Path, mesh: &TriangleMesh) -> Result<(), OutputError> {
    let mut text = String::with_capacity(40 * (mesh.vertices().len() + mesh.triangles().len()));
    text.push_str("# springsph fluid surface (m)\n");
    for v in mesh.vertices() {
        let _ = writeln!(text, "v {} {} {}", v.x, v.y, v.z);
    }
    for t in mesh.triangles() {
        let _ = writeln!(text, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    write_bytes(path, text.as_bytes())
}
