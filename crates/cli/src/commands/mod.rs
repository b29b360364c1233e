//! One module per subcommand.

pub mod bench;
pub mod compare;
pub mod plot;
pub mod resume;
pub mod run;
pub mod show;
