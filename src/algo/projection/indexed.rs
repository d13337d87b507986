//! Mapping a mask through a pixel ↔ point index (SPEC §6): for an image synthesized from
//! a scan, the points it shows are exactly those that fell in its pixels, so no depth test
//! is needed or wanted; each point reads the mask at the centre of its own pixel and votes
//! as a projected point would (same boundary distance, view angle and resolution weights).

use super::{
    BackgroundInput, ClassMask, LocalView, MappingError, MappingParams, MappingPoints,
    MappingResult, MaskReader, Observation,
};
use crate::algo::evidence::{BackgroundVotes, Sighting};
use crate::model::{Camera, PixelIndex};
use crate::util::bitset::BitSet;

/// [`super::map_points`] for an image with a pixel index. `row_of` gives each cloud point's
/// row in `points` (`None` when rows are cloud order).
pub fn map_points_through_index(
    points: &MappingPoints<'_>,
    row_of: Option<&[u32]>,
    camera: &Camera,
    mask: &ClassMask,
    index: &PixelIndex,
    params: &MappingParams<'_>,
    background: Option<BackgroundInput<'_>>,
) -> Result<MappingResult, MappingError> {
    mask.check()?;
    if camera.width == 0 || camera.height == 0 {
        return Err(MappingError::EmptyCamera);
    }
    let view = LocalView::new(&points.origin, camera);
    let labeller = MaskReader::new(mask, camera, params.border_erosion_px);
    let count = points.positions.len();
    let mut result = MappingResult {
        visible: BitSet::new(count),
        grid_cell_px: 1,
        ..MappingResult::default()
    };
    let (mut sums, against) = match background {
        Some(b) => (Some(b.votes.sums_mut()), Some((b.weights, b.confidence))),
        None => (None, None),
    };
    let width = index.width.max(1);
    for &(point, pixel) in &index.point_pixel {
        let row = row_of.map_or(point as usize, |rows| rows[point as usize] as usize);
        if row >= count {
            continue;
        }
        result.visible.insert(point as usize);
        let p = points.positions[row];
        let range = (0..3)
            .map(|a| (p[a] - view.center[a]).powi(2))
            .sum::<f32>()
            .sqrt();
        let view_cos = view.view_cos(points, row, range);
        let (u, v) = ((pixel % width) as f32 + 0.5, (pixel / width) as f32 + 0.5);
        let (class, boundary_px) = labeller.class_at(u, v);
        let pixels_per_m = view.focal_px / range.max(f32::MIN_POSITIVE);
        if class != 0 {
            result.observations.push(Observation {
                point,
                row: row as u32,
                class,
                view_cos,
                pixels_per_m,
                boundary_px,
            });
        } else if let (Some(sums), Some((weights, confidence))) = (sums.as_deref_mut(), against) {
            let weight = weights.weight(&Sighting {
                confidence,
                view_cos,
                pixels_per_m,
                boundary_px,
            });
            BackgroundVotes::add(&mut sums[row], weight);
        }
    }
    // Fusion walks observations in row order, as `map_points` gives them.
    result.observations.sort_by_key(|o| o.row);
    result.visible_count = result.visible.count();
    Ok(result)
}
