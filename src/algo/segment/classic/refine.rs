//! The steps of the weight-free segmenter (see the parent module): seeds from the prompt,
//! the EM loop producing a log-likelihood field, clean-up and upsampling.

use rayon::prelude::*;

use super::gaussian::{Gaussian, Mixture};
use super::lab::{LabImage, box_blur};
use crate::algo::segment::Prompt;
use crate::algo::segment::edit::{
    dilate, erode, fill_holes, keep_components_with, keep_largest_component,
    squared_distance_to_inside,
};
use crate::model::Mask;

/// χ²₃ 99.9 % quantile: the round-0 colour bound on Mahalanobis².
const CHI2_3_999: f64 = 16.27;
/// Log-likelihood ratio forced on pixels the prompt decides.
const FORCED: f32 = 30.0;
/// Most colour samples used to fit one model.
const MAX_SAMPLES: usize = 6_000;

/// The prompt in working-image pixels.
pub(super) struct Seeds {
    positive: Vec<[f32; 2]>,
    negative: Vec<[f32; 2]>,
    bbox: Option<[f32; 4]>,
    radius: f32,
    width: usize,
    height: usize,
}

impl Seeds {
    /// Scales the prompt by `(sx, sy)`; the seed disk radius is `fraction` of the long side.
    pub(super) fn from_prompt(
        prompt: &Prompt,
        sx: f32,
        sy: f32,
        width: u32,
        height: u32,
        fraction: f32,
    ) -> Self {
        let pick = |positive: bool| {
            prompt
                .points
                .iter()
                .filter(|p| p.positive == positive)
                .map(|p| [p.x * sx, p.y * sy])
                .collect()
        };
        Self {
            positive: pick(true),
            negative: pick(false),
            bbox: prompt
                .bbox
                .map(|b| [b.x0 * sx, b.y0 * sy, b.x1 * sx, b.y1 * sy]),
            radius: (fraction * width.max(height) as f32).max(2.0),
            width: width as usize,
            height: height as usize,
        }
    }

    /// Whether pixel `i`'s centre is within `r` of any of `points`.
    fn near(&self, points: &[[f32; 2]], i: usize, r: f32) -> bool {
        let (x, y) = ((i % self.width) as f32 + 0.5, (i / self.width) as f32 + 0.5);
        points
            .iter()
            .any(|p| (p[0] - x).powi(2) + (p[1] - y).powi(2) <= r * r)
    }

    /// Whether pixel `i`'s centre is inside the box (always true without a box).
    fn in_box(&self, i: usize) -> bool {
        let (x, y) = ((i % self.width) as f32 + 0.5, (i / self.width) as f32 + 0.5);
        self.bbox
            .is_none_or(|b| x >= b[0] && x <= b[2] && y >= b[1] && y <= b[3])
    }

    /// The constraint the prompt puts on pixel `i`: `Some(true)` in, `Some(false)` out.
    fn forced(&self, i: usize) -> Option<bool> {
        if !self.in_box(i) || self.near(&self.negative, i, self.radius) {
            Some(false)
        } else if self.near(&self.positive, i, 0.5 * self.radius) {
            Some(true)
        } else {
            None
        }
    }

    /// Positive clicks as pixel coordinates (clamped into the image).
    fn seed_pixels(&self) -> Vec<(u32, u32)> {
        self.positive
            .iter()
            .map(|p| {
                (
                    (p[0].max(0.0) as usize).min(self.width - 1) as u32,
                    (p[1].max(0.0) as usize).min(self.height - 1) as u32,
                )
            })
            .collect()
    }
}

/// Every `stride`-th colour of the pixels where `select` holds, at most `MAX_SAMPLES`.
fn samples(lab: &LabImage, select: impl Fn(usize) -> bool) -> Vec<[f32; 3]> {
    let chosen: Vec<usize> = (0..lab.pixels.len()).filter(|&i| select(i)).collect();
    let stride = chosen.len().div_ceil(MAX_SAMPLES).max(1);
    chosen
        .iter()
        .step_by(stride)
        .map(|&i| lab.pixels[i])
        .collect()
}

/// Pixels of a mask-sized grid that pass `inside`, as a mask.
fn mask_where(seeds: &Seeds, inside: impl Fn(usize) -> bool + Sync) -> Mask {
    let bytes = (0..seeds.width * seeds.height)
        .into_par_iter()
        .map(|i| u8::from(inside(i)))
        .collect();
    Mask::from_binary(seeds.width as u32, seeds.height as u32, bytes)
        .unwrap_or_else(|| Mask::new(seeds.width as u32, seeds.height as u32))
}

/// Round 0: for each positive click, the pixels connected to it whose colour is within the
/// χ² bound of its disk's Gaussian and better explained by it than by the whole image's
/// colour mixture; the union over the clicks. Each click has its own Gaussian, so clicks on
/// an object's lit and shadowed parts each take their own part: one Gaussian over both
/// disks would be so wide that the image's mixture explains every pixel better.
fn initial_mask(lab: &LabImage, seeds: &Seeds) -> Mask {
    if seeds.positive.is_empty() {
        return mask_where(seeds, |i| seeds.in_box(i));
    }
    let everything = samples(lab, |_| true);
    let forced = || mask_where(seeds, |i| seeds.forced(i) == Some(true));
    let Some(image_model) = Mixture::fit(&everything, 6) else {
        return forced();
    };
    let mut union: Option<Mask> = None;
    for (click, pixel) in seeds.positive.iter().zip(seeds.seed_pixels()) {
        let fg = samples(lab, |i| {
            seeds.near(std::slice::from_ref(click), i, seeds.radius)
        });
        let Some(model) = Gaussian::fit(&fg) else {
            continue;
        };
        let close = mask_where(seeds, |i| {
            let p = lab.pixels[i];
            seeds.forced(i) != Some(false)
                && model.mahalanobis_sq(p) < CHI2_3_999
                && model.log_density(p) as f32 > image_model.log_density(p)
        });
        let part = keep_components_with(&close, &[pixel]);
        match &mut union {
            None => union = Some(part),
            Some(all) => {
                for (a, b) in all.as_mut_slice().iter_mut().zip(part.as_slice()) {
                    *a |= *b;
                }
            }
        }
    }
    union.unwrap_or_else(forced)
}

/// The smoothed, constrained log-likelihood ratio (foreground vs background) per pixel.
pub(super) fn likelihood_field(lab: &LabImage, seeds: &Seeds, rounds: usize) -> Vec<f32> {
    let (w, h) = (seeds.width, seeds.height);
    let mut mask = initial_mask(lab, seeds);
    let mut field = signed_from(&mask);
    let negatives = samples(lab, |i| seeds.near(&seeds.negative, i, seeds.radius));
    for _ in 0..rounds {
        let Some([bx0, by0, bx1, by1]) = mask.bounds() else {
            break;
        };
        let area = mask.area() as f32;
        let gap = (0.1 * area.sqrt()).max(3.0);
        let reach = (0.6 * area.sqrt()).max(0.1 * w.max(h) as f32);
        let core = erode(&mask, 1.0);
        let core = if core.is_empty() { &mask } else { &core };
        let distance = squared_distance_to_inside(&mask);
        let within = |i: usize, r: f32| distance[i] <= r * r;
        let fg = samples(lab, |i| core.as_slice()[i] != 0);
        let mut bg = samples(lab, |i| {
            !within(i, gap) && (within(i, gap + reach) || seeds.bbox.is_some() && seeds.in_box(i))
        });
        for _ in 0..3 {
            bg.extend_from_slice(&negatives);
        }
        let (Some(fg_model), Some(bg_model)) = (Mixture::fit(&fg, 2), Mixture::fit(&bg, 4)) else {
            break;
        };
        // Only pixels near the current mask can join it.
        let margin = (2.0 * reach) as usize;
        let (x0, x1) = (
            (bx0 as usize).saturating_sub(margin),
            (bx1 as usize + margin).min(w - 1),
        );
        let (y0, y1) = (
            (by0 as usize).saturating_sub(margin),
            (by1 as usize + margin).min(h - 1),
        );
        let mut raw = vec![-FORCED; w * h];
        raw.par_chunks_mut(w)
            .enumerate()
            .skip(y0)
            .take(y1 + 1 - y0)
            .for_each(|(y, row)| {
                for (x, out) in row.iter_mut().enumerate().take(x1 + 1).skip(x0) {
                    let p = lab.pixels[y * w + x];
                    *out = (fg_model.log_density(p) - bg_model.log_density(p)).clamp(-20.0, 20.0);
                }
            });
        field = box_blur(&raw, w, h, (w.max(h) / 200).max(1));
        for (i, v) in field.iter_mut().enumerate() {
            match seeds.forced(i) {
                Some(true) => *v = FORCED,
                Some(false) => *v = -FORCED,
                None => {}
            }
        }
        mask = clean(&field, seeds, 0.0);
    }
    field
}

/// A mask's ±1 field (used when no EM round runs).
fn signed_from(mask: &Mask) -> Vec<f32> {
    mask.as_slice()
        .iter()
        .map(|&v| if v != 0 { 1.0 } else { -1.0 })
        .collect()
}

/// Thresholds the field at `t` and cleans the mask up (see the parent module, step 4).
pub(super) fn clean(field: &[f32], seeds: &Seeds, t: f32) -> Mask {
    let raw = mask_where(seeds, |i| field[i] > t);
    let opened = dilate(&erode(&raw, 1.0), 1.0);
    let constrained = mask_where(seeds, |i| match seeds.forced(i) {
        Some(inside) => inside,
        None => opened.as_slice()[i] != 0,
    });
    let kept = if seeds.positive.is_empty() {
        keep_largest_component(&constrained)
    } else {
        keep_components_with(&constrained, &seeds.seed_pixels())
    };
    let closed = erode(&dilate(&fill_holes(&kept), 1.5), 1.5);
    mask_where(seeds, |i| {
        closed.as_slice()[i] != 0 && seeds.forced(i) != Some(false)
    })
}

/// The cleaned mask as a signed field: positive inside, negative outside, following the
/// smooth field (shifted by the threshold `t`) near the edge.
pub(super) fn signed_field(field: &[f32], mask: &Mask, t: f32) -> Vec<f32> {
    field
        .iter()
        .zip(mask.as_slice())
        .map(|(&v, &m)| {
            if m != 0 {
                (v - t).max(0.05)
            } else {
                (v - t).min(-0.05)
            }
        })
        .collect()
}

/// SAM's stability score around a cleaned mask: IoU of the field thresholded at `t + 1`
/// and `t − 1`, counted over the mask's bounding box grown by a quarter of its size.
pub(super) fn stability(field: &[f32], mask: &Mask, t: f32) -> f32 {
    let Some([x0, y0, x1, y1]) = mask.bounds() else {
        return 0.0;
    };
    let (w, h) = (mask.width() as usize, mask.height() as usize);
    let (mx, my) = ((x1 - x0) as usize / 4 + 1, (y1 - y0) as usize / 4 + 1);
    let (x0, x1) = (
        (x0 as usize).saturating_sub(mx),
        (x1 as usize + mx).min(w - 1),
    );
    let (y0, y1) = (
        (y0 as usize).saturating_sub(my),
        (y1 as usize + my).min(h - 1),
    );
    let (mut inter, mut union) = (0usize, 0usize);
    for y in y0..=y1 {
        for &v in &field[y * w + x0..=y * w + x1] {
            inter += usize::from(v > t + 1.0);
            union += usize::from(v > t - 1.0);
        }
    }
    if union == 0 {
        0.0
    } else {
        inter as f32 / union as f32
    }
}

/// Bilinear upsampling of a signed working field to `w × h`, thresholded at 0.
pub(super) fn upsample_sign(field: &[f32], fw: u32, fh: u32, w: u32, h: u32) -> Mask {
    let (fw, fh) = (fw as usize, fh as usize);
    let (sx, sy) = (fw as f32 / w as f32, fh as f32 / h as f32);
    let mut bytes = vec![0u8; w as usize * h as usize];
    bytes
        .par_chunks_mut(w as usize)
        .enumerate()
        .for_each(|(y, row)| {
            let v = ((y as f32 + 0.5) * sy - 0.5).clamp(0.0, (fh - 1) as f32);
            let (y0, ty) = (v.floor() as usize, v - v.floor());
            let y1 = (y0 + 1).min(fh - 1);
            for (x, out) in row.iter_mut().enumerate() {
                let u = ((x as f32 + 0.5) * sx - 0.5).clamp(0.0, (fw - 1) as f32);
                let (x0, tx) = (u.floor() as usize, u - u.floor());
                let x1 = (x0 + 1).min(fw - 1);
                let top = field[y0 * fw + x0] * (1.0 - tx) + field[y0 * fw + x1] * tx;
                let bottom = field[y1 * fw + x0] * (1.0 - tx) + field[y1 * fw + x1] * tx;
                *out = u8::from(top * (1.0 - ty) + bottom * ty > 0.0);
            }
        });
    Mask::from_binary(w, h, bytes).unwrap_or_else(|| Mask::new(w, h))
}
