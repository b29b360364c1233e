//! The integration tests of springsph-scenes, one module per concern, in one test binary (one
//! link instead of one per file: the release build's thin LTO makes each link cost a minute).

mod bodies;
mod common;
mod elastic_gate;
mod emitters;
mod fuzz_scenes;
mod hard_cases;
mod lobovsky;
mod membrane;
mod mesh_bodies;
mod obstacles;
mod probes;
mod validation;
