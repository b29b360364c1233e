//! The files of a springsph run: ParaView frames (VTK XML `.vtu` and `.pvd` series), binary
//! PLY, `metrics.csv`, `summary.json`, checkpoints, atomic writes, scene files and the OBJ
//! and STL meshes they name ([`load_meshes`]), the fluid's surface as a mesh
//! ([`fluid_surface`], with splashsurf_lib, written per frame with `output.surface`), and
//! [`FolderSink`], the run sink that writes them into an [`OutputFolder`].
//!
//! Every file is written under a temporary name and renamed ([`atomically`]), so a killed
//! run leaves no torn file; the next run into the folder removes the temporaries.
//!
//! # Example
//! ```
//! use springsph_io::{FolderSink, OutputFolder};
//! use springsph_scenes::{builtin, run, RunOptions};
//!
//! let dir = std::env::temp_dir().join(format!("springsph-io-doc-{}", std::process::id()));
//! let scene = builtin("hydrostatic")?
//!     .with_override("duration=0.002")?
//!     .with_override("fluid.particle_spacing=0.02")?
//!     .with_override("fluid.support_radius=0.04")?;
//! let mut files = FolderSink::new(OutputFolder::new(&dir), true);
//! run(&scene, &RunOptions::default(), &mut [&mut files])?;
//! assert!(files.folder().holds_finished_run());
//! assert!(dir.join("frames/frame_00000.vtu").exists());
//! # std::fs::remove_dir_all(&dir).ok();
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

mod atomic;
mod checkpoint;
mod csv;
mod error;
mod folder;
mod frames;
mod meshes;
mod scene_file;
mod sink;
mod surface;

pub use atomic::{atomically, is_partial, remove_partials, write_bytes};
pub use checkpoint::{read_checkpoint, write_checkpoint};
pub use csv::{parse_csv, read_csv, to_csv};
pub use error::OutputError;
pub use folder::OutputFolder;
pub use frames::{write_ply, write_pvd, write_vtu, FrameData, ParticleKind};
pub use meshes::{load_builtin_meshes, load_meshes, parse_mesh, read_mesh};
pub use scene_file::load_scene;
pub use sink::{write_body_frame, write_fluid_frame, FolderSink};
pub use surface::{fluid_surface, write_obj};
