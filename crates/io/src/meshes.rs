//! Mesh files for `[[obstacles]]` and mesh bodies: Wavefront OBJ (`tobj`) and STL, binary or ASCII (`stl_io`).

use crate::error::OutputError;
use glam::Vec3;
use springsph_scenes::{builtin_mesh_file, BodyShape, Scene, TriangleMesh};
use std::path::Path;

/// Reads a triangle mesh from an `.obj` or `.stl` file (by its extension): every object of an
/// OBJ file together, its faces fanned into triangles (materials are not read).
pub fn read_mesh(path: &Path) -> Result<TriangleMesh, OutputError> {
    let bytes = std::fs::read(path).map_err(|e| OutputError::io(path, e))?;
    parse_mesh(path, &bytes)
}

/// Parses the bytes of a mesh file named `path` (its extension says the format).
pub fn parse_mesh(path: &Path, bytes: &[u8]) -> Result<TriangleMesh, OutputError> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let (vertices, triangles) = match extension.as_deref() {
        Some("obj") => read_obj(path, bytes)?,
        Some("stl") => read_stl(path, bytes)?,
        _ => {
            return Err(OutputError::io(
                path,
                "is neither .obj nor .stl, the mesh formats springsph reads",
            ))
        }
    };
    TriangleMesh::new(vertices, triangles).map_err(|e| OutputError::io(path, e))
}

type Triangles = (Vec<Vec3>, Vec<[u32; 3]>);

fn read_obj(path: &Path, bytes: &[u8]) -> Result<Triangles, OutputError> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, _materials) = tobj::load_obj_buf(&mut &bytes[..], &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| OutputError::io(path, e))?;
    let (mut vertices, mut triangles) = (Vec::new(), Vec::new());
    for model in models {
        let offset = vertices.len() as u32;
        let mesh = model.mesh;
        vertices.extend(
            mesh.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        triangles.extend(
            mesh.indices
                .chunks_exact(3)
                .map(|t| [t[0] + offset, t[1] + offset, t[2] + offset]),
        );
    }
    Ok((vertices, triangles))
}

fn read_stl(path: &Path, bytes: &[u8]) -> Result<Triangles, OutputError> {
    let mesh =
        stl_io::read_stl(&mut std::io::Cursor::new(bytes)).map_err(|e| OutputError::io(path, e))?;
    let vertices = mesh
        .vertices
        .iter()
        .map(|v| Vec3::new(v[0], v[1], v[2]))
        .collect();
    let triangles = mesh
        .faces
        .iter()
        .map(|f| f.vertices.map(|i| i as u32))
        .collect();
    Ok((vertices, triangles))
}

/// Each mesh file the scene names (obstacles' `mesh`, bodies' `shape.mesh`) with the key
/// that names it.
fn wanted_meshes(scene: &Scene) -> Vec<(String, String)> {
    let obstacles = scene
        .obstacles
        .iter()
        .enumerate()
        .filter_map(|(k, o)| Some((format!("obstacles.{k}.mesh"), o.mesh.clone()?)));
    let bodies = scene
        .bodies
        .iter()
        .enumerate()
        .filter_map(|(k, b)| match &b.shape {
            BodyShape::Mesh { mesh, .. } => Some((format!("bodies.{k}.shape.mesh"), mesh.clone())),
            _ => None,
        });
    obstacles.chain(bodies).collect()
}

/// Reads every mesh the scene's obstacles and bodies name that [`Scene::meshes`] does not
/// hold yet, each path relative to `base_dir` (the scene file's folder); the error names the
/// key.
pub fn load_meshes(scene: &mut Scene, base_dir: &Path) -> Result<(), OutputError> {
    for (key, name) in wanted_meshes(scene) {
        if !scene.meshes.contains_key(&name) {
            insert(scene, &key, &name, read_mesh(&base_dir.join(&name)))?;
        }
    }
    Ok(())
}

/// Reads the meshes a built-in scene names from the copies compiled into the scene library
/// ([`springsph_scenes::builtin_mesh_file`]); a mesh no built-in scene has is left for
/// [`load_meshes`].
pub fn load_builtin_meshes(scene: &mut Scene) -> Result<(), OutputError> {
    for (key, name) in wanted_meshes(scene) {
        if let (Some(bytes), false) = (builtin_mesh_file(&name), scene.meshes.contains_key(&name)) {
            insert(scene, &key, &name, parse_mesh(Path::new(&name), bytes))?;
        }
    }
    Ok(())
}

fn insert(
    scene: &mut Scene,
    key: &str,
    name: &str,
    mesh: Result<TriangleMesh, OutputError>,
) -> Result<(), OutputError> {
    let mesh = mesh.map_err(|e| springsph_scenes::SceneError::InvalidValue {
        key: key.to_string(),
        value: format!("{name:?}"),
        rule: format!("cannot be read: {e}"),
    })?;
    scene.meshes.insert(name.to_string(), mesh);
    Ok(())
}
