//! Rendering agreement: an independent OpenCV projection of ground-truth points lands on
//! their mask class, photo edges follow mask edges, and patches are hidden in some views.

use std::sync::OnceLock;

use nalgebra::Vector3;

use super::site;
use crate::demo::cameras::plan_views;
use crate::demo::render::{RayMap, RenderedView, render_view};
use crate::demo::sampling::sample_cloud;
use crate::demo::shadow::ShadowMap;
use crate::demo::sun_direction;
use crate::model::labels::class_id::*;
use crate::model::{Camera, CameraModel, PointCloud};

const VIEWS: usize = 3;

/// Three views at 800 × 600 (the middle one with the rational sensor) and a 30 k point
/// cloud.
fn scene() -> &'static (Vec<Camera>, Vec<RenderedView>, PointCloud) {
    static SCENE: OnceLock<(Vec<Camera>, Vec<RenderedView>, PointCloud)> = OnceLock::new();
    SCENE.get_or_init(|| {
        let site = site();
        let views = plan_views(site, VIEWS, 800, 600, site.seed);
        let shadow = ShadowMap::new(&site.mesh, sun_direction());
        let cameras: Vec<Camera> = views.iter().map(|v| v.camera.clone()).collect();
        let rendered = cameras
            .iter()
            .enumerate()
            .map(|(k, c)| render_view(site, c, &RayMap::new(c).unwrap(), &shadow, k as u64))
            .collect();
        (cameras, rendered, sample_cloud(site, 30_000, &mut |_| {}))
    })
}

/// OpenCV's `projectPoints` written out from its documented formula (rational model,
/// tangential and thin-prism terms), independently of `model::camera`. Returns Ashlar
/// pixel coordinates (top-left corner at (0, 0)) and the depth.
fn opencv_project(camera: &Camera, p: &Vector3<f64>) -> Option<([f64; 2], f64)> {
    let CameraModel::Opencv(k) = &camera.model else {
        return None;
    };
    let pose = &camera.camera_from_world;
    let c = pose.rotation * p + pose.translation;
    if c.z <= 0.0 {
        return None;
    }
    let (x, y) = (c.x / c.z, c.y / c.z);
    let r2 = x * x + y * y;
    let (r4, r6) = (r2 * r2, r2 * r2 * r2);
    let [k1, k2, k3, k4, k5, k6] = k.k;
    let [p1, p2] = k.p;
    let [s1, s2, s3, s4] = k.s;
    let radial = (1.0 + k1 * r2 + k2 * r4 + k3 * r6) / (1.0 + k4 * r2 + k5 * r4 + k6 * r6);
    let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x) + s1 * r2 + s2 * r4;
    let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y + s3 * r2 + s4 * r4;
    Some(([k.fx * xd + k.cx, k.fy * yd + k.cy], c.z))
}

/// The pixel index a projected point falls in, if inside the image.
fn pixel_of(camera: &Camera, uv: [f64; 2]) -> Option<usize> {
    let (u, v) = (uv[0].floor(), uv[1].floor());
    (u >= 0.0 && v >= 0.0 && u < f64::from(camera.width) && v < f64::from(camera.height))
        .then(|| v as usize * camera.width as usize + u as usize)
}

/// Whether a point at depth `z` is the surface seen at its pixel.
fn visible(view: &RenderedView, pixel: usize, z: f64) -> bool {
    view.depth[pixel] > 0.0 && (f64::from(view.depth[pixel]) - z).abs() < 0.02 + 0.001 * z
}

#[test]
fn independent_projection_lands_on_the_mask_class() {
    let (cameras, views, cloud) = scene();
    let (mut visible_count, mut agree) = (0usize, 0usize);
    for (camera, view) in cameras.iter().zip(views) {
        for i in 0..cloud.len() {
            let p = cloud.world_position(i);
            let Some((uv, z)) = opencv_project(camera, &p) else {
                continue;
            };
            let Some(pixel) = pixel_of(camera, uv) else {
                continue;
            };
            if !visible(view, pixel, z) {
                continue;
            }
            visible_count += 1;
            let class_ok = u16::from(view.class[pixel]) == cloud.labels.class[i];
            let instance_ok = u32::from(view.instance[pixel]) == cloud.labels.instance[i];
            agree += usize::from(class_ok && instance_ok);
        }
    }
    let rate = agree as f64 / visible_count as f64;
    assert!(
        visible_count > 20_000,
        "only {visible_count} visible projections"
    );
    assert!(rate >= 0.995, "agreement {rate:.5} over {visible_count}");
}

#[test]
fn the_rational_sensor_is_in_use_and_distortion_matters() {
    let (cameras, _, cloud) = scene();
    let rational = cameras
        .iter()
        .filter(|c| matches!(&c.model, CameraModel::Opencv(k) if k.k[3] != 0.0))
        .count();
    assert_eq!(rational, 1);
    // Dropping the distortion would move points by many pixels near the corners.
    let camera = &cameras[0];
    let CameraModel::Opencv(k) = &camera.model else {
        unreachable!()
    };
    let mut pinhole = camera.clone();
    pinhole.model = CameraModel::Opencv(crate::model::OpencvIntrinsics {
        k: [0.0; 6],
        p: [0.0; 2],
        ..k.clone()
    });
    let shift = (0..cloud.len())
        .filter_map(|i| {
            let p = cloud.world_position(i);
            let (a, _) = opencv_project(camera, &p)?;
            let (b, _) = opencv_project(&pinhole, &p)?;
            pixel_of(camera, a)?;
            Some((a[0] - b[0]).hypot(a[1] - b[1]))
        })
        .fold(0.0, f64::max);
    assert!(shift > 5.0, "max distortion shift {shift} px");
}

/// An sRGB pixel as a vector.
fn rgb(photo: &[u8], k: usize) -> Vector3<f64> {
    Vector3::new(
        f64::from(photo[3 * k]),
        f64::from(photo[3 * k + 1]),
        f64::from(photo[3 * k + 2]),
    )
}

/// Fraction of mask boundary pixel pairs (an anomaly class next to stone or merlon) whose
/// photo colours are each nearer the local mean of their own side than of the other side
/// (means over the 9 × 9 window around the pair, per the mask shifted by `offset` pixels).
fn boundary_agreement(view: &RenderedView, offset: usize) -> (usize, f64) {
    let (w, h) = (view.width, view.height);
    let class_at = |k: usize| view.class.get(k + offset).copied().unwrap_or(0);
    let (mut pairs, mut good) = (0usize, 0usize);
    for row in 4..h - 5 {
        for col in 4..w - 5 {
            let k = row * w + col;
            for n in [k + 1, k + w] {
                let (a, b) = (class_at(k), class_at(n));
                let (anomaly, base, ka, kb) = match (a, b) {
                    (LICHEN_U8 | VEGETATION_U8 | ENCRUSTATION_U8, STONE_U8 | MERLON_U8) => {
                        (a, b, k, n)
                    }
                    (STONE_U8 | MERLON_U8, LICHEN_U8 | VEGETATION_U8 | ENCRUSTATION_U8) => {
                        (b, a, n, k)
                    }
                    _ => continue,
                };
                let mut sums = [(Vector3::zeros(), 0.0); 2];
                for dy in 0..9 {
                    for dx in 0..9 {
                        let q = k + dy * w + dx - 4 * w - 4;
                        if q == ka || q == kb {
                            continue;
                        }
                        let side = match class_at(q) {
                            c if c == anomaly => 0,
                            c if c == base => 1,
                            _ => continue,
                        };
                        sums[side].0 += rgb(&view.photo, q);
                        sums[side].1 += 1.0;
                    }
                }
                if sums[0].1 < 5.0 || sums[1].1 < 5.0 {
                    continue;
                }
                let (ma, mb) = (sums[0].0 / sums[0].1, sums[1].0 / sums[1].1);
                let (pa, pb) = (rgb(&view.photo, ka), rgb(&view.photo, kb));
                pairs += 1;
                good += usize::from(
                    (pa - ma).norm() < (pa - mb).norm() && (pb - mb).norm() < (pb - ma).norm(),
                );
            }
        }
    }
    (pairs, good as f64 / pairs.max(1) as f64)
}

const LICHEN_U8: u8 = LICHEN as u8;
const VEGETATION_U8: u8 = VEGETATION as u8;
const ENCRUSTATION_U8: u8 = ENCRUSTATION as u8;
const STONE_U8: u8 = STONE as u8;
const MERLON_U8: u8 = MERLON as u8;

#[test]
fn photo_edges_follow_mask_edges_at_patch_boundaries() {
    let (_, views, _) = scene();
    let (mut pairs, mut weighted, mut shifted_weighted) = (0, 0.0, 0.0);
    for view in views {
        let (n, rate) = boundary_agreement(view, 0);
        let (_, shifted) = boundary_agreement(view, 3);
        pairs += n;
        weighted += rate * n as f64;
        shifted_weighted += shifted * n as f64;
    }
    let rate = weighted / pairs as f64;
    let shifted = shifted_weighted / pairs as f64;
    assert!(pairs > 300, "only {pairs} boundary pairs");
    assert!(
        rate > 0.8,
        "boundary agreement {rate:.3} (shifted mask: {shifted:.3})"
    );
    // Control: the same test on a mask shifted by 3 px must do clearly worse.
    assert!(
        rate - shifted > 0.25,
        "aligned {rate:.3} vs shifted {shifted:.3}"
    );
}

#[test]
fn some_patches_are_hidden_from_some_views() {
    let (cameras, views, cloud) = scene();
    let site = site();
    let normal_of = |i: usize| {
        let n = cloud.normals.as_ref().unwrap()[i];
        Vector3::new(f64::from(n[0]), f64::from(n[1]), f64::from(n[2]))
    };
    let mut hidden = 0;
    let mut seen = 0;
    for (camera, view) in cameras.iter().zip(views) {
        let eye = camera.center_in_world();
        for i in 0..cloud.len() {
            if !(LICHEN..=HEALING).contains(&cloud.labels.class[i]) {
                continue;
            }
            let p = cloud.world_position(i);
            let Some((uv, z)) = opencv_project(camera, &p) else {
                continue;
            };
            let Some(pixel) = pixel_of(camera, uv) else {
                continue;
            };
            if normal_of(i).dot(&(eye - p)) <= 0.0 {
                continue;
            }
            if visible(view, pixel, z) {
                seen += 1;
            } else if view.depth[pixel] > 0.0 && f64::from(view.depth[pixel]) < z - 0.1 {
                hidden += 1;
            }
        }
    }
    assert!(
        seen > 500 && hidden > 20,
        "seen {seen}, hidden behind something {hidden}"
    );
    assert!(!site.patches.is_empty());
}

#[test]
fn masks_hold_only_known_classes_and_present_merlons() {
    let (_, views, _) = scene();
    let site = site();
    let mut classes = std::collections::BTreeSet::new();
    for view in views {
        for (k, &c) in view.class.iter().enumerate() {
            classes.insert(c);
            let inst = u32::from(view.instance[k]);
            if inst != 0 {
                assert!(site.merlon(inst).is_some_and(|m| m.is_present()));
                assert!(
                    c == MERLON_U8 || (LICHEN_U8..=HEALING as u8).contains(&c),
                    "class {c} on merlon {inst}"
                );
            } else {
                assert_ne!(c, MERLON_U8);
            }
        }
    }
    for c in [
        0,
        STONE_U8,
        LICHEN_U8,
        ENCRUSTATION_U8,
        VEGETATION_U8,
        HEALING as u8,
        MERLON_U8,
    ] {
        assert!(
            classes.contains(&c),
            "class {c} never rendered: {classes:?}"
        );
    }
}

#[test]
fn a_full_flight_sees_every_patch() {
    // Every anomaly patch must be in some photo of the default flight, or no method could
    // label it from the photos; the vault is seen only from the view under the arch.
    let site = site();
    let views = plan_views(site, 12, 400, 300, site.seed);
    let shadow = ShadowMap::new(&site.mesh, sun_direction());
    let cloud = sample_cloud(site, 60_000, &mut |_| {});
    let rendered: Vec<RenderedView> = views
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let map = RayMap::new(&v.camera).unwrap();
            render_view(site, &v.camera, &map, &shadow, k as u64)
        })
        .collect();
    for patch in &site.patches {
        let members: Vec<usize> = (0..cloud.len())
            .filter(|&i| {
                cloud.labels.class[i] == patch.class && patch.contains(&cloud.world_position(i))
            })
            .collect();
        let seen = members.iter().any(|&i| {
            let p = cloud.world_position(i);
            views.iter().zip(&rendered).any(|(v, r)| {
                opencv_project(&v.camera, &p)
                    .and_then(|(uv, z)| pixel_of(&v.camera, uv).map(|px| visible(r, px, z)))
                    .unwrap_or(false)
            })
        });
        assert!(
            members.is_empty() || seen,
            "patch \"{}\" ({} points) is in no photo",
            patch.note,
            members.len()
        );
    }
}
