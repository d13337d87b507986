//! Per-class agreement between predicted and true labels: intersection over union,
//! precision, recall, the confusion matrix, overall accuracy, object (instance) matching
//! and the leak of one set of classes into another. The one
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

/// The confusion matrix of paired class ids: `count(truth, predicted)`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Confusion {
    /// Class ids present in the truth or the prediction, ascending (0 included when seen).
    pub classes: Vec<u16>,
    /// `counts[t][p]`: points of true class `classes[t]` predicted as `classes[p]`.
    pub counts: Vec<Vec<usize>>,
}

impl Confusion {
    /// The matrix of `pred` against `truth` (paired by position).
    pub fn of(pred: &[u16], truth: &[u16]) -> Self {
        let mut seen = [false; 1 << 16];
        for (&p, &t) in pred.iter().zip(truth) {
            seen[usize::from(p)] = true;
            seen[usize::from(t)] = true;
        }
        let classes: Vec<u16> = (0..=u16::MAX).filter(|&c| seen[usize::from(c)]).collect();
        let mut slot = vec![0usize; 1 << 16];
        for (k, &c) in classes.iter().enumerate() {
            slot[usize::from(c)] = k;
        }
        let mut counts = vec![vec![0usize; classes.len()]; classes.len()];
        for (&p, &t) in pred.iter().zip(truth) {
            counts[slot[usize::from(t)]][slot[usize::from(p)]] += 1;
        }
        Self { classes, counts }
    }

    /// Adds `other`'s counts (another image of the same comparison).
    pub fn merge(&mut self, other: &Confusion) {
        let mut classes = self.classes.clone();
        classes.extend(&other.classes);
        classes.sort_unstable();
        classes.dedup();
        let at = |c: u16| {
            classes
                .binary_search(&c)
                .expect("merged classes hold every class")
        };
        let mut counts = vec![vec![0usize; classes.len()]; classes.len()];
        for m in [&*self, other] {
            for (t, row) in m.counts.iter().enumerate() {
                for (p, &n) in row.iter().enumerate() {
                    counts[at(m.classes[t])][at(m.classes[p])] += n;
                }
            }
        }
        *self = Self { classes, counts };
    }

    /// The counts of one class (its row and column of the matrix).
    pub fn class(&self, class: u16) -> ClassCounts {
        let Some(k) = self.classes.iter().position(|&c| c == class) else {
            return ClassCounts::default();
        };
        let row: usize = self.counts[k].iter().sum();
        let column: usize = self.counts.iter().map(|r| r[k]).sum();
        let both = self.counts[k][k];
        ClassCounts {
            both,
            predicted_only: column - both,
            true_only: row - both,
        }
    }

    /// Share of the points whose prediction equals the truth.
    pub fn accuracy(&self) -> f64 {
        let total: usize = self.counts.iter().flatten().sum();
        let right: usize = (0..self.classes.len()).map(|k| self.counts[k][k]).sum();
        ratio(right, total)
    }

    /// The mean IoU over the classes present in either (0, "unlabeled", left out).
    pub fn mean_iou(&self) -> f64 {
        let labelled: Vec<u16> = self.classes.iter().copied().filter(|&c| c != 0).collect();
        if labelled.is_empty() {
            return 0.0;
        }
        labelled.iter().map(|&c| self.class(c).iou()).sum::<f64>() / labelled.len() as f64
    }
}

/// How well predicted objects (instances) match the true ones (seed 000 §4): each true
/// object's best IoU with a predicted one, and precision and recall of the objects at an
/// IoU threshold, each predicted object matching at most one true object.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ObjectScores {
    /// `(true instance id, best IoU with a predicted instance, that instance or 0)`.
    pub objects: Vec<(u32, f64, u32)>,
    /// Predicted instances (ids ≠ 0).
    pub predicted: usize,
    /// Matches at or above the threshold.
    pub matched: usize,
}

impl ObjectScores {
    /// The scores of `pred` against `truth` instance ids (0 = none), matched greedily by
    /// IoU (highest first) at `threshold`.
    pub fn of(pred: &[u32], truth: &[u32], threshold: f64) -> Self {
        use std::collections::HashMap;
        let mut overlap: HashMap<(u32, u32), usize> = HashMap::new();
        let (mut pred_size, mut truth_size) = (HashMap::new(), HashMap::new());
        for (&p, &t) in pred.iter().zip(truth) {
            if p != 0 {
                *pred_size.entry(p).or_insert(0usize) += 1;
            }
            if t != 0 {
                *truth_size.entry(t).or_insert(0usize) += 1;
            }
            if p != 0 && t != 0 {
                *overlap.entry((t, p)).or_insert(0) += 1;
            }
        }
        let iou =
            |(t, p): (u32, u32), both: usize| ratio(both, truth_size[&t] + pred_size[&p] - both);
        let mut pairs: Vec<(f64, u32, u32)> = overlap
            .iter()
            .map(|(&(t, p), &both)| (iou((t, p), both), t, p))
            .collect();
        pairs.sort_by(|a, b| b.0.total_cmp(&a.0).then((a.1, a.2).cmp(&(b.1, b.2))));
        let (mut used_t, mut used_p) = (HashMap::new(), HashMap::new());
        let mut matched = 0;
        for &(value, t, p) in &pairs {
            if value >= threshold && !used_t.contains_key(&t) && !used_p.contains_key(&p) {
                used_t.insert(t, p);
                used_p.insert(p, t);
                matched += 1;
            }
        }
        let mut objects: Vec<(u32, f64, u32)> = truth_size
            .keys()
            .map(|&t| {
                let best = pairs.iter().find(|&&(_, tt, _)| tt == t);
                best.map_or((t, 0.0, 0), |&(v, _, p)| (t, v, p))
            })
            .collect();
        objects.sort_by_key(|o| o.0);
        Self {
            objects,
            predicted: pred_size.len(),
            matched,
        }
    }

    /// Matched predicted objects over all predicted ones.
    pub fn precision(&self) -> f64 {
        ratio(self.matched, self.predicted)
    }

    /// Matched true objects over all true ones.
    pub fn recall(&self) -> f64 {
        ratio(self.matched, self.objects.len())
    }
}

/// `a / b`, 0 when `b` is 0 (every ratio of the metrics and the evaluations).
pub(crate) fn ratio(a: usize, b: usize) -> f64 {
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

    /// Hand-counted: the same pairs as above as a confusion matrix, and instances
    /// truth 5 5 5 6 6 0 0 7 against prediction 8 8 9 9 9 0 0 0.
    #[test]
    fn confusion_and_objects_match_a_hand_computed_case() {
        let truth = [1, 1, 1, 2, 2, 0, 0, 3];
        let pred = [1, 1, 2, 2, 2, 0, 1, 0];
        let m = Confusion::of(&pred, &truth);
        assert_eq!(m.classes, vec![0, 1, 2, 3]);
        assert_eq!(
            m.counts,
            vec![
                vec![1, 1, 0, 0],
                vec![0, 2, 1, 0],
                vec![0, 0, 2, 0],
                vec![1, 0, 0, 0]
            ]
        );
        assert_eq!(m.class(1), ClassCounts::of(&pred, &truth, 1));
        assert_eq!(m.accuracy(), 5.0 / 8.0);
        assert!((m.mean_iou() - (0.5 + 2.0 / 3.0 + 0.0) / 3.0).abs() < 1e-12);

        let scores = ObjectScores::of(&[8, 8, 9, 9, 9, 0, 0, 0], &[5, 5, 5, 6, 6, 0, 0, 7], 0.5);
        let third = 2.0 / 3.0;
        assert_eq!(scores.objects.len(), 3);
        for (got, want) in scores
            .objects
            .iter()
            .zip([(5, third, 8), (6, third, 9), (7, 0.0, 0)])
        {
            assert!(
                got.0 == want.0 && (got.1 - want.1).abs() < 1e-12 && got.2 == want.2,
                "{got:?}"
            );
        }
        assert_eq!((scores.predicted, scores.matched), (2, 2));
        assert_eq!(scores.precision(), 1.0);
        assert!((scores.recall() - third).abs() < 1e-12);
    }
}
