//! The integration tests of springsph (the command), one module per concern, in one test binary (one
//! link instead of one per file: the release build's thin LTO makes each link cost a minute).

mod robustness;
mod scene_files;
