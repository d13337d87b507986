//! The tables `ashlar evaluate` prints: what an expert reads first, one aligned line per
//! class (or grade), then the means.

use crate::algo::evaluation::clouds::CloudEvaluation;
use crate::algo::evaluation::damage::{DamageEvaluation, ErrorStats};
use crate::algo::evaluation::glass::GlassEvaluation;
use crate::algo::evaluation::masks::MaskEvaluation;
use crate::algo::evaluation::{ClassFigures, Evaluation};

/// The table of any comparison.
pub fn table(evaluation: &Evaluation) -> String {
    match evaluation {
        Evaluation::Clouds(e) => cloud_table(e),
        Evaluation::Masks(e) => mask_table(e),
        Evaluation::Damage(e) => damage_table(e),
        Evaluation::Glass(e) => glass_table(e),
    }
}

/// One line per class, then the mean and the overall accuracy.
fn class_lines(figures: &ClassFigures) -> String {
    let width = figures
        .classes
        .iter()
        .map(|c| c.name.chars().count())
        .max()
        .unwrap_or(5)
        .max(5);
    let mut out = format!(
        "{:<width$}  {:>6}  {:>9}  {:>6}  {:>9}\n",
        "class", "IoU", "precision", "recall", "support",
    );
    for c in &figures.classes {
        out += &format!(
            "{:<width$}  {:>6.3}  {:>9.3}  {:>6.3}  {:>9}\n",
            c.name, c.iou, c.precision, c.recall, c.support
        );
    }
    out += &format!("{:<width$}  {:>6.3}\n", "mean", figures.miou);
    out += &format!("overall accuracy {:.3}\n", figures.overall_accuracy);
    out
}

fn cloud_table(e: &CloudEvaluation) -> String {
    let mut out = format!(
        "{} points paired by {}{}\n\n",
        e.points,
        e.paired_by,
        if e.unpaired > 0 {
            format!(" ({} prediction points without a truth point)", e.unpaired)
        } else {
            String::new()
        },
    );
    out += &class_lines(&e.figures);
    if let Some(o) = &e.objects {
        out += &format!(
            "objects at IoU {}: precision {:.3}, recall {:.3} ({} true, {} predicted)\n",
            o.iou_threshold, o.precision, o.recall, o.true_objects, o.predicted_objects
        );
    }
    out
}

fn mask_table(e: &MaskEvaluation) -> String {
    let mut out = format!("{} photos, {} pixels\n", e.images, e.pixels);
    for (what, keys) in [
        ("no prediction for", &e.missing_in_prediction),
        ("no truth for", &e.missing_in_truth),
    ] {
        if !keys.is_empty() {
            out += &format!(
                "{what} {} photos (not counted): {}\n",
                keys.len(),
                keys.join(", ")
            );
        }
    }
    out += "\n";
    out += &class_lines(&e.figures);
    if let Some(i) = &e.instances {
        out += &format!(
            "instances at IoU {}: precision {:.3}, recall {:.3}, AP {:.3} ({} true, {} predicted)\n",
            i.iou_threshold, i.precision, i.recall, i.ap, i.true_instances, i.predicted_instances
        );
    }
    out
}

fn errors(what: &str, stats: &Option<ErrorStats>, digits: usize, unit: &str) -> String {
    match stats {
        Some(s) => format!(
            "{what}: mean {:.digits$}, max {:.digits$}{unit} ({} objects)\n",
            s.mean, s.max, s.objects
        ),
        None => format!("{what}: no object to measure\n"),
    }
}

fn damage_table(e: &DamageEvaluation) -> String {
    let o = &e.objects;
    let mut out = format!(
        "{} true objects, {} predicted, {} matched within {:.3} (precision {:.3}, recall {:.3})\n\n",
        o.true_objects, o.predicted_objects, o.matched, e.match_distance, o.precision, o.recall
    );
    let labels = &e.grade.labels;
    let width = labels.iter().map(|l| l.len()).max().unwrap_or(9);
    out += &format!("{:<width$}", "true \\ predicted");
    for l in labels {
        out += &format!("  {l:>width$}");
    }
    out += &format!("  {:>6}\n", "right");
    for (t, row) in e.grade.confusion.iter().enumerate() {
        let total: usize = row.iter().sum();
        if total == 0 {
            continue;
        }
        out += &format!("{:<width$}", labels[t]);
        for n in row {
            out += &format!("  {n:>width$}");
        }
        out += &if t < 4 {
            format!("  {:>6.3}\n", row[t] as f64 / total as f64)
        } else {
            "\n".to_owned()
        };
    }
    out += &format!("grade accuracy {:.3}\n", e.grade.accuracy);
    out += &errors(
        "volume-reduction error",
        &e.volume_reduction_error,
        2,
        " points",
    );
    out += &errors("localization error", &e.localization_error, 3, "");
    let m = &e.missing;
    out += &format!(
        "missing objects: {} true, {} predicted, {} found\n",
        m.true_missing, m.predicted_missing, m.found
    );
    if m.found > 0 {
        out += &errors(
            "missing objects' localization error",
            &m.localization_error,
            3,
            "",
        );
    }
    out
}

/// One line per true pane, then seed 001's three errors.
fn glass_table(e: &GlassEvaluation) -> String {
    let mut out = format!(
        "{} true panes, {} predicted, {} found within {:.3}\n\n",
        e.true_panes, e.predicted_panes, e.found, e.match_distance
    );
    out += &format!(
        "{:>5}  {:>9}  {:>14}  {:>9}  {:>11}  {:>11}\n",
        "pane", "predicted", "localization", "angle °", "area", "predicted"
    );
    let opt = |v: Option<f64>, digits: usize| {
        v.map_or_else(|| "—".to_owned(), |v| format!("{v:.digits$}"))
    };
    for p in &e.panes {
        out += &format!(
            "{:>5}  {:>9}  {:>14}  {:>9}  {:>11.3}  {:>11}\n",
            p.truth_id,
            p.predicted_id
                .map_or_else(|| "—".to_owned(), |id| id.to_string()),
            opt(p.localization_m, 3),
            opt(p.angle_deg, 2),
            p.true_area_m2,
            opt(p.predicted_area_m2, 3),
        );
    }
    out += &errors("localization error", &e.localization_m, 3, "");
    out += &errors("angle error", &e.angle_deg, 2, "°");
    out += &errors("area error", &e.area_error_m2, 3, " m²");
    out += &errors("area error", &e.area_error_pct, 1, " %");
    out
}
