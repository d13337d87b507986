//! Two annotated clouds: per class IoU, precision, recall and support, the mean IoU over
//! the classes present in either, overall accuracy, the confusion matrix, and, when both
//! carry instances, each true object's best IoU with the objects' precision and recall at
//! IoU 0.5 (seed 000 §4). Points pair by order when the clouds hold the same points in the
//! same order, else by position within a tolerance.

use nalgebra::Vector3;
use serde::Serialize;

use super::{ClassFigures, OBJECT_IOU, ObjectSummary};
use crate::algo::metrics::{Confusion, ObjectScores};
use crate::algo::point_matching::match_by_position;
use crate::model::{LabelSet, PointCloud};

/// Share of the prediction's points that must find a truth point when pairing by position.
const MIN_PAIRED: f64 = 0.99;

/// The cloud comparison, as the JSON holds it.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct CloudEvaluation {
    /// `"clouds"`.
    pub kind: &'static str,
    /// Points compared.
    pub points: usize,
    /// How points were paired: `"order"` or `"position"`.
    pub paired_by: &'static str,
    /// Prediction points with no truth point within the tolerance (position pairing).
    pub unpaired: usize,
    /// The per-class figures over the paired points.
    #[serde(flatten)]
    pub figures: ClassFigures,
    /// Object scores, when both clouds carry instance ids.
    pub objects: Option<ObjectSummary>,
}

/// Why two clouds cannot be compared.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error(
    "the clouds hold {prediction} and {truth} points and only {paired} prediction points have \
     a truth point within {tolerance} m: not the same points (raise the tolerance if they are)"
)]
pub struct NotTheSamePoints {
    /// Prediction points.
    pub prediction: usize,
    /// Truth points.
    pub truth: usize,
    /// Prediction points with a truth point within the tolerance.
    pub paired: usize,
    /// The tolerance used, scene units.
    pub tolerance: f64,
}

/// Compares two annotated clouds (see the module docs); `tolerance` is how far apart two
/// points may be and still be the same point.
pub fn evaluate_clouds(
    prediction: &PointCloud,
    truth: &PointCloud,
    labels: &LabelSet,
    tolerance: f64,
) -> Result<CloudEvaluation, NotTheSamePoints> {
    let world = |c: &PointCloud| -> Vec<Vector3<f64>> {
        (0..c.len()).map(|i| c.world_position(i)).collect()
    };
    let same_order = prediction.len() == truth.len()
        && (0..prediction.len())
            .all(|i| (prediction.world_position(i) - truth.world_position(i)).norm() <= tolerance);
    let (pairs, paired_by): (Vec<(usize, usize)>, _) = if same_order {
        ((0..prediction.len()).map(|i| (i, i)).collect(), "order")
    } else {
        let matched = match_by_position(&world(prediction), &world(truth), tolerance);
        let pairs: Vec<(usize, usize)> = matched
            .iter()
            .enumerate()
            .filter_map(|(i, m)| m.map(|t| (i, t)))
            .collect();
        if (pairs.len() as f64) < MIN_PAIRED * prediction.len() as f64 || pairs.is_empty() {
            return Err(NotTheSamePoints {
                prediction: prediction.len(),
                truth: truth.len(),
                paired: pairs.len(),
                tolerance,
            });
        }
        (pairs, "position")
    };
    let pick_class = |c: &PointCloud, k: usize| c.labels.class.get(k).copied().unwrap_or(0);
    let pred_class: Vec<u16> = pairs
        .iter()
        .map(|&(p, _)| pick_class(prediction, p))
        .collect();
    let true_class: Vec<u16> = pairs.iter().map(|&(_, t)| pick_class(truth, t)).collect();
    let confusion = Confusion::of(&pred_class, &true_class);
    let has_instances = |c: &PointCloud| c.labels.instance.iter().any(|&i| i != 0);
    let objects = (has_instances(prediction) && has_instances(truth)).then(|| {
        let pick = |c: &PointCloud, k: usize| c.labels.instance.get(k).copied().unwrap_or(0);
        let pred: Vec<u32> = pairs.iter().map(|&(p, _)| pick(prediction, p)).collect();
        let tru: Vec<u32> = pairs.iter().map(|&(_, t)| pick(truth, t)).collect();
        ObjectSummary::of(&ObjectScores::of(&pred, &tru, OBJECT_IOU))
    });
    Ok(CloudEvaluation {
        kind: "clouds",
        points: pairs.len(),
        paired_by,
        unpaired: prediction.len() - pairs.len(),
        figures: ClassFigures::of(confusion, labels),
        objects,
    })
}
