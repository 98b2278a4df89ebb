//! The `babbler` command's modules: its arguments, its commands' wiring
//! and printing.

pub(crate) mod args;
pub(crate) mod commands;
pub(crate) mod study;
