//! SAM's mask post-processing, evaluated sparsely: a binary mask at the original image size
//! straight from the decoder's `256 × 256` low-resolution logits.
//!
//! SAM's ONNX export (`SamOnnxModel.mask_postprocessing` in segment-anything) makes its
//! full-size `masks` output from `low_res_masks` in two bilinear steps, both
//! `align_corners=False` (source coordinate `(dst + 0.5) · in/out − 0.5`, clamped to the
//! grid): `256 → 1024`, crop to the resized image (`floor(side · 1024 / long + 0.5)`), then
//! `→ H × W`. A mask is `logit > 0`.
//!
//! Reading the model's 80 MB of full-size logits for a 20 MP photo costs more than the whole
//! post-processing budget, so this module gets the same mask from the 256 KB of low-res
//! logits. The value at an output pixel is a convex combination of the low-res logits its
//! two interpolation steps touch, so an output tile whose window of low-res logits is all
//! positive is all inside, and one that is all non-positive is all outside; only tiles that
//! straddle the zero level are evaluated pixel by pixel, with both steps done exactly.
//! [`SamDecoder`](super::SamDecoder) checks on its first call that a model's `masks` really
//! are this function of its `low_res_masks` before it relies on it.

use rayon::prelude::*;

use crate::algo::segment::{LOW_RES_SIDE, Mask};

/// SAM's input side: the low-res grid is upsampled to this before cropping.
const SAM_SIDE: usize = 1024;
/// Output tile side in pixels for the solid-tile test.
const TILE: usize = 16;

/// One bilinear tap: the two source indices and the weight of the second.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tap {
    lo: usize,
    hi: usize,
    frac: f32,
}

/// The tap of `dst` when resizing `in_len` samples to `out_len` (`align_corners=False`).
fn tap(dst: usize, in_len: usize, out_len: usize) -> Tap {
    let scale = in_len as f32 / out_len as f32;
    let src = ((dst as f32 + 0.5) * scale - 0.5).max(0.0);
    let lo = (src as usize).min(in_len - 1);
    Tap {
        lo,
        hi: (lo + 1).min(in_len - 1),
        frac: src - lo as f32,
    }
}

/// Both steps along one axis of an output pixel folded into weights of (at most four)
/// low-res samples: the step-2 tap into the 1024 grid, each of its two samples expanded by
/// its step-1 tap into the low-res grid.
#[derive(Clone, Copy, Debug)]
struct AxisWeights {
    taps: [(usize, f32); 4],
}

impl AxisWeights {
    fn new(outer: Tap, inner_lo: Tap, inner_hi: Tap) -> Self {
        let (a, b) = (1.0 - outer.frac, outer.frac);
        Self {
            taps: [
                (inner_lo.lo, a * (1.0 - inner_lo.frac)),
                (inner_lo.hi, a * inner_lo.frac),
                (inner_hi.lo, b * (1.0 - inner_hi.frac)),
                (inner_hi.hi, b * inner_hi.frac),
            ],
        }
    }

    /// Smallest and largest low-res index this output sample reads.
    fn low_res_span(&self) -> (usize, usize) {
        (self.taps[0].0, self.taps[3].0)
    }
}

/// The weights of every output sample along an axis of `out_len` samples whose resized
/// (pre-padding) length in the 1024 frame is `resized_len`.
fn axis_weights(out_len: usize, resized_len: usize) -> Vec<AxisWeights> {
    let inner = |u: usize| tap(u, LOW_RES_SIDE, SAM_SIDE);
    (0..out_len)
        .map(|d| {
            let outer = tap(d, resized_len, out_len);
            AxisWeights::new(outer, inner(outer.lo), inner(outer.hi))
        })
        .collect()
}

/// The image's size in SAM's 1024 frame before padding, rounded as the ONNX export does
/// (in `f32`: `floor(side · 1024 / long + 0.5)`).
fn resized_len(side: u32, long: u32) -> usize {
    let scale = SAM_SIDE as f32 / long as f32;
    ((scale * side as f32 + 0.5).floor() as usize).clamp(1, SAM_SIDE)
}

/// `logits > 0` after SAM's post-processing of `low_res` (row-major `256 × 256`) to
/// `width × height`; `None` if `low_res` has the wrong length or the size is empty.
pub fn mask_from_low_res(low_res: &[f32], width: u32, height: u32) -> Option<Mask> {
    if low_res.len() != LOW_RES_SIDE * LOW_RES_SIDE || width == 0 || height == 0 {
        return None;
    }
    let long = width.max(height);
    let (w, h) = (width as usize, height as usize);
    let cols = axis_weights(w, resized_len(width, long));
    let rows = axis_weights(h, resized_len(height, long));
    let mut bytes = vec![0u8; w * h];
    bytes
        .par_chunks_mut(TILE * w)
        .enumerate()
        .for_each(|(band, out)| {
            let rows = &rows[band * TILE..(band * TILE + TILE).min(h)];
            fill_band(low_res, rows, &cols, out, w);
        });
    Mask::from_binary(width, height, bytes)
}

/// Fills one band of output rows, tile by tile.
fn fill_band(
    low_res: &[f32],
    rows: &[AxisWeights],
    cols: &[AxisWeights],
    out: &mut [u8],
    w: usize,
) {
    let (Some(first_row), Some(last_row)) = (rows.first(), rows.last()) else {
        return;
    };
    let (r0, r1) = (first_row.low_res_span().0, last_row.low_res_span().1);
    // Row-interpolated low-res values of a mixed tile: `rows.len()` × its column window.
    let mut row_pass: Vec<f32> = Vec::new();
    for x0 in (0..w).step_by(TILE) {
        let x1 = (x0 + TILE).min(w);
        let (c0, c1) = (cols[x0].low_res_span().0, cols[x1 - 1].low_res_span().1);
        let (mut any_in, mut any_out) = (false, false);
        for r in r0..=r1 {
            for &v in &low_res[r * LOW_RES_SIDE + c0..=r * LOW_RES_SIDE + c1] {
                any_in |= v > 0.0;
                any_out |= v <= 0.0;
            }
        }
        match (any_in, any_out) {
            (true, false) => {
                for y in 0..rows.len() {
                    out[y * w + x0..y * w + x1].fill(1);
                }
            }
            (false, _) => {}
            (true, true) => {
                // Separable: first along rows for the window's columns, then along columns.
                let span = c1 - c0 + 1;
                row_pass.clear();
                for row in rows {
                    for c in c0..=c1 {
                        row_pass.push(
                            row.taps
                                .iter()
                                .map(|&(r, wr)| wr * low_res[r * LOW_RES_SIDE + c])
                                .sum(),
                        );
                    }
                }
                for (y, line) in row_pass.chunks_exact(span).enumerate() {
                    for (x, col) in cols[x0..x1].iter().enumerate() {
                        let v: f32 = col.taps.iter().map(|&(c, wc)| wc * line[c - c0]).sum();
                        out[y * w + x0 + x] = u8::from(v > 0.0);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dense reference written straight from the two `F.interpolate` calls.
    fn dense(low_res: &[f32], width: usize, height: usize) -> Vec<bool> {
        let long = width.max(height) as u32;
        let (rw, rh) = (
            resized_len(width as u32, long),
            resized_len(height as u32, long),
        );
        let resize = |src: &[f32], (iw, ih): (usize, usize), (ow, oh): (usize, usize)| {
            let mut out = vec![0.0f32; ow * oh];
            for y in 0..oh {
                let ty = tap(y, ih, oh);
                for x in 0..ow {
                    let tx = tap(x, iw, ow);
                    let a = src[ty.lo * iw + tx.lo] * (1.0 - tx.frac)
                        + src[ty.lo * iw + tx.hi] * tx.frac;
                    let b = src[ty.hi * iw + tx.lo] * (1.0 - tx.frac)
                        + src[ty.hi * iw + tx.hi] * tx.frac;
                    out[y * ow + x] = a * (1.0 - ty.frac) + b * ty.frac;
                }
            }
            out
        };
        let up = resize(low_res, (256, 256), (1024, 1024));
        let crop: Vec<f32> = (0..rh)
            .flat_map(|y| up[y * 1024..y * 1024 + rw].to_vec())
            .collect();
        resize(&crop, (rw, rh), (width, height))
            .into_iter()
            .map(|v| v > 0.0)
            .collect()
    }

    fn blob(cx: f32, cy: f32, r: f32) -> Vec<f32> {
        (0..256 * 256)
            .map(|i| {
                let (x, y) = ((i % 256) as f32, (i / 256) as f32);
                r * r - ((x - cx).powi(2) + (y - cy).powi(2))
            })
            .collect()
    }

    #[test]
    fn taps_follow_align_corners_false() {
        // 256 → 1024: src = (d + 0.5) / 4 − 0.5, clamped at 0.
        assert_eq!(
            tap(0, 256, 1024),
            Tap {
                lo: 0,
                hi: 1,
                frac: 0.0
            }
        );
        let t = tap(5, 256, 1024);
        assert_eq!((t.lo, t.hi), (0, 1));
        assert!((t.frac - 0.875).abs() < 1e-6);
        let last = tap(1023, 256, 1024);
        assert_eq!((last.lo, last.hi), (255, 255));
    }

    #[test]
    fn resized_lengths_round_like_sam() {
        assert_eq!(resized_len(3648, 5472), 683);
        assert_eq!(resized_len(5472, 5472), 1024);
        assert_eq!(resized_len(480, 640), 768);
    }

    #[test]
    fn sparse_tiles_equal_the_dense_two_step_resize() {
        for (w, h) in [(640, 480), (480, 640), (333, 517), (1024, 1024), (97, 61)] {
            let low = blob(90.0, 70.0, 33.0);
            let mask = mask_from_low_res(&low, w as u32, h as u32).unwrap();
            let reference = dense(&low, w, h);
            let differing = reference
                .iter()
                .zip(mask.as_slice())
                .filter(|(r, m)| **r != (**m == 1))
                .count();
            // Summation order differs from the nested reference: allow rounding at zero.
            assert!(differing <= 2, "{w}×{h}: {differing} pixels differ");
            assert!(mask.area() > 0 && mask.area() < w * h, "{w}×{h}");
        }
    }

    #[test]
    fn solid_low_res_gives_solid_masks_and_bad_input_none() {
        let inside = mask_from_low_res(&vec![2.0; 256 * 256], 50, 30).unwrap();
        assert_eq!(inside.area(), 1500);
        let outside = mask_from_low_res(&vec![-2.0; 256 * 256], 50, 30).unwrap();
        assert!(outside.is_empty());
        assert!(mask_from_low_res(&[1.0; 10], 50, 30).is_none());
        assert!(mask_from_low_res(&vec![1.0; 256 * 256], 0, 30).is_none());
    }
}
