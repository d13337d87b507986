//! The SAM prompt decoder with the standard ONNX signature (`scripts/export_onnx_model.py`
//! of segment-anything): inputs `image_embeddings [1,256,64,64]`, `point_coords [1,N,2]`,
//! `point_labels [1,N]`, `mask_input [1,1,256,256]`, `has_mask_input [1]`,
//! `orig_im_size [2]` (height, width) → `masks [1,M,H,W]` (logits at the original size),
//! `iou_predictions [1,M]`, `low_res_masks [1,M,256,256]`.
//!
//! Exports with `return_single_mask=False` give M = 4: mask 0 answers a single-mask
//! request, masks 1–3 are the multi-mask candidates (as `SamPredictor` does). Other M are
//! taken as they come. A mask is `logits > 0`.
//!
//! Reading a 20 MP mask's 80 MB of full-size logits is the hot part, so on its first call a
//! decoder checks whether the model's `masks` are SAM's own post-processing of its
//! `low_res_masks` (as every export of `SamOnnxModel` is) by computing both; if they agree,
//! later calls build masks from the 256 KB of low-res logits instead
//! ([`upsample`](super::upsample)). Models whose outputs disagree (or lack `low_res_masks`)
//! keep thresholding the full-size logits, in parallel over the borrowed output buffer.

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use ort::session::Session;
use ort::value::{Tensor, TensorRef};
use rayon::prelude::*;

use super::preprocess::prompt_tensors;
use super::session::open;
use super::upsample::mask_from_low_res;
use super::{Embedding, SamError};
use crate::algo::segment::{LOW_RES_SIDE, LowResMask, Mask, Prompt, ScoredMask};

/// Inputs every SAM decoder export has.
const INPUTS: [&str; 6] = [
    "image_embeddings",
    "point_coords",
    "point_labels",
    "mask_input",
    "has_mask_input",
    "orig_im_size",
];
/// Outputs read from the decoder (`low_res_masks` is optional).
const OUTPUTS: [&str; 2] = ["masks", "iou_predictions"];

/// Where the time of the last decode went.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DecodeTiming {
    /// Inside `Session::run`, plus releasing the tensors it returned.
    pub model: Duration,
    /// The whole `decode` call, pre/post-processing included.
    pub total: Duration,
}

impl DecodeTiming {
    /// Time spent outside the model.
    pub fn overhead(&self) -> Duration {
        self.total.saturating_sub(self.model)
    }
}

/// Where masks are read from (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MaskReadout {
    /// Not decided yet: the first decode compares both.
    Unchecked,
    /// The low-res logits, post-processed here.
    LowRes,
    /// The model's full-size logits.
    FullSize,
}

/// Largest fraction of pixels on which the two readouts may differ (float rounding at the
/// zero level) for the low-res path to be trusted.
const READOUT_TOLERANCE: f64 = 1e-4;

/// A loaded decoder session.
pub struct SamDecoder {
    session: Session,
    last_timing: DecodeTiming,
    readout: MaskReadout,
}

impl SamDecoder {
    /// Loads a decoder and checks it has SAM's input and output names.
    pub fn load(path: &Path) -> Result<Self, SamError> {
        let session = open(path, "decoder")?;
        let has_input = |n: &str| session.inputs().iter().any(|i| i.name() == n);
        let has_output = |n: &str| session.outputs().iter().any(|o| o.name() == n);
        let missing: Vec<&str> = INPUTS
            .iter()
            .filter(|n| !has_input(n))
            .chain(OUTPUTS.iter().filter(|n| !has_output(n)))
            .copied()
            .collect();
        if !missing.is_empty() {
            return Err(SamError::Model {
                path: path.to_owned(),
                reason: format!(
                    "not a SAM decoder with the standard ONNX signature (missing {})",
                    missing.join(", ")
                ),
            });
        }
        Ok(Self {
            session,
            last_timing: DecodeTiming::default(),
            readout: MaskReadout::Unchecked,
        })
    }

    /// Where this decoder reads masks from.
    pub fn readout(&self) -> MaskReadout {
        self.readout
    }

    /// Timing of the last successful [`decode`](Self::decode).
    pub fn last_timing(&self) -> DecodeTiming {
        self.last_timing
    }

    /// Masks for `prompt` on the image `embedding` was computed from, best first.
    pub fn decode(
        &mut self,
        embedding: &Embedding,
        prompt: &Prompt,
    ) -> Result<Vec<ScoredMask>, SamError> {
        let start = Instant::now();
        let (w, h) = embedding.image_size;
        prompt
            .validate(w, h)
            .map_err(|e| SamError::Inference(e.to_string()))?;
        let run = |e: ort::Error| SamError::Inference(e.to_string());
        let (coords, labels) = prompt_tensors(prompt, w, h);
        let n = labels.len();
        let low_res_len = LOW_RES_SIDE * LOW_RES_SIDE;
        let (mask_input, has_mask) = match &prompt.previous {
            Some(previous) if previous.logits.len() == low_res_len => {
                (previous.logits.clone(), 1.0)
            }
            Some(_) => {
                return Err(SamError::Inference(format!(
                    "the previous mask must have {LOW_RES_SIDE}×{LOW_RES_SIDE} logits"
                )));
            }
            None => (vec![0.0; low_res_len], 0.0f32),
        };
        let inputs = ort::inputs![
            "image_embeddings" => TensorRef::from_array_view((embedding.shape.clone(), embedding.data.as_slice())).map_err(run)?,
            "point_coords" => Tensor::from_array(([1, n, 2], coords)).map_err(run)?,
            "point_labels" => Tensor::from_array(([1, n], labels)).map_err(run)?,
            "mask_input" => Tensor::from_array(([1, 1, LOW_RES_SIDE, LOW_RES_SIDE], mask_input)).map_err(run)?,
            "has_mask_input" => Tensor::from_array(([1], vec![has_mask])).map_err(run)?,
            "orig_im_size" => Tensor::from_array(([2], vec![h as f32, w as f32])).map_err(run)?,
        ];
        let model_start = Instant::now();
        let outputs = self.session.run(inputs).map_err(run)?;
        let model = model_start.elapsed();
        let missing = |name: &str| SamError::Inference(format!("decoder output `{name}` missing"));
        let (mask_shape, logits) = outputs
            .get("masks")
            .ok_or_else(|| missing("masks"))?
            .try_extract_tensor::<f32>()
            .map_err(run)?;
        let (_, scores) = outputs
            .get("iou_predictions")
            .ok_or_else(|| missing("iou_predictions"))?
            .try_extract_tensor::<f32>()
            .map_err(run)?;
        let [_, m, mh, mw] = mask_shape[..] else {
            return Err(SamError::Inference(format!(
                "masks have shape {mask_shape:?}, expected [1,M,H,W]"
            )));
        };
        let (m, plane) = (m.max(0) as usize, (w as usize) * (h as usize));
        if (mw, mh) != (i64::from(w), i64::from(h)) || scores.len() < m || logits.len() < m * plane
        {
            return Err(SamError::Inference(format!(
                "masks have shape {mask_shape:?}, expected [1,M,{h},{w}] with M IoU scores"
            )));
        }
        let low_res = match outputs.get("low_res_masks") {
            Some(v) => Some(v.try_extract_tensor::<f32>().map_err(run)?.1),
            None => None,
        };
        let low_res_of = |k: usize| {
            low_res
                .filter(|l| l.len() >= (k + 1) * low_res_len)
                .map(|l| &l[k * low_res_len..(k + 1) * low_res_len])
        };
        let chosen = select(m, scores, prompt.multimask);
        if self.readout == MaskReadout::Unchecked {
            self.readout = check_readout(&chosen, logits, plane, low_res_of, w, h);
        }
        let readout = self.readout;
        let mut out: Vec<ScoredMask> = chosen
            .into_iter()
            .map(|k| {
                let full = || threshold_logits(&logits[k * plane..(k + 1) * plane], w, h);
                let mask = match (readout, low_res_of(k)) {
                    (MaskReadout::LowRes, Some(l)) => {
                        mask_from_low_res(l, w, h).unwrap_or_else(full)
                    }
                    _ => full(),
                };
                ScoredMask {
                    mask,
                    score: scores[k],
                    low_res: low_res_of(k).map(|l| Arc::new(LowResMask { logits: l.to_vec() })),
                }
            })
            .collect();
        out.sort_by(|a, b| b.score.total_cmp(&a.score));
        // Releasing the model's own output tensors (80 MB of full-size logits on a 20 MP
        // photo, whether read or not) is the model's cost, not post-processing.
        let release_start = Instant::now();
        drop(outputs);
        self.last_timing = DecodeTiming {
            model: model + release_start.elapsed(),
            total: start.elapsed(),
        };
        Ok(out)
    }
}

/// Which of the `m` output masks answer the request (see the module docs).
fn select(m: usize, scores: &[f32], multimask: bool) -> Vec<usize> {
    match (m, multimask) {
        (4, true) => vec![1, 2, 3],
        (4, false) => vec![0],
        (_, true) => (0..m).collect(),
        (_, false) => (0..m)
            .max_by(|&a, &b| scores[a].total_cmp(&scores[b]))
            .into_iter()
            .collect(),
    }
}

/// Whether the model's full-size masks are SAM's post-processing of its low-res masks,
/// judged on the first chosen mask.
fn check_readout<'a>(
    chosen: &[usize],
    logits: &[f32],
    plane: usize,
    low_res_of: impl Fn(usize) -> Option<&'a [f32]>,
    w: u32,
    h: u32,
) -> MaskReadout {
    let Some(&k) = chosen.first() else {
        return MaskReadout::Unchecked;
    };
    let Some(upsampled) = low_res_of(k).and_then(|l| mask_from_low_res(l, w, h)) else {
        return MaskReadout::FullSize;
    };
    let full = threshold_logits(&logits[k * plane..(k + 1) * plane], w, h);
    let differing = full
        .as_slice()
        .iter()
        .zip(upsampled.as_slice())
        .filter(|(a, b)| a != b)
        .count();
    if differing as f64 <= READOUT_TOLERANCE * plane as f64 {
        MaskReadout::LowRes
    } else {
        MaskReadout::FullSize
    }
}

/// `logits > 0` as a mask, in parallel blocks.
pub fn threshold_logits(logits: &[f32], width: u32, height: u32) -> Mask {
    const BLOCK: usize = 1 << 16;
    let mut bytes = vec![0u8; width as usize * height as usize];
    bytes
        .par_chunks_mut(BLOCK)
        .zip(logits.par_chunks(BLOCK))
        .for_each(|(out, logits)| {
            for (o, &l) in out.iter_mut().zip(logits) {
                *o = u8::from(l > 0.0);
            }
        });
    Mask::from_binary(width, height, bytes).unwrap_or_else(|| Mask::new(width, height))
}
