//! `ashlar export` on a project built from the demo scene's ground truth: the annotated
//! cloud (PLY read back, LAS read by laspy), the masks folder (accepted by
//! `ashlar propagate --masks`), COCO JSON (its RLE decodes to the masks), and errors.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ashlar::algo::segment::edit::{CocoRle, decode_rle};
use ashlar::io::mask_png::read_label_png;
use ashlar::io::project::save_project;
use ashlar::model::{ImageAnnotation, InstanceImage, LabelImage, LabelSet, Project, SceneSource};

use crate::demo_scene::{demo_scene, run_propagate};
use crate::support::*;

/// The photos the project annotates.
const STEMS: [&str; 3] = ["IMG_0002", "IMG_0006", "IMG_0010"];

fn label_image(path: &Path) -> LabelImage {
    let (width, height, values) = read_label_png(path).unwrap();
    LabelImage {
        width,
        height,
        values,
    }
}

/// A project over the demo scene holding its ground-truth masks of three photos and its
/// ground-truth point labels, saved into `dir`.
fn demo_project(dir: &Scratch) -> (PathBuf, Project) {
    let scene = demo_scene();
    let mut project = Project::new(
        SceneSource::Folder(scene.to_owned()),
        LabelSet::heritage_default(),
    );
    for stem in STEMS {
        let classes = label_image(&scene.join(format!("gt/masks/{stem}.png")));
        let instances = label_image(&scene.join(format!("gt/masks/instances/{stem}.png")));
        project.image_annotations.insert(
            stem.to_owned(),
            ImageAnnotation {
                classes,
                instances: Some(InstanceImage::from_label_image(&instances)),
                partial: false,
            },
        );
    }
    let truth = ashlar::io::ply::read_point_cloud(&scene.join("gt/cloud_labels.ply")).unwrap();
    project.point_labels = Some(truth.labels);
    project.next_instance = 1000;
    let path = dir.path("wall.ashlar");
    save_project(&path, &project).unwrap();
    (path, project)
}

fn export(project: &Path, format: &str, out: &Path) -> std::process::Output {
    ashlar(&[
        "export",
        project.to_str().unwrap(),
        "--format",
        format,
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn annotated_clouds_keep_points_and_labels() {
    let dir = Scratch::new("export-clouds");
    let (path, project) = demo_project(&dir);
    let labels = project.point_labels.as_ref().unwrap();
    let ply = dir.path("labels.ply");
    let run = export(&path, "ply", &ply);
    assert!(run.status.success(), "{}", stderr(&run));
    let back = ashlar::io::ply::read_point_cloud(&ply).unwrap();
    let input = ashlar::io::ply::read_point_cloud(&demo_scene().join("cloud.ply")).unwrap();
    assert_eq!(&back.labels, labels);
    assert_eq!(
        back.positions, input.positions,
        "input points in input order"
    );

    let las = dir.path("labels.las");
    let run = export(&path, "las", &las);
    assert!(run.status.success(), "{}", stderr(&run));
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/check_las.py");
    let python = std::env::var("ASHLAR_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let out = std::process::Command::new(python)
        .arg(script)
        .arg(&las)
        .output()
        .unwrap();
    let text = stdout(&out);
    assert!(out.status.success(), "laspy: {text}{}", stderr(&out));
    // The classification histogram laspy sees is the truth's, in ASPRS codes.
    let set = LabelSet::heritage_default();
    let mut histogram: BTreeMap<u8, usize> = BTreeMap::new();
    for class in &labels.class {
        *histogram
            .entry(set.get(*class).unwrap().asprs_code)
            .or_default() += 1;
    }
    let expected: Vec<String> = histogram.iter().map(|(c, n)| format!("{c}:{n}")).collect();
    assert!(
        text.contains(&format!("classification {}", expected.join(" "))),
        "{text}\nexpected {expected:?}"
    );
    let max_instance = labels.instance.iter().max().unwrap();
    assert!(text.contains(&format!("max {max_instance}")), "{text}");

    let split = dir.path("classes");
    let run = export(&path, "split", &split);
    assert!(run.status.success(), "{}", stderr(&run));
    let merlons = ashlar::io::ply::read_point_cloud(&split.join("07_merlon.ply")).unwrap();
    let truth_merlons = labels.class.iter().filter(|&&c| c == 7).count();
    assert_eq!(merlons.len(), truth_merlons);
}

#[test]
fn exported_masks_feed_propagate_and_coco_decodes_to_them() {
    let dir = Scratch::new("export-masks");
    let (path, project) = demo_project(&dir);
    let masks = dir.path("masks");
    let run = export(&path, "masks", &masks);
    assert!(run.status.success(), "{}", stderr(&run));
    for stem in STEMS {
        let exported = label_image(&masks.join(format!("{stem}.png")));
        assert_eq!(exported, project.image_annotations[stem].classes);
        assert!(masks.join(format!("instances/{stem}.png")).is_file());
    }
    let cloud = dir.path("projected.ply");
    let run = run_propagate(&masks, &cloud, &["--no-grow"]);
    assert!(run.status.success(), "{}", stderr(&run));

    let coco = dir.path("coco.json");
    let run = export(&path, "coco", &coco);
    assert!(run.status.success(), "{}", stderr(&run));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&coco).unwrap()).unwrap();
    let images = doc["images"].as_array().unwrap();
    assert_eq!(images.len(), 3);
    assert_eq!(images[0]["file_name"], "IMG_0002.jpg");
    assert_eq!(doc["categories"].as_array().unwrap().len(), 8);
    for (image, stem) in images.iter().zip(STEMS) {
        let id = image["id"].as_u64().unwrap();
        let annotation = &project.image_annotations[stem];
        let truth_instances = annotation.instances.as_ref().unwrap();
        let mut painted = vec![0u16; annotation.classes.values.len()];
        for ann in doc["annotations"].as_array().unwrap() {
            if ann["image_id"].as_u64() != Some(id) {
                continue;
            }
            let rle: CocoRle = serde_json::from_value(ann["segmentation"].clone()).unwrap();
            let mask = decode_rle(&rle).unwrap();
            assert_eq!(ann["area"].as_u64().unwrap() as usize, mask.area());
            let category = ann["category_id"].as_u64().unwrap() as u16;
            let instance = ann["instance_id"].as_u64().map(|v| v as u32);
            for (i, &inside) in mask.as_slice().iter().enumerate() {
                if inside == 1 {
                    assert_eq!(painted[i], 0, "{stem}: pixel {i} in two annotations");
                    painted[i] = category;
                    if let Some(instance) = instance {
                        assert_eq!(truth_instances.values[i], instance, "{stem}: pixel {i}");
                    }
                }
            }
        }
        assert!(
            painted == annotation.classes.values,
            "{stem}: COCO regions differ from the mask"
        );
    }
}

#[test]
fn export_errors_name_the_file_and_write_nothing() {
    let dir = Scratch::new("export-errors");
    let not_a_project = dir.path("empty");
    std::fs::create_dir_all(&not_a_project).unwrap();
    let out = dir.path("x.ply");
    let run = export(&not_a_project, "ply", &out);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("project.json"), "{}", stderr(&run));

    let mut project = Project::new(
        SceneSource::Folder(demo_scene().to_owned()),
        LabelSet::heritage_default(),
    );
    let path = dir.path("unlabelled.ashlar");
    save_project(&path, &project).unwrap();
    let run = export(&path, "las", &dir.path("x.las"));
    assert!(!run.status.success());
    assert!(stderr(&run).contains("no point labels"), "{}", stderr(&run));
    let run = export(&path, "coco", &dir.path("x.txt"));
    assert!(
        stderr(&run).contains("--format coco writes a .json file"),
        "{}",
        stderr(&run)
    );

    project.scene_source = SceneSource::Folder(dir.path("moved-away"));
    project.point_labels = Some(ashlar::model::PointLabels::unlabeled(10));
    save_project(&path, &project).unwrap();
    let run = export(&path, "ply", &out);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("moved-away"), "{}", stderr(&run));
    assert!(stderr(&run).contains("--scene"), "{}", stderr(&run));

    let bad = path.join("labels.bin");
    let bytes = std::fs::read(&bad).unwrap();
    std::fs::write(&bad, &bytes[..bytes.len() - 3]).unwrap();
    let run = export(&path, "ply", &out);
    assert!(
        stderr(&run).contains("labels.bin (byte"),
        "{}",
        stderr(&run)
    );
    assert!(!out.exists() && !dir.path("x.las").exists() && !dir.path("x.txt").exists());
}
