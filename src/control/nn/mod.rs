//! Neural inverse model of the master robot (SPEC §7). Training lands with
//! its own issue; until then `feedforward: nn` is refused with a clear error.
