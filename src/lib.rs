#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

pub mod bench;
pub mod control;
pub mod dmp;
pub mod experiment;
pub mod graph;
pub mod learn;
pub mod math;
pub mod record;
pub mod skills;
pub mod spec;
pub mod world;
