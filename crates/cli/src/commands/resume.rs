//! `springsph resume`: continues an interrupted run from its checkpoint.

use super::run::{print_summary, resume_in};
use crate::error::CliError;
use crate::terminal::report;
use indicatif::ProgressBar;
use std::path::Path;

/// `springsph resume DIR`.
pub fn command(
    dir: &Path,
    threads: Option<usize>,
    bar: &ProgressBar,
    quiet: bool,
) -> Result<(), CliError> {
    let summary = resume_in(dir, threads, &mut |p| report(bar, "", p));
    bar.finish_and_clear();
    let summary = summary?;
    if !quiet {
        print_summary(&summary);
        println!("output in {}", dir.display());
    }
    Ok(())
}
