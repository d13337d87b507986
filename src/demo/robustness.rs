//! Propagation judged as a new user would meet it: on the demo scene's ground truth, from
//! photos drawn at random (never the best ones), with masks a few pixels off, on clouds
//! without colours and on the scene in other units. The CI suite and the benchmark's
//! table run the same cases through [`run_case`].

use std::ops::ControlFlow;
use std::path::PathBuf;

use super::perturb::{dilated, eroded, shifted};
use super::site::Site;
use super::{Contrast, DemoParams};
use crate::algo::metrics::{leak, mean_iou};
use crate::algo::propagate::{MaskedImage, PropagateParams, PropagateReport, propagate};
use crate::algo::spatial_index::{IndexParams, SpatialIndex};
use crate::io::masks::{ImageMasks, read_mask_dir};
use crate::io::ply::read_point_cloud;
use crate::io::scene::{SceneOverrides, load_scene};
use crate::model::labels::class_id;
use crate::model::{LabelImage, PointCloud, Scene};
use crate::util::rng::SplitMix64;

/// Seed 002's anomaly classes, whose IoU is averaged.
pub const ANOMALIES: [u16; 4] = [
    class_id::LICHEN,
    class_id::ENCRUSTATION,
    class_id::VEGETATION,
    class_id::HEALING,
];

/// How the masks of a case differ from the ground truth.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Perturbation {
    /// The ground-truth masks.
    Exact,
    /// Every mask moved by this many pixels across and down.
    Shifted(i32, i32),
    /// The anomaly classes grown by this many pixels.
    Dilated(u32),
    /// The anomaly classes shrunk by this many pixels.
    Eroded(u32),
}

impl Perturbation {
    /// A short name for tables.
    pub fn name(self) -> String {
        match self {
            Self::Exact => "exact".into(),
            Self::Shifted(dx, dy) => format!("shifted {dx:+},{dy:+} px"),
            Self::Dilated(r) => format!("anomalies dilated {r} px"),
            Self::Eroded(r) => format!("anomalies eroded {r} px"),
        }
    }

    /// The perturbed mask.
    pub fn apply(self, mask: &LabelImage) -> LabelImage {
        match self {
            Self::Exact => mask.clone(),
            Self::Shifted(dx, dy) => shifted(mask, dx, dy),
            Self::Dilated(r) => dilated(mask, &ANOMALIES, r),
            Self::Eroded(r) => eroded(mask, &ANOMALIES, r),
        }
    }
}

/// A demo scene with the ground truth the suites measure against.
pub struct TruthScene {
    /// The scene as a user opens it.
    pub scene: Scene,
    /// Per-point true classes, cloud order.
    pub truth: Vec<u16>,
    /// The ground-truth masks of its photos.
    pub masks: Vec<ImageMasks>,
}

/// The suites' demo scene: `points` points, 12 photos of 1000 × 750, in `out`.
pub fn suite_params(out: PathBuf, seed: u64, contrast: Contrast, points: usize) -> DemoParams {
    DemoParams {
        out,
        points,
        images: 12,
        width: 1000,
        height: 750,
        seed,
        contrast,
    }
}

/// The demo scene of `params`, generated into `params.out` unless that already holds one,
/// loaded with its ground truth.
pub fn load_or_generate(params: &DemoParams) -> Result<TruthScene, String> {
    let dir = &params.out;
    if !dir.join("scene.json").is_file() {
        super::generate(params, &mut |_| {}).map_err(|e| e.to_string())?;
    }
    let scene = load_scene(dir, &SceneOverrides::default()).map_err(|e| e.to_string())?;
    let truth = read_point_cloud(&dir.join("gt/cloud_labels.ply"))
        .map_err(|e| e.to_string())?
        .labels
        .class;
    let masks = read_mask_dir(&dir.join("gt/masks"), &scene, &scene.labels)
        .map_err(|e| e.to_string())?
        .masks;
    Ok(TruthScene {
        scene,
        truth,
        masks,
    })
}

/// `count` sets of `per_set` photo indices out of `images`, drawn with a generator seeded
/// by `seed` (each set distinct within itself, sorted).
pub fn random_photo_sets(
    images: usize,
    per_set: usize,
    count: usize,
    seed: u64,
) -> Vec<Vec<usize>> {
    let mut rng = SplitMix64::new(seed);
    (0..count)
        .map(|_| {
            let mut all: Vec<usize> = (0..images).collect();
            rng.shuffle(&mut all);
            let mut set = all[..per_set.min(images)].to_vec();
            set.sort_unstable();
            set
        })
        .collect()
}

/// Each point's anomaly patch (a connected component of one anomaly class's true points,
/// linked within three point spacings), numbered from 0 in cloud order; `None` for points
/// of no anomaly class.
pub fn anomaly_patches(cloud: &PointCloud, truth: &[u16]) -> Vec<Option<u32>> {
    let anomaly: Vec<usize> = (0..truth.len())
        .filter(|&i| ANOMALIES.contains(&truth[i]))
        .collect();
    let index = SpatialIndex::build(&cloud.positions, &IndexParams::default());
    let link = 3.0 * index.mean_spacing(4096);
    // Union-find over the anomaly points, linked to same-class neighbours.
    let mut parent: Vec<usize> = (0..truth.len()).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let mut near = Vec::new();
    for &i in &anomaly {
        index.radius(cloud.positions[i], link, &mut near);
        for n in &near {
            let j = n.index as usize;
            if truth[j] == truth[i] {
                let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut number = std::collections::HashMap::<usize, u32>::new();
    let mut patches = vec![None; truth.len()];
    for &i in &anomaly {
        let next = number.len() as u32;
        patches[i] = Some(*number.entry(root(&mut parent, i)).or_insert(next));
    }
    patches
}

/// The anomaly points of the patches some of `photos` see ([`anomaly_patches`]; a patch is
/// seen when at least [`SEEN_POINTS`] of its points are visible in one photo, on a surface
/// the photo resolves, on a ground-truth mask pixel of their class). A patch none of them
/// sees can only be found by chance, not by propagation: the suite judges propagation on
/// the others. One flag per point: `false` for the anomaly points of unseen patches.
pub fn seen_patches(
    site: &Site,
    scene: &Scene,
    masks: &[ImageMasks],
    truth: &[u16],
    photos: &[usize],
) -> Result<Vec<bool>, String> {
    let cloud = scene.cloud.as_ref().ok_or("the scene has no cloud")?;
    let patches = anomaly_patches(cloud, truth);
    let mut seen_in_patch = std::collections::HashMap::<u32, usize>::new();
    for &k in photos {
        let Some(m) = masks.get(k) else { continue };
        let Some(classes) = m.classes.as_ref() else {
            continue;
        };
        let camera = &scene.images[m.image].camera;
        let sightings =
            super::visibility::sightings(site, camera, cloud).map_err(|e| e.to_string())?;
        let mut per_patch = std::collections::HashMap::<u32, usize>::new();
        for (i, patch) in patches.iter().enumerate() {
            let Some(patch) = *patch else { continue };
            let ok = sightings[i].is_some_and(|s| s.visible() && s.resolved())
                && camera
                    .project(&cloud.world_position(i))
                    .is_some_and(|[u, v]| {
                        let (x, y) = (u as u32, v as u32);
                        x < classes.width
                            && y < classes.height
                            && classes.values[(y * classes.width + x) as usize] == truth[i]
                    });
            if ok {
                *per_patch.entry(patch).or_default() += 1;
            }
        }
        for (patch, n) in per_patch {
            let best = seen_in_patch.entry(patch).or_default();
            *best = (*best).max(n);
        }
    }
    Ok(patches
        .iter()
        .map(|patch| patch.is_none_or(|p| seen_in_patch.get(&p).is_some_and(|&n| n >= SEEN_POINTS)))
        .collect())
}

/// Points of a patch one photo must see for the patch to count as seen.
pub const SEEN_POINTS: usize = 10;

/// What one case gave.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseResult {
    /// Mean IoU over [`ANOMALIES`].
    pub anomaly_miou: f64,
    /// The same over the patches the photos see ([`seen_patches`]).
    pub seen_miou: f64,
    /// Share of the true stone points labelled as an anomaly.
    pub stone_leak: f64,
    /// The propagation's report.
    pub report: PropagateReport,
}

/// Propagates the `perturbation` of the ground-truth masks of `photos` (indices into
/// `masks`, which hold the scene's ground-truth masks) into `scene`'s cloud and measures the
/// result against `truth` (per-point classes, cloud order), over every point and over the
/// points `counted` ([`seen_patches`]).
pub fn run_case(
    scene: &Scene,
    masks: &[ImageMasks],
    truth: &[u16],
    counted: &[bool],
    photos: &[usize],
    perturbation: Perturbation,
    params: &PropagateParams,
) -> Result<CaseResult, String> {
    let mut cloud = scene.cloud.clone().ok_or("the scene has no cloud")?;
    let perturbed: Vec<(usize, LabelImage)> = photos
        .iter()
        .filter_map(|&k| {
            let m = masks.get(k)?;
            Some((m.image, perturbation.apply(m.classes.as_ref()?)))
        })
        .collect();
    let images: Vec<MaskedImage<'_>> =
        MaskedImage::of_scene(scene, perturbed.iter().map(|(i, m)| (*i, m, None)));
    let report = propagate(&mut cloud, &images, &scene.labels, params, |_| {
        ControlFlow::Continue(())
    })
    .map_err(|e| e.to_string())?;
    let pred = &cloud.labels.class;
    let kept = |values: &[u16]| -> Vec<u16> {
        values
            .iter()
            .zip(counted)
            .filter(|(_, c)| **c)
            .map(|(v, _)| *v)
            .collect()
    };
    Ok(CaseResult {
        anomaly_miou: mean_iou(pred, truth, &ANOMALIES),
        seen_miou: mean_iou(&kept(pred), &kept(truth), &ANOMALIES),
        stone_leak: leak(pred, truth, &[class_id::STONE], &ANOMALIES),
        report,
    })
}

/// `scene` in other units: every length times `factor` (the cloud, the mesh and the
/// cameras' positions; intrinsics and rotations stay).
pub fn scaled(scene: &Scene, factor: f64) -> Scene {
    let mut scene = scene.clone();
    if let Some(cloud) = scene.cloud.as_mut() {
        cloud.origin *= factor;
        let f = factor as f32;
        for p in &mut cloud.positions {
            *p = p.map(|x| x * f);
        }
    }
    if let Some(mesh) = scene.mesh.as_mut() {
        mesh.origin *= factor;
        let f = factor as f32;
        for p in &mut mesh.positions {
            *p = p.map(|x| x * f);
        }
    }
    for image in &mut scene.images {
        image.camera.camera_from_world.translation *= factor;
    }
    scene
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn photo_sets_are_distinct_sorted_and_reproducible() {
        let sets = random_photo_sets(12, 3, 5, 9);
        assert_eq!(sets.len(), 5);
        for set in &sets {
            assert_eq!(set.len(), 3);
            assert!(set.windows(2).all(|w| w[0] < w[1]));
            assert!(set.iter().all(|&i| i < 12));
        }
        assert_eq!(sets, random_photo_sets(12, 3, 5, 9));
        assert_ne!(sets, random_photo_sets(12, 3, 5, 10));
    }
}
