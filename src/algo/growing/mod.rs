//! Region growing from projected seeds (seed 002 §4.2.2, SPEC §4.3).
//!
//! Labelled points are seeds; unlabeled points within `r = radius_gsd_factor × GSD`
//! (seed 002: 5 × GSD) of a class member may join that class when all three of the
//! seed's criteria hold, with `n` the *reference normal* — the normal of the member the
//! candidate is reached from (local, the default), or the class's mean normal (global):
//! 1. normal: the angle between the candidate's normal and `n` is at most
//!    `max_normal_angle_deg` (`n_c · n ≥ cos θ`; normals must be consistently oriented);
//! 2. expansion vector: `v = candidate − member` lies within `max_plane_angle_deg` of the
//!    class plane, the plane perpendicular to `n` (`|v · n| ≤ sin θ · |v|`);
//! 3. colour, by [`GrowingParams::colour`] (skipped when the cloud has no colours):
//!    - [`ColourRule::Contrast`] (the default, SPEC §4.4 c): the candidate's colour is
//!      closer to the seed patch it grows from than to what surrounds that patch — the
//!      points the photos' evidence blocks and the other classes' trusted seeds — and
//!      than to such points over the whole cloud ([`colour_model`], [`patches`]).
//!      Projected labels growth does not trust (a small margin over the other votes, or
//!      seen only near mask borders) are reopened first when their colour speaks against
//!      their class: their surround, or a class seeded next to them, explains it better
//!      ([`reopen`]);
//!    - [`ColourRule::Threshold`] (seed 002's rule): the CIE76 ΔE*ab between the
//!      candidate's colour and the class colour (the running mean of its members in
//!      CIELAB) is at most the class's threshold: `max_delta_e`, raised for textured
//!      classes to `delta_e_per_spread × σ` (σ = the RMS ΔE of the class's seeds from
//!      their mean colour, measured once before the first wave), at most
//!      `max_textured_delta_e`.
//!
//! Points the photos' evidence blocks ([`GrowingInput::blocked`]: complete photos saw them
//! as none of the classes) are never grown into. Without colours, growth under
//! [`ColourRule::Contrast`] only closes gaps `colourless_waves` radii wide: geometry alone
//! would carry a class over every connected surface.
//!
//! # Waves
//! Growth runs in waves: wave 1 expands from the seeds, wave `w + 1` only from the points
//! added in wave `w`. Within a wave all candidates are judged against the class state at
//! the start of the wave; a candidate several classes accept goes to the closest colour
//! (smallest ΔE, or distance to the class model in standard deviations), then the lowest class id (each candidate is
//! judged by one task, so the outcome does not depend on scheduling). After each wave the
//! class colours and mean normals are updated and a [`WaveProgress`] is published; the
//! callback may stop the growth.
//!
//! # Defaults
//! 20° for the normal and 20° for the plane: on the demo scenes the two angles change
//! nothing between 10° and 45° (flat faces meeting at right angles), while the colour
//! criterion decides the result. No single ΔE threshold serves every class: lichen varies
//! by σ ≈ 15 around its mean, so ΔE 12 stops it after a few waves, while ΔE ≥ 20 lets
//! stone and vegetation flood the ground (ΔE 20–25 away), and a low-contrast class (ΔE
//! 10–12 from its stone) floods under any threshold that lets it grow at all. The
//! contrast rule needs no threshold tied to a scene's colours: it compares the class
//! with its own surroundings, measured on the seeds and the photos' evidence of each
//! project (`BENCHMARKS.md`, "Propagation robustness", across seeds, photo subsets,
//! perturbed masks and low contrast). Seed 002's threshold stays available for
//! comparison. A grown point's confidence is `1 − ΔE / threshold` under the threshold
//! rule and `1 − m / REACH` under the contrast rule, `m` its distance to the class model
//! in standard deviations (1 without colours).

mod class_colours;
pub mod colour_model;
mod forecast;
mod gaps;
mod members;
mod patches;
mod reopen;
mod settings;
mod wave;

use std::ops::ControlFlow;

use rayon::prelude::*;

use super::spatial_index::SpatialIndex;
use crate::model::{LabelSource, PointLabels};
use crate::util::bitset::BitSet;
use crate::util::packed_normal::PackedNormal;
use crate::util::scatter;

use forecast::GrowthForecast;

/// Which normal the criteria compare a candidate with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NormalReference {
    /// The normal of the class member the candidate is reached from.
    #[default]
    Local,
    /// The class's mean normal (flat classes only).
    Global,
}

/// How the colour criterion judges a candidate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ColourRule {
    /// Closer to the class than to what surrounds it ([`colour_model`], SPEC §4.4 c);
    /// projected labels growth does not trust are judged the same way first.
    #[default]
    Contrast,
    /// Within a ΔE threshold of the class's running mean colour (seed 002).
    Threshold,
}

/// How to grow regions.
#[derive(Clone, Debug, PartialEq)]
pub struct GrowingParams {
    /// Ground sampling distance of the images, m.
    pub gsd_m: f32,
    /// Search radius in GSDs (seed 002: 5).
    pub radius_gsd_factor: f32,
    /// Criterion 1: largest angle between candidate and reference normal, degrees.
    pub max_normal_angle_deg: f32,
    /// Criterion 2: largest angle between expansion vector and class plane, degrees.
    pub max_plane_angle_deg: f32,
    /// Criterion 3: largest CIE76 ΔE*ab to the class colour (classes of uniform colour).
    pub max_delta_e: f32,
    /// Textured classes: the threshold rises to this many RMS ΔE of the seeds from their
    /// mean colour (0 = every class uses `max_delta_e`).
    pub delta_e_per_spread: f32,
    /// Largest threshold a textured class may reach.
    pub max_textured_delta_e: f32,
    /// Local or global reference normal.
    pub normal_reference: NormalReference,
    /// Classes allowed to grow; `None` lets every seeded class grow.
    pub classes: Option<Vec<u16>>,
    /// Stop after this many waves.
    pub max_waves: usize,
    /// The colour criterion.
    pub colour: ColourRule,
    /// Waves growth runs on a cloud without colours under [`ColourRule::Contrast`]: with
    /// no colour to tell a class from its surroundings, geometry alone would carry a class
    /// over every connected surface, so growth only closes gaps this many radii wide
    /// around the labelled points.
    pub colourless_waves: usize,
}

impl Default for GrowingParams {
    fn default() -> Self {
        Self {
            gsd_m: 0.007,
            radius_gsd_factor: 5.0,
            max_normal_angle_deg: 20.0,
            max_plane_angle_deg: 20.0,
            max_delta_e: 12.0,
            delta_e_per_spread: 1.5,
            max_textured_delta_e: 24.0,
            normal_reference: NormalReference::Local,
            classes: None,
            max_waves: 1_000_000,
            colour: ColourRule::Contrast,
            colourless_waves: 3,
        }
    }
}

impl GrowingParams {
    /// The search radius `radius_gsd_factor × gsd_m`, m.
    pub fn radius_m(&self) -> f32 {
        self.radius_gsd_factor * self.gsd_m
    }

    /// The colour threshold of a class whose seeds spread by `spread` (RMS ΔE) around
    /// their mean colour.
    pub fn delta_e_threshold(&self, spread: f32) -> f32 {
        let textured = (self.delta_e_per_spread * spread).min(self.max_textured_delta_e);
        self.max_delta_e.max(textured).max(0.0)
    }
}

/// A per-point column growth reads and the order it comes in: in cloud order (growth
/// makes its own slot-ordered copy) or already in the index's slot order (read in place).
#[derive(Clone, Copy, Debug)]
pub enum Column<'a, C, S = C> {
    /// In cloud order.
    CloudOrder(&'a [C]),
    /// In the index's slot order.
    SlotOrder(&'a [S]),
}

impl<C, S> Column<'_, C, S> {
    fn len(&self) -> usize {
        match self {
            Self::CloudOrder(c) => c.len(),
            Self::SlotOrder(c) => c.len(),
        }
    }
}

/// Unit normals; growth reads them packed ([`PackedNormal`]: 6 B/point for as long as it
/// runs), so slot-ordered ones come packed (as mapping used them).
pub type Normals<'a> = Column<'a, [f32; 3], PackedNormal>;

/// 8-bit RGB colours (3 B/point); slot-ordered ones save growth a copy.
pub type Colors<'a> = Column<'a, [u8; 3]>;

/// Per-point columns growth reads; eligibility in cloud order.
#[derive(Clone, Copy, Debug)]
pub struct GrowingInput<'a> {
    /// Unit normals, consistently oriented (e.g. towards the cameras).
    pub normals: Normals<'a>,
    /// Colours; without them the colour criterion is skipped.
    pub colors: Option<Colors<'a>>,
    /// Points that may be grown into (e.g. statistical-outlier inliers); `None` = all.
    pub eligible: Option<&'a [bool]>,
    /// Points no class may grow into, by the index's slot (the photos' evidence is
    /// against every class there; slots beyond the set are not blocked); `None` = none.
    pub blocked: Option<&'a BitSet>,
    /// Labelled points growth does not trust, by slot (their projection's margin over the
    /// other votes was small, or every view saw it near a mask's border): with
    /// [`ColourRule::Contrast`] each keeps its label unless its colour speaks against its
    /// class ([`colour_model::ClassColour::contradicts`]), and is grown into like any other
    /// point otherwise. `None` = every label is trusted.
    pub weak: Option<&'a BitSet>,
}

/// Points of one class.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ClassCount {
    /// Class id.
    pub class: u16,
    /// Number of points.
    pub points: usize,
}

/// What one wave did, for animation and cancellation.
#[derive(Clone, Copy, Debug)]
pub struct WaveProgress<'a> {
    /// Wave number, from 1.
    pub wave: usize,
    /// Cloud indices of the points this wave added.
    pub added: &'a [u32],
    /// Members per growing class after this wave, ascending class id.
    pub class_counts: &'a [ClassCount],
    /// Every point's labels after this wave (the classes of `added`, and on wave 1 the
    /// projected labels the growth started from), for live display.
    pub labels: &'a PointLabels,
    /// Estimated fraction of the growth done (forecast from the shrinking waves; `None`
    /// while no estimate can be made), for a progress bar.
    pub estimate: Option<f32>,
}

/// The outcome of growing.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GrowingResult {
    /// Waves completed.
    pub waves: usize,
    /// Points added in all.
    pub grown: usize,
    /// Whether the callback stopped the growth.
    pub cancelled: bool,
    /// Whether growth stopped at `max_waves` with points still to judge (not because the
    /// criteria stopped it).
    pub hit_wave_limit: bool,
    /// Untrusted labels taken back before growth (their colour spoke against their
    /// class).
    pub reopened: usize,
    /// Whether growth ran without colours and so stopped after
    /// [`GrowingParams::colourless_waves`].
    pub colourless: bool,
    /// Members per growing class at the end, ascending class id.
    pub class_counts: Vec<ClassCount>,
}

/// Why growth could not start.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum GrowingError {
    /// A per-point column does not match the indexed cloud.
    #[error("{column} has {len} values for a cloud of {expected} points")]
    LengthMismatch {
        /// The column.
        column: &'static str,
        /// Its length.
        len: usize,
        /// The cloud's size.
        expected: usize,
    },
}

/// Grows the labelled classes of `labels` over unlabeled points; added points get
/// [`LabelSource::Grown`].
pub fn grow_regions(
    index: &SpatialIndex,
    input: &GrowingInput,
    labels: &mut PointLabels,
    params: &GrowingParams,
    mut progress: impl FnMut(&WaveProgress) -> ControlFlow<()>,
) -> Result<GrowingResult, GrowingError> {
    let n = index.len();
    let check = |column, len| {
        (len == n)
            .then_some(())
            .ok_or(GrowingError::LengthMismatch {
                column,
                len,
                expected: n,
            })
    };
    check("normals", input.normals.len())?;
    check("labels.class", labels.class.len())?;
    check("labels.source", labels.source.len())?;
    check("labels.confidence", labels.confidence.len())?;
    if let Some(colors) = input.colors {
        check("colors", colors.len())?;
    }
    if let Some(eligible) = input.eligible {
        check("eligible", eligible.len())?;
    }

    let mut state = wave::State::new(index, input, &labels.class, params);
    let reopened = state.take_reopened();
    for &slot in &reopened {
        let i = index.original()[slot as usize] as usize;
        labels.class[i] = 0;
        labels.source[i] = LabelSource::None;
        labels.confidence[i] = 0.0;
    }
    let colourless = input.colors.is_none() && params.colour == ColourRule::Contrast;
    let max_waves = if colourless {
        params.max_waves.min(params.colourless_waves)
    } else {
        params.max_waves
    };
    let mut result = GrowingResult {
        class_counts: state.class_counts(),
        reopened: reopened.len(),
        colourless,
        ..GrowingResult::default()
    };
    let (mut added, mut added_points) = (Vec::new(), Vec::new());
    // Without colours the wave limit is where growth ends; otherwise it is a safety stop
    // far beyond real growth and says nothing about progress.
    let mut forecast = GrowthForecast::new(colourless.then_some(max_waves));
    loop {
        state.expand(index, params, &mut added);
        if added.is_empty() {
            break;
        }
        if result.waves >= max_waves {
            result.hit_wave_limit = !colourless;
            break;
        }
        result.waves += 1;
        result.grown += added.len();
        // The labels and the growth state are disjoint: the sequential commit runs beside
        // the parallel label writes.
        rayon::join(
            || state.commit(&added),
            || {
                added_points.clear();
                added_points.par_extend(added.par_iter().map(|join| join.point));
                write_joins(labels, &added_points, &added);
            },
        );
        result.class_counts = state.class_counts();
        let report = WaveProgress {
            wave: result.waves,
            added: &added_points,
            class_counts: &result.class_counts,
            labels,
            estimate: forecast.observe(added.len()),
        };
        if progress(&report).is_break() {
            result.cancelled = true;
            break;
        }
    }
    Ok(result)
}

/// Writes a wave's joins (`joins[k]` is cloud point `points[k]`) into `labels`, one range
/// of the cloud per task ([`scatter`]), so the random writes run side by side.
fn write_joins(labels: &mut PointLabels, points: &[u32], joins: &[wave::Joined]) {
    let part = scatter::part_len(labels.class.len());
    labels
        .class
        .par_chunks_mut(part)
        .zip(labels.source.par_chunks_mut(part))
        .zip(labels.confidence.par_chunks_mut(part))
        .enumerate()
        .for_each(|(task, ((class, source), confidence))| {
            for (k, j) in scatter::in_part(points, task * part, class.len()) {
                class[j] = joins[k].class;
                source[j] = LabelSource::Grown;
                confidence[j] = joins[k].confidence;
            }
        });
}

#[cfg(test)]
mod tests;
