//! Points seen through glass inside an object's mask (seed 001 §3.2.2): a door with a
//! glass panel lets the scanner see the room behind it, so the points its mask collects
//! hold a second, farther depth cluster. The object keeps the nearest cluster that holds
//! a real share of its points; what lies beyond it is removed.

use super::dbscan::dbscan_1d;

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
}
