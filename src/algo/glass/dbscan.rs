//! DBSCAN on one dimension (seed 001 clusters the band's points by their depth).
//!
//! In one dimension DBSCAN's ε-neighbourhoods are intervals, so after sorting, a cluster
//! is a maximal run whose neighbouring values are at most ε apart and which holds a core
//! point (one with at least `min_points` values within ε, itself included); values of no
//! cluster are noise.

/// Clusters of `values`, each as the indices of its members, nearest (smallest values)
/// first.
pub fn dbscan_1d(values: &[f64], eps: f64, min_points: usize) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..values.len())
        .filter(|&i| values[i].is_finite())
        .collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let sorted: Vec<f64> = order.iter().map(|&i| values[i]).collect();
    // Neighbour counts within ε by two pointers.
    let mut core = vec![false; sorted.len()];
    let (mut lo, mut hi) = (0, 0);
    for (k, &v) in sorted.iter().enumerate() {
        while sorted[lo] < v - eps {
            lo += 1;
        }
        while hi < sorted.len() && sorted[hi] <= v + eps {
            hi += 1;
        }
        core[k] = hi - lo >= min_points;
    }
    // The nearest core value on each side of every value, for the border test.
    let mut prev_core = vec![None; sorted.len()];
    let mut last = None;
    for k in 0..sorted.len() {
        if core[k] {
            last = Some(k);
        }
        prev_core[k] = last;
    }
    let mut next_core = vec![None; sorted.len()];
    let mut last = None;
    for k in (0..sorted.len()).rev() {
        if core[k] {
            last = Some(k);
        }
        next_core[k] = last;
    }
    let near_core = |k: usize| {
        [prev_core[k], next_core[k]]
            .into_iter()
            .flatten()
            .any(|c| (sorted[c] - sorted[k]).abs() <= eps)
    };
    let mut clusters = Vec::new();
    let mut start = 0;
    while start < sorted.len() {
        let mut end = start + 1;
        while end < sorted.len() && sorted[end] - sorted[end - 1] <= eps {
            end += 1;
        }
        // A border value belongs to the cluster only if a core value is within ε of it.
        let members: Vec<usize> = (start..end)
            .filter(|&k| near_core(k))
            .map(|k| order[k])
            .collect();
        if !members.is_empty() {
            clusters.push(members);
        }
        start = end;
    }
    clusters
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_near_frame_and_the_street_behind_are_two_clusters() {
        // 3.00–3.04 m (frame), one stray value at 5 m, 15.0–15.2 m (through the glass).
        let mut depths: Vec<f64> = (0..5).map(|k| 3.0 + 0.01 * f64::from(k)).collect();
        depths.push(5.0);
        depths.extend((0..5).map(|k| 15.0 + 0.05 * f64::from(k)));
        let clusters = dbscan_1d(&depths, 0.06, 3);
        assert_eq!(clusters, vec![vec![0, 1, 2, 3, 4], vec![6, 7, 8, 9, 10]]);
    }

    #[test]
    fn a_run_without_a_core_point_is_noise() {
        // Spaced exactly ε apart: each value has only itself and one neighbour per side.
        let values = [0.0, 1.0, 2.0, 3.0];
        assert!(dbscan_1d(&values, 1.0, 4).is_empty());
        assert_eq!(dbscan_1d(&values, 1.0, 3), vec![vec![0, 1, 2, 3]]);
    }
}
