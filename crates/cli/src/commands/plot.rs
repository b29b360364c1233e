//! `springsph plot`: redraws a run's plots from its `metrics.csv`.

use crate::error::CliError;
use std::path::Path;

/// `springsph plot DIR`.
pub fn command(dir: &Path, quiet: bool) -> Result<(), CliError> {
    let written = springsph_pictures::plots::write_plots(dir)?;
    if !quiet {
        println!(
            "{} plots (PNG and SVG) in {}",
            written.len() / 2,
            dir.join("plots").display()
        );
    }
    Ok(())
}
