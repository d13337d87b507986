//! Whole workflows on the demo scene, checked against its ground truth (written by the
//! generator from the scene's geometry, independent of the code under test).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ashlar::algo::metrics::{ClassCounts, ObjectScores};
use ashlar::demo::robustness::ANOMALIES;
use ashlar::demo::{DemoParams, generate};
use ashlar::model::labels::class_id;

use crate::support::*;

/// One demo scene per test run (generating it is the slow part), shared with the other
/// workflow tests (e.g. `export`); it lives under Cargo's target folder and the next run
/// replaces it.
pub fn demo_scene() -> &'static Path {
    static SCENE: OnceLock<PathBuf> = OnceLock::new();
    SCENE.get_or_init(|| {
        let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ashlar-cli-demo");
        let _ = std::fs::remove_dir_all(&out);
        let params = DemoParams {
            out: out.clone(),
            points: 300_000,
            images: 12,
            width: 1000,
            height: 750,
            seed: 7,
            contrast: ashlar::demo::Contrast::Normal,
        };
        generate(&params, &mut |_| {}).unwrap();
        out
    })
}

/// Per-point `class` of an annotated PLY, in file order.
fn classes(path: &Path) -> Vec<u16> {
    ashlar::io::ply::read_point_cloud(path)
        .unwrap()
        .labels
        .class
}

/// Intersection over union of one class between prediction and truth (the crate's one
/// implementation, which `ashlar evaluate` uses).
fn iou(pred: &[u16], truth: &[u16], class: u16) -> f64 {
    ClassCounts::of(pred, truth, class).iou()
}

/// Share of the points predicted as `class` that truly are.
fn precision(pred: &[u16], truth: &[u16], class: u16) -> f64 {
    ClassCounts::of(pred, truth, class).precision()
}

/// A masks folder holding the ground-truth class masks of the named images.
fn masks_of(dir: &Scratch, images: &[&str]) -> PathBuf {
    let masks = dir.path("masks");
    std::fs::create_dir_all(&masks).unwrap();
    for name in images {
        let file = format!("{name}.png");
        std::fs::copy(demo_scene().join("gt/masks").join(&file), masks.join(&file)).unwrap();
    }
    masks
}

/// `ashlar propagate` on the demo scene with `masks`, writing `out`.
pub fn run_propagate(masks: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "propagate",
        demo_scene().to_str().unwrap(),
        "--masks",
        masks.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    ashlar(&args)
}

fn propagate(dir: &Scratch, masks: &Path, extra: &[&str]) -> (Vec<u16>, String) {
    let out = dir.path("labels.ply");
    let run = run_propagate(masks, &out, extra);
    assert!(run.status.success(), "{}", stderr(&run));
    (classes(&out), stdout(&run))
}

fn truth() -> Vec<u16> {
    classes(&demo_scene().join("gt/cloud_labels.ply"))
}

#[test]
fn demo_scene_loads_with_info() {
    let out = ashlar_on("info", demo_scene(), &["--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let info: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(info["images"], 12);
    assert_eq!(info["points"], 300_000);
    assert!(info["triangles"].as_u64().unwrap() > 10_000);
}

#[test]
fn projected_labels_do_not_see_through_occluders() {
    // Every point visible in some photo gets that photo's mask class; a point hidden in a
    // view must not take the class of the surface in front of it there. Projection alone
    // (no growth) must therefore be precise for every class.
    let dir = Scratch::new("demo-occlusion");
    let all: Vec<String> = (1..=12).map(|i| format!("IMG_{i:04}")).collect();
    let names: Vec<&str> = all.iter().map(String::as_str).collect();
    let (pred, _) = propagate(&dir, &masks_of(&dir, &names), &["--no-grow"]);
    let truth = truth();
    for class in ANOMALIES
        .into_iter()
        .chain([class_id::STONE, class_id::MERLON])
    {
        let p = precision(&pred, &truth, class);
        assert!(p >= 0.95, "class {class}: precision {p:.3}");
    }
}

#[test]
fn growth_from_three_images_adds_correct_points() {
    // Seed 002 labels a few photos chosen to cover the object. These three (IMG_0004 from
    // the outer side, IMG_0007 with the wide lens from the inner side along the wall,
    // IMG_0009 from the inner side) see every anomaly patch except the vault's, which only
    // the photo under the arch (IMG_0012) sees. Growth must add correct points: stone the
    // photos miss, and anomaly points the masks' borders and the depth test leave out,
    // while the untrusted projected labels it takes back are wrong ones.
    let dir = Scratch::new("demo-three");
    let masks = masks_of(&dir, &["IMG_0004", "IMG_0007", "IMG_0009"]);
    let (projected, _) = propagate(&dir, &masks, &["--no-grow"]);
    let (grown, table) = propagate(&dir, &masks, &[]);
    let truth = truth();
    let count = |v: &[u16], class: u16| v.iter().filter(|c| **c == class).count();
    // Measured: 144 k stone points from the photos, 160 k after growing.
    assert!(
        count(&grown, class_id::STONE) > count(&projected, class_id::STONE) + 8_000,
        "stone did not grow:\n{table}"
    );
    let miou = |v: &[u16]| ANOMALIES.iter().map(|&c| iou(v, &truth, c)).sum::<f64>() / 4.0;
    for class in ANOMALIES {
        // Measured: every class's IoU rises, by 0.02 (lichen) to 0.20 (encrustation).
        let (before, after) = (iou(&projected, &truth, class), iou(&grown, &truth, class));
        assert!(
            after >= before + 0.005,
            "class {class}: IoU {before:.3} → {after:.3}\n{table}"
        );
        let p = precision(&grown, &truth, class);
        assert!(p >= 0.97, "class {class}: precision after growing {p:.3}");
    }
    let (before, after) = (miou(&projected), miou(&grown));
    println!("{table}anomaly mIoU {before:.3} → {after:.3}");
    // Measured 0.874 → 0.971 (BENCHMARKS.md, "Propagation accuracy").
    assert!(
        after >= before + 0.05,
        "anomaly mIoU {before:.3} → {after:.3}"
    );
    assert!(after >= 0.93, "anomaly mIoU from three photos {after:.3}");
}

#[test]
fn photos_marked_partial_give_no_evidence_against_growth() {
    // A complete photo's unlabeled pixels are evidence against every class (the ground,
    // the grass); `--partial` says a photo was annotated in part, so its unlabeled pixels
    // say nothing, and growth may reach what they show. An unknown stem is an error.
    let dir = Scratch::new("demo-partial");
    let masks = masks_of(&dir, &["IMG_0004", "IMG_0007", "IMG_0009"]);
    let (complete, _) = propagate(&dir, &masks, &[]);
    let (partial, table) = propagate(&dir, &masks, &["--partial", "IMG_0004,IMG_0007,IMG_0009"]);
    let truth = truth();
    let on_unlabelled_truth = |v: &[u16]| {
        (v.iter().zip(&truth))
            .filter(|(p, t)| **p != 0 && **t == 0)
            .count()
    };
    assert!(
        on_unlabelled_truth(&partial) > on_unlabelled_truth(&complete),
        "marking the photos partial changed nothing:\n{table}"
    );
    let run = run_propagate(
        &masks,
        &dir.path("labels.ply"),
        &["--partial", "IMG_0004,IMG_0099"],
    );
    assert!(!run.status.success());
    assert!(stderr(&run).contains("IMG_0099"), "{}", stderr(&run));
}

#[test]
fn all_images_label_most_anomaly_points() {
    let dir = Scratch::new("demo-all");
    let all: Vec<String> = (1..=12).map(|i| format!("IMG_{i:04}")).collect();
    let names: Vec<&str> = all.iter().map(String::as_str).collect();
    let (pred, table) = propagate(&dir, &masks_of(&dir, &names), &[]);
    let truth = truth();
    let miou = ANOMALIES
        .iter()
        .map(|&c| iou(&pred, &truth, c))
        .sum::<f64>()
        / 4.0;
    println!("{table}anomaly mIoU {miou:.3}");
    // Issue target 0.97; measured 0.996 (BENCHMARKS.md, "Propagation accuracy").
    assert!(miou >= 0.97, "anomaly mIoU {miou:.3}");
    assert!(iou(&pred, &truth, class_id::STONE) >= 0.9);
}

#[test]
fn damage_from_instance_masks_matches_ground_truth() {
    let dir = Scratch::new("demo-damage");
    let table = dir.path("damage.csv");
    let run = ashlar(&[
        "damage",
        demo_scene().to_str().unwrap(),
        "--masks",
        demo_scene().join("gt/masks").to_str().unwrap(),
        "--out",
        table.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let header = read_csv(&table).remove(0);
    let truth_header = read_csv(&demo_scene().join("gt/objects.csv")).remove(0);
    assert_eq!(header[..], truth_header[..11], "SPEC §8 column order");
    // Reductions within 3 points (measured 0.5, BENCHMARKS.md "Damage").
    let found = ashlar::io::damage_table::read_damage_csv(&table).unwrap();
    crate::damage_review::check_against_truth(found, demo_scene(), 3.0);
}

/// A small CSV reader for the damage tables (no quoted fields occur there).
pub fn read_csv(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect()
}

#[test]
fn mesh_objects_from_masks_match_true_triangles() {
    use ashlar::algo::damage::pipeline::{MaskPipelineParams, MaskedView, mesh_objects_from_masks};
    use ashlar::algo::damage::triangle_ids::{NO_TRIANGLE, TriangleIdParams, render_triangle_ids};
    use ashlar::io::masks::read_mask_dir;
    use ashlar::io::scene::{SceneOverrides, load_scene};

    let scene = load_scene(demo_scene(), &SceneOverrides::default()).unwrap();
    let mesh = scene.mesh.as_ref().unwrap();
    let masks = read_mask_dir(&demo_scene().join("gt/masks"), &scene, &scene.labels)
        .unwrap()
        .masks;
    let ids: Vec<(usize, Vec<u32>)> = masks
        .iter()
        .filter_map(|m| m.instances.as_ref().map(|i| (m.image, i.to_u32())))
        .collect();
    let views: Vec<MaskedView<'_>> = ids
        .iter()
        .map(|(image, instances)| MaskedView {
            camera: &scene.images[*image].camera,
            instances,
        })
        .collect();
    let found = mesh_objects_from_masks(mesh, &views, &MaskPipelineParams::default());
    let mut truth_ids: Vec<u32> = mesh
        .triangle_instance
        .iter()
        .copied()
        .filter(|&i| i != 0)
        .collect();
    truth_ids.sort_unstable();
    truth_ids.dedup();
    // Only triangles some photo sees can be labelled from photos: the truth is restricted
    // to them (merlon bottoms sit on the wall, some faces hide behind neighbours).
    let mut seen = std::collections::HashSet::new();
    for view in &views {
        let buffer = render_triangle_ids(mesh, view.camera, &TriangleIdParams::default());
        seen.extend(buffer.ids.iter().copied().filter(|&t| t != NO_TRIANGLE));
        seen.extend(buffer.subpixel_samples.iter().map(|&(t, _)| t));
    }
    // Per triangle: its object (index + 1) and its true merlon where a photo sees it; each
    // merlon's best IoU through the crate's one object-matching implementation.
    let mut predicted = vec![0u32; mesh.triangles.len()];
    for (k, o) in found.integration.objects.iter().enumerate() {
        for &t in &o.elements {
            assert_eq!(predicted[t as usize], 0, "triangle {t} in two objects");
            predicted[t as usize] = k as u32 + 1;
        }
    }
    let truth: Vec<u32> = (0..mesh.triangles.len())
        .map(|t| {
            if seen.contains(&(t as u32)) {
                mesh.triangle_instance[t]
            } else {
                0
            }
        })
        .collect();
    let scores = ObjectScores::of(&predicted, &truth, 0.5);
    let ious: Vec<f64> = scores.objects.iter().map(|&(_, iou, _)| iou).collect();
    assert_eq!(ious.len(), truth_ids.len(), "every merlon scored");
    let miou = ious.iter().sum::<f64>() / ious.len() as f64;
    println!("mesh object IoUs {ious:.3?}, mIoU {miou:.3}");
    assert_eq!(
        found.objects.len(),
        truth_ids.len(),
        "one object per merlon"
    );
    assert!(miou >= 0.9, "mesh object mIoU {miou:.3}");
}

/// The (ASPRS code, instance) pairs of `--pairs` output of scripts/check_las.py.
fn laspy_pairs(text: &str) -> std::collections::BTreeMap<(u8, u32), usize> {
    let line = text
        .lines()
        .find_map(|l| l.strip_prefix("pairs "))
        .unwrap_or_else(|| panic!("no pairs line in:\n{text}"));
    line.split_whitespace()
        .map(|t| {
            let v: Vec<&str> = t.split(':').collect();
            (
                (v[0].parse().unwrap(), v[1].parse().unwrap()),
                v[2].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn propagate_writes_a_las_that_laspy_reads_with_classes_and_instances() {
    // The CI check: `ashlar propagate` on the demo scene, class and instance
    // masks of every photo (SPEC §8 `--masks DIR` with `DIR/instances/`), `--out X.las`;
    // laspy must read the same per-point (classification, instance) pairs Ashlar wrote,
    // and those labels must be the scene's.
    let dir = Scratch::new("demo-las");
    let all: Vec<String> = (1..=12).map(|i| format!("IMG_{i:04}")).collect();
    let names: Vec<&str> = all.iter().map(String::as_str).collect();
    let masks = masks_of(&dir, &names);
    std::fs::create_dir_all(masks.join("instances")).unwrap();
    for name in &names {
        let file = format!("{name}.png");
        let from = demo_scene().join("gt/masks/instances").join(&file);
        std::fs::copy(from, masks.join("instances").join(&file)).unwrap();
    }
    let out = dir.path("labels.las");
    let run = run_propagate(&masks, &out, &[]);
    assert!(run.status.success(), "{}", stderr(&run));

    let python = std::env::var("ASHLAR_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/check_las.py");
    let check = std::process::Command::new(python)
        .arg(script)
        .arg("--pairs")
        .arg(&out)
        .output()
        .expect("python3 must be installed: run scripts/test.sh");
    let text = stdout(&check);
    assert!(
        check.status.success(),
        "laspy could not read the file (run scripts/test.sh to install laspy): {text}{}",
        stderr(&check)
    );
    assert!(text.contains("version 1.4"), "{text}");
    assert!(text.contains("points 300000"), "{text}");

    let labels = ashlar::model::LabelSet::heritage_default();
    let code = |class: u16| labels.get(class).unwrap().asprs_code;
    let written = ashlar::io::read_point_cloud(&out, &labels).unwrap().labels;
    let mut expected = std::collections::BTreeMap::new();
    for (class, instance) in written.class.iter().zip(&written.instance) {
        *expected.entry((code(*class), *instance)).or_insert(0usize) += 1;
    }
    assert_eq!(
        laspy_pairs(&text),
        expected,
        "laspy reads what Ashlar wrote"
    );

    // The labels are the scene's: every anomaly class is present, and the instance ids
    // are the merlons' object ids where they were set.
    let truth = ashlar::io::ply::read_point_cloud(&demo_scene().join("gt/cloud_labels.ply"))
        .unwrap()
        .labels;
    for class in ANOMALIES {
        assert!(
            expected.keys().any(|(c, _)| *c == code(class)),
            "class {class} missing from the LAS"
        );
    }
    let with_instance = written.instance.iter().filter(|i| **i != 0).count();
    let agreeing = written
        .instance
        .iter()
        .zip(&truth.instance)
        .filter(|(p, t)| **p != 0 && p == t)
        .count();
    let true_instances = truth.instance.iter().filter(|i| **i != 0).count();
    println!(
        "{with_instance} points with an instance, {agreeing} agree with the truth, {true_instances} true"
    );
    // Measured: 13,185 points with an instance, 98.5 % of them the true one (the rest
    // sit on merlon outlines), 99.9 % of the merlon points covered.
    assert!(agreeing as f64 >= 0.96 * with_instance as f64);
    assert!(with_instance as f64 >= 0.95 * true_instances as f64);
}
