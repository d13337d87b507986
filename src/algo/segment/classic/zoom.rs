//! The zoomed second pass of the weight-free segmenter: a small object found on the
//! downsampled whole photo is segmented again on a crop around it, at up to full
//! resolution, so thin borders and small patches are not lost to the working scale.

use image::RgbImage;
use image::imageops::crop_imm;

use crate::algo::segment::{BoxPrompt, Prompt, PromptPoint, ScoredMask};
use crate::model::Mask;

/// Margin around the first pass's object, as a multiple of its extent…
const MARGIN_PER_EXTENT: f32 = 1.0;
/// …and at least this fraction of the photo's long side, so the background ring fits.
const MIN_MARGIN_PER_LONG_SIDE: f32 = 0.1;
/// A crop is worth a second pass only when it is at least this much finer.
const MIN_GAIN: f32 = 1.5;

/// A crop of the photo in pixels: top-left corner and size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Region {
    x: u32,
    y: u32,
    width: u32,
    height: u32,
}

impl Region {
    /// The crop around the first pass's masks and the prompt, or `None` when zooming would
    /// not sample the object more finely (it is large, or the photo is already at the
    /// working size).
    pub(super) fn around(
        first: &[ScoredMask],
        prompt: &Prompt,
        (w, h): (u32, u32),
        working_side: u32,
    ) -> Option<Self> {
        let mut bounds: Option<[f32; 4]> = None;
        let mut include = |x0: f32, y0: f32, x1: f32, y1: f32| {
            bounds = Some(match bounds {
                None => [x0, y0, x1, y1],
                Some(b) => [b[0].min(x0), b[1].min(y0), b[2].max(x1), b[3].max(y1)],
            });
        };
        for m in first {
            if let Some([x0, y0, x1, y1]) = m.mask.bounds() {
                include(x0 as f32, y0 as f32, x1 as f32 + 1.0, y1 as f32 + 1.0);
            }
        }
        for p in &prompt.points {
            include(p.x, p.y, p.x + 1.0, p.y + 1.0);
        }
        if let Some(b) = prompt.bbox {
            include(b.x0, b.y0, b.x1, b.y1);
        }
        let [x0, y0, x1, y1] = bounds?;
        let long = w.max(h) as f32;
        let margin =
            (MARGIN_PER_EXTENT * (x1 - x0).max(y1 - y0)).max(MIN_MARGIN_PER_LONG_SIDE * long);
        let clamp = |v: f32, limit: u32| v.clamp(0.0, limit as f32);
        let (cx0, cy0) = (clamp(x0 - margin, w).floor(), clamp(y0 - margin, h).floor());
        let (cx1, cy1) = (clamp(x1 + margin, w).ceil(), clamp(y1 + margin, h).ceil());
        let region = Self {
            x: cx0 as u32,
            y: cy0 as u32,
            width: (cx1 - cx0) as u32,
            height: (cy1 - cy0) as u32,
        };
        let now = (working_side as f32 / long).min(1.0);
        let zoomed = (working_side as f32 / region.width.max(region.height) as f32).min(1.0);
        (region.width > 0 && region.height > 0 && zoomed >= MIN_GAIN * now).then_some(region)
    }

    /// The photo's pixels inside the region.
    pub(super) fn crop(&self, image: &RgbImage) -> RgbImage {
        crop_imm(image, self.x, self.y, self.width, self.height).to_image()
    }

    /// `prompt` in the region's pixel coordinates.
    pub(super) fn local_prompt(&self, prompt: &Prompt) -> Prompt {
        let (dx, dy) = (self.x as f32, self.y as f32);
        Prompt {
            points: prompt
                .points
                .iter()
                .map(|p| PromptPoint {
                    x: p.x - dx,
                    y: p.y - dy,
                    positive: p.positive,
                })
                .collect(),
            bbox: prompt.bbox.map(|b| BoxPrompt {
                x0: b.x0 - dx,
                y0: b.y0 - dy,
                x1: b.x1 - dx,
                y1: b.y1 - dy,
            }),
            previous: None,
            multimask: prompt.multimask,
        }
    }

    /// Whether `local` (a mask of the region) reaches a side of the region that is not a
    /// side of the `w × h` photo: the object may go on outside the crop.
    pub(super) fn cuts(&self, local: &Mask, (w, h): (u32, u32)) -> bool {
        let Some([x0, y0, x1, y1]) = local.bounds() else {
            return false;
        };
        (x0 == 0 && self.x > 0)
            || (y0 == 0 && self.y > 0)
            || (x1 + 1 == self.width && self.x + self.width < w)
            || (y1 + 1 == self.height && self.y + self.height < h)
    }

    /// `local` placed into an empty `w × h` mask at the region's position.
    pub(super) fn paste(&self, local: &Mask, (w, h): (u32, u32)) -> Mask {
        let mut out = Mask::new(w, h);
        let (rw, w) = (self.width as usize, w as usize);
        for (row, src) in local.as_slice().chunks_exact(rw).enumerate() {
            let start = (self.y as usize + row) * w + self.x as usize;
            out.as_mut_slice()[start..start + rw].copy_from_slice(src);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scored(mask: Mask) -> ScoredMask {
        ScoredMask {
            score: 1.0,
            mask,
            low_res: None,
        }
    }

    fn click(x: f32, y: f32) -> Prompt {
        Prompt {
            points: vec![PromptPoint {
                x,
                y,
                positive: true,
            }],
            ..Prompt::default()
        }
    }

    #[test]
    fn a_small_object_gets_a_crop_with_its_margin_and_a_large_one_none() {
        let size = (2000, 1500);
        let small = Mask::from_fn(2000, 1500, |x, y| {
            (1000..1040).contains(&x) && (700..730).contains(&y)
        });
        let region = Region::around(&[scored(small)], &click(1020.0, 715.0), size, 640).unwrap();
        // Margin: max(40 px extent, 10 % of 2000) = 200 px on every side.
        assert_eq!(
            region,
            Region {
                x: 800,
                y: 500,
                width: 440,
                height: 430
            }
        );
        let large = Mask::from_fn(2000, 1500, |x, _| (200..1400).contains(&x));
        assert_eq!(
            Region::around(&[scored(large)], &click(500.0, 500.0), size, 640),
            None
        );
        // A photo already at the working size is never zoomed.
        let tiny = Mask::from_fn(600, 400, |x, y| x < 10 && y < 10);
        assert_eq!(
            Region::around(&[scored(tiny)], &click(5.0, 5.0), (600, 400), 640),
            None
        );
    }

    #[test]
    fn prompts_move_into_the_crop_and_masks_back_out() {
        let region = Region {
            x: 10,
            y: 20,
            width: 30,
            height: 40,
        };
        let local = region.local_prompt(&click(15.0, 25.0));
        assert_eq!((local.points[0].x, local.points[0].y), (5.0, 5.0));
        let inside = Mask::from_fn(30, 40, |x, y| x == 5 && y == 5);
        let pasted = region.paste(&inside, (100, 100));
        assert!(pasted.get(15, 25));
        assert_eq!(pasted.area(), 1);
        assert!(!region.cuts(&inside, (100, 100)));
        let at_left = Mask::from_fn(30, 40, |x, y| x == 0 && (10..20).contains(&y));
        assert!(region.cuts(&at_left, (100, 100)));
        // The same edge is fine when it is the photo's own edge.
        let at_photo_edge = Region { x: 0, ..region };
        assert!(!at_photo_edge.cuts(&at_left, (100, 100)));
    }
}
