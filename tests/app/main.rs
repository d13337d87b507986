//! The desktop app driven through egui_kittest with the wgpu renderer (lavapipe on CI):
//! the real `AshlarApp`, real clicks and keys, snapshots of the main states.

#![allow(clippy::unwrap_used)]

mod project;
mod support;
mod view3d;
mod workflow;

use egui_kittest::kittest::Queryable;

#[test]
fn start_screen_offers_the_demo_and_a_folder_dialog() {
    let mut harness = support::harness(support::options(None));
    harness.run();
    harness.get_by_label("Open the demo scene");
    harness.get_by_label("Open a scene or project folder… (Ctrl+O)");
    support::snapshot(&mut harness, "start_screen");
}
