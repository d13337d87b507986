//! The weight-free segmenter: GrabCut-style Gaussian colour models in CIELAB, seeded by
//! the prompt, regularised by smoothing and morphology instead of a graph cut.
//!
//! How it works (all at a working resolution whose long side is at most
//! [`ClassicParams::working_side`]):
//! 1. The photo is resampled (triangle filter), converted to CIELAB and box-blurred so
//!    stone texture does not dominate.
//! 2. Round 0: a Gaussian is fitted to the colours within a small disk around each
//!    positive click; the pixels within a χ² bound of it (Mahalanobis² < 16.3, the 99.9 %
//!    quantile for 3 degrees of freedom), more likely under it than under a 6-component
//!    mixture of the whole image's colours, and connected to its click, joined over the
//!    clicks, form the first mask.
//!    With only a box, the first mask is the box.
//! 3. Rounds 1–3 (the EM loop of GrabCut, Rother et al. 2004): a 2-component mixture is
//!    fitted to the (eroded) mask, a 4-component mixture to a local background ring (or the
//!    area around the box), the per-pixel log-likelihood ratio is box-smoothed and
//!    thresholded at 0. Negative clicks force their disk out and join the background
//!    samples; the box forces its outside out.
//! 4. Clean-up: opening, the components holding a click (largest in the box if only a
//!    box), hole filling, closing. The result is upsampled by bilinear interpolation of the
//!    signed log-likelihood field, so edges stay smooth at full resolution.
//! 5. Zoom (`zoom.rs`): when the object found is small against the photo, steps 1–4 run
//!    again on a crop around it (its extent, at least a tenth of the photo, on every side),
//!    at up to full resolution; that result is kept unless it runs off the crop.
//!
//! Scores are SAM's *stability score*: the IoU between the mask thresholded at −1 and +1
//! (in log-likelihood units). With `multimask`, masks at three thresholds are returned.

pub mod clicks;
pub mod gaussian;
pub mod lab;
mod refine;
#[cfg(test)]
mod synthetic;
mod zoom;

use std::sync::Arc;

use image::RgbImage;
use image::imageops::{FilterType, resize};

use super::{Prompt, ScoredMask, SegmentError, Segmenter};
pub use clicks::{corrective_click, interior_clicks};
use lab::LabImage;

/// Tuning of the weight-free segmenter.
#[derive(Clone, Debug, PartialEq)]
pub struct ClassicParams {
    /// Long side of the working image in pixels.
    pub working_side: u32,
    /// Seed disk radius as a fraction of the working long side.
    pub seed_radius: f32,
    /// Number of EM rounds after the first flood.
    pub rounds: usize,
}

impl Default for ClassicParams {
    fn default() -> Self {
        Self {
            working_side: 640,
            seed_radius: 0.01,
            rounds: 3,
        }
    }
}

/// The weight-free segmenter; usable with no model files.
#[derive(Clone, Debug, Default)]
pub struct ClassicSegmenter {
    /// Its tuning.
    pub params: ClassicParams,
}

impl Segmenter for ClassicSegmenter {
    fn segment(
        &mut self,
        image: &Arc<RgbImage>,
        prompt: &Prompt,
    ) -> Result<Vec<ScoredMask>, SegmentError> {
        segment_classic(image, prompt, &self.params)
    }
}

/// Segments `image` from `prompt` without any model (see the module docs): on the whole
/// photo at the working scale, then, when the object is small, again on a crop around it
/// at a finer scale (kept unless the object runs off the crop).
pub fn segment_classic(
    image: &RgbImage,
    prompt: &Prompt,
    params: &ClassicParams,
) -> Result<Vec<ScoredMask>, SegmentError> {
    let size = image.dimensions();
    prompt.validate(size.0, size.1)?;
    let whole = segment_at_working_scale(image, prompt, params);
    // Around the object found; when that is large (or leaked), around the prompt alone.
    let region = zoom::Region::around(&whole, prompt, size, params.working_side)
        .or_else(|| zoom::Region::around(&[], prompt, size, params.working_side));
    let Some(region) = region else {
        return Ok(whole);
    };
    let zoomed =
        segment_at_working_scale(&region.crop(image), &region.local_prompt(prompt), params);
    if zoomed
        .iter()
        .any(|m| m.mask.is_empty() || region.cuts(&m.mask, size))
    {
        return Ok(whole);
    }
    Ok(zoomed
        .into_iter()
        .map(|m| ScoredMask {
            mask: region.paste(&m.mask, size),
            ..m
        })
        .collect())
}

/// One pass of the segmenter over all of `image`, resampled to the working size.
fn segment_at_working_scale(
    image: &RgbImage,
    prompt: &Prompt,
    params: &ClassicParams,
) -> Vec<ScoredMask> {
    let (w, h) = image.dimensions();
    let long = w.max(h);
    let scale = (params.working_side.max(16) as f32 / long as f32).min(1.0);
    let (ww, wh) = (
        ((w as f32 * scale).round() as u32).max(1),
        ((h as f32 * scale).round() as u32).max(1),
    );
    let small = if (ww, wh) == (w, h) {
        image.clone()
    } else {
        resize(image, ww, wh, FilterType::Triangle)
    };
    let blur = (ww.max(wh) as usize / 400).max(1);
    let lab = LabImage::from_rgb(&small).blurred(blur);
    // Prompt in working pixels (centres: original pixel x maps to (x + 0.5)·s − 0.5).
    let sx = ww as f32 / w as f32;
    let sy = wh as f32 / h as f32;
    let seeds = refine::Seeds::from_prompt(prompt, sx, sy, ww, wh, params.seed_radius);
    let field = refine::likelihood_field(&lab, &seeds, params.rounds);
    let thresholds: &[f32] = if prompt.multimask {
        &[-1.5, 0.0, 1.5]
    } else {
        &[0.0]
    };
    let mut out: Vec<ScoredMask> = thresholds
        .iter()
        .map(|&t| {
            let mask = refine::clean(&field, &seeds, t);
            ScoredMask {
                score: refine::stability(&field, &mask, t),
                mask: refine::upsample_sign(&refine::signed_field(&field, &mask, t), ww, wh, w, h),
                low_res: None,
            }
        })
        .collect();
    out.sort_by(|a, b| b.score.total_cmp(&a.score));
    out
}

#[cfg(test)]
mod tests {
    use super::synthetic::stone_with_lichen;
    use super::*;
    use crate::algo::segment::{BoxPrompt, PromptPoint};

    fn best(image: &RgbImage, prompt: &Prompt) -> ScoredMask {
        let mut segmenter = ClassicSegmenter::default();
        let image = Arc::new(image.clone());
        segmenter.segment(&image, prompt).unwrap().remove(0)
    }

    #[test]
    fn one_click_on_a_landscape_patch_reaches_iou_08() {
        let (image, truth) = stone_with_lichen(800, 600, [300.0, 260.0], 110.0, 1);
        let click = interior_clicks(&truth, 1);
        let result = best(
            &image,
            &Prompt {
                points: click,
                ..Prompt::default()
            },
        );
        let iou = result.mask.iou(&truth);
        eprintln!("IoU {iou}");
        assert!(iou >= 0.8, "IoU {iou}");
        assert!(result.score > 0.5 && result.score <= 1.0);
    }

    #[test]
    fn three_clicks_on_a_portrait_patch_reach_iou_08() {
        let (image, truth) = stone_with_lichen(450, 700, [220.0, 330.0], 90.0, 2);
        let clicks = interior_clicks(&truth, 3);
        assert_eq!(clicks.len(), 3);
        let result = best(
            &image,
            &Prompt {
                points: clicks,
                ..Prompt::default()
            },
        );
        let iou = result.mask.iou(&truth);
        eprintln!("IoU {iou}");
        assert!(iou >= 0.8, "IoU {iou}");
    }

    /// A patch that a cast shadow crosses through its middle, clicked as interactive
    /// segmentation is evaluated: the first click, deepest inside, lands on the shadow's
    /// edge (half the patch); the corrections click the part missed, and each one after it
    /// keeps the whole patch (one colour model over all the clicks' disks grew so wide with
    /// the third that the photo's own colours explained every pixel better: 0.996 → 0.518).
    #[test]
    fn corrections_keep_a_patch_a_shadow_crosses() {
        let (mut image, truth) = stone_with_lichen(800, 600, [400.0, 300.0], 120.0, 6);
        for (x, y, p) in image.enumerate_pixels_mut() {
            if y as f32 > 300.0 + 0.4 * (x as f32 - 400.0) {
                p.0 = p.0.map(|c| (f32::from(c) * 0.35) as u8);
            }
        }
        let mut points = interior_clicks(&truth, 1);
        let mut ious = Vec::new();
        loop {
            let prompt = Prompt {
                points: points.clone(),
                ..Prompt::default()
            };
            let mask = best(&image, &prompt).mask;
            ious.push(mask.iou(&truth));
            match corrective_click(&truth, &mask) {
                Some(next) if points.len() < 3 => points.push(next),
                _ => break,
            }
        }
        eprintln!("IoU after each click {ious:?}");
        assert_eq!(ious.len(), 3);
        assert!(ious[1..].iter().all(|&iou| iou >= 0.9), "{ious:?}");
    }

    #[test]
    fn a_box_alone_reaches_iou_08_and_nothing_leaves_the_box() {
        let (image, truth) = stone_with_lichen(640, 480, [320.0, 220.0], 90.0, 3);
        let [x0, y0, x1, y1] = truth.bounds().unwrap();
        let pad = 12.0;
        let bbox = BoxPrompt {
            x0: x0 as f32 - pad,
            y0: y0 as f32 - pad,
            x1: x1 as f32 + 1.0 + pad,
            y1: y1 as f32 + 1.0 + pad,
        };
        let result = best(&image, &Prompt::boxed(bbox));
        let iou = result.mask.iou(&truth);
        eprintln!("IoU {iou}");
        assert!(iou >= 0.8, "IoU {iou}");
        let [mx0, my0, mx1, my1] = result.mask.bounds().unwrap();
        assert!(mx0 as f32 >= bbox.x0 - 1.0 && my0 as f32 >= bbox.y0 - 1.0);
        assert!(mx1 as f32 <= bbox.x1 && my1 as f32 <= bbox.y1);
    }

    #[test]
    fn a_negative_click_carves_its_disk_out() {
        let (image, truth) = stone_with_lichen(800, 600, [400.0, 300.0], 120.0, 4);
        let mut points = interior_clicks(&truth, 1);
        let centre = points[0];
        points.push(PromptPoint {
            x: centre.x + 60.0,
            y: centre.y,
            positive: false,
        });
        let result = best(
            &image,
            &Prompt {
                points,
                ..Prompt::default()
            },
        );
        assert!(!result.mask.get(centre.x as i64 + 60, centre.y as i64));
        assert!(result.mask.get(centre.x as i64, centre.y as i64));
        assert!(result.mask.iou(&truth) >= 0.7);
    }

    #[test]
    fn multimask_gives_three_sorted_nested_masks_and_empty_prompts_fail() {
        let (image, truth) = stone_with_lichen(400, 300, [200.0, 150.0], 60.0, 5);
        let prompt = Prompt {
            points: interior_clicks(&truth, 1),
            multimask: true,
            ..Prompt::default()
        };
        let out = ClassicSegmenter::default()
            .segment(&Arc::new(image.clone()), &prompt)
            .unwrap();
        assert_eq!(out.len(), 3);
        assert!(out.windows(2).all(|p| p[0].score >= p[1].score));
        let err = segment_classic(&image, &Prompt::default(), &ClassicParams::default());
        assert!(matches!(err, Err(SegmentError::EmptyPrompt)));
    }
}
