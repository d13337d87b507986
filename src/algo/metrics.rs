//! Per-class agreement between predicted and true labels: intersection over union,
//! precision, recall and the leak of one set of classes into another. The one
//! implementation of these metrics in the crate (`ashlar evaluate`, the accuracy tests and
//! the benchmarks all use it).

/// Counts of one class over paired predictions and truths.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ClassCounts {
    /// Predicted and true.
    pub both: usize,
    /// Predicted, not true.
    pub predicted_only: usize,
    /// True, not predicted.
    pub true_only: usize,
}

impl ClassCounts {
    /// The counts of `class` over `pred` and `truth` (paired by position).
    pub fn of(pred: &[u16], truth: &[u16], class: u16) -> Self {
        let mut counts = Self::default();
        for (&p, &t) in pred.iter().zip(truth) {
            match (p == class, t == class) {
                (true, true) => counts.both += 1,
                (true, false) => counts.predicted_only += 1,
                (false, true) => counts.true_only += 1,
                (false, false) => {}
            }
        }
        counts
    }

    /// Intersection over union (0 when the class is in neither).
    pub fn iou(&self) -> f64 {
        ratio(self.both, self.both + self.predicted_only + self.true_only)
    }

    /// Share of the predictions that are right (0 without predictions).
    pub fn precision(&self) -> f64 {
        ratio(self.both, self.both + self.predicted_only)
    }

    /// Share of the truth that is predicted (0 without truth).
    pub fn recall(&self) -> f64 {
        ratio(self.both, self.both + self.true_only)
    }

    /// Points truly of the class.
    pub fn support(&self) -> usize {
        self.both + self.true_only
    }
}

/// The mean IoU over `classes`.
pub fn mean_iou(pred: &[u16], truth: &[u16], classes: &[u16]) -> f64 {
    if classes.is_empty() {
        return 0.0;
    }
    classes
        .iter()
        .map(|&c| ClassCounts::of(pred, truth, c).iou())
        .sum::<f64>()
        / classes.len() as f64
}

/// The share of the points truly of a class in `from` that are predicted as a class in
/// `into`.
pub fn leak(pred: &[u16], truth: &[u16], from: &[u16], into: &[u16]) -> f64 {
    let (mut total, mut leaked) = (0usize, 0usize);
    for (p, t) in pred.iter().zip(truth) {
        if from.contains(t) {
            total += 1;
            leaked += usize::from(into.contains(p));
        }
    }
    ratio(leaked, total)
}

fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 { 0.0 } else { a as f64 / b as f64 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand-counted: truth 1 1 1 2 2 0 0 3, prediction 1 1 2 2 2 0 1 0.
    #[test]
    fn counts_match_a_hand_computed_case() {
        let truth = [1, 1, 1, 2, 2, 0, 0, 3];
        let pred = [1, 1, 2, 2, 2, 0, 1, 0];
        let one = ClassCounts::of(&pred, &truth, 1);
        assert_eq!((one.both, one.predicted_only, one.true_only), (2, 1, 1));
        assert_eq!(one.iou(), 0.5);
        assert!((one.precision() - 2.0 / 3.0).abs() < 1e-12);
        assert!((one.recall() - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(one.support(), 3);
        let two = ClassCounts::of(&pred, &truth, 2);
        assert!((two.iou() - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(ClassCounts::of(&pred, &truth, 3).iou(), 0.0);
        assert_eq!(
            ClassCounts::of(&pred, &truth, 9).iou(),
            0.0,
            "absent everywhere"
        );
        assert!((mean_iou(&pred, &truth, &[1, 2]) - (0.5 + 2.0 / 3.0) / 2.0).abs() < 1e-12);
        // Truth 1 (three points): one predicted as 2.
        assert!((leak(&pred, &truth, &[1], &[2, 3]) - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(leak(&pred, &truth, &[7], &[2]), 0.0);
    }
}
