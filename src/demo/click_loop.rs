//! The whole annotation loop measured as a user meets it: clicks on one photo, the
//! weight-free segmenter's mask, that mask alone propagated into the cloud, and the patch's
//! 3D IoU against the demo's ground truth. Clicks follow the protocol interactive
//! segmentation is evaluated by (first deepest inside the patch's true mask, each next one
//! deepest inside the error; Xu et al. 2016), up to a budget.

use std::ops::ControlFlow;
use std::sync::Arc;

use super::robustness::{SEEN_POINTS, anomaly_patches};
use super::site::Site;
use super::visibility::sightings;
use crate::algo::propagate::{MaskedImage, PropagateParams, propagate};
use crate::algo::segment::classic::{ClassicSegmenter, corrective_click, interior_clicks};
use crate::algo::segment::edit::morph::components;
use crate::algo::segment::{Prompt, Segmenter};
use crate::io::masks::ImageMasks;
use crate::io::photo::decode_photo;
use crate::model::{LabelImage, Mask, Scene};

/// A patch's true mask in its photo covers at least this share of the photo to be clicked
/// (the segmenter's own benchmark draws the same line).
pub const MIN_PATCH_SHARE: f64 = 0.0008;

/// How one patch fared.
#[derive(Clone, Debug, PartialEq)]
pub struct PatchOutcome {
    /// The patch's class.
    pub class: u16,
    /// Its true points.
    pub points: usize,
    /// The photo it was clicked on (index into the scene's images).
    pub image: usize,
    /// Clicks given (at most the budget; fewer when the target was reached).
    pub clicks: usize,
    /// 3D IoU of the points labelled with its class against its true points, after each
    /// click.
    pub iou: Vec<f64>,
}

/// Clicks every anomaly patch of the demo `scene` (with ground-truth `masks` and per-point
/// classes `truth`) of at least [`SEEN_POINTS`] points on the photo that sees most of it,
/// where its true mask covers [`MIN_PATCH_SHARE`] of the photo, up to `max_clicks` times or
/// until its 3D IoU reaches `target`, propagating each mask alone (a photo annotated in
/// part).
pub fn click_every_patch(
    site: &Site,
    scene: &Scene,
    masks: &[ImageMasks],
    truth: &[u16],
    params: &PropagateParams,
    max_clicks: usize,
    target: f64,
) -> Result<Vec<PatchOutcome>, String> {
    let cloud = scene.cloud.as_ref().ok_or("the scene has no cloud")?;
    let patch_of = anomaly_patches(cloud, truth);
    let patch_count = patch_of
        .iter()
        .filter_map(|p| *p)
        .max()
        .map_or(0, |p| p + 1);
    // Per patch and photo, the mask pixels under its points the photo truly sees there, on
    // a mask pixel of their class.
    let mut pixels: Vec<Vec<Vec<u32>>> = vec![vec![Vec::new(); masks.len()]; patch_count as usize];
    for (k, m) in masks.iter().enumerate() {
        let Some(classes) = m.classes.as_ref() else {
            continue;
        };
        let camera = &scene.images[m.image].camera;
        let sighted = sightings(site, camera, cloud).map_err(|e| e.to_string())?;
        for (i, patch) in patch_of.iter().enumerate() {
            let Some(patch) = *patch else { continue };
            if !sighted[i].is_some_and(|s| s.visible() && s.resolved()) {
                continue;
            }
            let Some([u, v]) = camera.project(&cloud.world_position(i)) else {
                continue;
            };
            let (x, y) = (u.floor(), v.floor());
            if x < 0.0 || y < 0.0 || x >= f64::from(classes.width) || y >= f64::from(classes.height)
            {
                continue;
            }
            let pixel = y as u32 * classes.width + x as u32;
            if classes.values[pixel as usize] == truth[i] {
                pixels[patch as usize][k].push(pixel);
            }
        }
    }
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); pixels.len()];
    for (i, patch) in patch_of.iter().enumerate() {
        if let Some(p) = patch {
            members[*p as usize].push(i);
        }
    }
    // Largest patches first: each is clicked on the photo that sees most of it, and the
    // smaller patches of its class that photo shows inside the same mask region (pieces
    // of it the point spacing links no more, round an edge) join its truth.
    let mut order: Vec<usize> = (0..members.len()).collect();
    order.sort_by_key(|&p| (std::cmp::Reverse(members[p].len()), p));
    let mut done = vec![false; members.len()];
    let mut outcomes = Vec::new();
    let mut photos: Vec<Option<Arc<_>>> = vec![None; masks.len()];
    for &patch in &order {
        if done[patch] || members[patch].len() < SEEN_POINTS {
            continue;
        }
        done[patch] = true;
        let Some((k, _)) = pixels[patch]
            .iter()
            .enumerate()
            .filter(|(_, seen)| !seen.is_empty())
            .max_by_key(|(k, seen)| (seen.len(), std::cmp::Reverse(*k)))
        else {
            continue;
        };
        let class = truth[members[patch][0]];
        let classes = masks[k].classes.as_ref().expect("a photo that saw it");
        let Some(true_mask) = patch_mask(classes, class, &pixels[patch][k]) else {
            continue;
        };
        if (true_mask.area() as f64) < MIN_PATCH_SHARE * f64::from(classes.width * classes.height) {
            continue;
        }
        let mut truth_points = members[patch].clone();
        for other in 0..members.len() {
            let inside = pixels[other][k]
                .iter()
                .filter(|&&px| true_mask.as_slice()[px as usize] != 0)
                .count();
            if !done[other]
                && truth[members[other][0]] == class
                && 2 * inside > pixels[other][k].len()
            {
                done[other] = true;
                truth_points.extend_from_slice(&members[other]);
            }
        }
        truth_points.sort_unstable();
        let image = masks[k].image;
        let photo = match &photos[k] {
            Some(photo) => Arc::clone(photo),
            None => {
                let info = &scene.images[image];
                let photo = Arc::new(decode_photo(&info.path, info.grid)?);
                photos[k] = Some(Arc::clone(&photo));
                photo
            }
        };
        let mut prompt = Prompt {
            points: interior_clicks(&true_mask, 1),
            ..Prompt::default()
        };
        let mut iou = Vec::new();
        loop {
            let mask = ClassicSegmenter::default()
                .segment(&photo, &prompt)
                .map_err(|e| e.to_string())?
                .swap_remove(0)
                .mask;
            let labelled = propagate_one(scene, image, &mask, class, params)?;
            iou.push(set_iou(&labelled, &truth_points, class));
            let reached = iou.last().is_some_and(|&v| v >= target);
            if reached || prompt.points.len() >= max_clicks {
                break;
            }
            let Some(next) = corrective_click(&true_mask, &mask) else {
                break;
            };
            prompt.points.push(next);
        }
        outcomes.push(PatchOutcome {
            class,
            points: truth_points.len(),
            image,
            clicks: prompt.points.len(),
            iou,
        });
    }
    Ok(outcomes)
}

/// The connected component of `class` pixels in `classes` that holds most of `pixels`.
fn patch_mask(classes: &LabelImage, class: u16, pixels: &[u32]) -> Option<Mask> {
    let (w, h) = (classes.width, classes.height);
    let of_class = Mask::from_fn(w, h, |x, y| classes.values[(y * w + x) as usize] == class);
    let parts = components(&of_class);
    let mut votes = std::collections::HashMap::<u32, usize>::new();
    for &p in pixels {
        let label = parts.labels[p as usize];
        if label != 0 {
            *votes.entry(label).or_default() += 1;
        }
    }
    let (label, _) = votes
        .into_iter()
        .max_by_key(|&(l, n)| (n, std::cmp::Reverse(l)))?;
    Some(Mask::from_fn(w, h, |x, y| {
        parts.labels[(y * w + x) as usize] == label
    }))
}

/// The classes `mask` (labelled `class`) on photo `image` gives the cloud, propagated alone
/// with the photo marked as annotated in part.
fn propagate_one(
    scene: &Scene,
    image: usize,
    mask: &Mask,
    class: u16,
    params: &PropagateParams,
) -> Result<Vec<u16>, String> {
    let mut cloud = scene.cloud.clone().ok_or("the scene has no cloud")?;
    let (w, h) = (mask.width(), mask.height());
    let labels = LabelImage {
        width: w,
        height: h,
        values: mask
            .as_slice()
            .iter()
            .map(|&inside| if inside != 0 { class } else { 0 })
            .collect(),
    };
    let mut images = MaskedImage::of_scene(scene, [(image, &labels, None)]);
    for i in &mut images {
        i.partial = true;
    }
    propagate(&mut cloud, &images, &scene.labels, params, |_| {
        ControlFlow::Continue(())
    })
    .map_err(|e| e.to_string())?;
    Ok(cloud.labels.class)
}

/// IoU of the points labelled `class` against `members` (sorted point indices).
fn set_iou(labels: &[u16], members: &[usize], class: u16) -> f64 {
    let predicted = labels.iter().filter(|&&c| c == class).count();
    let hit = members.iter().filter(|&&i| labels[i] == class).count();
    let union = predicted + members.len() - hit;
    if union == 0 {
        0.0
    } else {
        hit as f64 / union as f64
    }
}
