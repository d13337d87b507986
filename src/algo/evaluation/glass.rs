//! Glass tables against their truth (seed 001 §3.3): panes paired by centroid, then per
//! pane the localization error (eq. 7, centroid distance), the angle error (the acute
//! angle between the two pane normals, the third principal components of eq. 9) and the
//! surface difference (eq. 8, |Ŝ − S|, also as a share of S).

use nalgebra::Vector3;
use serde::Serialize;

use super::damage::ErrorStats;
use super::matching::{centroid_distance, default_match_distance, match_by_centroid};
use crate::algo::glass::GlassPane;

/// The comparison of two glass tables.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct GlassEvaluation {
    /// `"glass"`.
    pub kind: &'static str,
    /// Panes farther apart than this were not paired (metres).
    pub match_distance: f64,
    /// Panes in the truth.
    pub true_panes: usize,
    /// Panes in the prediction.
    pub predicted_panes: usize,
    /// True panes paired with a prediction.
    pub found: usize,
    /// Localization error of the paired panes, metres.
    pub localization_m: Option<ErrorStats>,
    /// Angle error of the paired panes, degrees.
    pub angle_deg: Option<ErrorStats>,
    /// |Ŝ − S| of the paired panes, m².
    pub area_error_m2: Option<ErrorStats>,
    /// |Ŝ − S| / S of the paired panes, per cent.
    pub area_error_pct: Option<ErrorStats>,
    /// Every true pane and what the prediction made of it.
    pub panes: Vec<PanePair>,
}

/// One true pane and its predicted partner.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PanePair {
    /// The true pane's id.
    pub truth_id: u32,
    /// The paired prediction's id (`None`: not found).
    pub predicted_id: Option<u32>,
    /// Centroid distance, metres.
    pub localization_m: Option<f64>,
    /// Angle between the normals, degrees.
    pub angle_deg: Option<f64>,
    /// True area, m².
    pub true_area_m2: f64,
    /// Predicted area, m².
    pub predicted_area_m2: Option<f64>,
}

/// The acute angle between two normals, degrees.
pub fn normal_angle_deg(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let (a, b) = (Vector3::from(*a), Vector3::from(*b));
    let cos = (a.dot(&b) / (a.norm() * b.norm())).abs().min(1.0);
    cos.acos().to_degrees()
}

/// Compares `prediction` with `truth`; `match_distance` defaults to half the median
/// spacing of the true panes.
pub fn evaluate_glass(
    prediction: &[GlassPane],
    truth: &[GlassPane],
    match_distance: Option<f64>,
) -> GlassEvaluation {
    let centroids = |panes: &[GlassPane]| panes.iter().map(|p| p.centroid).collect::<Vec<_>>();
    let match_distance =
        match_distance.unwrap_or_else(|| default_match_distance(&centroids(truth)));
    let matches = match_by_centroid(&centroids(truth), &centroids(prediction), match_distance);
    let panes: Vec<PanePair> = truth
        .iter()
        .zip(&matches)
        .map(|(t, m)| {
            let p = m.map(|(k, _)| &prediction[k]);
            PanePair {
                truth_id: t.object_id,
                predicted_id: p.map(|p| p.object_id),
                localization_m: p.map(|p| centroid_distance(&p.centroid, &t.centroid)),
                angle_deg: p.map(|p| normal_angle_deg(&p.normal, &t.normal)),
                true_area_m2: t.area_m2,
                predicted_area_m2: p.map(|p| p.area_m2),
            }
        })
        .collect();
    let paired: Vec<&PanePair> = panes.iter().filter(|p| p.predicted_id.is_some()).collect();
    let stats = |f: &dyn Fn(&PanePair) -> f64| {
        ErrorStats::of(&paired.iter().map(|p| f(p)).collect::<Vec<_>>())
    };
    let area_error = |p: &PanePair| (p.predicted_area_m2.unwrap_or(0.0) - p.true_area_m2).abs();
    GlassEvaluation {
        kind: "glass",
        match_distance,
        true_panes: truth.len(),
        predicted_panes: prediction.len(),
        found: paired.len(),
        localization_m: stats(&|p| p.localization_m.unwrap_or(0.0)),
        angle_deg: stats(&|p| p.angle_deg.unwrap_or(0.0)),
        area_error_m2: stats(&area_error),
        area_error_pct: stats(&|p| 100.0 * area_error(p) / p.true_area_m2.max(f64::MIN_POSITIVE)),
        panes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pane(id: u32, centroid: [f64; 3], normal: [f64; 3], area: f64) -> GlassPane {
        GlassPane {
            object_id: id,
            centroid,
            normal,
            area_m2: area,
            width_m: 1.0,
            height_m: area,
            points: 100,
        }
    }

    #[test]
    fn errors_are_worked_by_hand() {
        // Truth: two panes 4 m apart. Prediction: the first 0.05 m off with its normal
        // turned 3° (and flipped: the sign of a normal does not count) and 10 % too large;
        // the second not found; a stray pane far away.
        let truth = [
            pane(1, [1.0, 0.0, 1.5], [0.0, 1.0, 0.0], 1.5),
            pane(2, [5.0, 0.0, 1.5], [0.0, 1.0, 0.0], 2.0),
        ];
        let turned = 3f64.to_radians();
        let prediction = [
            pane(
                7,
                [1.03, -0.04, 1.5],
                [turned.sin(), -turned.cos(), 0.0],
                1.65,
            ),
            pane(8, [20.0, 0.0, 1.5], [0.0, 1.0, 0.0], 2.0),
        ];
        let e = evaluate_glass(&prediction, &truth, None);
        assert_eq!(e.match_distance, 2.0, "half the 4 m spacing");
        assert_eq!((e.true_panes, e.predicted_panes, e.found), (2, 2, 1));
        assert_eq!(e.panes[0].predicted_id, Some(7));
        assert_eq!(e.panes[1].predicted_id, None);
        assert!((e.localization_m.as_ref().unwrap().max - 0.05).abs() < 1e-12);
        assert!((e.angle_deg.as_ref().unwrap().mean - 3.0).abs() < 1e-9);
        assert!((e.area_error_m2.as_ref().unwrap().mean - 0.15).abs() < 1e-12);
        assert!((e.area_error_pct.as_ref().unwrap().mean - 10.0).abs() < 1e-9);
    }
}
