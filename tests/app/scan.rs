//! A scan's panorama scene (`ashlar demo --scan`, then `ashlar panoramas`) in the real app:
//! it opens with its equirectangular panoramas and virtual views, and Propagate maps a
//! panorama's masks through the pixel ↔ point index: only the points of that station's
//! scan take labels from it, each its own pixel's class, although the other station's
//! points lie on the same walls the panorama's camera sees.

use std::time::Duration;

use ashlar::io::mask_png::{read_label_png, write_label_png};
use ashlar::io::pixel_index::read_pixel_index;
use ashlar::model::LabelSource;

use super::support::{self, run_until};

#[test]
fn a_panorama_scene_opens_and_propagates_through_its_index() {
    let dir = support::temp_dir("scan");
    let (scan, panoramas) = (dir.join("scan"), dir.join("panoramas"));
    let ashlar = |args: &[&str]| {
        let run = std::process::Command::new(env!("CARGO_BIN_EXE_ashlar"))
            .args(args)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
    };
    ashlar(&[
        "demo",
        "--scan",
        "--headless",
        "--points",
        "120000",
        "--seed",
        "5",
        "--out",
        scan.to_str().unwrap(),
    ]);
    ashlar(&[
        "panoramas",
        scan.to_str().unwrap(),
        "--out",
        panoramas.to_str().unwrap(),
    ]);

    let mut options = support::options(None);
    options.open = Some(ashlar::ui::OpenRequest::Scene(panoramas.clone()));
    let mut harness = support::harness(options);
    run_until(
        &mut harness,
        "the panorama scene",
        Duration::from_secs(300),
        |app| app.workspace().is_some(),
    );
    let ws = harness.state().workspace().unwrap();
    assert_eq!(ws.scene().images.len(), 18, "2 panoramas and 16 views");
    let cloud_len = ws.scene().cloud.as_ref().unwrap().len();

    let masks = dir.join("masks");
    std::fs::create_dir_all(&masks).unwrap();
    let (w, h, truth) = read_label_png(&scan.join("gt/masks/station_01.png")).unwrap();
    write_label_png(&masks.join("station_01.png"), w, h, &truth).unwrap();
    let ctx = harness.ctx.clone();
    harness
        .state_mut()
        .workspace_mut()
        .unwrap()
        .import_masks_from(masks, &ctx);
    run_until(&mut harness, "the import", Duration::from_secs(60), |app| {
        app.workspace().is_some_and(|w| !w.is_importing_masks())
    });
    harness.key_press(egui::Key::G);
    harness.run_steps(2);
    run_until(
        &mut harness,
        "propagation",
        Duration::from_secs(300),
        |app| app.workspace().is_some_and(|w| !w.propagation().running()),
    );
    let ws = harness.state().workspace().unwrap();
    assert_eq!(ws.propagation().error, None);

    let index = read_pixel_index(&panoramas.join("index/station_01.pxi")).unwrap();
    let labels = &ws.document().point_labels;
    let mut in_panorama = vec![false; cloud_len];
    let (mut projected, mut wrong) = (0, 0);
    for &(point, pixel) in &index.point_pixel {
        let p = point as usize;
        in_panorama[p] = true;
        if labels.source[p] == LabelSource::Projected {
            projected += 1;
            wrong += usize::from(labels.class[p] != truth[pixel as usize]);
        }
    }
    assert!(
        projected > index.point_pixel.len() / 2,
        "{projected} projected"
    );
    assert_eq!(wrong, 0, "a projected label is its pixel's class");
    let elsewhere = (0..cloud_len)
        .filter(|&p| !in_panorama[p] && labels.source[p] == LabelSource::Projected)
        .count();
    assert_eq!(
        elsewhere, 0,
        "the other station's points take no label from this panorama"
    );
}
