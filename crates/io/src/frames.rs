//! Particle frames: ParaView's VTK XML `.vtu` with a `.pvd` series, and binary PLY.

use crate::atomic::{atomically, write_bytes};
use crate::error::OutputError;
use glam::Vec3;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataArray, DataSet, IOBuffer,
    UnstructuredGridPiece, Version, VertexNumbers,
};
use vtkio::Vtk;

/// Particle kinds as written in the `kind` array of the frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum ParticleKind {
    /// Fluid particles.
    Fluid = 0,
    /// Body particles.
    Body = 1,
    /// Wall particles.
    Wall = 2,
}

/// One particle set's per-particle arrays for a frame.
pub struct FrameData<'a> {
    /// Positions (m).
    pub positions: &'a [Vec3],
    /// Velocities (m/s).
    pub velocities: Option<&'a [Vec3]>,
    /// Densities (kg/m³).
    pub densities: Option<&'a [f32]>,
    /// Pressures (Pa).
    pub pressures: Option<&'a [f32]>,
    /// Stable particle ids.
    pub ids: Option<&'a [u32]>,
    /// What the particles are.
    pub kind: ParticleKind,
    /// Further per-particle scalars by name (e.g. `length_ratio_density`, `stretch`).
    pub extras: &'a [(&'a str, &'a [f32])],
}

impl FrameData<'_> {
    /// Every per-particle array has one value per particle.
    fn check(&self, path: &Path) -> Result<(), OutputError> {
        let n = self.positions.len();
        let lengths = [
            ("velocity", self.velocities.map(<[Vec3]>::len)),
            ("density", self.densities.map(<[f32]>::len)),
            ("pressure", self.pressures.map(<[f32]>::len)),
            ("id", self.ids.map(<[u32]>::len)),
        ];
        let extras = self.extras.iter().map(|(name, v)| (*name, Some(v.len())));
        for (name, len) in lengths.into_iter().chain(extras) {
            if len.is_some_and(|len| len != n) {
                return Err(OutputError::io(
                    path,
                    format!("array `{name}` has {len:?} values for {n} particles"),
                ));
            }
        }
        Ok(())
    }
}

fn flatten(v: &[Vec3]) -> Vec<f32> {
    v.iter().flat_map(|p| p.to_array()).collect()
}

/// Writes `data` as a VTK XML unstructured grid of vertex cells (ParaView: Point Gaussian).
pub fn write_vtu(path: &Path, data: &FrameData<'_>) -> Result<(), OutputError> {
    data.check(path)?;
    let n = data.positions.len();
    let mut point = vec![Attribute::DataArray(
        DataArray::scalars("kind", 1).with_data(vec![data.kind as u8; n]),
    )];
    if let Some(v) = data.velocities {
        point.push(Attribute::DataArray(
            DataArray::vectors("velocity").with_data(flatten(v)),
        ));
    }
    if let Some(d) = data.densities {
        point.push(Attribute::DataArray(
            DataArray::scalars("density", 1).with_data(d.to_vec()),
        ));
    }
    if let Some(p) = data.pressures {
        point.push(Attribute::DataArray(
            DataArray::scalars("pressure", 1).with_data(p.to_vec()),
        ));
    }
    for (name, values) in data.extras {
        point.push(Attribute::DataArray(
            DataArray::scalars(*name, 1).with_data(values.to_vec()),
        ));
    }
    if let Some(ids) = data.ids {
        point.push(Attribute::DataArray(
            DataArray::scalars("id", 1).with_data(ids.to_vec()),
        ));
    }
    let vtk = Vtk {
        version: Version::new((1, 0)),
        title: String::from("springsph particles"),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::inline(UnstructuredGridPiece {
            points: IOBuffer::F32(flatten(data.positions)),
            cells: Cells {
                cell_verts: VertexNumbers::XML {
                    connectivity: (0..n as u64).collect(),
                    offsets: (1..=n as u64).collect(),
                },
                types: vec![CellType::Vertex; n],
            },
            data: Attributes {
                point,
                cell: Vec::new(),
            },
        }),
    };
    atomically(path, |tmp| {
        vtk.export(tmp).map_err(|e| OutputError::io(path, e))
    })
}

/// Writes `data` as a binary little-endian PLY point cloud (Blender, Houdini, MeshLab): one
/// `vertex` element per particle with float `x y z`, `vx vy vz`, `density`, `pressure`, the
/// extras, uchar `kind` and uint `id` (those present).
pub fn write_ply(path: &Path, data: &FrameData<'_>) -> Result<(), OutputError> {
    data.check(path)?;
    use ply_rs_bw::ply::{
        Addable, DefaultElement, ElementDef, Encoding, Ply, Property, PropertyDef, PropertyType,
        ScalarType,
    };
    let mut ply = Ply::<DefaultElement>::new();
    ply.header.encoding = Encoding::BinaryLittleEndian;
    ply.header
        .comments
        .push(format!("springsph particles ({:?})", data.kind));
    let mut element = ElementDef::new("vertex".to_string());
    let mut floats: Vec<(String, Vec<f32>)> = Vec::new();
    let mut columns = |names: [&str; 3], v: &[Vec3]| {
        for (k, name) in names.iter().enumerate() {
            floats.push((name.to_string(), v.iter().map(|p| p[k]).collect()));
        }
    };
    columns(["x", "y", "z"], data.positions);
    if let Some(v) = data.velocities {
        columns(["vx", "vy", "vz"], v);
    }
    if let Some(d) = data.densities {
        floats.push(("density".into(), d.to_vec()));
    }
    if let Some(p) = data.pressures {
        floats.push(("pressure".into(), p.to_vec()));
    }
    for (name, values) in data.extras {
        floats.push((name.to_string(), values.to_vec()));
    }
    for (name, _) in &floats {
        element.properties.add(PropertyDef::new(
            name.clone(),
            PropertyType::Scalar(ScalarType::Float),
        ));
    }
    element.properties.add(PropertyDef::new(
        "kind".into(),
        PropertyType::Scalar(ScalarType::UChar),
    ));
    if data.ids.is_some() {
        element.properties.add(PropertyDef::new(
            "id".into(),
            PropertyType::Scalar(ScalarType::UInt),
        ));
    }
    ply.header.elements.add(element);
    let vertices: Vec<DefaultElement> = (0..data.positions.len())
        .map(|i| {
            let mut vertex = DefaultElement::new();
            for (name, values) in &floats {
                vertex.insert(name.clone(), Property::Float(values[i]));
            }
            vertex.insert("kind".into(), Property::UChar(data.kind as u8));
            if let Some(ids) = data.ids {
                vertex.insert("id".into(), Property::UInt(ids[i]));
            }
            vertex
        })
        .collect();
    ply.payload.insert("vertex".into(), vertices);
    atomically(path, |tmp| {
        let file = std::fs::File::create(tmp).map_err(|e| OutputError::io(path, e))?;
        let mut out = std::io::BufWriter::new(file);
        ply_rs_bw::writer::Writer::new()
            .write_ply(&mut out, &mut ply)
            .map_err(|e| OutputError::io(path, e))?;
        std::io::Write::flush(&mut out).map_err(|e| OutputError::io(path, e))
    })
}

/// Writes a ParaView `.pvd` collection listing `(time, file)` frames.
pub fn write_pvd(path: &Path, frames: &[(f64, PathBuf)]) -> Result<(), OutputError> {
    let mut text = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, file) in frames {
        let _ = writeln!(
            text,
            "    <DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{}\"/>",
            file.display()
        );
    }
    text.push_str("  </Collection>\n</VTKFile>\n");
    write_bytes(path, text.as_bytes())
}
