//! E57 scans as scenes, read against files written by pye57 (libE57Format, the format's
//! reference implementation) with the expected world coordinates computed by numpy
//! (`scripts/make_e57_fixture.py`): poses applied, colours and intensity, a folder of
//! several scans, and bad files.

use std::path::{Path, PathBuf};

use ashlar::model::LabelSet;
use serde_json::Value;

use crate::support::*;

/// Writes the fixture into `dir` and returns the file and the expected values.
fn fixture(dir: &Scratch, name: &str) -> (PathBuf, Value) {
    let (file, expected) = (dir.path(name), dir.path(&format!("{name}.json")));
    std::fs::create_dir_all(file.parent().unwrap()).unwrap();
    let python = std::env::var("ASHLAR_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let run = std::process::Command::new(python)
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/make_e57_fixture.py"
        ))
        .arg(&file)
        .arg(&expected)
        .output()
        .expect("python3 with pye57 (scripts/test.sh installs it)");
    assert!(run.status.success(), "{}", stderr(&run));
    let value = serde_json::from_str(&std::fs::read_to_string(&expected).unwrap()).unwrap();
    std::fs::remove_file(&expected).unwrap();
    (file, value)
}

/// Every point at its expected world position (within 10 µm: positions are f32 about the
/// cloud origin), colours as written, the
/// intensity-only scan in grey of its intensity.
fn check_cloud(path: &Path, expected: &Value, copies: usize) {
    let cloud = ashlar::io::read_point_cloud(path, &LabelSet::heritage_default()).unwrap();
    let world = expected["world"].as_array().unwrap();
    assert_eq!(cloud.len(), copies * world.len());
    let colours = expected["colours"].as_array().unwrap();
    let intensity = expected["intensity"].as_array().unwrap();
    let got_colours = cloud.colors.as_ref().expect("colours");
    for copy in 0..copies {
        for (k, want) in world.iter().enumerate() {
            let i = copy * world.len() + k;
            let p = cloud.world_position(i);
            for (axis, w) in want.as_array().unwrap().iter().enumerate() {
                let w = w.as_f64().unwrap();
                assert!(
                    (p[axis] - w).abs() < 1e-6,
                    "point {i} axis {axis}: {} vs {w}",
                    p[axis]
                );
            }
            let colour = got_colours[i];
            if k < colours.len() {
                let c: Vec<u64> = colours[k]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_u64().unwrap())
                    .collect();
                assert_eq!(colour.map(u64::from).to_vec(), c, "point {i} colour");
            } else {
                // Grey of the intensity, normalized by the scan's intensity limits (written
                // as the values' minimum and maximum).
                let values: Vec<f64> = intensity.iter().map(|v| v.as_f64().unwrap()).collect();
                let (lo, hi) = values
                    .iter()
                    .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
                let grey = (255.0 * (values[k - colours.len()] - lo) / (hi - lo)).round();
                assert!(
                    colour[0] == colour[1] && colour[1] == colour[2],
                    "grey at {i}"
                );
                assert!(
                    (f64::from(colour[0]) - grey).abs() <= 1.0,
                    "point {i}: {colour:?} vs {grey}"
                );
            }
        }
    }
}

#[test]
fn an_e57_file_is_a_scene_with_its_scans_in_world_coordinates() {
    let dir = Scratch::new("e57-file");
    let (file, expected) = fixture(&dir, "site.e57");
    check_cloud(&file, &expected, 1);
    let run = ashlar(&["info", file.to_str().unwrap(), "--json"]);
    assert!(run.status.success(), "{}", stderr(&run));
    let info: Value = serde_json::from_str(&stdout(&run)).unwrap();
    assert_eq!(info["points"], 1500, "{info}");
    // Each scan is a station: its name, its points, its optic centre (the pose's
    // translation) and, for the structured one, its 20 × 50 row/column grid.
    let scene = ashlar::io::scene::load_scene(&file, &ashlar::io::scene::SceneOverrides::default())
        .unwrap();
    let names: Vec<&str> = scene.stations.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["station 1", "station 2"]);
    assert_eq!(scene.stations[0].points, 0..1000);
    assert_eq!(scene.stations[1].points, 1000..1500);
    assert_eq!(
        scene.stations[0].grid,
        Some(ashlar::model::ScanGrid {
            rows: 20,
            columns: 50
        })
    );
    assert_eq!(scene.stations[1].grid, None);
    for (station, centre) in scene
        .stations
        .iter()
        .zip([[10.0, 20.0, 1.5], [-5.0, 0.0, 0.0]])
    {
        let c = station.scanner_from_world.center_in_world();
        assert!((c - nalgebra::Vector3::from(centre)).norm() < 1e-9, "{c:?}");
    }
    // A scanner-frame point is where the fixture put it: the first point of each scan.
    let world = expected["world"].as_array().unwrap();
    let cloud = scene.cloud.as_ref().unwrap();
    for (station, k) in scene.stations.iter().zip([0usize, 1000]) {
        let w: Vec<f64> = world[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let p = cloud.world_position(k);
        assert!((p - nalgebra::Vector3::new(w[0], w[1], w[2])).norm() < 1e-5);
        let local = station.scanner_from_world.transform_point(&p);
        assert!(
            local.norm() < 3.0 * 3f64.sqrt() + 1e-6,
            "inside the fixture's ±3 m box: {local:?}"
        );
    }
    // A folder holding the scan is a scene too.
    let folder = dir.path("scan");
    std::fs::create_dir_all(&folder).unwrap();
    std::fs::copy(&file, folder.join("site.e57")).unwrap();
    let run = ashlar(&["info", folder.to_str().unwrap(), "--json"]);
    assert!(run.status.success(), "{}", stderr(&run));
    let info: Value = serde_json::from_str(&stdout(&run)).unwrap();
    assert_eq!(info["points"], 1500);
}

/// The file's full-sphere spherical PNG and pinhole JPEG are photos of the scene, their
/// bytes as embedded, their cameras putting world points where E57's conventions do (the
/// fixture's numpy, within 1e-6 px); the half sphere and the visual reference are left out
/// with a note each. `ashlar panoramas` carries the photos into its scene.
#[test]
fn an_e57_files_embedded_photos_are_photos_with_their_cameras() {
    let dir = Scratch::new("e57-photos");
    let (file, expected) = fixture(&dir, "site.e57");
    let scene = ashlar::io::scene::load_scene(&file, &ashlar::io::scene::SceneOverrides::default())
        .unwrap();
    let keys: Vec<&str> = scene.images.iter().map(|i| i.key()).collect();
    assert_eq!(keys, ["pano", "photo"]);
    for name in ["half", "reference"] {
        assert!(
            scene
                .notes
                .iter()
                .any(|n| n.contains(&format!("embedded {name} left out"))),
            "{:?}",
            scene.notes
        );
    }
    for image in &scene.images {
        let want = &expected["images"][image.key()];
        let file = want["file"].as_str().unwrap();
        assert_eq!(
            std::fs::read(&image.path).unwrap(),
            std::fs::read(file).unwrap()
        );
        let size: Vec<u64> = want["size"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        assert_eq!(
            [
                u64::from(image.camera.width),
                u64::from(image.camera.height)
            ],
            size[..]
        );
        let worlds = want["world"].as_array().unwrap();
        let pixels = want["pixels"].as_array().unwrap();
        for (world, pixel) in worlds.iter().zip(pixels) {
            let xyz = |v: &Value, i: usize| v[i].as_f64().unwrap();
            let p = nalgebra::Vector3::new(xyz(world, 0), xyz(world, 1), xyz(world, 2));
            let got = image
                .camera
                .project(&p)
                .unwrap_or_else(|| panic!("{}: {p:?} not in the image", image.key()));
            let err = (got[0] - xyz(pixel, 0)).hypot(got[1] - xyz(pixel, 1));
            assert!(err < 1e-6, "{}: {got:?} vs {pixel}", image.key());
        }
    }

    // A cache that cannot be written costs the photos, named on stderr, not the scan.
    let blocked = dir.write("not-a-folder", b"a file where the cache folder would go");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_ashlar"))
        .args(["info", file.to_str().unwrap()])
        .env("XDG_CACHE_HOME", &blocked)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(
        stderr(&run).contains("embedded pano left out: it could not be cached"),
        "{}",
        stderr(&run)
    );

    let out = dir.path("pano-scene");
    let run = ashlar(&[
        "panoramas",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--size",
        "64x32",
        "--views",
        "0",
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(
        stdout(&run).contains("the scan's 2 own photos"),
        "{}",
        stdout(&run)
    );
    let panoramas =
        ashlar::io::scene::load_scene(&out, &ashlar::io::scene::SceneOverrides::default()).unwrap();
    for image in &scene.images {
        let copied = panoramas
            .image(&format!("photos/{}", image.name))
            .unwrap_or_else(|| panic!("photos/{} in the panorama scene", image.name));
        let (a, b) = (&copied.camera, &image.camera);
        assert_eq!((&a.model, a.width, a.height), (&b.model, b.width, b.height));
        let pose = |c: &ashlar::model::Camera| {
            (
                c.camera_from_world.rotation,
                c.camera_from_world.translation,
            )
        };
        assert!((pose(a).0 - pose(b).0).norm() < 1e-9 && (pose(a).1 - pose(b).1).norm() < 1e-9);
        assert_eq!(
            std::fs::read(&copied.path).unwrap(),
            std::fs::read(&image.path).unwrap()
        );
    }
}

/// A folder of E57 files is one scene of all their scans, its read reported file by file.
#[test]
fn a_folder_of_e57_files_is_one_scene_of_all_their_scans() {
    let dir = Scratch::new("e57-folder");
    let (first, expected) = fixture(&dir, "scans/a.e57");
    std::fs::copy(&first, dir.path("scans/b.e57")).unwrap();
    let run = ashlar(&["info", dir.path("scans").to_str().unwrap(), "--json"]);
    assert!(run.status.success(), "{}", stderr(&run));
    let info: Value = serde_json::from_str(&stdout(&run)).unwrap();
    assert_eq!(info["points"], 3000);
    // The read's progress: each file counts alike, reported after each of its scans.
    let mut heard = Vec::new();
    let scene = ashlar::io::scene::load_scene_reporting(
        &dir.path("scans"),
        &ashlar::io::scene::SceneOverrides::default(),
        &mut |f| heard.push(f),
    )
    .unwrap();
    assert!(heard.windows(2).all(|w| w[0] <= w[1]), "{heard:?}");
    assert!(
        heard.contains(&0.5),
        "the first file ends half way: {heard:?}"
    );
    assert_eq!(heard.last(), Some(&1.0));
    let cloud = scene.cloud.unwrap();
    assert_eq!(cloud.len(), 3000);
    check_cloud(&first, &expected, 1);

    // The preview sample the app draws while the scans are read: every stride-th point
    // of the two files, in world coordinates.
    struct Preview(Vec<[f64; 3]>);
    impl ashlar::io::ReadListener for Preview {
        fn progress(&mut self, _: f32) {}
        fn preview_budget(&self) -> usize {
            100
        }
        fn preview(&mut self, world: &[[f64; 3]], _: Option<&[[u8; 3]]>) {
            self.0.extend_from_slice(world);
        }
    }
    let mut preview = Preview(Vec::new());
    ashlar::io::scene::load_scene_reporting(
        &dir.path("scans"),
        &ashlar::io::scene::SceneOverrides::default(),
        &mut preview,
    )
    .unwrap();
    let stride = 3000usize.div_ceil(100);
    assert_eq!(preview.0.len(), 3000usize.div_ceil(stride));
    for (k, p) in preview.0.iter().enumerate() {
        let truth = cloud.world_position(k * stride);
        let gap = (nalgebra::Vector3::from(*p) - truth).amax();
        assert!(gap < 1e-4, "point {}: {p:?} vs {truth}", k * stride);
    }
}

#[test]
fn a_damaged_e57_is_refused_naming_the_file() {
    let dir = Scratch::new("e57-bad");
    let (file, _) = fixture(&dir, "site.e57");
    let bytes = std::fs::read(&file).unwrap();
    let cut = dir.write("cut.e57", &bytes[..bytes.len() / 2]);
    let garbage = dir.write("garbage.e57", b"not an e57 file at all, just text");
    for bad in [&cut, &garbage] {
        let run = ashlar(&["info", bad.to_str().unwrap()]);
        assert!(!run.status.success());
        let message = stderr(&run);
        assert!(
            message.contains(bad.to_str().unwrap()) && message.contains("E57"),
            "{message}"
        );
    }
}
