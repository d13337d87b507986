//! Ashlar: annotation and review of heritage and building inspection data.
//!
//! Layers point one way (see `STYLE.md`):
//! `model` (plain data and camera math) ← `io` (file formats) and `algo` (CPU algorithms)
//! ← `demo` (the synthetic scene with ground truth) and `export` (project exports)
//! ← `render` (wgpu, feature `gpu`) ← `cli` (the command line) and `ui` (the desktop app,
//! feature `app`; the only place egui meets `render`).

pub mod algo;
pub mod cli;
pub mod demo;
pub mod export;
#[cfg(feature = "sam")]
pub mod inference;
pub mod io;
pub mod model;
#[cfg(feature = "gpu")]
pub mod render;
#[cfg(test)]
mod test_scratch;
#[cfg(feature = "app")]
pub mod ui;
