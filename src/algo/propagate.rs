//! The whole mask → cloud pipeline of `ashlar propagate` and the app's Propagate button
//! (SPEC §4): one spatial index, normals when the cloud has none, per-image mapping with
//! occlusion, multi-view fusion, region growing in waves, and the seed 002 Table 2 summary.
//!
//! Instance masks, when given, are mapped and fused the same way as class masks; instance
//! ids are not grown (objects are seen whole in the photos that label them).

use std::borrow::Cow;
use std::ops::ControlFlow;
use std::time::Instant;

use nalgebra::Vector3;
use rayon::prelude::*;

use super::evidence::{BOUNDARY_PX, BackgroundVotes};
use super::fusion::{FusionParams, FusionResult, ViewFusion, ViewInput, apply_fusion};
use super::glass::see_through::see_through_points;
use super::growing::{
    Colors, ColourRule, GrowingInput, GrowingParams, GrowingResult, Normals, WaveProgress,
    grow_regions,
};
use super::normals::{
    NormalParams, Orientation, estimate_packed_normals_by_slot, is_usable_normal,
    orient_packed_by_slot,
};
use super::outliers::{OutlierParams, remove_statistical_outliers};
use super::projection::{
    BackgroundInput, ClassMask, CullBounds, MappingParams, MappingPoints, MappingResult,
    Observation, Spacing, indexed::map_points_through_index, map_points,
};
use super::spatial_index::{IndexParams, SpatialIndex};
use super::summary::{PropagationSummary, count_classes, summarize};
use crate::model::{Camera, LabelImage, LabelSet, PixelIndex, PointCloud, Scene};
use crate::util::bitset::BitSet;
use crate::util::freed_memory;
use crate::util::packed_normal::{NormalColumn, PackedNormal};

/// Reads a mask when its image is mapped; the error names the file and the reason.
pub type MaskReader<'a> = dyn Fn() -> Result<LabelImage, String> + Sync + 'a;

/// An image's mask: in memory (the app's edited masks), or read when its image is mapped,
/// so that a run over hundreds of 20–45 MP photos holds one mask at a time.
#[derive(Clone, Copy)]
pub enum MaskPixels<'a> {
    /// Already in memory.
    InMemory(&'a LabelImage),
    /// Read when needed.
    Deferred(&'a MaskReader<'a>),
}

impl<'a> MaskPixels<'a> {
    /// The mask's pixels.
    pub fn read(&self) -> Result<Cow<'a, LabelImage>, String> {
        match self {
            Self::InMemory(mask) => Ok(Cow::Borrowed(*mask)),
            Self::Deferred(read) => read().map(Cow::Owned),
        }
    }
}

impl std::fmt::Debug for MaskPixels<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::InMemory(mask) => write!(f, "InMemory({}×{})", mask.width, mask.height),
            Self::Deferred(_) => f.write_str("Deferred"),
        }
    }
}

/// One labelled photo: its camera and masks.
#[derive(Clone, Copy, Debug)]
pub struct MaskedImage<'a> {
    /// The calibrated camera.
    pub camera: &'a Camera,
    /// Class ids per pixel.
    pub classes: MaskPixels<'a>,
    /// Instance ids per pixel, if any.
    pub instances: Option<MaskPixels<'a>>,
    /// Mask confidence in [0, 1] (1 for hand-made or ground-truth masks).
    pub confidence: f32,
    /// Whether its unlabeled pixels mean "not annotated" rather than "none of the
    /// classes" (only its labelled pixels then vote).
    pub partial: bool,
    /// The image's pixel ↔ point index, when it was synthesized from a scan: its masks
    /// then label exactly the points behind their pixels, with no depth test.
    pub pixel_index: Option<&'a PixelIndex>,
}

impl<'a> MaskedImage<'a> {
    /// The labelled photos among per-image masks `(image index into scene.images, class
    /// mask, instance mask)`, with full confidence (hand-made or ground-truth masks);
    /// masks of another size than their photo are scaled by mapping.
    pub fn of_scene(
        scene: &'a Scene,
        masks: impl IntoIterator<Item = (usize, &'a LabelImage, Option<&'a LabelImage>)>,
    ) -> Vec<Self> {
        masks
            .into_iter()
            .filter_map(|(image, classes, instances)| {
                Some(MaskedImage {
                    camera: &scene.images.get(image)?.camera,
                    classes: MaskPixels::InMemory(classes),
                    instances: instances.map(MaskPixels::InMemory),
                    confidence: 1.0,
                    partial: false,
                    pixel_index: None,
                })
            })
            .collect()
    }
}

/// Options of [`propagate`].
#[derive(Clone, Debug, PartialEq)]
pub struct PropagateParams {
    /// Neighbours for normals when the cloud has none.
    pub normal_k: usize,
    /// Footprint of a point in the depth buffer, in multiples of its local spacing.
    pub splat_scale: f32,
    /// Depth tolerance in multiples of footprint + depth cell (see
    /// [`MappingParams::depth_tolerance`]).
    pub depth_tolerance: f32,
    /// Depth tolerance added on oblique surfaces (see [`MappingParams::slope_tolerance`]).
    pub slope_tolerance: f32,
    /// Mask border erosion in pixels (0 = off).
    pub border_erosion_px: u32,
    /// Vote weighting.
    pub fusion: FusionParams,
    /// Growth criteria; `gsd_m` is the scene's GSD.
    pub growing: GrowingParams,
    /// Statistical outlier removal before growing (outliers are neither labelled by
    /// growth nor used to grow); `None` = off.
    pub outliers: Option<OutlierParams>,
    /// Skip region growing (labels from images only).
    pub skip_growing: bool,
    /// The growth criteria.
    pub criteria: Criteria,
}

impl Default for PropagateParams {
    fn default() -> Self {
        Self {
            normal_k: 16,
            // Judged on four demo seeds, random photo subsets and masks shifted, dilated
            // and eroded by 2 px (BENCHMARKS.md, "Propagation robustness"): footprints of
            // two spacings close the depth buffer over sparse and oblique surfaces, the
            // tilt-aware tolerance keeps a surface from hiding itself, and mask borders
            // vote at reduced weight instead of being eroded away.
            splat_scale: 2.0,
            depth_tolerance: 1.0,
            slope_tolerance: 1.0,
            border_erosion_px: 0,
            fusion: FusionParams::default(),
            growing: GrowingParams::default(),
            outliers: None,
            skip_growing: false,
            criteria: Criteria::Robust,
        }
    }
}

/// Which growth criteria propagation applies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Criteria {
    /// SPEC §4.4: normal, plane, colour closer to the class than to its surroundings, and
    /// no photo's evidence against it.
    #[default]
    Robust,
    /// Seed 002's three: normal, plane and a colour threshold (for comparison).
    Seed002,
}

/// A projected label's smallest margin over the runner-up (another class, or background)
/// for growth to take it as a seed unquestioned: one interior vote at half weight.
pub const SEED_MARGIN: f32 = 0.5;

/// Summed background weight from which a point is not grown into (one complete photo
/// seeing it head-on, from inside an unlabeled region, at half the scene's resolution).
pub const BLOCK_WEIGHT: f32 = 0.5;

impl PropagateParams {
    /// How fusion weighs votes: the configured weights with the scene's GSD as the
    /// resolution reference.
    pub fn fusion_params(&self) -> FusionParams {
        let mut fusion = self.fusion;
        fusion.weights.gsd = self.growing.gsd_m;
        fusion
    }

    /// The mapping options of these parameters, with `spacing` per row of the mapped
    /// points ([`SPACING_K`]-neighbour local spacing, see [`local_spacing`]).
    pub fn mapping<'a>(&self, spacing: &'a [f32]) -> MappingParams<'a> {
        MappingParams {
            spacing: Spacing::PerPoint(spacing),
            splat_scale: self.splat_scale,
            depth_tolerance: self.depth_tolerance,
            border_erosion_px: self.border_erosion_px,
            slope_tolerance: self.slope_tolerance,
            ..MappingParams::default()
        }
    }
}

/// Neighbours the local spacing (splat footprints) averages over.
pub const SPACING_K: usize = 4;

/// The local point spacing of `positions` in their order, as propagation sizes the
/// footprints (for seeing through the same depth test elsewhere, e.g. the app's pixel map).
pub fn local_spacing(positions: &[[f32; 3]]) -> Vec<f32> {
    let index = SpatialIndex::build(positions, &IndexParams::default());
    let mut spacing = index.local_spacing_by_slot(SPACING_K);
    index.zero_lone_spacing(&mut spacing);
    index.to_cloud_order(&spacing)
}

/// Wall-clock seconds spent per stage.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PropagateTimings {
    /// Building the spatial index.
    pub index_secs: f64,
    /// Estimating normals (0 when the cloud had them).
    pub normals_secs: f64,
    /// Local point spacing for the splat footprints (0 when it came with the normals).
    pub spacing_secs: f64,
    /// Mapping + depth buffer, per image.
    pub mapping_secs: Vec<f64>,
    /// Fusing the views: summing each one's votes once it is mapped, then the labels
    /// from the sums.
    pub fusion_secs: f64,
    /// Outlier removal.
    pub outliers_secs: f64,
    /// Region growing.
    pub growing_secs: f64,
    /// Putting the positions (and estimated normals) back into cloud order.
    pub restore_secs: f64,
}

/// What [`propagate`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct PropagateReport {
    /// Points labelled from images vs after growing, per class.
    pub summary: PropagationSummary,
    /// Points labelled by projection.
    pub projected: usize,
    /// The growth (waves, points grown, cancelled).
    pub growing: Option<GrowingResult>,
    /// Whether normals were estimated here.
    pub estimated_normals: bool,
    /// Outliers excluded from growth.
    pub outliers: usize,
    /// The most depth-grid memory one image's mapping held, bytes (an image buffer, like
    /// the masks; for memory accounting).
    pub depth_grid_bytes: usize,
    /// What the user should know about the input or the result.
    pub warnings: Vec<PropagateWarning>,
    /// Time per stage.
    pub timings: PropagateTimings,
}

/// Something propagation worked around or could not do well, for the user to see.
#[derive(Clone, Debug, PartialEq)]
pub enum PropagateWarning {
    /// Some of the cloud's normals were not finite unit vectors: all were estimated.
    NormalsReplaced {
        /// How many were unusable.
        unusable: usize,
    },
    /// The growth radius is under twice the median point spacing: few points have a
    /// neighbour in reach, so growth barely spreads.
    RadiusUnderSpacing {
        /// The growth radius, scene units.
        radius: f32,
        /// The median local spacing, scene units.
        spacing: f32,
    },
    /// Growth stopped at its wave limit with points still joining.
    WaveLimit {
        /// The limit.
        waves: usize,
    },
    /// The cloud has no colours: growth judged geometry only and stopped after a few
    /// waves.
    Colourless {
        /// The waves it was allowed.
        waves: usize,
    },
}

impl std::fmt::Display for PropagateWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NormalsReplaced { unusable } => write!(
                f,
                "{unusable} of the cloud's normals are not finite unit vectors; all normals were estimated"
            ),
            Self::RadiusUnderSpacing { radius, spacing } => write!(
                f,
                "growth radius {radius:.4} is under twice the median point spacing {spacing:.4}: growth barely spreads (raise --gsd or --radius-gsd)"
            ),
            Self::WaveLimit { waves } => write!(
                f,
                "growth stopped at its limit of {waves} waves with points still joining (raise --max-waves)"
            ),
            Self::Colourless { waves } => write!(
                f,
                "the cloud has no colours: growth judged normals and planes only and stopped after {waves} waves"
            ),
        }
    }
}

/// Why propagation could not run.
#[derive(Debug, thiserror::Error)]
pub enum PropagateError {
    /// A mask could not be mapped (size mismatch, empty camera).
    #[error("image {image}: {reason}")]
    Mapping {
        /// Index into the masked images.
        image: usize,
        /// What went wrong.
        reason: String,
    },
    /// Growing rejected its input.
    #[error("region growing: {0}")]
    Growing(String),
    /// Cancelled while the images were mapped: no label changed.
    #[error("cancelled while mapping image {done} of {total}; no label changed")]
    Cancelled {
        /// Images mapped before the cancel.
        done: usize,
        /// Images to map.
        total: usize,
    },
}

/// Where a propagation is, for progress bars and cancelling.
#[derive(Clone, Copy, Debug)]
pub enum PropagateProgress<'a> {
    /// `done` of `total` images mapped (reported before each image and after the last).
    Mapping {
        /// Images mapped so far.
        done: usize,
        /// Images to map.
        total: usize,
    },
    /// A growth wave finished.
    Wave(&'a WaveProgress<'a>),
}

/// Labels `cloud` from the masked images and grows the labels. `progress` sees the mapping
/// of every image and every growth wave, and may cancel: during mapping no label changes
/// ([`PropagateError::Cancelled`]); during growth the labels of the finished waves are
/// kept.
pub fn propagate(
    cloud: &mut PointCloud,
    images: &[MaskedImage<'_>],
    label_set: &LabelSet,
    params: &PropagateParams,
    progress: impl FnMut(PropagateProgress<'_>) -> ControlFlow<()>,
) -> Result<PropagateReport, PropagateError> {
    let mut index_secs = 0.0;
    // While propagation runs, the index holds the only copy of the positions (in slot
    // order: 12 B/point less at the peak); the cloud gets them back, bit for bit, on every
    // return. Clouds beyond the index's 2³² points keep their own.
    let lend = cloud.len() <= u32::MAX as usize;
    let (mut index, slot_colors) = stage(&mut index_secs, || {
        let index = if lend {
            let positions = std::mem::take(&mut cloud.positions);
            SpatialIndex::build_owning(positions, &IndexParams::default())
        } else {
            SpatialIndex::build(&cloud.positions, &IndexParams::default())
        };
        // The colours are held in slot order too, which is how growth reads them (it
        // would otherwise copy them: 3 B/point at the peak).
        let slot_colors = cloud.colors.take().map(|c| index.to_slot_order(&c));
        (index, slot_colors)
    });
    let outcome = propagate_indexed(
        cloud,
        &mut index,
        slot_colors.as_deref(),
        images,
        label_set,
        params,
        progress,
    );
    // Back into cloud order: the colours and the (still packed) estimated normals
    // through the index's slot map, no wider than they are now; then the positions,
    // after the index's cells are freed; then the normals are unpacked.
    let mut restore_secs = 0.0;
    let (outcome, slot_normals) = match outcome {
        Ok((report, normals)) => (Ok(report), normals),
        Err(error) => (Err(error), None),
    };
    let packed_normals = stage(&mut restore_secs, || {
        cloud.colors = slot_colors.map(|c| index.to_cloud_order(&c));
        let packed_normals = slot_normals.map(|n| index.to_cloud_order(&n));
        if lend {
            cloud.positions = index.into_cloud_positions();
        }
        packed_normals
    });
    // Estimated normals are kept; a cloud's own stay as they were.
    if let Some(packed) = packed_normals {
        stage(&mut restore_secs, || {
            cloud.normals = Some(packed.par_iter().map(|p| p.unpack()).collect());
        });
    }
    outcome.map(|mut report| {
        report.timings.index_secs = index_secs;
        report.timings.restore_secs = restore_secs;
        report
    })
}

/// Runs one stage of propagation and adds its wall-clock time to `secs`. The stage starts
/// on the heap pages the stages before it freed (the caller's loading included): they are
/// handed back to the OS first ([`freed_memory`]), which is the one place propagation
/// applies the allocator policy.
fn stage<T>(secs: &mut f64, work: impl FnOnce() -> T) -> T {
    freed_memory::return_to_os();
    let clock = Instant::now();
    let out = work();
    *secs += clock.elapsed().as_secs_f64();
    out
}

/// [`propagate`] over a built index (the cloud's positions may be lent to it, and its
/// colours are `slot_colors`: this never reads either); the normals it estimated, in slot
/// order.
fn propagate_indexed(
    cloud: &mut PointCloud,
    index: &mut SpatialIndex,
    slot_colors: Option<&[[u8; 3]]>,
    images: &[MaskedImage<'_>],
    label_set: &LabelSet,
    params: &PropagateParams,
    mut progress: impl FnMut(PropagateProgress<'_>) -> ControlFlow<()>,
) -> Result<(PropagateReport, Option<Vec<PackedNormal>>), PropagateError> {
    let mut timings = PropagateTimings::default();
    // Mapping and growth read the normals in the index's slot order, packed (6 B/point,
    // see `packed_normal`); estimated ones stay so until growth is done, so the
    // cloud-order `f32` column never sits beside them.
    // Given normals are used only if every one is finite and of unit length; else they
    // are estimated like missing ones (reported).
    let unusable = cloud.normals.as_deref().map_or(0, |n| {
        n.par_iter().filter(|n| !is_usable_normal(**n)).count()
    });
    let given = cloud.normals.as_deref().filter(|_| unusable == 0);
    let estimated_normals = given.is_none();
    let centres: Vec<[f32; 3]> = images
        .iter()
        .map(|i| {
            let c = i.camera.center_in_world() - cloud.origin;
            [c.x as f32, c.y as f32, c.z as f32]
        })
        .collect();
    let orientation = if centres.is_empty() {
        Orientation::Unoriented
    } else {
        Orientation::TowardsNearestCamera(&centres)
    };
    let (slot_normals, spacing) = match given {
        Some(normals) => {
            let mut slot_normals = index.to_slot_order_with(normals, |n| PackedNormal::pack(*n));
            // Turned towards the cameras, as estimated ones are.
            orient_packed_by_slot(index, &mut slot_normals, orientation);
            let spacing = stage(&mut timings.spacing_secs, || {
                index.local_spacing_by_slot(SPACING_K)
            });
            (slot_normals, spacing)
        }
        None => stage(&mut timings.normals_secs, || {
            let result = estimate_packed_normals_by_slot(
                index,
                &NormalParams {
                    k: params.normal_k,
                    orientation,
                    spacing_k: SPACING_K,
                },
            );
            (result.normals, result.spacing)
        }),
    };
    let mut warnings = Vec::new();
    if unusable > 0 {
        warnings.push(PropagateWarning::NormalsReplaced { unusable });
    }
    // A stray point must not hide the surface around it.
    let mut spacing = spacing;
    index.zero_lone_spacing(&mut spacing);
    let median_spacing = median(&spacing);
    if params.growing.radius_m() < 2.0 * median_spacing {
        warnings.push(PropagateWarning::RadiusUnderSpacing {
            radius: params.growing.radius_m(),
            spacing: median_spacing,
        });
    }

    let mut outliers = 0;
    let eligible = params.outliers.as_ref().map(|outlier_params| {
        stage(&mut timings.outliers_secs, || {
            let result = remove_statistical_outliers(index, outlier_params);
            outliers = result.removed;
            result.inlier
        })
    });
    // Those were the last neighbour queries: mapping and growth walk cells and runs.
    index.release_neighbour_queries();

    // Complete photos' votes against every class, and their instance masks' against
    // every instance, by slot (2 B/point each).
    let mut background = BackgroundVotes::new(index.len());
    let has_instances = images.iter().any(|image| image.instances.is_some());
    let mut instance_background = BackgroundVotes::new(if has_instances { index.len() } else { 0 });
    let fusion = params.fusion_params();
    // The positions may be lent to the index: the cloud's length is the index's.
    let mut class_fusion = ViewFusion::new(index.len(), &fusion);
    let mut instance_fusion = ViewFusion::new(if has_instances { index.len() } else { 0 }, &fusion);
    let depth_grid_bytes = map_images(
        cloud,
        index,
        spacing,
        &slot_normals,
        images,
        params,
        [&mut background, &mut instance_background],
        [&mut class_fusion, &mut instance_fusion],
        &mut timings,
        &mut progress,
    )?;

    let (projected, weak) = stage(&mut timings.fusion_secs, || {
        let classes = class_fusion.finish(Some(&background));
        let instances = has_instances.then(|| instance_fusion.finish(Some(&instance_background)));
        apply_fused_labels(cloud, &classes, instances.as_ref(), background.len())
    });
    let projected_counts = count_classes(&cloud.labels.class);
    // Points that the complete photos see, and see as none of the classes, are not
    // grown into, and labels of a narrow margin are judged again by growth (SPEC §4.3;
    // seed 002's criteria have neither).
    let robust = params.criteria == Criteria::Robust;
    let blocked = robust.then(|| background.at_least(BLOCK_WEIGHT));
    let weak = robust.then_some(weak);
    drop(background);

    let growing = if params.skip_growing {
        None
    } else {
        let input = GrowingInput {
            normals: Normals::SlotOrder(&slot_normals),
            colors: slot_colors.map(Colors::SlotOrder),
            eligible: eligible.as_deref(),
            blocked: blocked.as_ref(),
            weak: weak.as_ref(),
        };
        let mut growing = params.growing.clone();
        if !robust {
            growing.colour = ColourRule::Threshold;
        }
        let result = stage(&mut timings.growing_secs, || {
            grow_regions(index, &input, &mut cloud.labels, &growing, |wave| {
                progress(PropagateProgress::Wave(wave))
            })
        })
        .map_err(|e| PropagateError::Growing(e.to_string()))?;
        if result.colourless {
            warnings.push(PropagateWarning::Colourless {
                waves: growing.colourless_waves,
            });
        } else if result.hit_wave_limit {
            warnings.push(PropagateWarning::WaveLimit {
                waves: growing.max_waves,
            });
        }
        Some(result)
    };
    let report = PropagateReport {
        summary: summarize(
            &projected_counts,
            &count_classes(&cloud.labels.class),
            label_set,
        ),
        projected,
        growing,
        estimated_normals,
        outliers,
        depth_grid_bytes,
        warnings,
        timings,
    };
    Ok((report, estimated_normals.then_some(slot_normals)))
}

/// The median of `values` (0 when empty), from an even sample of at most a million of
/// them (a warning's figure: no copy of a 100 M-point column).
fn median(values: &[f32]) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let step = values.len().div_ceil(1 << 20);
    let mut sorted: Vec<f32> = values.iter().step_by(step).copied().collect();
    let middle = sorted.len() / 2;
    let (_, median, _) = sorted.select_nth_unstable_by(middle, f32::total_cmp);
    *median
}

/// Writes fused class labels into the cloud's labels and fused instances into its instance
/// ids; the number of points labelled, and the rows (of `rows` mapped points) whose labels
/// growth should not trust: labelled by a margin under [`SEED_MARGIN`], or seen by no view
/// from [`BOUNDARY_PX`] or more inside its mask region.
fn apply_fused_labels(
    cloud: &mut PointCloud,
    classes: &FusionResult,
    instances: Option<&FusionResult>,
    rows: usize,
) -> (usize, BitSet) {
    let mut weak = BitSet::new(rows);
    for p in classes
        .provenance
        .iter()
        .filter(|p| p.margin < SEED_MARGIN || p.inside_px < BOUNDARY_PX)
    {
        weak.insert(p.row as usize);
    }
    let projected = apply_fusion(classes, &mut cloud.labels, false);
    for p in instances.iter().flat_map(|i| &i.provenance) {
        cloud.labels.instance[p.point as usize] = u32::from(p.class);
    }
    (projected, weak)
}

/// Depth clusters of an object's points closer than this share of their median depth are
/// one surface (as for glass frames: `GlassParams::depth_eps_fraction`).
const SEE_THROUGH_EPS: f64 = super::glass::GlassParams::DEFAULT_DEPTH_EPS;
/// DBSCAN's core size for the see-through test.
const SEE_THROUGH_MIN_POINTS: usize = super::glass::GlassParams::DEFAULT_MIN_POINTS;

/// Maps every image's class masks (and instance masks, where given) onto the cloud,
/// walking it in the index's Morton order, and adds each mapping to its fusion (of the
/// class masks, of the instance masks) before the next image is mapped; complete photos
/// add their votes for none to `backgrounds`. Returns the most depth-grid memory one
/// mapping held. The spacing it needs is dropped on return, before growth allocates its
/// state.
#[allow(clippy::too_many_arguments)]
fn map_images(
    cloud: &PointCloud,
    index: &SpatialIndex,
    spacing: Vec<f32>,
    slot_normals: &[PackedNormal],
    images: &[MaskedImage<'_>],
    params: &PropagateParams,
    [background, instance_background]: [&mut BackgroundVotes; 2],
    [class_fusion, instance_fusion]: [&mut ViewFusion; 2],
    timings: &mut PropagateTimings,
    progress: &mut dyn FnMut(PropagateProgress<'_>) -> ControlFlow<()>,
) -> Result<usize, PropagateError> {
    // Mapping walks the points in the index's Morton order (see `projection`).
    let bounds = CullBounds::of(index.sorted_positions());
    let points = MappingPoints {
        positions: index.sorted_positions(),
        normals: Some(NormalColumn::Packed(slot_normals)),
        ids: Some(index.original()),
        origin: cloud.origin,
        bounds: Some(&bounds),
    };
    let mapping_params = params.mapping(&spacing);
    let weights = params.fusion_params().weights;
    // Indexed images name points by cloud index: their rows in the index's order.
    let row_of: Option<Vec<u32>> = images.iter().any(|i| i.pixel_index.is_some()).then(|| {
        let mut rows = vec![0u32; index.len()];
        for (row, &point) in index.original().iter().enumerate() {
            rows[point as usize] = row as u32;
        }
        rows
    });
    let map = |image: usize,
               camera: &Camera,
               pixel_index: Option<&PixelIndex>,
               mask: MaskPixels<'_>,
               against: Option<BackgroundInput<'_>>|
     -> Result<MappingResult, PropagateError> {
        let mask = mask
            .read()
            .map_err(|reason| PropagateError::Mapping { image, reason })?;
        let mask = ClassMask {
            width: mask.width,
            height: mask.height,
            pixels: &mask.values,
        };
        match pixel_index {
            Some(pixels) => map_points_through_index(
                &points,
                row_of.as_deref(),
                camera,
                &mask,
                pixels,
                &mapping_params,
                against,
            ),
            None => map_points(&points, camera, &mask, &mapping_params, against),
        }
        .map_err(|e| PropagateError::Mapping {
            image,
            reason: e.to_string(),
        })
    };
    let mut depth_grid_bytes = 0;
    let mut fuse = |fusion: &mut ViewFusion, mapping: MappingResult, confidence: f32| {
        depth_grid_bytes = depth_grid_bytes.max(mapping.depth_grid_bytes);
        let clock = Instant::now();
        fusion.add_view(&ViewInput {
            mapping: &mapping,
            confidence,
        });
        timings.fusion_secs += clock.elapsed().as_secs_f64();
    };
    let mut mapping_secs = Vec::with_capacity(images.len());
    let total = images.len();
    for (i, image) in images.iter().enumerate() {
        if progress(PropagateProgress::Mapping { done: i, total }).is_break() {
            return Err(PropagateError::Cancelled { done: i, total });
        }
        let mut secs = 0.0;
        let (classes, objects) = stage(&mut secs, || -> Result<_, PropagateError> {
            let against = (!image.partial).then_some(BackgroundInput {
                votes: &mut *background,
                weights,
                confidence: image.confidence,
            });
            let mut classes = map(i, image.camera, image.pixel_index, image.classes, against)?;
            let Some(instances) = image.instances else {
                return Ok((classes, None));
            };
            let against = (!image.partial).then_some(BackgroundInput {
                votes: &mut *instance_background,
                weights,
                confidence: image.confidence,
            });
            let mut objects = map(i, image.camera, image.pixel_index, instances, against)?;
            // Through an image's index every point behind a pixel is seen, so an object's
            // mask also collects what its glass lets through (the room behind a glass
            // door): those points take neither its class nor its id.
            if image.pixel_index.is_some() {
                let slots = index.sorted_positions();
                let through = see_through_points(
                    &objects.observations,
                    |o| Vector3::from(slots[o.row as usize].map(f64::from)),
                    cloud.colors.as_deref(),
                    image.camera.center_in_world() - cloud.origin,
                    SEE_THROUGH_EPS,
                    SEE_THROUGH_MIN_POINTS,
                );
                let behind = |o: &Observation| through.binary_search(&o.point).is_ok();
                objects.observations.retain(|o| !behind(o));
                classes.observations.retain(|o| !behind(o));
            }
            Ok((classes, Some(objects)))
        })?;
        mapping_secs.push(secs);
        if let Some(objects) = objects {
            fuse(instance_fusion, objects, image.confidence);
        }
        fuse(class_fusion, classes, image.confidence);
    }
    timings.mapping_secs = mapping_secs;
    if progress(PropagateProgress::Mapping { done: total, total }).is_break() {
        return Err(PropagateError::Cancelled { done: total, total });
    }
    Ok(depth_grid_bytes)
}

#[cfg(test)]
mod tests {
    use nalgebra::{Matrix3, Vector3};

    use super::*;
    use crate::model::{PointLabels, Pose};
    use crate::testing::cameras::pinhole;
    use crate::testing::clouds::jittered_plane;
    use crate::util::rng::SplitMix64;

    /// A 2 × 2 m wall 5 m in front of a 500 px camera at a UTM-sized origin.
    fn wall() -> (PointCloud, Camera) {
        let origin = Vector3::new(512_345.0, 4_401_234.0, 321.0);
        let positions: Vec<[f32; 3]> = jittered_plane(2.0, 2.0, 5.0, 0.01, &mut SplitMix64::new(3))
            .into_iter()
            .map(|p| [p[0] - 1.0, p[1] - 1.0, p[2]])
            .collect();
        let len = positions.len();
        let cloud = PointCloud {
            origin,
            positions,
            // One shade, with a last-bit pattern that shows any point given another's.
            colors: Some((0..len).map(|i| [120 + (i % 3) as u8, 110, 100]).collect()),
            labels: PointLabels::unlabeled(len),
            ..PointCloud::default()
        };
        let pose = Pose {
            rotation: Matrix3::identity(),
            translation: -origin,
        };
        (cloud, pinhole((500, 500), 1000.0, [250.0, 250.0], pose))
    }

    /// A mask labelling the wall image's left half (x < 0 on the wall) as class 2.
    fn left_half_class_2() -> LabelImage {
        LabelImage {
            width: 500,
            height: 500,
            values: (0..500 * 500)
                .map(|i| if i % 500 < 250 { 2 } else { 0 })
                .collect(),
        }
    }

    /// `mask` on `camera` as a partial mask: its unlabeled half says nothing.
    fn partial_image<'a>(camera: &'a Camera, mask: &'a LabelImage) -> MaskedImage<'a> {
        MaskedImage {
            camera,
            classes: MaskPixels::InMemory(mask),
            instances: None,
            confidence: 1.0,
            partial: true,
            pixel_index: None,
        }
    }

    /// Progress reports every image before it is mapped and once after the last, then the
    /// waves; a cancel while mapping changes no label and gives the cloud back whole.
    #[test]
    fn mapping_reports_each_image_and_a_cancel_there_changes_nothing() {
        let (mut cloud, camera) = wall();
        let before = cloud.clone();
        let mask = left_half_class_2();
        let image = partial_image(&camera, &mask);
        let labels = LabelSet::heritage_default();
        let params = PropagateParams::default();
        let mut seen = Vec::new();
        propagate(&mut cloud, &[image, image], &labels, &params, |p| {
            seen.push(match p {
                PropagateProgress::Mapping { done, total } => format!("map {done}/{total}"),
                PropagateProgress::Wave(w) => format!("wave {}", w.wave),
            });
            ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!(seen[..3], ["map 0/2", "map 1/2", "map 2/2"]);
        assert!(
            seen.len() > 3 && seen[3..].iter().all(|s| s.starts_with("wave")),
            "{seen:?}"
        );

        let mut cloud = before.clone();
        let result = propagate(&mut cloud, &[image, image], &labels, &params, |p| match p {
            PropagateProgress::Mapping { done: 1, .. } => ControlFlow::Break(()),
            _ => ControlFlow::Continue(()),
        });
        assert!(
            matches!(result, Err(PropagateError::Cancelled { done: 1, total: 2 })),
            "{result:?}"
        );
        assert_eq!(cloud.labels, before.labels);
        assert_eq!(cloud.positions, before.positions);
    }

    /// A mask read when its image is mapped labels as the same mask in memory does, is
    /// read once per image, in image order, and its reading error is the image's.
    #[test]
    fn deferred_masks_are_read_one_at_a_time_and_label_as_masks_in_memory() {
        let (cloud, camera) = wall();
        let labels = LabelSet::heritage_default();
        let params = PropagateParams::default();
        let mask = left_half_class_2();
        let mut in_memory = cloud.clone();
        let image = partial_image(&camera, &mask);
        propagate(&mut in_memory, &[image, image], &labels, &params, |_| {
            ControlFlow::Continue(())
        })
        .unwrap();

        let reads = std::sync::Mutex::new(Vec::new());
        let reader = |k: usize| {
            let (reads, mask) = (&reads, &mask);
            move || {
                reads.lock().unwrap().push(k);
                Ok(mask.clone())
            }
        };
        let (first, second) = (reader(0), reader(1));
        let mut streamed = cloud.clone();
        let images = [
            MaskedImage {
                classes: MaskPixels::Deferred(&first),
                ..image
            },
            MaskedImage {
                classes: MaskPixels::Deferred(&second),
                ..image
            },
        ];
        propagate(&mut streamed, &images, &labels, &params, |_| {
            ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!(*reads.lock().unwrap(), [0, 1]);
        assert_eq!(streamed.labels, in_memory.labels);

        let unreadable = || Err("masks/IMG_0002.png: not a readable PNG".to_owned());
        let images = [
            images[0],
            MaskedImage {
                classes: MaskPixels::Deferred(&unreadable),
                ..image
            },
        ];
        let mut failed = cloud.clone();
        let result = propagate(&mut failed, &images, &labels, &params, |_| {
            ControlFlow::Continue(())
        });
        assert!(
            matches!(&result, Err(PropagateError::Mapping { image: 1, reason }) if reason.contains("IMG_0002")),
            "{result:?}"
        );
        assert_eq!(failed.labels, cloud.labels, "no label changed");
    }

    /// The index borrows the positions and colours while propagating: they come back bit
    /// for bit, on success and on error, and the estimated normals face the camera.
    #[test]
    fn the_cloud_gets_its_positions_back_and_its_normals() {
        let (mut cloud, camera) = wall();
        let before = cloud.positions.clone();
        let colors_before = cloud.colors.clone();
        let mask = left_half_class_2();
        let image = partial_image(&camera, &mask);
        let labels = LabelSet::heritage_default();
        let run = |cloud: &mut PointCloud, image| {
            propagate(
                cloud,
                &[image],
                &labels,
                &PropagateParams::default(),
                |_| ControlFlow::Continue(()),
            )
        };
        let report = run(&mut cloud, image).unwrap();
        assert_eq!(cloud.positions, before);
        assert_eq!(cloud.colors, colors_before);
        let normals = cloud.normals.as_ref().expect("normals were estimated");
        assert_eq!(normals.len(), before.len());
        assert!(
            normals.iter().all(|n| n[2] < -0.99),
            "normals face the camera"
        );
        let left = before.iter().filter(|p| p[0] < -0.01).count();
        assert!(report.projected >= left * 9 / 10 && report.projected <= left + before.len() / 50);
        // The wall is flat and of one colour: growth labels all of it.
        assert!(cloud.labels.class.iter().all(|&c| c == 2));
        // The same mask complete: its unlabeled half is evidence against growing there,
        // bar a border of the width at which its votes weigh less than a full vote's half.
        let (mut complete, _) = wall();
        run(
            &mut complete,
            MaskedImage {
                partial: false,
                ..image
            },
        )
        .unwrap();
        let grown_right = (complete.positions.iter().zip(&complete.labels.class))
            .filter(|(p, c)| p[0] > 0.03 && **c == 2)
            .count();
        assert_eq!(
            grown_right, 0,
            "grown over the complete mask's unlabeled half"
        );

        let (mut cloud, camera) = wall();
        let broken = LabelImage {
            width: 500,
            height: 500,
            values: vec![0; 10],
        };
        let image = MaskedImage {
            classes: MaskPixels::InMemory(&broken),
            camera: &camera,
            ..image
        };
        let result = run(&mut cloud, image);
        assert!(matches!(
            result,
            Err(PropagateError::Mapping { image: 0, .. })
        ));
        assert_eq!(cloud.positions, before);
        assert_eq!(cloud.colors, colors_before);
        assert!(cloud.normals.is_none() && cloud.labels.class.iter().all(|&c| c == 0));
    }

    /// Estimated normals come back in cloud order: on a bent wall each point's normal is
    /// the analytic one of its own position, facing the camera.
    #[test]
    fn estimated_normals_are_each_points_own() {
        let (mut cloud, camera) = wall();
        // z = 5 + 0.3 x²: the normal turns by up to 31° across the wall.
        for p in &mut cloud.positions {
            p[2] += 0.3 * p[0] * p[0];
        }
        let mask = LabelImage {
            width: 500,
            height: 500,
            values: vec![0; 500 * 500],
        };
        let image = MaskedImage {
            camera: &camera,
            classes: MaskPixels::InMemory(&mask),
            instances: None,
            confidence: 1.0,
            partial: false,
            pixel_index: None,
        };
        let params = PropagateParams {
            skip_growing: true,
            ..PropagateParams::default()
        };
        let labels = LabelSet::heritage_default();
        propagate(&mut cloud, &[image], &labels, &params, |_| {
            ControlFlow::Continue(())
        })
        .unwrap();
        let normals = cloud.normals.as_ref().expect("normals were estimated");
        let worst = (cloud.positions.iter().zip(normals))
            .map(|(p, n)| {
                let want = Vector3::new(0.6 * p[0], 0.0, -1.0).normalize();
                want.dot(&Vector3::new(n[0], n[1], n[2]))
                    .acos()
                    .to_degrees()
            })
            .fold(0.0f32, f32::max);
        assert!(worst < 5.0, "worst normal {worst:.1}° off");
    }
}
