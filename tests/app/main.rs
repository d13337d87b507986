//! The desktop app driven through egui_kittest with the wgpu renderer (lavapipe on CI):
//! the real `AshlarApp`, real clicks and keys, snapshots of the main states.

#![allow(clippy::unwrap_used)]

mod damage;
mod large_photos;
mod mask_import;
mod project;
mod scan;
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

#[test]
fn the_interface_scale_chosen_in_the_view_menu_applies_and_is_remembered() {
    let settings = support::temp_dir("ui-scale").join("settings.json");
    let options = ashlar::ui::AppOptions {
        settings_path: Some(settings.clone()),
        ..support::options(None)
    };
    let mut harness = support::harness(options.clone());
    harness.run();
    assert_eq!(harness.ctx.zoom_factor(), 1.0);
    harness.get_by_label("View").click();
    harness.run();
    harness.get_by_label("200 %").click();
    harness.run();
    assert_eq!(harness.ctx.zoom_factor(), 2.0);
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&settings).unwrap()).unwrap();
    assert_eq!(saved["ui_scale"], 2.0);
    // The next start comes up at the remembered scale.
    let mut reopened = support::harness(options);
    reopened.run();
    assert_eq!(reopened.ctx.zoom_factor(), 2.0);
}

#[test]
fn the_frame_log_gets_one_line_per_frame() {
    let log = support::temp_dir("frame-log").join("frames.tsv");
    let options = ashlar::ui::AppOptions {
        frame_log: Some(log.clone()),
        ..support::options(None)
    };
    let mut harness = support::harness(options);
    harness.run_steps(5);
    drop(harness);
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "interval_ms\tbuild_ms");
    assert!(lines.len() > 5, "{text}");
    for line in &lines[1..] {
        let times: Vec<f64> = line.split('\t').map(|v| v.parse().unwrap()).collect();
        assert!(
            times.len() == 2 && times.iter().all(|t| *t >= 0.0),
            "{line}"
        );
    }
}
