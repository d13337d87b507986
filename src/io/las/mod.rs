//! ASPRS LAS 1.0–1.4 and LAZ point clouds through the `las` crate (LAZ via its `laz`
//! feature).
//!
//! # Reading
//! Coordinates are decoded to `f64`, then stored as `f32` offsets from an origin chosen
//! like [`crate::model::cloud::choose_origin`] (the bounding-box centre rounded to whole
//! metres), so UTM-sized coordinates keep millimetre precision. Colours are 16-bit in LAS
//! and become `round(v / 257)`; a file whose channels never exceed 255 is taken to hold
//! 8-bit values already. Classification codes map to the first class of the [`LabelSet`]
//! with that `asprs_code`. **Codes no class claims** (e.g. 2 "ground" in a survey file)
//! become class 0 (unlabeled) — they are not Ashlar classes, and reusing the code as a
//! class id would collide with real ids (code 2 would read as "lichen") — and the raw codes
//! are kept as a `classification` (u8) extra so nothing is lost. The writer puts a kept
//! foreign code back on points that are still unlabeled. Non-zero intensities are kept as
//! an `intensity` (u16) extra. Extra-bytes dimensions named `instance`, `source` and
//! `confidence` fill the label columns; other scalar extra dimensions are kept as extras.
//!
//! # Writing
//! LAS 1.4, point format 7 (RGB) or 6 (no colours), both with 8-bit classification
//! (0–255, so the user-definable codes 64–255 fit). Scale is [`SCALE_M`] (1 mm) on every
//! axis and the offsets are the cloud's origin, so the integer coordinates are the `f32`
//! offsets in millimetres. Return number and count are 1, GPS time 0. Labels go into
//! extra bytes declared in an Extra Bytes VLR (`LASF_Spec`, record 4) so laspy, PDAL and
//! CloudCompare show them as named dimensions, in this order:
//!
//! | name | type | meaning |
//! |---|---|---|
//! | `instance` | u32 (type 5) | instance id, 0 = none |
//! | `source` | u8 (type 1) | [`crate::model::LabelSource`] as its byte |
//! | `confidence` | f32 (type 9) | label confidence in [0, 1] |
//!
//! followed by the cloud's other extras (each in its own type). A class whose
//! `asprs_code` is 12 is refused: formats 6–10 reserve 12 and flag overlap separately.
//! The file is written to a temporary sibling and renamed into place.

mod extra_bytes;
mod header_check;
mod read;
mod write;

#[cfg(test)]
mod tests;

pub use read::{read_las, read_las_reporting};
pub use write::write_las;

#[cfg(doc)]
use crate::model::LabelSet;

/// Coordinate resolution of written files: 1 mm.
pub const SCALE_M: f64 = 0.001;

/// Extra-bytes dimension holding the instance id.
const INSTANCE: &str = "instance";
/// Extra-bytes dimension holding the label source.
const SOURCE: &str = "source";
/// Extra-bytes dimension holding the label confidence.
const CONFIDENCE: &str = "confidence";
/// Extra carrying LAS intensities.
const INTENSITY: &str = "intensity";
/// Extra carrying classification codes no class of the label set claims.
const CLASSIFICATION: &str = "classification";
