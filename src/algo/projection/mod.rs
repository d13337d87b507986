//! Mapping image masks onto cloud points with occlusion (seed 002 §4.2.1, SPEC §4.1).
//!
//! # How it works
//! For one image, every point is projected through the camera (pose and full distortion
//! model, [`crate::model::camera::Projector::project_local_f32`]). The camera is moved into
//! the cloud's local frame once (`t_local = R · origin + t`), so the per-point work never
//! meets UTM-sized numbers and runs in `f32`, eight points at a time
//! ([`crate::model::camera::Projector::project_local_f32_into`]). Two parallel passes
//! follow, each over blocks of 256 consecutive points; a block whose bounding
//! sphere lies outside a cone holding all the image's rays (`cone`) is skipped
//! unprojected (its bounds, [`CullBounds`], are found once per cloud):
//! 1. project, and splat each point inside the image into a coarse `depth::DepthGrid`
//!    with a footprint of `splat_scale × point_spacing` (seed 002's z-buffer, made
//!    gap-free). Each worker fills a grid of its own with the blocks of one strip of the
//!    image, nearest first, and does not splat a block its grid already hides
//!    (`splat_plan`); the grids are merged by `min`;
//! 2. project again (cheaper than keeping 12 bytes per point between the passes), except
//!    the blocks the merged grid hides whole (`front_bound`, about 70 % of the blocks in
//!    view on the benchmark's photos). Before it the merged grid is closed
//!    (`DepthGrid::close`), so the rim the splats spread past a foreground's silhouette
//!    hides nothing beside it. A point is visible when its range (distance to the optic
//!    centre) is within `tolerance` of its grid cell's front range: `depth_tolerance ×`
//!    the footprint in metres at that range (the cloud's noise and relief), plus
//!    `slope_tolerance × tan θ ×` (half the footprint plus the cell size), θ the smaller
//!    of the point's and the front's tilt to the ray ([`tilt`]): a surface seen obliquely
//!    changes range across a cell and must not hide itself. A visible point takes the
//!    class of the mask at its exact sub-pixel position, read bilinearly (the class whose
//!    pixels weigh most among the four around it), unless the mask changes value within
//!    `border_erosion_px` of that pixel (edge bleed; off by default, as propagation
//!    weighs points by their distance to the mask's boundary instead,
//!    [`crate::algo::evidence`]).
//!
//! Neither skip changes a result: a block is left out of a grid only when its splat
//! would lower no cell, and out of pass 2 only when none of its points can pass the
//! depth test.
//!
//! The grid cell defaults to the median footprint in pixels, so a point touches about 2×2
//! cells. Each labelled point becomes an [`Observation`] carrying what fusion weighs: the
//! cosine between the normal and the viewing ray, and the resolution in pixels per metre.
//!
//! The passes walk the points in whatever row order [`MappingPoints`] gives:
//! [`crate::algo::propagate`] passes the spatial index's Morton order, so neighbouring rows
//! land on neighbouring pixels, the depth grid and mask stay in cache (in a cloud stored
//! in random order, as the demo's, almost every access would miss) and the culling blocks
//! are small patches of surface.

mod cone;
mod depth;
mod front_bound;
pub mod indexed;
pub mod pixel_map;
mod splat_plan;
pub mod tilt;

use rayon::prelude::*;

use crate::algo::evidence::boundary::BoundaryDistance;
use crate::algo::evidence::{BOUNDARY_PX, BackgroundVotes, Sighting, VoteWeights};
use crate::algo::spatial_index::finite_box;
use crate::model::{Camera, PointCloud};
use crate::util::bitset::BitSet;
use crate::util::packed_normal::NormalColumn;
use cone::ViewCone;
use depth::DepthGrid;
use front_bound::{BlockReach, FrontBound};
use splat_plan::SplatPlan;
use tilt::{TILT_MASK, range_of, tan_code, tan_of};

/// A class mask: one class id per pixel, row-major (0 = unlabeled).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClassMask<'a> {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// `width × height` class ids.
    pub pixels: &'a [u16],
}

impl ClassMask<'_> {
    /// Refuses an empty mask or one whose buffer does not match its size.
    fn check(&self) -> Result<(), MappingError> {
        if self.width == 0
            || self.height == 0
            || self.pixels.len() != self.width as usize * self.height as usize
        {
            return Err(MappingError::MaskSize {
                width: self.width,
                height: self.height,
                len: self.pixels.len(),
            });
        }
        Ok(())
    }
}

/// The distance between neighbouring points that sizes each point's footprint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Spacing<'a> {
    /// One spacing for the whole cloud, m
    /// ([`crate::algo::spatial_index::SpatialIndex::mean_spacing`]).
    Uniform(f32),
    /// One spacing per row of the [`MappingPoints`], m
    /// ([`crate::algo::spatial_index::SpatialIndex::local_spacing_by_slot`]); clouds of
    /// varying density need it, or their sparse parts leak.
    PerPoint(&'a [f32]),
}

/// The points to map, in any row order.
#[derive(Clone, Copy, Debug)]
pub struct MappingPoints<'a> {
    /// Local positions (the cloud's frame), one per row.
    pub positions: &'a [[f32; 3]],
    /// Unit normals per row, for the view angle fusion weighs.
    pub normals: Option<NormalColumn<'a>>,
    /// The cloud index of each row, a permutation of `0..positions.len()`; `None` when
    /// row `i` is point `i`.
    pub ids: Option<&'a [u32]>,
    /// The cloud's origin (world = origin + local).
    pub origin: nalgebra::Vector3<f64>,
    /// The culling blocks' bounds of `positions` ([`CullBounds::of`] these very
    /// positions: only their count is checked), when the caller maps several images of
    /// the same points; `None` finds them per call.
    pub bounds: Option<&'a CullBounds>,
}

/// The bounding box of the finite points of each block of `CULL_BLOCK` (256) consecutive
/// rows: a cloud's are found once and shared by all its images' view-cone culling.
#[derive(Clone, Debug, PartialEq)]
pub struct CullBounds(Vec<([f32; 3], [f32; 3])>);

impl CullBounds {
    /// The blocks' bounds of `positions`.
    pub fn of(positions: &[[f32; 3]]) -> Self {
        Self(positions.par_chunks(CULL_BLOCK).map(finite_box).collect())
    }
}

impl<'a> MappingPoints<'a> {
    /// A cloud's points in cloud order.
    pub fn of_cloud(cloud: &'a PointCloud) -> Self {
        Self {
            positions: &cloud.positions,
            normals: cloud.normals.as_deref().map(NormalColumn::Float),
            ids: None,
            origin: cloud.origin,
            bounds: None,
        }
    }

    /// The cloud index of row `row`.
    fn id(&self, row: usize) -> u32 {
        self.ids.map_or(row as u32, |ids| ids[row])
    }
}

/// How to map one image.
#[derive(Clone, Debug, PartialEq)]
pub struct MappingParams<'a> {
    /// Point spacing that sizes the footprints.
    pub spacing: Spacing<'a>,
    /// Footprint side as a multiple of the spacing (≥ 1 keeps a surface gap-free; random
    /// sampling leaves holes up to about twice the mean spacing).
    pub splat_scale: f32,
    /// Depth tolerance at normal incidence, in footprints (the cloud's noise and relief).
    pub depth_tolerance: f32,
    /// Depth tolerance added on surfaces seen at θ, in multiples of `tan θ ×` (half the
    /// footprint plus the cell size): how far in front a splat over the cell may lie on the
    /// same surface ([`tilt`]).
    pub slope_tolerance: f32,
    /// Depth-grid cell in pixels; `None` uses the median point footprint.
    pub grid_cell_px: Option<u32>,
    /// Points whose mask pixel has a different value within this many pixels stay
    /// unlabeled (0 = off).
    pub border_erosion_px: u32,
}

impl Default for MappingParams<'_> {
    fn default() -> Self {
        Self {
            spacing: Spacing::Uniform(0.01),
            splat_scale: 2.0,
            depth_tolerance: 1.0,
            slope_tolerance: 1.0,
            grid_cell_px: None,
            border_erosion_px: 0,
        }
    }
}

/// A labelled sighting of one point in one image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    /// Point index in the cloud.
    pub point: u32,
    /// Its row in the mapped points (where its background votes are summed).
    pub row: u32,
    /// Class read from the mask (never 0).
    pub class: u16,
    /// `|normal · ray|`, 1 when the cloud has no normals.
    pub view_cos: f32,
    /// Image resolution on the surface, pixels per unit length (`focal_px / range`).
    pub pixels_per_m: f32,
    /// Pixels from the pixel to the nearest change of mask value, capped
    /// ([`crate::algo::evidence::boundary`]).
    pub boundary_px: u8,
}

/// A complete mask's votes against every class on its unlabeled pixels: where they are
/// summed, how they weigh, and the mask's confidence.
#[derive(Debug)]
pub struct BackgroundInput<'a> {
    /// The sums, one per row of the mapped points.
    pub votes: &'a mut BackgroundVotes,
    /// How a vote weighs.
    pub weights: VoteWeights,
    /// The mask's confidence in [0, 1].
    pub confidence: f32,
}

/// What one image sees and labels.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MappingResult {
    /// The points visible in the image.
    pub visible: BitSet,
    /// Number of visible points.
    pub visible_count: usize,
    /// Visible points on a labelled mask pixel, in row order.
    pub observations: Vec<Observation>,
    /// Depth-grid cell used, pixels.
    pub grid_cell_px: u32,
    /// The depth grids held at once (one per splatting worker), bytes: an image buffer,
    /// reported for memory accounting.
    pub depth_grid_bytes: usize,
}

impl MappingResult {
    /// Whether point `i` is visible.
    pub fn is_visible(&self, i: usize) -> bool {
        self.visible.contains(i)
    }
}

/// Why an image could not be mapped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MappingError {
    /// The mask's pixel buffer does not match its size, or it is empty.
    #[error("mask buffer holds {len} values for a {width}×{height} mask")]
    MaskSize {
        /// Declared columns.
        width: u32,
        /// Declared rows.
        height: u32,
        /// Values present.
        len: usize,
    },
    /// The camera has no pixels.
    #[error("camera image is empty")]
    EmptyCamera,
}

/// Points processed per parallel task.
const CHUNK: usize = 1 << 14;

/// Consecutive rows culled together when their bounding box is outside the view cone
/// (in Morton order such a block is a small patch of surface).
const CULL_BLOCK: usize = 256;

/// Memory the workers' private depth grids may take together.
const SPLAT_GRIDS_BYTES: usize = 256 << 20;

/// Culling blocks per parallel task.
const BLOCKS_PER_CHUNK: usize = CHUNK / CULL_BLOCK;

/// Projects `mask` (taken by `camera`) onto `cloud`, walking it in cloud order; masks of
/// another size than the camera's image are scaled to it.
pub fn map_image(
    cloud: &PointCloud,
    camera: &Camera,
    mask: &ClassMask,
    params: &MappingParams<'_>,
) -> Result<MappingResult, MappingError> {
    map_points(&MappingPoints::of_cloud(cloud), camera, mask, params, None)
}

/// Projects `mask` (taken by `camera`) onto `points` in their row order; the result
/// names points by cloud index. With `background`, the mask is complete: each visible
/// point on an unlabeled pixel adds its vote against every class to the point's row there
/// (see [`crate::algo::evidence`]).
pub fn map_points(
    points: &MappingPoints<'_>,
    camera: &Camera,
    mask: &ClassMask,
    params: &MappingParams<'_>,
    background: Option<BackgroundInput<'_>>,
) -> Result<MappingResult, MappingError> {
    mask.check()?;
    let visibility = ImageVisibility::new(points, camera, params)?;
    let labeller = MaskReader::new(mask, camera, params.border_erosion_px);
    let focal_px = visibility.view.focal_px;
    let (sums, against) = match background {
        Some(b) => (Some(b.votes.sums_mut()), Some((b.weights, b.confidence))),
        None => (None, None),
    };
    let observe = |(visible, observations): &mut (Vec<u32>, Vec<Observation>),
                   background_sum: Option<&mut u16>,
                   seen: VisiblePoint| {
        let point = points.id(seen.row);
        visible.push(point);
        let (class, boundary_px) = labeller.class_at(seen.u, seen.v);
        if class != 0 {
            observations.push(Observation {
                point,
                row: seen.row as u32,
                class,
                view_cos: seen.view_cos,
                pixels_per_m: focal_px / seen.range,
                boundary_px,
            });
        } else if let (Some(sum), Some((weights, confidence))) = (background_sum, against) {
            let weight = weights.weight(&Sighting {
                confidence,
                view_cos: seen.view_cos,
                pixels_per_m: focal_px / seen.range,
                boundary_px,
            });
            BackgroundVotes::add(sum, weight);
        }
    };
    let init = || (Vec::new(), Vec::new());
    let parts = match sums {
        Some(sums) => {
            visibility.par_visit_with(sums, init, |acc, sum, seen| observe(acc, Some(sum), seen))
        }
        None => visibility.par_visit(init, |acc, seen| observe(acc, None, seen)),
    };
    let count = points.positions.len();
    let mut result = MappingResult {
        visible: BitSet::new(count),
        grid_cell_px: visibility.cell_px,
        depth_grid_bytes: visibility.depth_grid_bytes,
        // Sized once: growing by doubling would copy the observations at the mapping's
        // peak.
        observations: Vec::with_capacity(parts.iter().map(|(_, o)| o.len()).sum()),
        ..MappingResult::default()
    };
    for (visible, observations) in parts {
        for i in visible {
            result.visible.insert(i as usize);
        }
        result.observations.extend(observations);
    }
    result.visible_count = result.visible.count();
    Ok(result)
}

/// A point that passes one image's depth test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VisiblePoint {
    /// Its row in the [`MappingPoints`].
    pub row: usize,
    /// Its pixel (top-left corner of the image at (0, 0)).
    pub u: f32,
    /// Its pixel row coordinate.
    pub v: f32,
    /// Its distance from the optic centre, local units.
    pub range: f32,
    /// `|cos θ|` between its normal and the viewing ray (1 without normals).
    pub view_cos: f32,
}

/// One image's depth test over a set of points: the splatted depth grid (pass 1) and what
/// pass 2 needs to find the visible points. Mapping, the app's pixel ↔ point map and
/// the hover overlay all see through it, so they agree on what a photo sees.
pub struct ImageVisibility<'p> {
    points: &'p MappingPoints<'p>,
    view: LocalView,
    grid: DepthGrid,
    reaches: Vec<BlockReach>,
    params: MappingParams<'p>,
    cell_m_per_m: f32,
    /// Depth-grid cell used, pixels.
    pub cell_px: u32,
    /// The depth grids held at once while splatting, bytes.
    pub depth_grid_bytes: usize,
}

impl<'p> ImageVisibility<'p> {
    /// Splats `points` as `camera` sees them (pass 1).
    pub fn new(
        points: &'p MappingPoints<'p>,
        camera: &Camera,
        params: &MappingParams<'p>,
    ) -> Result<Self, MappingError> {
        if camera.width == 0 || camera.height == 0 {
            return Err(MappingError::EmptyCamera);
        }
        let view = LocalView::new(&points.origin, camera);
        let count = points.positions.len();
        let cell_px = params
            .grid_cell_px
            .unwrap_or_else(|| {
                median_footprint(&view, points.positions, |i| footprint_m(params, i))
            })
            .clamp(1, 64);
        let cone = ViewCone::new(camera, &points.origin);
        let owned_bounds;
        let bounds = match points.bounds {
            Some(bounds) => bounds,
            None => {
                owned_bounds = CullBounds::of(points.positions);
                &owned_bounds
            }
        };
        assert_eq!(
            bounds.0.len(),
            count.div_ceil(CULL_BLOCK),
            "bounds of these points"
        );
        let cell_m_per_m = cell_px as f32 / view.focal_px;

        // Each worker splats into a grid of its own (no atomics, no shared cache lines)
        // the blocks of one strip of the image, nearest first (`SplatPlan`), and leaves
        // out a block whose splat would lower no cell of its grid; the grids are merged by
        // `min`, which does not care about order. No more workers than chunks, and fewer
        // than threads when the grids would be big (one-pixel cells on a large photo are
        // 80 MB each): a call takes up to SPLAT_GRIDS_BYTES of grids. Each projected
        // block's reach is noted for pass 2.
        let grid_bytes = DepthGrid::bytes_for(camera.width, camera.height, cell_px);
        let workers = rayon::current_num_threads()
            .min(SPLAT_GRIDS_BYTES / grid_bytes)
            .min(count.div_ceil(CHUNK))
            .max(1);
        let plan = SplatPlan::new(&view, &cone, &bounds.0, workers);
        let splat_strip = |strip: &Vec<usize>| {
            let mut grid = DepthGrid::new(camera.width, camera.height, cell_px);
            let mut reaches = Vec::with_capacity(strip.len());
            let mut out = [[0.0f32; 3]; CULL_BLOCK];
            let mut footprint_px = [0.0f32; CULL_BLOCK];
            let mut tilt = [0u32; CULL_BLOCK];
            for &block in strip {
                let base = block * CULL_BLOCK;
                let positions = &points.positions[base..(base + CULL_BLOCK).min(count)];
                let out = &mut out[..positions.len()];
                view.projector.project_local_f32_into(positions, out);
                let footprint_px = &mut footprint_px[..out.len()];
                let tilt = &mut tilt[..out.len()];
                for (j, &[_, _, range]) in out.iter().enumerate() {
                    footprint_px[j] = view.focal_px * footprint_m(params, base + j) / range;
                    tilt[j] = if range.is_nan() {
                        0
                    } else {
                        tan_code(view.view_cos(points, base + j, range))
                    };
                }
                // A point's own tilt bounds its tolerance: the reach stays an upper bound.
                let reach = BlockReach::of(out, footprint_px, |j, range| {
                    tolerance_m(params, cell_m_per_m, base + j, range, tan_of(tilt[j]))
                });
                if !reach.splat_changes_nothing(&grid) {
                    grid.splat(out, footprint_px, tilt);
                }
                reaches.push((block, reach));
            }
            (grid, reaches)
        };
        let shares: Vec<(DepthGrid, Vec<(usize, BlockReach)>)> =
            plan.strips.par_iter().map(splat_strip).collect();
        let mut reaches = vec![BlockReach::EMPTY; bounds.0.len()];
        let mut grid = None;
        for (other, share) in shares {
            for (block, reach) in share {
                reaches[block] = reach;
            }
            match &mut grid {
                None => grid = Some(other),
                Some(grid) => grid.merge_min(&other),
            }
        }
        let mut grid = grid.expect("at least one worker");
        grid.close();
        Ok(Self {
            points,
            view,
            grid,
            reaches,
            params: params.clone(),
            cell_m_per_m,
            cell_px,
            depth_grid_bytes: grid_bytes * plan.strips.len(),
        })
    }

    /// Visits every visible point (pass 2) in parallel: each task folds the points of
    /// one chunk of rows, in row order, into an accumulator from `init`; the accumulators
    /// come back in row order. Blocks with no point in the image or all behind the front
    /// (`front_bound`) are not projected again.
    pub fn par_visit<T: Send>(
        &self,
        init: impl Fn() -> T + Sync,
        visit: impl Fn(&mut T, VisiblePoint) + Sync,
    ) -> Vec<T> {
        let mut none = vec![(); self.points.positions.len()];
        self.par_visit_with(&mut none, init, |acc, _, p| visit(acc, p))
    }

    /// [`Self::par_visit`] that also hands `visit` the entry of `per_row` (one per row of
    /// the points) for the visible point's row, to write without sharing.
    pub fn par_visit_with<T: Send, O: Send>(
        &self,
        per_row: &mut [O],
        init: impl Fn() -> T + Sync,
        visit: impl Fn(&mut T, &mut O, VisiblePoint) + Sync,
    ) -> Vec<T> {
        assert_eq!(
            per_row.len(),
            self.points.positions.len(),
            "one entry per row"
        );
        let front_bound = FrontBound::of(&self.grid);
        self.points
            .positions
            .par_chunks(CHUNK)
            .zip(per_row.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(chunk, (positions, per_row))| {
                let mut acc = init();
                let mut out = [[0.0f32; 3]; CULL_BLOCK];
                for (block, positions) in positions.chunks(CULL_BLOCK).enumerate() {
                    let out = &mut out[..positions.len()];
                    let reach = &self.reaches[chunk * BLOCKS_PER_CHUNK + block];
                    if reach.is_empty() || front_bound.hides(reach) {
                        continue;
                    }
                    self.view.projector.project_local_f32_into(positions, out);
                    let base = chunk * CHUNK + block * CULL_BLOCK;
                    for (j, &[u, v, range]) in out.iter().enumerate() {
                        if range.is_nan() {
                            continue;
                        }
                        let row = base + j;
                        let front = self.grid.front_bits(u, v);
                        let view_cos = self.view.view_cos(self.points, row, range);
                        let own = tan_code(view_cos);
                        let tan = tan_of(own.min(front & TILT_MASK));
                        let reach = range_of(front)
                            + tolerance_m(&self.params, self.cell_m_per_m, row, range, tan);
                        // A NaN front is a cell no splat reached.
                        if reach.is_nan() || range > reach {
                            continue;
                        }
                        let seen = VisiblePoint {
                            row,
                            u,
                            v,
                            range,
                            view_cos,
                        };
                        visit(&mut acc, &mut per_row[row - chunk * CHUNK], seen);
                    }
                }
                acc
            })
            .collect()
    }
}

/// The footprint side of row `row`, local units.
fn footprint_m(params: &MappingParams, row: usize) -> f32 {
    let spacing = match params.spacing {
        Spacing::Uniform(s) => s,
        Spacing::PerPoint(s) => s.get(row).copied().unwrap_or(0.0),
    };
    params.splat_scale.max(0.0) * spacing.max(0.0)
}

/// The depth tolerance of row `row` at `range` on a surface seen at `tan θ`:
/// `depth_tolerance × footprint + slope_tolerance × tan θ × (footprint / 2 + cell)`, the
/// cell's size taken at that range.
fn tolerance_m(params: &MappingParams, cell_m_per_m: f32, row: usize, range: f32, tan: f32) -> f32 {
    let footprint = footprint_m(params, row);
    let cell_m = cell_m_per_m * range;
    params.depth_tolerance * footprint + params.slope_tolerance * tan * (0.5 * footprint + cell_m)
}

/// The camera moved into the cloud's local frame.
struct LocalView {
    projector: crate::model::camera::Projector,
    center: [f32; 3],
    focal_px: f32,
}

impl LocalView {
    fn new(origin: &nalgebra::Vector3<f64>, camera: &Camera) -> Self {
        let center = camera.camera_from_world.center_in_world() - origin;
        Self {
            projector: camera.projector().with_origin(origin),
            center: [center.x as f32, center.y as f32, center.z as f32],
            focal_px: camera.focal_px() as f32,
        }
    }

    /// Pixel and range of a local point inside the image.
    #[inline]
    fn project(&self, p: [f32; 3]) -> Option<[f32; 3]> {
        self.projector.project_local_f32(p)
    }

    /// `|n · ray|` for row `row` at `range`, 1 without (valid) normals.
    fn view_cos(&self, points: &MappingPoints, row: usize, range: f32) -> f32 {
        let Some(n) = points.normals.and_then(|n| n.get(row)) else {
            return 1.0;
        };
        let p = points.positions[row];
        let dot: f32 = (0..3).map(|a| n[a] * (p[a] - self.center[a])).sum();
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() * range;
        if len > 0.0 {
            (dot / len).abs().min(1.0)
        } else {
            1.0
        }
    }
}

/// The median footprint in pixels over an evenly strided sample of visible points.
fn median_footprint(
    view: &LocalView,
    positions: &[[f32; 3]],
    footprint_m: impl Fn(usize) -> f32,
) -> u32 {
    let stride = (positions.len() / 4096).max(1);
    let mut sizes: Vec<f32> = positions
        .iter()
        .enumerate()
        .step_by(stride)
        .filter_map(|(i, p)| Some((i, view.project(*p)?)))
        .map(|(i, [_, _, range])| view.focal_px * footprint_m(i) / range)
        .filter(|s| s.is_finite())
        .collect();
    if sizes.is_empty() {
        return 1;
    }
    let mid = sizes.len() / 2;
    let (_, median, _) = sizes.select_nth_unstable_by(mid, f32::total_cmp);
    median.round().clamp(1.0, 64.0) as u32
}

/// Reads classes from a mask, with optional border erosion.
struct MaskReader<'a> {
    mask: &'a ClassMask<'a>,
    scale: [f32; 2],
    boundary: BoundaryDistance,
    erosion_px: u32,
}

impl<'a> MaskReader<'a> {
    fn new(mask: &'a ClassMask<'a>, camera: &Camera, erosion_px: u32) -> Self {
        Self {
            mask,
            scale: [
                mask.width as f32 / camera.width as f32,
                mask.height as f32 / camera.height as f32,
            ],
            boundary: BoundaryDistance::of(
                mask.width,
                mask.height,
                mask.pixels,
                erosion_px.clamp(u32::from(BOUNDARY_PX), 64) as u8,
            ),
            erosion_px,
        }
    }

    /// The class at image position `(u, v)` and the pixel's distance from the nearest
    /// change of mask value. Where the four mask pixels around `(u, v)` disagree (a class
    /// boundary passes within a pixel), the class with the largest bilinear weight at
    /// `(u, v)` wins, ties going to the pixel `(u, v)` lies in: the boundary is placed
    /// between pixel centres, not on pixel edges. With erosion, classes closer than
    /// `erosion_px` to a change of value read as 0.
    fn class_at(&self, u: f32, v: f32) -> (u16, u8) {
        let (w, h) = (self.mask.width as i32, self.mask.height as i32);
        let (mu, mv) = (u * self.scale[0], v * self.scale[1]);
        let x = (mu as i32).clamp(0, w - 1);
        let y = (mv as i32).clamp(0, h - 1);
        let class = self.bilinear_class(mu, mv, x, y);
        let distance = self.boundary.at(x as usize, y as usize);
        let boundary_px = distance.min(BOUNDARY_PX);
        if class != 0 && u32::from(distance) < self.erosion_px {
            return (0, boundary_px);
        }
        (class, boundary_px)
    }

    /// The class of largest bilinear weight at mask position `(mu, mv)`, whose pixel is
    /// `(x, y)` (see [`Self::class_at`]).
    #[inline]
    fn bilinear_class(&self, mu: f32, mv: f32, x: i32, y: i32) -> u16 {
        let (w, h) = (self.mask.width as i32, self.mask.height as i32);
        let at =
            |x: i32, y: i32| self.mask.pixels[(y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize];
        let own = at(x, y);
        // The pixel centres around (mu, mv): (x0 + ½, y0 + ½) … (x0 + 1½, y0 + 1½).
        let (gx, gy) = (mu - 0.5, mv - 0.5);
        let (x0, y0) = (gx.floor() as i32, gy.floor() as i32);
        let corners = [
            at(x0, y0),
            at(x0 + 1, y0),
            at(x0, y0 + 1),
            at(x0 + 1, y0 + 1),
        ];
        if corners.iter().all(|&c| c == own) {
            return own;
        }
        let (fx, fy) = (gx - x0 as f32, gy - y0 as f32);
        let weights = [
            (1.0 - fx) * (1.0 - fy),
            fx * (1.0 - fy),
            (1.0 - fx) * fy,
            fx * fy,
        ];
        let weight_of = |class: u16| -> f32 {
            corners
                .iter()
                .zip(weights)
                .filter(|(c, _)| **c == class)
                .map(|(_, w)| w)
                .sum()
        };
        let mut best = (own, weight_of(own));
        for &c in &corners {
            let weight = weight_of(c);
            if weight > best.1 {
                best = (c, weight);
            }
        }
        best.0
    }
}

#[cfg(test)]
mod tests;
