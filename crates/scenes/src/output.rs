//! Output files: ParaView frames (VTK XML `.vtu` + a `.pvd` series), `metrics.csv`,
//! `summary.json`.

use crate::SceneError;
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
pub(crate) enum ParticleKind {
    Fluid = 0,
    Body = 1,
    Wall = 2,
}

/// One particle set's per-particle arrays for a frame.
pub(crate) struct FrameData<'a> {
    pub positions: &'a [Vec3],
    pub velocities: Option<&'a [Vec3]>,
    pub densities: Option<&'a [f32]>,
    pub pressures: Option<&'a [f32]>,
    pub ids: Option<&'a [u32]>,
    pub kind: ParticleKind,
    /// Further per-particle scalars by name (e.g. `length_ratio_density`, `stretch`).
    pub extras: &'a [(&'a str, &'a [f32])],
}

fn flatten(v: &[Vec3]) -> Vec<f32> {
    v.iter().flat_map(|p| p.to_array()).collect()
}

/// Writes `data` as a VTK XML unstructured grid of vertex cells (ParaView: Point Gaussian).
pub(crate) fn write_vtu(path: &Path, data: &FrameData<'_>) -> Result<(), SceneError> {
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
    vtk.export(path).map_err(|e| SceneError::io(path, e))
}

/// Writes a ParaView `.pvd` collection listing `(time, file)` frames.
pub(crate) fn write_pvd(path: &Path, frames: &[(f64, PathBuf)]) -> Result<(), SceneError> {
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
    std::fs::write(path, text).map_err(|e| SceneError::io(path, e))
}

/// A CSV table written at the end of a run.
#[derive(Debug, Default)]
pub(crate) struct CsvTable {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl CsvTable {
    pub(crate) fn push(&mut self, row: &[(&str, f64)]) {
        if self.header.is_empty() {
            self.header = row.iter().map(|(k, _)| k.to_string()).collect();
        }
        self.rows.push(row.iter().map(|(_, v)| *v).collect());
    }

    pub(crate) fn write(&self, path: &Path) -> Result<(), SceneError> {
        let mut text = self.header.join(",");
        text.push('\n');
        for row in &self.rows {
            let cells: Vec<String> = row.iter().map(|v| format!("{v}")).collect();
            text.push_str(&cells.join(","));
            text.push('\n');
        }
        std::fs::write(path, text).map_err(|e| SceneError::io(path, e))
    }
}
