//! Mesh files for `[[obstacles]]`: Wavefront OBJ (`tobj`) and STL, binary or ASCII (`stl_io`).

use crate::error::OutputError;
use glam::Vec3;
use springsph_scenes::{Scene, TriangleMesh};
use std::path::Path;

/// Reads a triangle mesh from an `.obj` or `.stl` file (by its extension): every object of an
/// OBJ file together, its faces fanned into triangles.
pub fn read_mesh(path: &Path) -> Result<TriangleMesh, OutputError> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let (vertices, triangles) = match extension.as_deref() {
        Some("obj") => read_obj(path)?,
        Some("stl") => read_stl(path)?,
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

fn read_obj(path: &Path) -> Result<Triangles, OutputError> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, _materials) =
        tobj::load_obj(path, &options).map_err(|e| OutputError::io(path, e))?;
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

fn read_stl(path: &Path) -> Result<Triangles, OutputError> {
    let mut file = std::fs::File::open(path).map_err(|e| OutputError::io(path, e))?;
    let mesh = stl_io::read_stl(&mut file).map_err(|e| OutputError::io(path, e))?;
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

/// Reads every mesh the scene's obstacles name that [`Scene::meshes`] does not hold yet, each
/// path relative to `base_dir` (the scene file's folder); the error names the obstacle's key.
pub fn load_meshes(scene: &mut Scene, base_dir: &Path) -> Result<(), OutputError> {
    let wanted: Vec<(usize, String)> = scene
        .obstacles
        .iter()
        .enumerate()
        .filter_map(|(k, o)| o.mesh.clone().map(|m| (k, m)))
        .collect();
    for (k, name) in wanted {
        if scene.meshes.contains_key(&name) {
            continue;
        }
        let mesh = read_mesh(&base_dir.join(&name)).map_err(|e| {
            springsph_scenes::SceneError::InvalidValue {
                key: format!("obstacles.{k}.mesh"),
                value: format!("{name:?}"),
                rule: format!("cannot be read: {e}"),
            }
        })?;
        scene.meshes.insert(name, mesh);
    }
    Ok(())
}
