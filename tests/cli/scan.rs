//! The scanner pipeline of SPEC §6 through the binary, on the scan demo (`ashlar demo
//! --scan`, seeds other than the ones its defaults were explored on): stations read from
//! the demo's E57 files, panoramas and virtual views with their pixel ↔ point index
//! (checked both ways, the views against OpenCV's projection), masks mapped back through
//! the index, glass panes from exact, dilated and eroded masks, and a glass door located by
//! its own points.

use std::path::{Path, PathBuf};

use ashlar::io::mask_png::{read_label_png, write_label_png};
use ashlar::io::pixel_index::read_pixel_index;
use ashlar::io::scene::{SceneOverrides, load_scene};
use ashlar::model::labels::building_class_id::{DOOR, GLASS};
use ashlar::model::{LabelImage, LabelSet, NO_POINT};
use serde_json::Value;

use crate::support::*;

/// `ashlar demo --scan` then `ashlar panoramas` into `dir`: (scan demo, panorama scene).
fn scan_and_panoramas(dir: &Scratch, seed: u64) -> (PathBuf, PathBuf) {
    let (demo, panoramas) = (dir.path("scan"), dir.path("panoramas"));
    let seed = seed.to_string();
    let run = ashlar(&[
        "demo",
        "--scan",
        "--headless",
        "--seed",
        &seed,
        "--out",
        demo.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let run = ashlar_on("panoramas", &demo, &["--out", panoramas.to_str().unwrap()]);
    assert!(run.status.success(), "{}", stderr(&run));
    (demo, panoramas)
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// `ashlar SUB SCENE --masks MASKS --out OUT [extra…]`, which must succeed.
fn run_with_masks(sub: &str, scene: &Path, masks: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec![
        "--masks",
        masks.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    let run = ashlar_on(sub, scene, &args);
    assert!(run.status.success(), "{}", stderr(&run));
}

/// `ashlar evaluate PREDICTION --truth TRUTH [extra…]`'s JSON, written to `report`.
fn evaluation(prediction: &Path, truth: &Path, report: &Path, extra: &[&str]) -> Value {
    let mut args = vec![
        "evaluate",
        prediction.to_str().unwrap(),
        "--truth",
        truth.to_str().unwrap(),
        "--json",
        report.to_str().unwrap(),
    ];
    args.extend(extra);
    let run = ashlar(&args);
    assert!(run.status.success(), "{}", stderr(&run));
    json(report)
}

#[test]
fn the_scan_demo_is_a_scene_of_two_structured_stations_with_aligned_truth() {
    let dir = Scratch::new("scan-demo");
    let demo = dir.path("scan");
    let run = ashlar(&[
        "demo",
        "--scan",
        "--headless",
        "--seed",
        "5",
        "--points",
        "200000",
        "--out",
        demo.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let run = ashlar_on("info", &demo, &["--json"]);
    assert!(run.status.success(), "{}", stderr(&run));
    let info: Value = serde_json::from_str(&stdout(&run)).unwrap();
    let stations = info["stations"].as_array().unwrap();
    assert_eq!(stations.len(), 2, "{info}");
    for s in stations {
        let [rows, columns] = [0, 1].map(|k| s["grid"][k].as_u64().unwrap());
        // 150° of polar angle at the azimuth step: rows = columns · 150 / 360.
        assert_eq!(rows, (columns as f64 * 150.0 / 360.0).round() as u64);
        // Every beam of the closed room returns.
        assert!(
            s["points"].as_u64().unwrap() >= rows * columns * 98 / 100,
            "{s}"
        );
        assert!(
            (1.3..1.7).contains(&s["centre"][2].as_f64().unwrap()),
            "scanner height {s}"
        );
    }
    // The truth cloud holds the points the scene reads, in its order.
    let scene = load_scene(&demo, &SceneOverrides::default()).unwrap();
    let cloud = scene.cloud.unwrap();
    let truth = ashlar::io::read_point_cloud(
        &demo.join("gt/cloud_labels.ply"),
        &LabelSet::building_default(),
    )
    .unwrap();
    assert_eq!(truth.len(), cloud.len());
    for i in (0..cloud.len()).step_by(997) {
        let d = (truth.world_position(i) - cloud.world_position(i)).norm();
        assert!(d < 1e-4, "point {i} is {d} m from its truth");
    }
    assert_eq!(
        scene.labels,
        LabelSet::building_default(),
        "classes.json is the scene's"
    );
    // Deterministic by seed: the same seed writes the same bytes, another moves the windows.
    let files = |dir: &Path| -> Vec<(PathBuf, Vec<u8>)> {
        let mut out = Vec::new();
        let mut stack = vec![dir.to_owned()];
        while let Some(d) = stack.pop() {
            for entry in std::fs::read_dir(&d).unwrap().flatten() {
                let path = entry.path();
                if path.is_dir() {
                    stack.push(path);
                } else {
                    let bytes = std::fs::read(&path).unwrap();
                    out.push((path.strip_prefix(dir).unwrap().to_owned(), bytes));
                }
            }
        }
        out.sort();
        out
    };
    for (seed, same) in [("5", true), ("6", false)] {
        let again = dir.path(&format!("again-{seed}"));
        let out = again.to_str().unwrap();
        let run = ashlar(&[
            "demo",
            "--scan",
            "--headless",
            "--seed",
            seed,
            "--points",
            "200000",
            "--out",
            out,
        ]);
        assert!(run.status.success(), "{}", stderr(&run));
        let windows = |d: &Path| std::fs::read_to_string(d.join("gt/windows.csv")).unwrap();
        if same {
            assert!(
                files(&demo) == files(&again),
                "seed {seed} wrote other bytes"
            );
        } else {
            assert_ne!(
                windows(&demo),
                windows(&again),
                "seed {seed} placed the same windows"
            );
        }
    }
}

#[test]
fn panorama_pixels_and_points_name_each_other_and_views_project_as_opencv() {
    let dir = Scratch::new("scan-panoramas");
    let (_, panoramas) = scan_and_panoramas(&dir, 17);
    let scene = load_scene(&panoramas, &SceneOverrides::default()).unwrap();
    let cloud = scene.cloud.as_ref().unwrap();
    assert_eq!(
        scene.images.len(),
        2 * 9,
        "a panorama and 8 views per station"
    );
    for image in &scene.images {
        let index = read_pixel_index(&scene.pixel_index_path(image).unwrap()).unwrap();
        let centre = image.camera.center_in_world();
        let range = |p: u32| (cloud.world_position(p as usize) - centre).norm();
        for &(point, pixel) in index.point_pixel.iter().step_by(7) {
            // The point falls in its pixel…
            let [u, v] = image
                .camera
                .project(&cloud.world_position(point as usize))
                .unwrap();
            assert_eq!(pixel, v as u32 * index.width + u as u32, "{}", image.name);
            // …and the pixel shows it or a nearer point.
            let shown = index.pixel_point[pixel as usize];
            assert!(shown != NO_POINT && range(shown) <= range(point) + 1e-9);
        }
    }
    // A virtual view against cv2.projectPoints with the pose and intrinsics of cameras.json.
    let view = scene.image("station_01_yaw045").unwrap();
    let index = read_pixel_index(&scene.pixel_index_path(view).unwrap()).unwrap();
    let sample: Vec<(u32, u32)> = index.point_pixel.iter().step_by(41).copied().collect();
    let world: Vec<[f64; 3]> = sample
        .iter()
        .map(|&(p, _)| cloud.world_position(p as usize).into())
        .collect();
    let points = dir.write("points.json", serde_json::to_string(&world).unwrap());
    let python = std::env::var("ASHLAR_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let run = std::process::Command::new(python)
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/view_reference.py"
        ))
        .arg(panoramas.join("cameras.json"))
        .arg(&view.name)
        .arg(&points)
        .output()
        .expect("python3 with OpenCV (scripts/test.sh installs it)");
    assert!(run.status.success(), "{}", stderr(&run));
    let reference: Vec<[f64; 2]> = serde_json::from_str(&stdout(&run)).unwrap();
    assert!(sample.len() > 1000);
    let mut off = 0;
    for (&(_, pixel), [u, v]) in sample.iter().zip(&reference) {
        let (col, row) = (pixel % index.width, pixel / index.width);
        // Points within 1e-6 px of a pixel edge may round either way.
        let inside =
            |x: f64, cell: u32| x >= f64::from(cell) - 1e-6 && x < f64::from(cell + 1) + 1e-6;
        if !(inside(*u, col) && inside(*v, row)) {
            off += 1;
        }
    }
    assert_eq!(
        off,
        0,
        "{off} of {} points outside the pixel OpenCV puts them in",
        sample.len()
    );
}

/// Writes the demo's masks, each class image and its instance image rewritten by
/// `perturb` into a new pair.
fn perturbed_masks(
    demo: &Path,
    out: &Path,
    perturb: impl Fn(&LabelImage, &LabelImage) -> (LabelImage, Vec<u16>),
) {
    std::fs::create_dir_all(out.join("instances")).unwrap();
    let masks = demo.join("gt/masks");
    for entry in std::fs::read_dir(&masks).unwrap().flatten() {
        let path = entry.path();
        if path.extension().is_none_or(|e| e != "png") {
            continue;
        }
        let name = path.file_name().unwrap();
        let read = |p: &Path| {
            let (width, height, values) = read_label_png(p).unwrap();
            LabelImage {
                width,
                height,
                values,
            }
        };
        let (classes, ids) = perturb(&read(&path), &read(&masks.join("instances").join(name)));
        let (w, h) = (classes.width, classes.height);
        write_label_png(&out.join(name), w, h, &classes.values).unwrap();
        write_label_png(&out.join("instances").join(name), w, h, &ids).unwrap();
    }
}

/// Writes the demo's masks with the glass class (and its instances) dilated by `radius` px.
fn dilated_glass_masks(demo: &Path, out: &Path, radius: u32) {
    perturbed_masks(demo, out, |classes, instances| {
        let grown = ashlar::demo::perturb::dilated(classes, &[GLASS], radius);
        // Each grown glass pixel takes the instance of the nearest original glass pixel.
        let glass_ids: Vec<u16> = (0..classes.values.len())
            .filter(|&i| classes.values[i] == GLASS)
            .map(|i| instances.values[i])
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let grown_ids = ashlar::demo::perturb::dilated(
            &LabelImage {
                values: (0..instances.values.len())
                    .map(|i| {
                        if classes.values[i] == GLASS {
                            instances.values[i]
                        } else {
                            0
                        }
                    })
                    .collect(),
                ..instances.clone()
            },
            &glass_ids,
            radius,
        );
        let ids: Vec<u16> = (0..grown.values.len())
            .map(|i| {
                if grown.values[i] == GLASS {
                    grown_ids.values[i]
                } else {
                    instances.values[i]
                }
            })
            .collect();
        (grown, ids)
    });
}

/// Writes the demo's masks with the glass class eroded by `radius` px (its rim takes the
/// frame's class; a window's instance covers its frame too, so the instances stay).
fn eroded_glass_masks(demo: &Path, out: &Path, radius: u32) {
    perturbed_masks(demo, out, |classes, instances| {
        let shrunk = ashlar::demo::perturb::eroded(classes, &[GLASS], radius);
        (shrunk, instances.values.clone())
    });
}

/// `ashlar glass` with `masks` (and `extra` arguments), then `ashlar evaluate` against the
/// demo's window truth.
fn glass_errors(
    dir: &Scratch,
    demo: &Path,
    panoramas: &Path,
    masks: &Path,
    tag: &str,
    extra: &[&str],
) -> Value {
    let (table, report) = (
        dir.path(&format!("glass-{tag}.csv")),
        dir.path(&format!("glass-{tag}.json")),
    );
    run_with_masks("glass", panoramas, masks, &table, extra);
    evaluation(&table, &demo.join("gt/windows.csv"), &report, &[])
}

#[test]
fn glass_panes_from_exact_dilated_and_eroded_masks_stay_within_their_margins() {
    // Measured on seeds 17 and 29 (BENCHMARKS.md): exact masks up to 0.009 m, 0.03°,
    // 1.7 %; glass masks dilated by 3 px up to 0.014 m, 0.00°, 1.6 % (the bleed onto the
    // frame is taken back: 36 % without; with the glass's edges on the pixels' whole sides
    // and the frame's sides within the plane's inlier distance taken for glass, 4.8 %);
    // eroded by 3 px up to 0.016 m, 0.04°, 1.6 %, with no pane lost or added (a band as
    // wide outside the hull as inside misses the frame there: panes placed 17 m out,
    // panes from views of a window cut by the image's edge). Seed 001 reports 0.09 m,
    // 3.14° and 0.27 m². The angle margin catches a normal from the frame ring alone (up
    // to 2.7° on these seeds), the area margins the skeleton's outline (5.5 % exact, 21 %
    // dilated) and a mask taken as it is, and the localization margins a pipeline that
    // loses the frame (the band misses it, or the far cluster wins): that moves panes by
    // metres. With the plane through the frame skeleton, as in seed 001, the reveals pull
    // each pane 4–6 cm towards the room (mean 0.034 m with exact masks); on its glass it
    // is a fifth of that.
    for seed in [17, 29] {
        let dir = Scratch::new(&format!("scan-glass-{seed}"));
        let (demo, panoramas) = scan_and_panoramas(&dir, seed);
        let (dilated, eroded) = (dir.path("dilated"), dir.path("eroded"));
        dilated_glass_masks(&demo, &dilated, 3);
        eroded_glass_masks(&demo, &eroded, 3);
        for (tag, masks, [loc, angle, area]) in [
            ("exact", demo.join("gt/masks"), [0.02, 0.3, 3.5]),
            ("dilated", dilated, [0.025, 0.3, 3.5]),
            ("eroded", eroded, [0.03, 0.5, 3.5]),
        ] {
            let e = glass_errors(&dir, &demo, &panoramas, &masks, tag, &[]);
            let count = |key: &str| e[key].as_u64();
            assert_eq!(
                (
                    count("true_panes"),
                    count("found"),
                    count("predicted_panes")
                ),
                (Some(3), Some(3), Some(3)),
                "seed {seed} {tag}: {e}"
            );
            let max = |key: &str| e[key]["max"].as_f64().unwrap();
            assert!(max("localization_m") <= loc, "seed {seed} {tag}: {e}");
            assert!(max("angle_deg") <= angle, "seed {seed} {tag}: {e}");
            assert!(max("area_error_pct") <= area, "seed {seed} {tag}: {e}");
            if tag == "exact" {
                let seed001 = glass_errors(
                    &dir,
                    &demo,
                    &panoramas,
                    &masks,
                    "seed001",
                    &["--plane", "skeleton"],
                );
                let mean = |e: &Value| e["localization_m"]["mean"].as_f64().unwrap();
                assert!(
                    mean(&e) < 0.6 * mean(&seed001),
                    "seed {seed}: on the glass {e}, through the skeleton {seed001}"
                );
            }
        }
    }
}

/// Seed 3's eroded masks: a grazing view of window 1's thin mask fits its plane to the
/// room behind the glass, 30 cm in and turned 73°. The masks' instance ids say it is still
/// window 1, so it is outvoted (within 0.5° of the truth); merged by distance it was a
/// fourth pane, and its pull on the normal gave 1.4°.
#[test]
fn a_grazing_view_that_misses_its_window_is_outvoted_not_a_pane_of_its_own() {
    let dir = Scratch::new("scan-glass-grazing");
    let (demo, panoramas) = scan_and_panoramas(&dir, 3);
    let eroded = dir.path("eroded");
    eroded_glass_masks(&demo, &eroded, 3);
    let e = glass_errors(&dir, &demo, &panoramas, &eroded, "eroded", &[]);
    let count = |key: &str| e[key].as_u64();
    assert_eq!(
        (count("found"), count("predicted_panes")),
        (Some(3), Some(3)),
        "{e}"
    );
    assert!(e["angle_deg"]["max"].as_f64().unwrap() <= 1.0, "{e}");
}

#[test]
fn objects_are_located_by_their_own_points_not_what_lies_behind_them() {
    // Seed 001: 0.019 m with the see-through points removed, 0.46 m without. Measured here
    // (seeds 17, 29): the glass door 0.002 / 0.003 m with, 0.48 / 0.45 m without; the depth
    // clusters alone, which keep what the panel shows just behind an oblique leaf, 0.020 /
    // 0.012 m. The solid door, boards and signs of seed 29 come within 0.003 m once the
    // wall they stand on, which the pixels along their outlines show, is left out; with it
    // up to 0.008 m (a sign) and 0.007 m (a board).
    let dir = Scratch::new("scan-door");
    let (demo, panoramas) = scan_and_panoramas(&dir, 29);
    let (table, report) = (dir.path("glass.csv"), dir.path("glass.json"));
    let json_arg = report.to_str().unwrap();
    run_with_masks(
        "glass",
        &panoramas,
        &demo.join("gt/masks"),
        &table,
        &["--json", json_arg],
    );
    let found = json(&report);
    let truth = std::fs::read_to_string(demo.join("gt/objects.csv")).unwrap();
    let mut doors = 0;
    for line in truth.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (id, class, glass) = (
            f[0].parse::<u64>().unwrap(),
            f[1].parse::<u16>().unwrap(),
            f[2] == "1",
        );
        let centre: Vec<f64> = f[3..6].iter().map(|v| v.parse().unwrap()).collect();
        let object = found["objects"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["instance"].as_u64() == Some(id))
            .unwrap_or_else(|| panic!("object {id} not in {found}"));
        let error = |key: &str| {
            (0..3)
                .map(|k| (object[key][k].as_f64().unwrap() - centre[k]).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        if glass {
            assert_eq!(class, DOOR);
            doors += 1;
            assert!(error("centroid") <= 0.008, "{object}");
            assert!(
                error("centroid_all") >= 0.3,
                "the corridor pulls it without removal: {object}"
            );
        } else {
            let (points, behind) = (object["points"].as_u64(), object["removed"].as_u64());
            assert!(
                behind.unwrap() * 10 <= points.unwrap(),
                "only the outline's wall goes: {object}"
            );
            assert!(error("centroid") <= 0.006, "{object}");
        }
    }
    assert_eq!(doors, 1);
}

#[test]
fn masks_on_a_panorama_label_exactly_the_points_behind_their_pixels() {
    // One panorama's truth masks, no growth: each point the index places in a pixel takes
    // that pixel's class; no depth test drops a point or adds one from behind.
    let dir = Scratch::new("scan-backprojection");
    let (demo, panoramas) = scan_and_panoramas(&dir, 17);
    let masks = dir.path("one");
    std::fs::create_dir_all(&masks).unwrap();
    std::fs::copy(
        demo.join("gt/masks/station_02.png"),
        masks.join("station_02.png"),
    )
    .unwrap();
    let out = dir.path("labels.ply");
    run_with_masks("propagate", &panoramas, &masks, &out, &["--no-grow"]);
    let labels = LabelSet::building_default();
    let cloud = ashlar::io::read_point_cloud(&out, &labels).unwrap();
    let scene = load_scene(&panoramas, &SceneOverrides::default()).unwrap();
    let index = read_pixel_index(
        &scene
            .pixel_index_path(scene.image("station_02").unwrap())
            .unwrap(),
    )
    .unwrap();
    let (_, _, mask) = read_label_png(&masks.join("station_02.png")).unwrap();
    let mut inside = vec![false; cloud.len()];
    let (mut agree, mut wrong, mut total) = (0usize, 0usize, 0usize);
    for &(point, pixel) in &index.point_pixel {
        inside[point as usize] = true;
        let want = mask[pixel as usize];
        if want != 0 {
            total += 1;
            let got = cloud.labels.class[point as usize];
            agree += usize::from(got == want);
            wrong += usize::from(got != want && got != 0);
        }
    }
    // No point takes another class than its pixel's. Points seen at a grazing angle (the
    // far ceiling) weigh nothing in fusion and stay unlabeled: 95 % of them on seed 17.
    assert_eq!(wrong, 0);
    assert!(agree as f64 >= 0.9 * total as f64, "{agree} of {total}");
    let outside = (0..cloud.len())
        .filter(|&i| !inside[i] && cloud.labels.class[i] != 0)
        .count();
    assert_eq!(outside, 0, "points of the other station took labels");
}

#[test]
fn propagated_objects_keep_their_own_points_and_lose_what_their_glass_shows() {
    // Truth masks with instances on every synthesized image of seed 29: doors, boards and
    // signs reach IoU 0.997–1.000 (seed 001: mIoU 0.83). Without the see-through removal
    // the glass door's mask labels the corridor behind it: door IoU 0.90, and the
    // exterior seen through the windows takes the glass class (glass IoU 0.13, now 0.84).
    let dir = Scratch::new("scan-objects");
    let (demo, panoramas) = scan_and_panoramas(&dir, 29);
    let (labels, report) = (dir.path("labels.ply"), dir.path("evaluation.json"));
    run_with_masks(
        "propagate",
        &panoramas,
        &demo.join("gt/masks"),
        &labels,
        &[],
    );
    let classes = demo.join("classes.json");
    let truth = demo.join("gt/cloud_labels.ply");
    let e = evaluation(
        &labels,
        &truth,
        &report,
        &["--classes", classes.to_str().unwrap()],
    );
    let iou = |name: &str| {
        e["classes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"] == name)
            .and_then(|c| c["iou"].as_f64())
            .unwrap_or_else(|| panic!("{name} in {e}"))
    };
    for (name, least) in [
        ("door", 0.97),
        ("board", 0.98),
        ("sign", 0.98),
        ("glass", 0.6),
    ] {
        assert!(iou(name) >= least, "{name}: {}", iou(name));
    }
    assert_eq!(
        e["objects"]["recall"], 1.0,
        "every object at IoU 0.5: {}",
        e["objects"]
    );
}

/// Writes the first station of `scene` to `ply` in its scanner frame, scaled by `scale`.
fn write_in_scanner_frame(scene: &ashlar::model::Scene, scale: f64, ply: &Path) {
    let station = &scene.stations[0];
    let cloud = scene.cloud.as_ref().unwrap();
    let local: Vec<[f64; 3]> = station
        .points
        .clone()
        .map(|i| {
            let p = station
                .scanner_from_world
                .transform_point(&cloud.world_position(i));
            (p * scale).into()
        })
        .collect();
    let mut scan = ashlar::model::PointCloud::from_world_positions(&local);
    scan.colors = cloud
        .colors
        .as_ref()
        .map(|c| c[station.points.clone()].to_vec());
    let options = ashlar::io::ply::PlyWriteOptions {
        positions: ashlar::io::ply::PositionType::Double,
        ..Default::default()
    };
    ashlar::io::ply::write_point_cloud(ply, &scan, &options).unwrap();
}

#[test]
fn glass_panes_do_not_depend_on_the_unit() {
    // One station at 1 and at 1/100 scale (metres, then hectometres as if centimetres were
    // read as metres): the same frame points, centroids and sizes scaled, the same normals.
    let dir = Scratch::new("scan-glass-units");
    let (demo, _) = scan_and_panoramas(&dir, 17);
    let scene = load_scene(&demo.join("station_01.e57"), &SceneOverrides::default()).unwrap();
    let masks = dir.path("masks");
    std::fs::create_dir_all(masks.join("instances")).unwrap();
    for sub in ["", "instances/"] {
        let from = demo.join(format!("gt/masks/{sub}station_01.png"));
        std::fs::copy(from, masks.join(format!("{sub}station.png"))).unwrap();
    }
    let panes = |scale: f64| {
        let folder = dir.path(&format!("at-{scale}"));
        std::fs::create_dir_all(&folder).unwrap();
        write_in_scanner_frame(&scene, scale, &folder.join("cloud.ply"));
        std::fs::copy(demo.join("classes.json"), folder.join("classes.json")).unwrap();
        let pano = dir.path(&format!("pano-{scale}"));
        let run = ashlar_on(
            "panoramas",
            &folder,
            &[
                "--station",
                "0,0,0",
                "--views",
                "0",
                "--out",
                pano.to_str().unwrap(),
            ],
        );
        assert!(run.status.success(), "{}", stderr(&run));
        // The JSON keeps full precision (the CSV rounds to 6 decimals).
        let table = dir.path(&format!("glass-{scale}.csv"));
        let report = dir.path(&format!("glass-{scale}.json"));
        run_with_masks(
            "glass",
            &pano,
            &masks,
            &table,
            &["--json", report.to_str().unwrap()],
        );
        json(&report)["panes"].as_array().unwrap().clone()
    };
    let (metres, small) = (panes(1.0), panes(0.01));
    assert_eq!(metres.len(), 3, "{metres:?}");
    assert_eq!(metres.len(), small.len());
    let f = |v: &Value| v.as_f64().unwrap();
    for (m, s) in metres.iter().zip(&small) {
        assert_eq!(m["points"], s["points"], "the same frame points");
        for k in 0..3 {
            let (mc, sc) = (f(&m["centroid"][k]), f(&s["centroid"][k]));
            assert!((mc - 100.0 * sc).abs() < 1e-6, "{m} {s}");
            assert!(
                (f(&m["normal"][k]) - f(&s["normal"][k])).abs() < 1e-6,
                "{m} {s}"
            );
        }
        let (ma, sa) = (f(&m["area_m2"]), f(&s["area_m2"]));
        assert!((ma - 1e4 * sa).abs() < 1e-6 * ma, "{m} {s}");
    }
}

#[test]
fn a_ply_scan_with_its_station_gives_the_panorama_of_the_e57() {
    // One station's points written to PLY in its scanner frame: `--station 0,0,0` must
    // give the panorama and index the E57 file gives (at the same size).
    let dir = Scratch::new("scan-ply-station");
    let demo = dir.path("scan");
    let run = ashlar(&[
        "demo",
        "--scan",
        "--headless",
        "--points",
        "150000",
        "--seed",
        "3",
        "--out",
        demo.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let e57 = demo.join("station_01.e57");
    let scene = load_scene(&e57, &SceneOverrides::default()).unwrap();
    let station = &scene.stations[0];
    let ply = dir.path("station_01.ply");
    write_in_scanner_frame(&scene, 1.0, &ply);
    let grid = station.grid.unwrap();
    let size = format!("{}x{}", grid.columns, grid.columns / 2);
    let (a, b) = (dir.path("from-e57"), dir.path("from-ply"));
    let run = ashlar_on(
        "panoramas",
        &e57,
        &[
            "--out",
            a.to_str().unwrap(),
            "--views",
            "0",
            "--size",
            &size,
        ],
    );
    assert!(run.status.success(), "{}", stderr(&run));
    let run = ashlar(&[
        "panoramas",
        "--cloud",
        ply.to_str().unwrap(),
        dir.path("").to_str().unwrap(),
        "--station",
        "0,0,0",
        "--out",
        b.to_str().unwrap(),
        "--views",
        "0",
        "--size",
        &size,
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let (ia, ib) = (
        read_pixel_index(&a.join("index/station_01.pxi")).unwrap(),
        read_pixel_index(&b.join("index/station.pxi")).unwrap(),
    );
    assert_eq!(ia.point_pixel.len(), ib.point_pixel.len());
    let same = ia
        .point_pixel
        .iter()
        .zip(&ib.point_pixel)
        .filter(|(x, y)| x == y)
        .count();
    // Points within rounding of a pixel edge may fall either side.
    assert!(
        same * 1000 >= 999 * ia.point_pixel.len(),
        "{same} of {}",
        ia.point_pixel.len()
    );
    // A scan that records its stations refuses one given by hand.
    let run = ashlar_on(
        "panoramas",
        &e57,
        &[
            "--out",
            dir.path("x").to_str().unwrap(),
            "--station",
            "1,2,3",
        ],
    );
    assert!(
        !run.status.success() && stderr(&run).contains("--station"),
        "{}",
        stderr(&run)
    );
}

#[test]
fn scan_commands_refuse_what_they_cannot_use_and_say_why() {
    let dir = Scratch::new("scan-bad-input");
    // A cloud without stations: no panoramas, and the message says what is missing.
    let cloud = dir.write("cloud.ply", ascii_cloud(50));
    let out = dir.path("pano");
    let run = ashlar(&[
        "panoramas",
        cloud.parent().unwrap().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!run.status.success());
    assert!(
        stderr(&run).contains("no scanner stations"),
        "{}",
        stderr(&run)
    );
    assert!(!out.exists(), "nothing half-written");
    let run = ashlar(&[
        "panoramas",
        cloud.parent().unwrap().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--fov",
        "200",
    ]);
    assert!(
        !run.status.success() && stderr(&run).contains("--fov"),
        "{}",
        stderr(&run)
    );
    // Glass on images without a pixel index: the demo's photos.
    let demo = dir.path("demo");
    let run = ashlar(&[
        "demo",
        "--headless",
        "--points",
        "20000",
        "--images",
        "2",
        "--size",
        "320x240",
        "--out",
        demo.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let masks = demo.join("gt/masks");
    let table = dir.path("glass.csv");
    let run = ashlar_on(
        "glass",
        &demo,
        &[
            "--masks",
            masks.to_str().unwrap(),
            "--out",
            table.to_str().unwrap(),
        ],
    );
    assert!(!run.status.success());
    assert!(
        stderr(&run).contains("pixel index") && stderr(&run).contains("ashlar panoramas"),
        "{}",
        stderr(&run)
    );
    assert!(!table.exists());
    // An index damaged after the fact is named with its file.
    let (scan, panoramas) = scan_and_panoramas(&dir, 17);
    let index = panoramas.join("index/station_01.pxi");
    let bytes = std::fs::read(&index).unwrap();
    std::fs::write(&index, &bytes[..bytes.len() - 5]).unwrap();
    let masks = scan.join("gt/masks");
    let run = ashlar_on(
        "glass",
        &panoramas,
        &[
            "--masks",
            masks.to_str().unwrap(),
            "--out",
            table.to_str().unwrap(),
        ],
    );
    assert!(!run.status.success());
    assert!(stderr(&run).contains("station_01.pxi"), "{}", stderr(&run));
}
