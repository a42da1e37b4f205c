#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod control;
pub mod dmp;
pub mod error;
pub mod eval;
pub mod explore;
pub mod frame;
pub mod grasp;
pub mod hand;
pub mod inspect;
pub mod kind;
pub mod log;
pub mod output;
pub mod sim;

pub use error::{Error, Result};
