//! Running one experiment on many machines: the deterministic, cost-balanced
//! split of its runs into shards ([`shard`]) and the Slurm batch scripts that
//! run the shards as job arrays and merge their results ([`slurm`]).
//!
//! Everything here is pure: it takes plain numbers and strings, reads no
//! file and starts no process, so that every machine computes the same
//! split and the same scripts from the experiment file alone.

pub mod shard;
pub mod slurm;

pub use shard::{RunCost, ShardAssignment, ShardSpec, ShardSpecError};
