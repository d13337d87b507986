//! Pairing predicted objects with true ones by centroid, for the tables that list objects
//! (damage, glass): greedy, nearest pair first, each object used once, within a distance.

/// Distance between two centroids.
pub fn centroid_distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

/// Half the median nearest-neighbour distance between the true centroids (infinite with
/// fewer than two): far enough for a fair estimate, too near to take a neighbour's place.
pub fn default_match_distance(truth: &[[f64; 3]]) -> f64 {
    let mut nearest: Vec<f64> = truth
        .iter()
        .enumerate()
        .filter_map(|(i, a)| {
            truth
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, b)| centroid_distance(a, b))
                .min_by(f64::total_cmp)
        })
        .collect();
    if nearest.is_empty() {
        return f64::INFINITY;
    }
    nearest.sort_by(f64::total_cmp);
    0.5 * nearest[nearest.len() / 2]
}

/// For each true centroid, the prediction paired with it and their distance: pairs within
/// `max_distance`, nearest first (ties by truth then prediction order), each used once.
pub fn match_by_centroid(
    truth: &[[f64; 3]],
    prediction: &[[f64; 3]],
    max_distance: f64,
) -> Vec<Option<(usize, f64)>> {
    let mut candidates: Vec<(f64, usize, usize)> = truth
        .iter()
        .enumerate()
        .flat_map(|(t, tc)| {
            prediction
                .iter()
                .enumerate()
                .map(move |(p, pc)| (centroid_distance(tc, pc), t, p))
        })
        .filter(|&(d, _, _)| d <= max_distance)
        .collect();
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))));
    let mut match_of_truth = vec![None; truth.len()];
    let mut used = vec![false; prediction.len()];
    for (d, t, p) in candidates {
        if match_of_truth[t].is_none() && !used[p] {
            match_of_truth[t] = Some((p, d));
            used[p] = true;
        }
    }
    match_of_truth
}
