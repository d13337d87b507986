//! The inspector's damage review from the command line, checked against the demo
//! generator's merlon table (`gt/objects.csv`, computed from the merlons' geometry): other
//! seeds, the same cloud exported +y up in centimetres into a folder holding only that
//! cloud, and the HTML report (parsed by html5lib, rendered by headless Chromium).

use std::path::{Path, PathBuf};

use ashlar::algo::damage::grades::Grade;
use ashlar::algo::damage::{DamageRow, ObjectStatus};
use ashlar::algo::evaluation::damage::{ErrorStats, evaluate_damage};
use ashlar::demo::{DemoParams, generate};
use ashlar::io::damage_table::read_damage_csv;
use ashlar::model::PointCloud;

use crate::demo_scene::{demo_scene, read_csv};
use crate::support::*;

/// A demo scene of `seed` with few small photos (the damage review reads only the labelled
/// cloud and the merlon table).
fn seeded_demo(seed: u64) -> PathBuf {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("ashlar-damage-seed-{seed}"));
    let _ = std::fs::remove_dir_all(&out);
    let params = DemoParams {
        out: out.clone(),
        points: 300_000,
        images: 2,
        width: 320,
        height: 240,
        seed,
        contrast: ashlar::demo::Contrast::Normal,
    };
    generate(&params, &mut |_| {}).unwrap();
    out
}

/// The rows of a damage CSV with their centroids mapped by `to_truth` into the demo's frame.
fn rows(table: &Path, to_truth: impl Fn([f64; 3]) -> [f64; 3]) -> Vec<DamageRow> {
    let mut rows = read_damage_csv(table).unwrap();
    for r in &mut rows {
        r.centroid = to_truth(r.centroid);
    }
    rows
}

/// Through `ashlar evaluate`'s library code: every merlon and missing slot found once,
/// grades equal, present merlons within 0.1 m and missing slots (where an intact merlon's
/// centroid would be) within 0.1 × the merlon width (0.8 m) of the truth in 3D,
/// reductions within `max_reduction_error` points.
pub fn check_against_truth(found: Vec<DamageRow>, scene: &Path, max_reduction_error: f64) {
    let truth = read_damage_csv(&scene.join("gt/objects.csv")).unwrap();
    let e = evaluate_damage(&found, &truth, None);
    let at = scene.display();
    assert_eq!(
        e.objects.matched, e.objects.true_objects,
        "{at}: {:?}",
        e.pairs
    );
    assert_eq!(e.objects.matched, e.objects.predicted_objects, "{at}");
    assert_eq!(e.grade.accuracy, 1.0, "{at}: {:?}", e.grade.confusion);
    assert_eq!(e.missing.found, e.missing.true_missing, "{at}");
    let worst = |s: &Option<ErrorStats>| s.as_ref().map_or(0.0, |s| s.max);
    assert!(
        worst(&e.localization_error) < 0.1,
        "{at}: {:?}",
        e.localization_error
    );
    assert!(
        worst(&e.missing.localization_error) < 0.08,
        "{at}: {:?}",
        e.missing.localization_error
    );
    assert!(
        worst(&e.volume_reduction_error) <= max_reduction_error,
        "{at}: {:?}",
        e.volume_reduction_error
    );
}

fn damage(args: &[&str]) {
    let run = ashlar(&[&["damage"], args].concat());
    assert!(run.status.success(), "{}", stderr(&run));
}

#[test]
fn labelled_clouds_of_other_seeds_grade_like_the_truth() {
    let seeds: Vec<PathBuf> = vec![demo_scene().to_owned(), seeded_demo(3), seeded_demo(11)];
    for scene in &seeds {
        let dir = Scratch::new("damage-seeds");
        let table = dir.path("damage.csv");
        damage(&[
            scene.to_str().unwrap(),
            "--instances",
            scene.join("gt/cloud_labels.ply").to_str().unwrap(),
            "--out",
            table.to_str().unwrap(),
        ]);
        // These 300 k-point clouds reach 3.6 points.
        check_against_truth(rows(&table, |c| c), scene, 5.0);
    }
}

/// The demo's labelled cloud turned +y up and scaled to centimetres, as many scanners and
/// engines export it: `(x, y, z) m → (x, z, −y) cm`.
fn y_up_centimetres(cloud: &mut PointCloud) {
    let world: Vec<[f64; 3]> = (0..cloud.len())
        .map(|i| {
            let p = cloud.world_position(i);
            [100.0 * p.x, 100.0 * p.z, -100.0 * p.y]
        })
        .collect();
    let moved = PointCloud::from_world_positions(&world);
    cloud.origin = moved.origin;
    cloud.positions = moved.positions;
    if let Some(normals) = &mut cloud.normals {
        for n in normals.iter_mut() {
            *n = [n[0], n[2], -n[1]];
        }
    }
}

#[test]
fn a_y_up_centimetre_cloud_alone_in_a_folder_grades_the_same() {
    let labels = ashlar::model::LabelSet::heritage_default();
    let mut cloud =
        ashlar::io::read_point_cloud(&demo_scene().join("gt/cloud_labels.ply"), &labels).unwrap();
    y_up_centimetres(&mut cloud);
    let dir = Scratch::new("damage-y-up-cm");
    let folder = dir.path("scan");
    std::fs::create_dir_all(&folder).unwrap();
    let moved = folder.join("merlons.ply");
    ashlar::io::write_point_cloud(&moved, &cloud, &labels).unwrap();
    let (table, json) = (dir.path("damage.csv"), dir.path("damage.json"));
    damage(&[
        folder.to_str().unwrap(),
        "--instances",
        moved.to_str().unwrap(),
        "--unit",
        "cm",
        "--out",
        table.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    let back = |c: [f64; 3]| [c[0] / 100.0, -c[2] / 100.0, c[1] / 100.0];
    check_against_truth(rows(&table, back), demo_scene(), 5.0);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let up: Vec<f64> = report["up"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(up[1] > 0.999, "detected up {up:?}");
    assert!(
        report["up_source"]["detected"].is_object(),
        "{}",
        report["up_source"]
    );
    // Volumes are in m³ whatever the scene unit: each reference is near one of the
    // demo's intact volumes (point volumes run up to ~15 % high on this cloud).
    let truth_references: Vec<f64> = read_csv(&demo_scene().join("gt/objects.csv"))[1..]
        .iter()
        .filter_map(|r| r[7].parse().ok())
        .collect();
    for reference in report["references"].as_array().unwrap() {
        let v = reference["volume_m3"].as_f64().unwrap();
        assert!(
            truth_references.iter().any(|t| (v / t - 1.0).abs() < 0.2),
            "reference {v} m³ vs the demo's {truth_references:?} m³"
        );
    }
}

#[test]
fn the_report_is_one_self_contained_page_a_browser_renders() {
    let dir = Scratch::new("damage-report");
    let (table, page) = (dir.path("damage.csv"), dir.path("report.html"));
    damage(&[
        demo_scene().to_str().unwrap(),
        "--instances",
        demo_scene().join("gt/cloud_labels.ply").to_str().unwrap(),
        "--out",
        table.to_str().unwrap(),
        "--report",
        page.to_str().unwrap(),
    ]);
    let found = rows(&table, |c| c);
    let damaged = found
        .iter()
        .filter(|r| matches!(r.grade, Some(Grade::Moderate | Grade::Severe)))
        .count();
    let present = found
        .iter()
        .filter(|r| r.status == ObjectStatus::Present)
        .count();
    let missing = found.len() - present;
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(damaged > 0);
    assert_eq!(
        html.matches("<figure class=\"closeup\"><img").count(),
        damaged,
        "one close-up per damaged object"
    );
    assert_eq!(
        html.matches("src=\"data:image/png;base64,").count(),
        damaged
    );
    assert_eq!(
        html.matches("<polygon class=\"object\"").count(),
        present,
        "every object on the plan"
    );
    assert_eq!(
        html.matches("<circle class=\"missing\"").count(),
        missing,
        "every missing slot on the plan"
    );
    let picture = rendered_report(&dir, &page, (1200, 1600));
    let coloured = picture
        .pixels()
        .filter(|p| {
            let [r, g, b] = p.0;
            r.max(g).max(b) - r.min(g).min(b) > 80
        })
        .count();
    assert!(
        coloured > 2000,
        "the rendered page shows the grade colours ({coloured} px)"
    );
}
