//! Points seen through glass inside an object's mask (seed 001 §3.2.2): a door with a
//! glass panel lets the scanner see the room behind it, so the points its mask collects
//! hold a second, farther depth cluster. The object keeps the nearest cluster that holds
//! a real share of its points; what lies beyond it is removed.

use super::dbscan::dbscan_1d;
use crate::algo::projection::Observation;

/// Share of an object's points its own surface holds at least (smaller near clusters are
/// strays in front of it).
const MIN_SHARE: f64 = 0.2;

/// Indices of the points to keep, given their depths from the image's optic centre
/// (`eps_fraction` of the median depth separates depth clusters, as for glass frames).
pub fn keep_own_surface(depths: &[f64], eps_fraction: f64, min_points: usize) -> Vec<usize> {
    if depths.is_empty() {
        return Vec::new();
    }
    let mut sorted = depths.to_vec();
    let mid = sorted.len() / 2;
    let median = *sorted.select_nth_unstable_by(mid, f64::total_cmp).1;
    let clusters = dbscan_1d(depths, eps_fraction * median, min_points);
    let needed = (MIN_SHARE * depths.len() as f64).ceil() as usize;
    let Some(own) = clusters.iter().find(|c| c.len() >= needed) else {
        return (0..depths.len()).collect();
    };
    let limit = own
        .iter()
        .map(|&k| depths[k])
        .fold(f64::NEG_INFINITY, f64::max);
    (0..depths.len()).filter(|&k| depths[k] <= limit).collect()
}

/// The points an image's instance mask puts in an instance although they lie behind its
/// own surface (seen through its glass), from the mask's observations (`class` holds the
/// instance id; depth is `1 / pixels_per_m`, proportional to the range, which is all
/// the relative clustering needs). Sorted.
pub fn see_through_points(
    observations: &[Observation],
    eps_fraction: f64,
    min_points: usize,
) -> Vec<u32> {
    let mut by_instance: std::collections::BTreeMap<u16, Vec<&Observation>> = Default::default();
    for o in observations {
        by_instance.entry(o.class).or_default().push(o);
    }
    let mut through = Vec::new();
    for seen in by_instance.values() {
        let depths: Vec<f64> = seen
            .iter()
            .map(|o| 1.0 / f64::from(o.pixels_per_m.max(f32::MIN_POSITIVE)))
            .collect();
        let mut kept = vec![false; seen.len()];
        for k in keep_own_surface(&depths, eps_fraction, min_points) {
            kept[k] = true;
        }
        through.extend(
            seen.iter()
                .zip(&kept)
                .filter(|(_, k)| !**k)
                .map(|(o, _)| o.point),
        );
    }
    through.sort_unstable();
    through
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_room_behind_a_glass_panel_is_removed_and_a_solid_door_kept_whole() {
        // A door leaf at 3.0–3.3 m and 30 % of its mask's points 2.5 m behind it.
        let leaf: Vec<f64> = (0..70).map(|k| 3.0 + 0.3 * f64::from(k) / 70.0).collect();
        let mut depths = leaf.clone();
        depths.extend((0..30).map(|k| 5.8 + 0.01 * f64::from(k)));
        let kept = keep_own_surface(&depths, 0.02, 5);
        assert_eq!(kept, (0..70).collect::<Vec<_>>());
        assert_eq!(keep_own_surface(&leaf, 0.02, 5).len(), 70);
    }

    #[test]
    fn observations_behind_an_instance_surface_are_named_per_instance() {
        // Instance 1: points 0–69 at 3 m, 70–99 at 5.8 m (behind its glass); instance 2:
        // points 100–149 at 5.8 m only, its own surface. Depth enters as 1 / pixels per m.
        let observe = |point: u32, class: u16, range: f32| Observation {
            point,
            row: point,
            class,
            view_cos: 1.0,
            pixels_per_m: 1000.0 / range,
            boundary_px: 8,
        };
        let mut seen: Vec<Observation> = (0..70)
            .map(|p| observe(p, 1, 3.0 + 0.001 * p as f32))
            .collect();
        seen.extend((70..100).map(|p| observe(p, 1, 5.8 + 0.001 * p as f32)));
        seen.extend((100..150).map(|p| observe(p, 2, 5.8 + 0.001 * p as f32)));
        assert_eq!(
            see_through_points(&seen, 0.02, 5),
            (70..100).collect::<Vec<u32>>()
        );
    }
}
