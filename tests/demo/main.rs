//! `ashlar demo` end to end: determinism for a seed, the folder layout the scene loader
//! reads, and the files reading back through Ashlar's own readers.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ashlar::demo::{DemoParams, generate};

#[cfg(test)]
mod util {
    use super::*;

    /// A scratch path under Cargo's target folder, cleared of any earlier run's files.
    pub fn temp(tag: &str) -> PathBuf {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("ashlar-demo-{tag}"));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    pub fn small(out: PathBuf, seed: u64) -> DemoParams {
        DemoParams {
            out,
            points: 20_000,
            images: 3,
            width: 320,
            height: 240,
            seed,
            contrast: ashlar::demo::Contrast::Normal,
        }
    }

    /// Every file under `dir` (relative path → bytes).
    pub fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
        let mut out = BTreeMap::new();
        let mut stack = vec![dir.to_owned()];
        while let Some(d) = stack.pop() {
            for entry in std::fs::read_dir(&d).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    stack.push(path);
                } else {
                    let rel = path
                        .strip_prefix(dir)
                        .unwrap()
                        .to_string_lossy()
                        .into_owned();
                    out.insert(rel, std::fs::read(&path).unwrap());
                }
            }
        }
        out
    }

    /// FNV-1a, 64 bit (a fixed, documented hash so failures print comparable digests).
    pub fn fnv1a(bytes: &[u8]) -> u64 {
        bytes.iter().fold(0xCBF2_9CE4_8422_2325, |h, &b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01B3)
        })
    }
}

use util::{files, fnv1a, small, temp};

#[test]
fn two_runs_with_one_seed_write_identical_files_and_another_seed_differs() {
    let (a, b, c) = (temp("a"), temp("b"), temp("c"));
    generate(&small(a.clone(), 7), &mut |_| {}).unwrap();
    generate(&small(b.clone(), 7), &mut |_| {}).unwrap();
    generate(&small(c.clone(), 8), &mut |_| {}).unwrap();
    let (fa, fb, fc) = (files(&a), files(&b), files(&c));
    assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>());
    for (name, bytes) in &fa {
        assert_eq!(
            fnv1a(bytes),
            fnv1a(&fb[name]),
            "{name} differs between runs"
        );
    }
    assert_ne!(
        fnv1a(&fa["cloud.ply"]),
        fnv1a(&fc["cloud.ply"]),
        "the seed changes nothing"
    );
    for dir in [a, b, c] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn the_scene_folder_has_the_documented_layout_and_reads_back() {
    let out = temp("layout");
    let summary = generate(&small(out.clone(), 1), &mut |_| {}).unwrap();
    assert_eq!(summary.out, out);
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("scene.json")).unwrap()).unwrap();
    assert_eq!(manifest["format"], "ashlar-scene");
    for key in ["images", "cameras", "cloud", "mesh"] {
        assert!(out.join(manifest[key].as_str().unwrap()).exists(), "{key}");
    }
    for k in 1..=3 {
        let stem = format!("IMG_{k:04}");
        let photo = image::open(out.join(format!("images/{stem}.jpg"))).unwrap();
        assert_eq!((photo.width(), photo.height()), (320, 240));
        let class = image::open(out.join(format!("gt/masks/{stem}.png"))).unwrap();
        assert_eq!(class.color(), image::ColorType::L8);
        let inst = image::open(out.join(format!("gt/masks/instances/{stem}.png"))).unwrap();
        assert_eq!(inst.color(), image::ColorType::L16);
    }
    // The user-facing cloud carries no answers; the GT cloud has the same points with them.
    let cloud = ashlar::io::ply::read_point_cloud(&out.join("cloud.ply")).unwrap();
    let truth = ashlar::io::ply::read_point_cloud(&out.join("gt/cloud_labels.ply")).unwrap();
    assert_eq!(cloud.len(), 20_000);
    assert_eq!(cloud.positions, truth.positions);
    assert!(cloud.labels.class.iter().all(|&c| c == 0));
    assert!(
        truth
            .labels
            .class
            .contains(&ashlar::model::labels::class_id::LICHEN)
    );
    assert!(cloud.normals.is_some() && cloud.colors.is_some());
    let mesh = ashlar::io::gltf::read_gltf(&out.join("mesh.glb")).unwrap();
    assert_eq!(mesh.triangle_class.len(), mesh.triangles.len());
    assert!(mesh.triangle_instance.iter().any(|&i| i > 0));
    let cameras = ashlar::io::read_cameras_json(&out.join("cameras.json")).unwrap();
    assert_eq!(cameras.images.len(), 3);
    let colmap = ashlar::io::read_colmap(&out.join("sparse/0")).unwrap();
    assert_eq!(colmap.images.len(), 3);
    let csv = std::fs::read_to_string(out.join("gt/objects.csv")).unwrap();
    assert!(csv.starts_with(
        "object_id,shape,status,centroid_x,centroid_y,centroid_z,volume_m3,reference_volume_m3,volume_reduction_pct,grade,paired_with"
    ));
    assert_eq!(csv.lines().count(), 1 + 24);
    assert!(out.join("gt/objects.json").exists() && out.join("gt/README.txt").exists());
    // The detector boxes, read as `ashlar segment --boxes` reads them, are the tight boxes of
    // the merlons' instance pixels (the far edges exclusive).
    let boxes = ashlar::io::detections::read_coco_boxes(&out.join("gt/boxes.json")).unwrap();
    for k in 1..=3 {
        let stem = format!("IMG_{k:04}");
        let inst = image::open(out.join(format!("gt/masks/instances/{stem}.png")))
            .unwrap()
            .to_luma16();
        let mut tight: std::collections::BTreeMap<u16, [u32; 4]> = Default::default();
        for (x, y, p) in inst.enumerate_pixels() {
            if p.0[0] != 0 {
                let b = tight.entry(p.0[0]).or_insert([x, y, x + 1, y + 1]);
                *b = [b[0].min(x), b[1].min(y), b[2].max(x + 1), b[3].max(y + 1)];
            }
        }
        let mut listed: Vec<[u32; 4]> = boxes
            .get(&format!("{stem}.jpg"))
            .map_or(&[][..], Vec::as_slice)
            .iter()
            .map(|d| {
                assert_eq!(d.class, u32::from(ashlar::model::labels::class_id::MERLON));
                d.bbox.map(|v| v as u32)
            })
            .collect();
        let mut want: Vec<[u32; 4]> = tight.into_values().collect();
        listed.sort_unstable();
        want.sort_unstable();
        assert_eq!(listed, want, "{stem}");
    }
    // Nothing left beside the scene.
    let parent = out.parent().unwrap();
    let name = out.file_name().unwrap().to_string_lossy().into_owned();
    let leftovers = std::fs::read_dir(parent)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.starts_with(&name) && n != name
        })
        .count();
    assert_eq!(leftovers, 0);
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn a_folder_that_is_not_a_scene_is_never_replaced() {
    let out = temp("foreign");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("thesis.tex"), "precious").unwrap();
    let err = generate(&small(out.clone(), 1), &mut |_| {}).unwrap_err();
    assert!(err.to_string().contains("not an Ashlar scene"), "{err}");
    assert_eq!(
        std::fs::read_to_string(out.join("thesis.tex")).unwrap(),
        "precious"
    );
    std::fs::remove_dir_all(out).unwrap();
}
