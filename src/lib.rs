//! Ashlar: annotation and review of heritage and building inspection data.
//!
//! Layers point one way (see `STYLE.md`):
//! `model` (plain data and camera math) ← `io` (file formats) and `algo` (CPU algorithms)
//! ← `demo` (the synthetic scene with ground truth) ← `cli` (the command line) and `ui`
//! (the desktop app, feature `app`).

pub mod algo;
pub mod cli;
pub mod demo;
#[cfg(feature = "sam")]
pub mod inference;
pub mod io;
pub mod model;
#[cfg(feature = "app")]
pub mod ui;
