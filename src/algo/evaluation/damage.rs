//! Two damage tables (SPEC §8 columns; the truth may be the demo's `gt/objects.csv`):
//! objects matched by centroid, the grade confusion and accuracy, the volume-reduction
//! error, and the missing objects found with their localization error (seed 000 §4,
//! Table 4).
//!
//! Objects match greedily, nearest centroids first, each used once, within the match
//! distance: by default half the median distance from a true object to its nearest true
//! neighbour, so that a prediction can only match the slot it stands in whatever the
//! scene's units. Status does not gate the match: a true merlon predicted missing is a
//! `destroyed` grade where the truth says otherwise.

use serde::Serialize;

use super::matching::match_by_centroid;
use crate::algo::damage::grades::Grade;
use crate::algo::damage::{DamageRow, ObjectStatus};
use crate::algo::metrics::ratio;

/// The grade rows and columns of the confusion matrix, then the "no object" one.
pub const GRADE_LABELS: [&str; 6] = [
    "none_slight",
    "moderate",
    "severe",
    "destroyed",
    "ungraded",
    "no_object",
];
const UNGRADED: usize = 4;
const NO_OBJECT: usize = 5;

/// The damage-table comparison, as the JSON holds it.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct DamageEvaluation {
    /// `"damage"`.
    pub kind: &'static str,
    /// The distance within which two centroids are the same object (scene units).
    pub match_distance: f64,
    /// Objects matched and not.
    pub objects: ObjectMatching,
    /// Grades of the matched objects.
    pub grade: GradeFigures,
    /// |predicted − true| volume reduction, percentage points, over the matched objects
    /// both tables measured (`None`: no such object).
    pub volume_reduction_error: Option<ErrorStats>,
    /// Distance between matched present objects' centroids (scene units).
    pub localization_error: Option<ErrorStats>,
    /// Missing objects (seed 000's destroyed merlons) found.
    pub missing: MissingFigures,
    /// Every true object with what it was matched to, in truth order.
    pub pairs: Vec<ObjectPair>,
    /// Predicted objects that match no true one.
    pub unmatched_predictions: Vec<u32>,
}

/// How many objects each side holds and how many matched.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ObjectMatching {
    /// Rows of the truth.
    pub true_objects: usize,
    /// Rows of the prediction.
    pub predicted_objects: usize,
    /// Pairs within the match distance.
    pub matched: usize,
    /// `matched / predicted_objects`.
    pub precision: f64,
    /// `matched / true_objects`.
    pub recall: f64,
}

/// The grade confusion (seed 000 Table 4's classes).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct GradeFigures {
    /// Share of the true objects matched to a prediction of the same grade (an unmatched
    /// true object counts as wrong; two ungraded objects do not count as right).
    pub accuracy: f64,
    /// The labels of the matrix's rows (truth) and columns (prediction): the four grades,
    /// `ungraded` (an empty grade field), `no_object` (nothing matched).
    pub labels: [&'static str; 6],
    /// `confusion[t][p]`: objects of true grade `labels[t]` predicted as `labels[p]`; the
    /// last column counts true objects nothing matched, the last row predicted objects
    /// that match no true one.
    pub confusion: [[usize; 6]; 6],
}

/// Mean and largest of a set of errors.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ErrorStats {
    /// Objects measured.
    pub objects: usize,
    /// Mean error.
    pub mean: f64,
    /// Largest error.
    pub max: f64,
}

impl ErrorStats {
    pub(super) fn of(errors: &[f64]) -> Option<Self> {
        (!errors.is_empty()).then(|| Self {
            objects: errors.len(),
            mean: errors.iter().sum::<f64>() / errors.len() as f64,
            max: errors.iter().copied().fold(0.0, f64::max),
        })
    }
}

/// Missing objects of the truth and what the prediction made of them.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct MissingFigures {
    /// True objects with status `missing`.
    pub true_missing: usize,
    /// Predicted objects with status `missing`.
    pub predicted_missing: usize,
    /// True missing objects matched to a predicted missing one.
    pub found: usize,
    /// Centroid distance of those found (scene units).
    pub localization_error: Option<ErrorStats>,
}

/// One true object and its match.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ObjectPair {
    /// The truth's object id.
    pub true_id: u32,
    /// The matched prediction's object id.
    pub predicted_id: Option<u32>,
    /// Centroid distance (scene units).
    pub distance: Option<f64>,
    /// The true grade (`ungraded` when empty).
    pub true_grade: &'static str,
    /// The predicted grade (`no_object` when unmatched).
    pub predicted_grade: &'static str,
    /// The true volume reduction, percent.
    pub true_reduction_pct: Option<f64>,
    /// The predicted volume reduction, percent.
    pub predicted_reduction_pct: Option<f64>,
}

fn grade_slot(grade: Option<Grade>) -> usize {
    grade.map_or(UNGRADED, |g| {
        Grade::ALL
            .iter()
            .position(|&a| a == g)
            .expect("every grade is listed")
    })
}

/// Half the median nearest-neighbour distance between the true objects (infinite with
/// fewer than two).
pub fn default_match_distance(truth: &[DamageRow]) -> f64 {
    let centroids: Vec<[f64; 3]> = truth.iter().map(|r| r.centroid).collect();
    super::matching::default_match_distance(&centroids)
}

/// Compares `prediction` with `truth` (see the module docs); `match_distance` defaults to
/// [`default_match_distance`].
pub fn evaluate_damage(
    prediction: &[DamageRow],
    truth: &[DamageRow],
    match_distance: Option<f64>,
) -> DamageEvaluation {
    let match_distance = match_distance.unwrap_or_else(|| default_match_distance(truth));
    let centroids = |rows: &[DamageRow]| rows.iter().map(|r| r.centroid).collect::<Vec<_>>();
    let match_of_truth =
        match_by_centroid(&centroids(truth), &centroids(prediction), match_distance);
    let mut used = vec![false; prediction.len()];
    for (p, _) in match_of_truth.iter().flatten() {
        used[*p] = true;
    }

    let mut confusion = [[0usize; 6]; 6];
    let (mut right, mut reduction_errors, mut localization, mut missing_localization) =
        (0, Vec::new(), Vec::new(), Vec::new());
    let mut pairs = Vec::with_capacity(truth.len());
    for (t, tr) in truth.iter().enumerate() {
        let row = grade_slot(tr.grade);
        let matched = match_of_truth[t].map(|(p, d)| (&prediction[p], d));
        let column = matched.map_or(NO_OBJECT, |(pr, _)| grade_slot(pr.grade));
        confusion[row][column] += 1;
        right += usize::from(row == column && row < UNGRADED);
        if let Some((pr, d)) = matched {
            if let (Some(a), Some(b)) = (pr.volume_reduction_pct, tr.volume_reduction_pct) {
                reduction_errors.push((a - b).abs());
            }
            match (tr.status, pr.status) {
                (ObjectStatus::Present, ObjectStatus::Present) => localization.push(d),
                (ObjectStatus::Missing, ObjectStatus::Missing) => missing_localization.push(d),
                _ => {}
            }
        }
        pairs.push(ObjectPair {
            true_id: tr.object_id,
            predicted_id: matched.map(|(pr, _)| pr.object_id),
            distance: matched.map(|(_, d)| d),
            true_grade: GRADE_LABELS[row],
            predicted_grade: GRADE_LABELS[column],
            true_reduction_pct: tr.volume_reduction_pct,
            predicted_reduction_pct: matched.and_then(|(pr, _)| pr.volume_reduction_pct),
        });
    }
    let unmatched_predictions: Vec<u32> = prediction
        .iter()
        .zip(&used)
        .filter(|&(_, &u)| !u)
        .map(|(r, _)| r.object_id)
        .collect();
    for (r, _) in prediction.iter().zip(&used).filter(|&(_, &u)| !u) {
        confusion[NO_OBJECT][grade_slot(r.grade)] += 1;
    }
    let matched = used.iter().filter(|&&u| u).count();
    let count_missing = |rows: &[DamageRow]| {
        rows.iter()
            .filter(|r| r.status == ObjectStatus::Missing)
            .count()
    };
    DamageEvaluation {
        kind: "damage",
        match_distance,
        objects: ObjectMatching {
            true_objects: truth.len(),
            predicted_objects: prediction.len(),
            matched,
            precision: ratio(matched, prediction.len()),
            recall: ratio(matched, truth.len()),
        },
        grade: GradeFigures {
            accuracy: ratio(right, truth.len()),
            labels: GRADE_LABELS,
            confusion,
        },
        volume_reduction_error: ErrorStats::of(&reduction_errors),
        localization_error: ErrorStats::of(&localization),
        missing: MissingFigures {
            true_missing: count_missing(truth),
            predicted_missing: count_missing(prediction),
            found: missing_localization.len(),
            localization_error: ErrorStats::of(&missing_localization),
        },
        pairs,
        unmatched_predictions,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(id: u32, at: [f64; 3], reduction: Option<f64>, grade: Option<Grade>) -> DamageRow {
        DamageRow {
            object_id: id,
            shape: "convex".into(),
            status: if reduction.is_some() {
                ObjectStatus::Present
            } else {
                ObjectStatus::Missing
            },
            centroid: at,
            volume_m3: reduction.map(|r| 1.0 - r / 100.0),
            reference_volume_m3: reduction.map(|_| 1.0),
            volume_reduction_pct: reduction,
            grade,
            paired_with: None,
            side: None,
        }
    }

    /// A hand-worked case: four true slots 1 m apart (match distance 0.5 m); the
    /// prediction finds slot 1 right (reduction 10 vs 12), grades slot 2 moderate where it
    /// is severe (45 vs 70), places the missing slot 3 0.3 m off, misses slot 4 and adds
    /// an object 5 m away.
    #[test]
    fn a_hand_worked_table_gives_its_written_down_numbers() {
        use Grade::*;
        let truth = [
            row(1, [0.0, 0.0, 0.0], Some(12.0), Some(NoneSlight)),
            row(2, [1.0, 0.0, 0.0], Some(70.0), Some(Severe)),
            row(3, [2.0, 0.0, 0.0], None, Some(Destroyed)),
            row(4, [3.0, 0.0, 0.0], Some(5.0), Some(NoneSlight)),
        ];
        let prediction = [
            row(10, [0.1, 0.0, 0.0], Some(10.0), Some(NoneSlight)),
            row(11, [1.0, 0.2, 0.0], Some(45.0), Some(Moderate)),
            row(12, [2.0, 0.0, 0.3], None, Some(Destroyed)),
            row(13, [8.0, 0.0, 0.0], Some(0.0), Some(NoneSlight)),
        ];
        let e = evaluate_damage(&prediction, &truth, None);
        assert!((e.match_distance - 0.5).abs() < 1e-12);
        assert_eq!(e.objects.matched, 3);
        assert!((e.objects.precision - 0.75).abs() < 1e-12);
        assert!((e.objects.recall - 0.75).abs() < 1e-12);
        // Right: slots 1 and 3 of 4.
        assert!((e.grade.accuracy - 0.5).abs() < 1e-12);
        let c = e.grade.confusion;
        assert_eq!(c[0][0], 1, "none_slight → none_slight");
        assert_eq!(c[2][1], 1, "severe → moderate");
        assert_eq!(c[3][3], 1, "destroyed → destroyed");
        assert_eq!(c[0][NO_OBJECT], 1, "slot 4 not found");
        assert_eq!(c[NO_OBJECT][0], 1, "object 13 matches nothing");
        assert_eq!(c.iter().flatten().sum::<usize>(), 5);
        // |10 − 12| and |45 − 70|.
        let v = e.volume_reduction_error.unwrap();
        assert_eq!(v.objects, 2);
        assert!((v.mean - 13.5).abs() < 1e-12 && (v.max - 25.0).abs() < 1e-12);
        let l = e.localization_error.unwrap();
        assert!((l.mean - 0.15).abs() < 1e-12 && (l.max - 0.2).abs() < 1e-12);
        assert_eq!((e.missing.true_missing, e.missing.found), (1, 1));
        assert!((e.missing.localization_error.unwrap().max - 0.3).abs() < 1e-12);
        assert_eq!(e.unmatched_predictions, vec![13]);
        assert_eq!(e.pairs[3].predicted_grade, "no_object");
    }

    #[test]
    fn an_explicit_match_distance_decides_what_is_the_same_object() {
        let truth = [row(1, [0.0; 3], Some(0.0), Some(Grade::NoneSlight))];
        let prediction = [row(2, [0.0, 0.0, 0.4], Some(0.0), Some(Grade::NoneSlight))];
        assert_eq!(
            evaluate_damage(&prediction, &truth, None).objects.matched,
            1
        );
        let strict = evaluate_damage(&prediction, &truth, Some(0.3));
        assert_eq!(strict.objects.matched, 0);
        assert_eq!(strict.grade.accuracy, 0.0);
    }
}
