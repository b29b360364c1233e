//! Pictures of springsph runs without ParaView: a software point splatter ([`render`]), the
//! contact sheet of a run, plots of its metrics ([`plots`], PNG and SVG with an embedded
//! font), several runs side by side, and [`PictureSink`], the run sink that draws them.
//!
//! # Example
//! ```
//! use springsph_pictures::render::{contact_sheet, render, Splats};
//! use springsph_scenes::RenderSettings;
//! use glam::Vec3;
//!
//! let mut settings = RenderSettings::looking_at([0.0; 3], [1.0; 3]);
//! settings.width = 64;
//! settings.height = 48;
//! let red = |_: usize| [1.0, 0.0, 0.0];
//! let points = [Vec3::splat(0.5)];
//! let picture = render(&settings, &[Splats { positions: &points, radius: 0.1, color: &red }]);
//! let sheet = contact_sheet(&[picture.clone(), picture], 2).unwrap();
//! assert_eq!(sheet.dimensions(), (128, 48));
//! ```
#![warn(missing_docs)]

pub mod labels;
pub mod plots;
pub mod probe_plots;
pub mod render;
mod side_by_side;
mod sink;

pub use side_by_side::side_by_side;
pub use sink::PictureSink;
