//! hx's integration tests, one module per area, linked into one test binary (`cargo test --test it`): one
//! link of hx and its dependencies instead of one per file. Run one area with a filter, e.g.
//! `cargo test --test it -- grasp::` (a filter matches any test whose path contains it).

mod badinput;
mod benchmark;
mod cli;
mod common;
mod dmp;
mod dome;
mod eval;
mod explore;
mod explore_sim;
mod frame;
mod fuzz;
mod grasp;
mod hand;
mod log;
mod manipulate;
mod objects;
mod params;
mod record;
mod ros2;
mod sim;
