//! Timings of the `ashlar propagate` hot paths on a synthetic 8 M-point wall seen by one
//! 20 MP camera (5472 × 3648). Run with `cargo bench --bench propagate`; `--points N`
//! changes the cloud size.
//!
//! The wall is 1 cm spacing with 2 mm relief and stone texture; lichen patches are
//! yellow discs. The camera stands 27 m away (GSD ≈ 7.4 mm, ≈ 1.35 px per point), with a
//! drone-like distorted lens. Growth starts from seeds covering 1 % of the wall and
//! grows stone and lichen over the whole of it (the heaviest case).

use std::ops::ControlFlow;
use std::time::Instant;

use ashlar::algo::fusion::{FusionParams, ViewInput, apply_fusion, fuse_views};
use ashlar::algo::growing::{Colors, GrowingInput, GrowingParams, Normals, grow_regions};
use ashlar::algo::normals::{NormalParams, Orientation, estimate_normals};
use ashlar::algo::outliers::{OutlierParams, remove_statistical_outliers};
use ashlar::algo::projection::{ClassMask, MappingParams, Spacing, map_image};
use ashlar::algo::spatial_index::{IndexParams, SpatialIndex};
use ashlar::model::{Camera, CameraModel, OpencvIntrinsics, PointCloud, PointLabels, Pose};
use ashlar::util::rng::SplitMix64;
use nalgebra::Vector3;

/// Deterministic noise in `[0, 1)`: the first draw of the generator seeded with `seed`.
fn unit(seed: u64) -> f32 {
    SplitMix64::new(seed).unit_f32()
}

/// Lichen patch centres (x, z) and radii on the 40 × 20 m wall.
fn patches() -> Vec<(f32, f32, f32)> {
    (0..60)
        .map(|i| {
            (
                1.0 + 38.0 * unit(1000 + i),
                1.0 + 18.0 * unit(2000 + i),
                0.2 + 0.6 * unit(3000 + i),
            )
        })
        .collect()
}

fn wall(points: usize) -> PointCloud {
    let aspect = 2.0f32;
    let rows = ((points as f32 / aspect).sqrt()) as usize;
    let cols = points / rows.max(1);
    let spacing = 20.0 / rows as f32;
    let patches = patches();
    let mut positions = Vec::with_capacity(rows * cols);
    let mut colors = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        for c in 0..cols {
            let i = (r * cols + c) as u64;
            let x = (c as f32 + 0.5 + 0.6 * (unit(3 * i) - 0.5)) * spacing;
            let z = (r as f32 + 0.5 + 0.6 * (unit(3 * i + 1) - 0.5)) * spacing;
            let y = 0.002 * (unit(3 * i + 2) - 0.5) + 0.01 * (x * 3.0).sin() * (z * 2.0).cos();
            positions.push([x - 20.0, y, z - 10.0]);
            let lichen = patches
                .iter()
                .any(|&(px, pz, pr)| (x - px).powi(2) + (z - pz).powi(2) < pr * pr);
            let t = (unit(i ^ 0x5555) * 16.0) as u8;
            colors.push(if lichen {
                [190 + t / 2, 170 + t / 2, 60 + t]
            } else {
                [140 + t, 130 + t, 115 + t]
            });
        }
    }
    let len = positions.len();
    PointCloud {
        origin: Vector3::new(451_000.0, 4_412_000.0, 120.0),
        positions,
        colors: Some(colors),
        labels: PointLabels::unlabeled(len),
        ..PointCloud::default()
    }
}

fn camera(origin: Vector3<f64>) -> Camera {
    let eye = origin + Vector3::new(3.0, -27.0, 2.0);
    Camera {
        width: 5472,
        height: 3648,
        model: CameraModel::Opencv(OpencvIntrinsics {
            fx: 3650.0,
            fy: 3652.5,
            cx: 2741.25,
            cy: 1818.75,
            k: [-0.05, 0.01, 0.0, 0.0, 0.0, 0.0],
            p: [4e-4, -2.5e-4],
            s: [0.0; 4],
        }),
        camera_from_world: Pose::look_at(eye, origin, Vector3::z()),
    }
}

/// The mask: class 1 (stone) and 2 (lichen) only in small squares around a 1 % sample of
/// the wall, so that growing has the rest to do.
fn mask(cloud: &PointCloud, camera: &Camera) -> Vec<u16> {
    let (w, h) = (camera.width as usize, camera.height as usize);
    let mut pixels = vec![0u16; w * h];
    let colors = cloud.colors.as_deref().unwrap_or_default();
    let projector = camera.projector().with_origin(&cloud.origin);
    for i in (0..cloud.len()).step_by(5000) {
        let Some([u, v]) = projector.project_f32(cloud.positions[i]) else {
            continue;
        };
        let class = if colors[i][2] < 100 { 2 } else { 1 };
        for y in (v as usize).saturating_sub(6)..(v as usize + 6).min(h) {
            for x in (u as usize).saturating_sub(6)..(u as usize + 6).min(w) {
                pixels[y * w + x] = class;
            }
        }
    }
    pixels
}

/// CPU seconds (user + system) this process has used so far, from `/proc/self/stat`
/// (Linux; 0 elsewhere). The machines are shared, so CPU time is the steadier measure.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let Some(rest) = stat.rsplit(')').next() else {
        return 0.0;
    };
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (ticks(11) + ticks(12)) / 100.0
}

fn time<T>(label: &str, f: impl FnOnce() -> T) -> T {
    let (start, cpu) = (Instant::now(), cpu_seconds());
    let out = f();
    println!(
        "{label:<34} wall {:>7.3} s   cpu {:>7.2} s",
        start.elapsed().as_secs_f64(),
        cpu_seconds() - cpu
    );
    out
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let points = args
        .iter()
        .position(|a| a == "--points")
        .and_then(|i| args.get(i + 1))
        .and_then(|n| n.parse().ok())
        .unwrap_or(8_000_000usize);
    println!("threads: {}", rayon::current_num_threads());
    let mut cloud = time("generate cloud", || wall(points));
    println!("points: {}", cloud.len());
    let camera = camera(cloud.origin);
    let center = camera.center_in_world() - cloud.origin;
    let center = [center.x as f32, center.y as f32, center.z as f32];

    let index = time("index build", || {
        SpatialIndex::build(&cloud.positions, &IndexParams::default())
    });
    println!(
        "cells: {} (cell {:.4} m)",
        index.cell_count(),
        index.cell_size()
    );
    let params = NormalParams {
        k: 16,
        orientation: Orientation::TowardsNearestCamera(&[center]),
        spacing_k: 0,
    };
    let normals = time("normals (k = 16, oriented)", || {
        estimate_normals(&index, &params)
    });
    println!("degenerate normals: {}", normals.degenerate);
    let outliers = time("statistical outliers (k = 16)", || {
        remove_statistical_outliers(&index, &OutlierParams::default())
    });
    println!("outliers: {}", outliers.removed);
    let spacing = time("mean spacing (sample 10 000)", || {
        index.mean_spacing(10_000)
    });
    println!("mean spacing: {spacing:.4} m");
    cloud.normals = Some(normals.normals);

    let pixels = time("build mask (bench setup)", || mask(&cloud, &camera));
    let mask = ClassMask {
        width: camera.width,
        height: camera.height,
        pixels: &pixels,
    };
    let mapping_params = MappingParams {
        spacing: Spacing::Uniform(spacing),
        ..MappingParams::default()
    };
    let mapping = time("mapping + depth (one 20 MP image)", || {
        map_image(&cloud, &camera, &mask, &mapping_params)
    });
    let Ok(mapping) = mapping else {
        println!("mapping failed");
        return;
    };
    println!(
        "visible: {}, labelled: {}, grid cell: {} px",
        mapping.visible_count,
        mapping.observations.len(),
        mapping.grid_cell_px
    );
    let fused = time("fusion (one view)", || {
        fuse_views(
            cloud.len(),
            &[ViewInput {
                mapping: &mapping,
                confidence: 1.0,
            }],
            None,
            &FusionParams::default(),
        )
    });
    apply_fusion(&fused, &mut cloud.labels, false);

    let gsd = camera.gsd_at(27.0) as f32;
    let growing = GrowingParams {
        gsd_m: gsd,
        ..GrowingParams::default()
    };
    println!("GSD {gsd:.4} m, radius {:.4} m", growing.radius_m());
    let Some(normals) = cloud.normals.as_deref() else {
        return;
    };
    let input = GrowingInput {
        normals: Normals::CloudOrder(normals),
        colors: cloud.colors.as_deref().map(Colors::CloudOrder),
        eligible: Some(&outliers.inlier),
        blocked: None,
        weak: None,
    };
    let result = time("region growing", || {
        grow_regions(&index, &input, &mut cloud.labels, &growing, |_| {
            ControlFlow::Continue(())
        })
    });
    if let Ok(result) = result {
        println!(
            "waves: {}, grown: {}, classes: {:?}",
            result.waves, result.grown, result.class_counts
        );
    }
}
