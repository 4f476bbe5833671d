//! Running one experiment on many machines: the deterministic, cost-balanced
//! split of its runs into shards ([`shard`]) and the Slurm batch scripts that
//! run the shards as job arrays and merge their results ([`slurm`]).
//!
//! Everything here is pure: it takes plain numbers, strings and paths, reads
//! no file and starts no process, so that every machine computes the same
//! split and the same scripts from the experiment file alone.
//!
//! Where each part of sharding lives:
//!
//! | concept | home |
//! |---|---|
//! | which shard a run belongs to (`K/N`, the cost model) | [`shard`] |
//! | a plan's split into shards, as the runner uses it | `runner::sharding` |
//! | the text of the Slurm scripts | [`slurm`] |
//! | writing and submitting them (`neurointerface slurm`) | the binary's `commands/slurm.rs` |
//! | the paths of `slurm/`, `shards/` and the shard lock files | [`crate::results::Layout`] |
//! | running a shard, merging shards | `run --shard`, [`crate::runner::merge`] |
//! | a local single-node Slurm to test the scripts on | `scripts/slurm-testbed/` |

pub mod shard;
pub mod slurm;

pub use shard::{RunCost, ShardAssignment, ShardSpec, ShardSpecError};
