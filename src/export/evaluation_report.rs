//! The evaluation report (`ashlar evaluate … --report F.html`): one self-contained HTML
//! file with the numbers of the comparison, a picture of its confusion matrix (cells shaded
//! by the share of their row) and bars per class — IoU, precision and recall for clouds and
//! masks; true against predicted volume reduction per object for damage tables. Pictures
//! are inline SVG; no scripts, no external styles or fonts.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use super::html::{escape, hex, page_start};
use crate::algo::damage::grades::{Grade, UNGRADED_COLOR};
use crate::algo::evaluation::damage::{DamageEvaluation, ErrorStats};
use crate::algo::evaluation::glass::GlassEvaluation;
use crate::algo::evaluation::{ClassFigures, Evaluation, class_name};
use crate::io::{FormatError, write_atomically};
use crate::model::LabelSet;

/// Side of a confusion-matrix cell, pixels.
const CELL: usize = 64;
/// Width of a bar at value 1, pixels.
const BAR: f64 = 420.0;

/// Writes the report of `evaluation` to `path` atomically (see the module docs).
pub fn write_evaluation_report(
    path: &Path,
    title: &str,
    evaluation: &Evaluation,
    labels: &LabelSet,
) -> Result<(), FormatError> {
    let html = evaluation_report_html(title, evaluation, labels);
    write_atomically(path, |w| w.write_all(html.as_bytes()))
}

/// The report as HTML text.
pub fn evaluation_report_html(title: &str, evaluation: &Evaluation, labels: &LabelSet) -> String {
    let mut h = page_start(&format!("Evaluation — {title}"));
    match evaluation {
        Evaluation::Clouds(e) => {
            let mut summary = vec![
                ("points compared", e.points.to_string()),
                ("paired by", e.paired_by.to_owned()),
                (
                    "prediction points without a truth point",
                    e.unpaired.to_string(),
                ),
            ];
            if let Some(o) = &e.objects {
                summary.push((
                    "objects (true / predicted)",
                    format!("{} / {}", o.true_objects, o.predicted_objects),
                ));
                summary.push(("object precision at IoU 0.5", format!("{:.3}", o.precision)));
                summary.push(("object recall at IoU 0.5", format!("{:.3}", o.recall)));
            }
            summary_table(&mut h, &summary, &e.figures);
            class_sections(&mut h, &e.figures, labels, "points");
        }
        Evaluation::Masks(e) => {
            let mut summary = vec![
                ("photos compared", e.images.to_string()),
                ("pixels compared", e.pixels.to_string()),
            ];
            if !e.missing_in_prediction.is_empty() {
                summary.push((
                    "photos without a prediction (not counted)",
                    e.missing_in_prediction.join(", "),
                ));
            }
            if !e.missing_in_truth.is_empty() {
                summary.push((
                    "photos without a truth (not counted)",
                    e.missing_in_truth.join(", "),
                ));
            }
            if let Some(i) = &e.instances {
                summary.push((
                    "instances (true / predicted)",
                    format!("{} / {}", i.true_instances, i.predicted_instances),
                ));
                summary.push((
                    "instance precision / recall at IoU 0.5",
                    format!("{:.3} / {:.3}", i.precision, i.recall),
                ));
                summary.push(("instance AP at IoU 0.5", format!("{:.3}", i.ap)));
            }
            summary_table(&mut h, &summary, &e.figures);
            class_sections(&mut h, &e.figures, labels, "pixels");
        }
        Evaluation::Damage(e) => damage_sections(&mut h, e),
        Evaluation::Glass(e) => glass_sections(&mut h, e),
    }
    h.push_str("</body>\n</html>\n");
    h
}

fn summary_table(h: &mut String, rows: &[(&str, String)], figures: &ClassFigures) {
    let mut all = vec![
        ("mean IoU", format!("{:.3}", figures.miou)),
        (
            "overall accuracy",
            format!("{:.3}", figures.overall_accuracy),
        ),
    ];
    all.extend(rows.iter().cloned());
    summary_rows(h, &all);
    h.push_str("</table>\n");
}

/// The summary heading and the rows of its table (left open for the caller to close).
fn summary_rows(h: &mut String, rows: &[(&str, String)]) {
    h.push_str("<h2>Summary</h2>\n<table id=\"summary\">\n");
    for (name, value) in rows {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td>{}</td></tr>",
            escape(name),
            escape(value)
        );
    }
}

/// The colour of class `id` in `labels` (unlisted classes: grey).
fn class_color(labels: &LabelSet, id: u16) -> [u8; 3] {
    labels.get(id).map_or([150, 150, 150], |c| c.color)
}

fn class_sections(h: &mut String, figures: &ClassFigures, labels: &LabelSet, unit: &str) {
    h.push_str("<h2>Per class</h2>\n");
    let rows: Vec<BarRow> = figures
        .classes
        .iter()
        .map(|c| {
            let color = class_color(labels, c.id);
            BarRow {
                label: c.name.clone(),
                bars: vec![
                    ("IoU", c.iou, color),
                    ("precision", c.precision, lighten(color, 0.35)),
                    ("recall", c.recall, lighten(color, 0.7)),
                ],
            }
        })
        .collect();
    h.push_str(&bars_svg("class-bars", &rows, |v| format!("{v:.3}")));
    let _ = writeln!(
        h,
        "<table id=\"classes\">\n<tr><th class=\"l\">class</th><th>IoU</th><th>precision</th><th>recall</th><th>support ({unit})</th></tr>"
    );
    for c in &figures.classes {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\"><span class=\"sw\" style=\"background:{}\"></span>{}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td><td>{}</td></tr>",
            hex(class_color(labels, c.id)),
            escape(&c.name),
            c.iou,
            c.precision,
            c.recall,
            c.support
        );
    }
    let _ = writeln!(
        h,
        "<tr><th class=\"l\">mean</th><th>{:.3}</th><th></th><th></th><th></th></tr>\n</table>",
        figures.miou
    );
    h.push_str("<h2>Confusion matrix</h2>\n<p>Rows: truth; columns: prediction; each cell shaded by its share of the row.</p>\n");
    let names: Vec<String> = figures
        .confusion_classes
        .iter()
        .map(|&id| class_name(labels, id))
        .collect();
    h.push_str(&confusion_svg(&names, &names, &figures.confusion));
}

fn damage_sections(h: &mut String, e: &DamageEvaluation) {
    let stat = |s: &Option<crate::algo::evaluation::damage::ErrorStats>, digits: usize| {
        s.as_ref().map_or_else(
            || "—".to_owned(),
            |s| {
                format!(
                    "mean {:.digits$}, max {:.digits$} ({} objects)",
                    s.mean, s.max, s.objects
                )
            },
        )
    };
    let o = &e.objects;
    let m = &e.missing;
    let rows = [
        ("grade accuracy", format!("{:.3}", e.grade.accuracy)),
        (
            "objects (true / predicted / matched)",
            format!(
                "{} / {} / {}",
                o.true_objects, o.predicted_objects, o.matched
            ),
        ),
        ("match distance", format!("{:.3}", e.match_distance)),
        (
            "volume-reduction error (percentage points)",
            stat(&e.volume_reduction_error, 2),
        ),
        (
            "localization error of present objects",
            stat(&e.localization_error, 3),
        ),
        (
            "missing objects (true / predicted / found)",
            format!("{} / {} / {}", m.true_missing, m.predicted_missing, m.found),
        ),
        (
            "localization error of missing objects found",
            stat(&m.localization_error, 3),
        ),
    ];
    summary_rows(h, &rows);
    h.push_str("</table>\n<h2>Grade confusion</h2>\n<p>Rows: truth; columns: prediction; <i>no_object</i>: nothing matched.</p>\n");
    let labels: Vec<String> = e.grade.labels.iter().map(|l| (*l).to_owned()).collect();
    let counts: Vec<Vec<usize>> = e.grade.confusion.iter().map(|r| r.to_vec()).collect();
    h.push_str(&confusion_svg(&labels, &labels, &counts));
    h.push_str("<h2>Volume reduction per object</h2>\n<p>Upper bar: truth; lower bar: prediction; each coloured by its grade.</p>\n");
    let grade_color = |name: &str| {
        Grade::ALL
            .into_iter()
            .find(|g| g.as_str() == name)
            .map_or(UNGRADED_COLOR, Grade::color)
    };
    let bar_rows: Vec<BarRow> = e
        .pairs
        .iter()
        .filter(|p| p.true_reduction_pct.is_some() || p.predicted_reduction_pct.is_some())
        .map(|p| BarRow {
            label: format!("object {}", p.true_id),
            bars: vec![
                (
                    "true",
                    p.true_reduction_pct.unwrap_or(0.0) / 100.0,
                    grade_color(p.true_grade),
                ),
                (
                    "predicted",
                    p.predicted_reduction_pct.unwrap_or(0.0) / 100.0,
                    lighten(grade_color(p.predicted_grade), 0.35),
                ),
            ],
        })
        .collect();
    h.push_str(&bars_svg("reduction-bars", &bar_rows, |v| {
        format!("{:.1} %", 100.0 * v)
    }));
    h.push_str(
        "<h2>Objects</h2>\n<table id=\"pairs\">\n<tr><th>true id</th><th>predicted id</th><th>distance</th>\
         <th class=\"l\">true grade</th><th class=\"l\">predicted grade</th><th>true reduction %</th><th>predicted reduction %</th></tr>\n",
    );
    let opt =
        |v: Option<f64>, digits: usize| v.map_or_else(String::new, |v| format!("{v:.digits$}"));
    for p in &e.pairs {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"l\"><span class=\"sw\" style=\"background:{}\"></span>{}</td>\
             <td class=\"l\"><span class=\"sw\" style=\"background:{}\"></span>{}</td><td>{}</td><td>{}</td></tr>",
            p.true_id,
            p.predicted_id.map_or_else(String::new, |i| i.to_string()),
            opt(p.distance, 3),
            hex(grade_color(p.true_grade)),
            p.true_grade,
            hex(grade_color(p.predicted_grade)),
            p.predicted_grade,
            opt(p.true_reduction_pct, 1),
            opt(p.predicted_reduction_pct, 1),
        );
    }
    h.push_str("</table>\n");
    if !e.unmatched_predictions.is_empty() {
        let ids: Vec<String> = e.unmatched_predictions.iter().map(u32::to_string).collect();
        let _ = writeln!(
            h,
            "<p>Predicted objects matching no true one: {}</p>",
            ids.join(", ")
        );
    }
}

/// Seed 001's three errors, then each pane's area, true against predicted.
fn glass_sections(h: &mut String, e: &GlassEvaluation) {
    let stat = |s: &Option<ErrorStats>, digits: usize, unit: &str| {
        s.as_ref().map_or_else(
            || "—".to_owned(),
            |s| {
                format!(
                    "mean {:.digits$}{unit}, max {:.digits$}{unit}",
                    s.mean, s.max
                )
            },
        )
    };
    let rows = [
        (
            "panes (true / predicted / found)",
            format!("{} / {} / {}", e.true_panes, e.predicted_panes, e.found),
        ),
        ("match distance", format!("{:.3}", e.match_distance)),
        ("localization error", stat(&e.localization_m, 3, "")),
        ("angle error", stat(&e.angle_deg, 2, "°")),
        ("area error", stat(&e.area_error_m2, 3, " m²")),
        (
            "area error (share of the true area)",
            stat(&e.area_error_pct, 1, " %"),
        ),
    ];
    summary_rows(h, &rows);
    h.push_str("</table>\n<h2>Pane areas</h2>\n<p>Upper bar: truth; lower bar: prediction (m², scaled to the largest; none for a pane not found).</p>\n");
    let largest = e
        .panes
        .iter()
        .flat_map(|p| [p.true_area_m2, p.predicted_area_m2.unwrap_or(0.0)])
        .fold(f64::MIN_POSITIVE, f64::max);
    let bar_rows: Vec<BarRow> = e
        .panes
        .iter()
        .map(|p| {
            // A pane not found has no predicted bar (not a bar of zero area).
            let mut bars = vec![("truth", p.true_area_m2 / largest, [70, 150, 200])];
            bars.extend(
                p.predicted_area_m2
                    .map(|a| ("predicted", a / largest, [150, 200, 230])),
            );
            BarRow {
                label: format!("pane {}", p.truth_id),
                bars,
            }
        })
        .collect();
    h.push_str(&bars_svg("area-bars", &bar_rows, |v| {
        format!("{:.3} m²", v * largest)
    }));
    h.push_str(
        "<h2>Panes</h2>\n<table id=\"pairs\">\n<tr><th>true id</th><th>predicted id</th>\
         <th>localization</th><th>angle °</th><th>true area m²</th><th>predicted area m²</th></tr>\n",
    );
    let opt =
        |v: Option<f64>, digits: usize| v.map_or_else(String::new, |v| format!("{v:.digits$}"));
    for p in &e.panes {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td><td>{}</td></tr>",
            p.truth_id,
            p.predicted_id.map_or_else(String::new, |i| i.to_string()),
            opt(p.localization_m, 3),
            opt(p.angle_deg, 2),
            p.true_area_m2,
            opt(p.predicted_area_m2, 3),
        );
    }
    h.push_str("</table>\n");
}

/// One labelled group of bars: `(name, value in [0, 1], colour)`.
struct BarRow {
    label: String,
    bars: Vec<(&'static str, f64, [u8; 3])>,
}

/// Horizontal grouped bars: per row its label, then one bar per value, each with its value
/// written by `value_text`.
fn bars_svg(id: &str, rows: &[BarRow], value_text: impl Fn(f64) -> String) -> String {
    let label_width = 12.0
        + 7.5
            * rows
                .iter()
                .map(|r| r.label.chars().count())
                .max()
                .unwrap_or(4) as f64;
    let series = rows.first().map_or(0, |r| r.bars.len());
    let series_width = 12.0
        + 7.5
            * rows
                .first()
                .map_or(0, |r| r.bars.iter().map(|b| b.0.len()).max().unwrap_or(0))
                as f64;
    let bar_height = 14.0;
    let group = bar_height * series as f64 + 10.0;
    let width = label_width + series_width + BAR + 80.0;
    let height = group * rows.len() as f64 + 10.0;
    let mut s = format!(
        "<svg id=\"{id}\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" font-size=\"12\">\n"
    );
    for (r, row) in rows.iter().enumerate() {
        let top = 5.0 + group * r as f64;
        let _ = writeln!(
            s,
            "<text x=\"6\" y=\"{:.1}\">{}</text>",
            top + group / 2.0,
            escape(&row.label)
        );
        for (k, &(name, value, shade)) in row.bars.iter().enumerate() {
            let y = top + bar_height * k as f64;
            let length = BAR * value.clamp(0.0, 1.0);
            let text = value_text(value);
            let _ = writeln!(
                s,
                "<text x=\"{:.1}\" y=\"{:.1}\" fill=\"#555\">{name}</text>\
                 <rect class=\"bar\" x=\"{:.1}\" y=\"{:.1}\" width=\"{length:.1}\" height=\"{:.1}\" fill=\"{}\" stroke=\"#444\" stroke-width=\"0.5\"/>\
                 <text x=\"{:.1}\" y=\"{:.1}\">{text}</text>",
                label_width,
                y + bar_height - 3.0,
                label_width + series_width,
                y + 1.0,
                bar_height - 2.0,
                hex(shade),
                label_width + series_width + length + 4.0,
                y + bar_height - 3.0,
            );
        }
    }
    s.push_str("</svg>\n");
    s
}

/// `color` moved towards white by `amount` ∈ [0, 1].
fn lighten(color: [u8; 3], amount: f64) -> [u8; 3] {
    let a = amount.clamp(0.0, 1.0);
    color.map(|c| (f64::from(c) + (255.0 - f64::from(c)) * a).round() as u8)
}

/// The confusion matrix as a grid of cells, each shaded by its share of its row (white to
/// dark blue) with its count written in it; row labels on the left, column labels above.
fn confusion_svg(rows: &[String], columns: &[String], counts: &[Vec<usize>]) -> String {
    let longest = rows
        .iter()
        .chain(columns)
        .map(|l| l.chars().count())
        .max()
        .unwrap_or(4) as f64;
    let left = 14.0 + 7.0 * longest;
    let top = 14.0 + 5.0 * longest;
    let width = left + (CELL * columns.len()) as f64 + top;
    let height = top + (CELL * rows.len()) as f64 + 10.0;
    let mut s = format!(
        "<svg id=\"confusion\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" font-size=\"12\">\n"
    );
    for (c, name) in columns.iter().enumerate() {
        let x = left + (CELL * c) as f64 + CELL as f64 / 2.0;
        let _ = writeln!(
            s,
            "<text x=\"{x:.1}\" y=\"{:.1}\" transform=\"rotate(-45 {x:.1} {:.1})\">{}</text>",
            top - 6.0,
            top - 6.0,
            escape(name)
        );
    }
    for (r, name) in rows.iter().enumerate() {
        let y = top + (CELL * r) as f64;
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
            left - 6.0,
            y + CELL as f64 / 2.0 + 4.0,
            escape(name)
        );
        let total: usize = counts.get(r).map_or(0, |row| row.iter().sum());
        for c in 0..columns.len() {
            let n = counts
                .get(r)
                .and_then(|row| row.get(c))
                .copied()
                .unwrap_or(0);
            let share = if total == 0 {
                0.0
            } else {
                n as f64 / total as f64
            };
            let shade = [
                (255.0 - 225.0 * share) as u8,
                (255.0 - 185.0 * share) as u8,
                (255.0 - 95.0 * share) as u8,
            ];
            let ink = if share > 0.55 { "#fff" } else { "#222" };
            let x = left + (CELL * c) as f64;
            let _ = writeln!(
                s,
                "<rect class=\"cell\" x=\"{x:.1}\" y=\"{y:.1}\" width=\"{CELL}\" height=\"{CELL}\" fill=\"{}\" stroke=\"#bbb\"/>\
                 <text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\" font-size=\"11\" fill=\"{ink}\">{n}</text>",
                hex(shade),
                x + CELL as f64 / 2.0,
                y + CELL as f64 / 2.0 + 4.0,
            );
        }
    }
    s.push_str("</svg>\n");
    s
}
