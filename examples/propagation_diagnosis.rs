//! Why propagation misses or mislabels anomaly points on a demo scene (issue "Mask → cloud").
//!
//! `cargo run --release --example propagation_diagnosis -- SCENE MASKS [key=value …]`
//! runs `propagate` as `ashlar propagate` does and explains every ground-truth anomaly point
//! (classes 2–5) it gets wrong, per class and per patch of `gt/objects.json`:
//! - projection: never in frame / in frame but truly hidden (the mesh's depth buffer is in
//!   front of it) / truly visible but its mask pixel holds another class / visible with the
//!   right mask pixel but rejected by the depth test / labelled;
//! - growth, for points still wrong after growing: no point of the true class within the
//!   growth radius, or which of the three criteria (normal, plane, ΔE) fails against the
//!   nearest such member (local normal, class mean colour of the final members).
//!
//! Keys: `normal=DEG plane=DEG de=X spread=K decap=X radius=K splat=S tol=T
//! erode=PX global=1 nogrow=1`; `quiet=1` prints only the mIoU line.
//! A development aid, not part of the product; the ground truth comes from the generator.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::Path;

use anyhow::Context;
use ashlar::algo::color::{Lab, delta_e76, srgb_to_lab};
use ashlar::algo::damage::triangle_ids::{TriangleIdParams, render_triangle_ids};
use ashlar::algo::growing::NormalReference;
use ashlar::algo::projection::{ClassMask, MappingParams, Spacing, map_image};
use ashlar::algo::propagate::{PropagateParams, propagate};
use ashlar::algo::spatial_index::{IndexParams, SpatialIndex};
use ashlar::cli::propagate::masked_images;
use ashlar::io::masks::read_mask_dir;
use ashlar::io::scene::{SceneOverrides, load_scene};
use nalgebra::Vector3;

/// Projection outcome of one point over the chosen images, best first.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug)]
enum Seen {
    Labelled,
    DepthRejected,
    MaskDiffers,
    Hidden,
    OutOfFrame,
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(scene_dir), Some(mask_dir)) = (args.first(), args.get(1)) else {
        anyhow::bail!("usage: propagation_diagnosis SCENE MASKS [key=value …]");
    };
    let options: BTreeMap<&str, f32> = args[2..]
        .iter()
        .filter_map(|a| a.split_once('='))
        .map(|(k, v)| Ok((k, v.parse::<f32>()?)))
        .collect::<anyhow::Result<_>>()?;
    let scene = load_scene(Path::new(scene_dir), &SceneOverrides::default())?;
    let truth_cloud =
        ashlar::io::ply::read_point_cloud(&Path::new(scene_dir).join("gt/cloud_labels.ply"))?;
    let truth = &truth_cloud.labels.class;
    let objects: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(
        Path::new(scene_dir).join("gt/objects.json"),
    )?)?;
    let masks = read_mask_dir(Path::new(mask_dir), &scene, &scene.labels)?;
    let images = masked_images(&scene, &masks, false);
    let mut cloud = scene.cloud.clone().context("no cloud")?;
    let gsd = scene.gsd_median().context("no GSD")? as f32;

    let mut params = PropagateParams::default();
    let get = |k: &str| options.get(k).copied();
    params.growing.gsd_m = gsd;
    if let Some(v) = get("radius") {
        params.growing.radius_gsd_factor = v;
    }
    if let Some(v) = get("normal") {
        params.growing.max_normal_angle_deg = v;
    }
    if let Some(v) = get("plane") {
        params.growing.max_plane_angle_deg = v;
    }
    if let Some(v) = get("de") {
        params.growing.max_delta_e = v;
    }
    if let Some(v) = get("splat") {
        params.splat_scale = v;
    }
    if let Some(v) = get("tol") {
        params.depth_tolerance = v;
    }
    if let Some(v) = get("spread") {
        params.growing.delta_e_per_spread = v;
    }
    if let Some(v) = get("decap") {
        params.growing.max_textured_delta_e = v;
    }
    if let Some(v) = get("erode") {
        params.border_erosion_px = v as u32;
    }
    if get("global") == Some(1.0) {
        params.growing.normal_reference = NormalReference::Global;
    }
    params.skip_growing = get("nogrow") == Some(1.0);
    let quiet = get("quiet") == Some(1.0);

    let mut projected_only = cloud.clone();
    let mut no_grow = params.clone();
    no_grow.skip_growing = true;
    propagate(
        &mut projected_only,
        &images,
        &scene.labels,
        &no_grow,
        |_| ControlFlow::Continue(()),
    )?;
    let report = propagate(&mut cloud, &images, &scene.labels, &params, |_| {
        ControlFlow::Continue(())
    })?;
    if quiet {
        let n = cloud.len();
        let ious: Vec<String> = (2..=5u16)
            .map(|c| {
                let inter = (0..n)
                    .filter(|&i| truth[i] == c && cloud.labels.class[i] == c)
                    .count();
                let union = (0..n)
                    .filter(|&i| truth[i] == c || cloud.labels.class[i] == c)
                    .count();
                inter as f64 / union.max(1) as f64
            })
            .map(|iou| format!("{iou:.3}"))
            .collect();
        let miou: f64 = ious
            .iter()
            .filter_map(|s| s.parse::<f64>().ok())
            .sum::<f64>()
            / 4.0;
        println!("mIoU {miou:.3} IoU {}", ious.join(" "));
        return Ok(());
    }
    println!(
        "{} images, GSD {:.1} mm, radius {:.0} mm, {} projected, {} grown",
        images.len(),
        gsd * 1e3,
        params.growing.radius_m() * 1e3,
        report.projected,
        report.growing.as_ref().map_or(0, |g| g.grown)
    );

    // Projection outcome per point.
    let n = cloud.len();
    let index = SpatialIndex::build(&cloud.positions, &IndexParams::default());
    let spacing = index.to_cloud_order(&index.local_spacing_by_slot(4));
    let mapping = MappingParams {
        spacing: Spacing::PerPoint(&spacing),
        splat_scale: params.splat_scale,
        depth_tolerance: params.depth_tolerance,
        border_erosion_px: params.border_erosion_px,
        ..MappingParams::default()
    };
    let mesh = scene.mesh.as_ref().context("no mesh")?;
    let mut seen = vec![Seen::OutOfFrame; n];
    for image in &images {
        let camera = image.camera;
        let mask = ClassMask {
            width: image.classes.width,
            height: image.classes.height,
            pixels: &image.classes.values,
        };
        let result = map_image(&projected_only, camera, &mask, &mapping)?;
        let ids = render_triangle_ids(mesh, camera, &TriangleIdParams::default());
        for i in 0..n {
            let c = truth[i];
            if !(2..=5).contains(&c) {
                continue;
            }
            let world = cloud.world_position(i);
            let Some([u, v]) = camera.project(&world) else {
                continue;
            };
            let (x, y) = (u as i64, v as i64);
            if x < 0 || y < 0 || x >= i64::from(camera.width) || y >= i64::from(camera.height) {
                continue;
            }
            let pixel = (y * i64::from(camera.width) + x) as usize;
            let z = camera.camera_from_world.transform_point(&world).z as f32;
            let outcome = if z > ids.depth[pixel] + 0.03 {
                Seen::Hidden
            } else if image.classes.values[pixel] != c {
                Seen::MaskDiffers
            } else if !result.is_visible(i) {
                Seen::DepthRejected
            } else {
                Seen::Labelled
            };
            seen[i] = seen[i].min(outcome);
        }
    }

    // Class colours and growth criteria against the final labels.
    let lab: Vec<Lab> = cloud
        .colors
        .as_ref()
        .map(|c| c.iter().map(|&c| srgb_to_lab(c)).collect())
        .unwrap_or_default();
    let mut mean_lab: BTreeMap<u16, ([f64; 3], usize)> = BTreeMap::new();
    for (&class, colour) in cloud.labels.class.iter().zip(&lab) {
        let e = mean_lab.entry(class).or_default();
        for (sum, x) in e.0.iter_mut().zip(colour) {
            *sum += f64::from(*x);
        }
        e.1 += 1;
    }
    let mean = |c: u16| -> Lab {
        mean_lab.get(&c).map_or([0.0; 3], |(s, k)| {
            [0, 1, 2].map(|a| (s[a] / (*k).max(1) as f64) as f32)
        })
    };
    // Each class's colour threshold, as growth sets it from its projected seeds.
    let class_threshold = |c: u16| -> f32 {
        let seeds: Vec<usize> = (0..n)
            .filter(|&i| projected_only.labels.class[i] == c)
            .collect();
        let k = seeds.len().max(1) as f64;
        let m: [f64; 3] =
            [0, 1, 2].map(|a| seeds.iter().map(|&i| f64::from(lab[i][a])).sum::<f64>() / k);
        let m = m.map(|x| x as f32);
        let spread = (seeds
            .iter()
            .map(|&i| f64::from(delta_e76(lab[i], m)).powi(2))
            .sum::<f64>()
            / k)
            .sqrt() as f32;
        params.growing.delta_e_threshold(spread)
    };
    let thresholds: BTreeMap<u16, f32> = (2..=5).map(|c| (c, class_threshold(c))).collect();
    let threshold = |c: u16| thresholds.get(&c).copied().unwrap_or(0.0);
    let normals = cloud.normals.clone().unwrap_or_default();
    let radius = params.growing.radius_m();
    let cos_n = params.growing.max_normal_angle_deg.to_radians().cos();
    let sin_p = params.growing.max_plane_angle_deg.to_radians().sin();
    let dot = |a: [f32; 3], b: [f32; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let growth_reason = |i: usize, c: u16| -> String {
        let mut near = Vec::new();
        index.radius(cloud.positions[i], radius, &mut near);
        let members: Vec<usize> = near
            .iter()
            .map(|nb| nb.index as usize)
            .filter(|&j| j != i && cloud.labels.class[j] == c)
            .collect();
        if members.is_empty() {
            return "no member within r".into();
        }
        let de = delta_e76(lab[i], mean(c));
        let mut fails = [true; 2];
        for &j in &members {
            let nj = normals[j];
            let d = [0, 1, 2].map(|a| cloud.positions[i][a] - cloud.positions[j][a]);
            let len = dot(d, d).sqrt();
            let normal_ok = dot(normals[i], nj) >= cos_n;
            let plane_ok = dot(d, nj).abs() <= sin_p * len;
            fails[0] &= !normal_ok;
            fails[1] &= !plane_ok;
            if normal_ok && plane_ok {
                fails = [false; 2];
                break;
            }
        }
        let mut why = Vec::new();
        if fails[0] {
            why.push("normal");
        }
        if fails[1] {
            why.push("plane");
        }
        if de > threshold(c) {
            why.push("ΔE");
        }
        if why.is_empty() {
            "geometry+colour pass (claimed elsewhere)".into()
        } else {
            why.join("+")
        }
    };

    // Patch of every anomaly point: nearest centre of its class in radii.
    let patches = objects["patches"].as_array().context("patches")?;
    let patch_of = |i: usize| -> Option<usize> {
        let p = cloud.world_position(i);
        patches
            .iter()
            .enumerate()
            .filter(|(_, q)| q["class"].as_u64() == Some(u64::from(truth[i])))
            .map(|(k, q)| {
                let c = &q["centre"];
                let centre = Vector3::new(
                    c[0].as_f64().unwrap_or(0.0),
                    c[1].as_f64().unwrap_or(0.0),
                    c[2].as_f64().unwrap_or(0.0),
                );
                (
                    k,
                    (p - centre).norm() / q["radius_m"].as_f64().unwrap_or(1.0),
                )
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(k, _)| k)
    };

    let name = |c: u16| {
        scene
            .labels
            .get(c)
            .map_or("?".to_owned(), |c| c.name.clone())
    };
    let mut per_patch: BTreeMap<usize, BTreeMap<String, usize>> = BTreeMap::new();
    let mut per_class: BTreeMap<u16, BTreeMap<String, usize>> = BTreeMap::new();
    for i in 0..n {
        let c = truth[i];
        if !(2..=5).contains(&c) {
            continue;
        }
        let projected = projected_only.labels.class[i];
        let fin = cloud.labels.class[i];
        let mut keys = vec![format!("seen:{:?}", seen[i])];
        if projected != 0 && projected != c {
            keys.push(format!("projected as {}", name(projected)));
        }
        if fin == c {
            keys.push(
                if projected == c {
                    "ok:projected"
                } else {
                    "ok:grown"
                }
                .into(),
            );
        } else if fin != 0 {
            keys.push(format!("final as {}", name(fin)));
        } else {
            keys.push(format!("unlabelled: {}", growth_reason(i, c)));
        }
        for key in keys {
            *per_class
                .entry(c)
                .or_default()
                .entry(key.clone())
                .or_default() += 1;
            if let Some(k) = patch_of(i) {
                *per_patch.entry(k).or_default().entry(key).or_default() += 1;
            }
        }
    }
    let mut ious = Vec::new();
    for c in 2..=5u16 {
        let inter = (0..n)
            .filter(|&i| truth[i] == c && cloud.labels.class[i] == c)
            .count();
        let union = (0..n)
            .filter(|&i| truth[i] == c || cloud.labels.class[i] == c)
            .count();
        let iou = inter as f64 / union.max(1) as f64;
        ious.push(iou);
        let mut fp: BTreeMap<String, usize> = BTreeMap::new();
        for i in (0..n).filter(|&i| cloud.labels.class[i] == c && truth[i] != c) {
            let source = if projected_only.labels.class[i] == c {
                "proj"
            } else {
                "grown"
            };
            *fp.entry(format!("{source} on {}", name(truth[i])))
                .or_default() += 1;
        }
        println!(
            "\n{} IoU {iou:.3}  truth {}  false positives {fp:?}",
            name(c),
            (0..n).filter(|&i| truth[i] == c).count()
        );
        for (k, v) in &per_class[&c] {
            println!("    {k:48} {v}");
        }
    }
    println!("\nanomaly mIoU {:.3}", ious.iter().sum::<f64>() / 4.0);
    println!("\nper patch:");
    for (k, counts) in &per_patch {
        let p = &patches[*k];
        let total = counts
            .iter()
            .filter(|(k, _)| k.starts_with("seen:"))
            .map(|(_, v)| v)
            .sum::<usize>();
        let ok: usize = counts
            .iter()
            .filter(|(k, _)| k.starts_with("ok:"))
            .map(|(_, v)| v)
            .sum();
        let rest: Vec<String> = counts.iter().map(|(k, v)| format!("{k}={v}")).collect();
        println!(
            "  #{k:2} {:20} {:42} n {total:5} recall {:.2}  {}",
            p["class_name"].as_str().unwrap_or(""),
            p["note"].as_str().unwrap_or(""),
            ok as f64 / total.max(1) as f64,
            rest.join(" ")
        );
    }
    Ok(())
}
