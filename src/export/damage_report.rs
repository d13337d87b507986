//! The inspection report (`ashlar damage … --report F.html`, and from the app's Damage tab):
//! one self-contained HTML file that opens in any browser without a network.
//!
//! It holds, in reading order: the grade statistics (seed 000 Table 4), a plan of the wall
//! (inline SVG: each object's outline seen from above, filled with its grade's colour,
//! missing slots as dashed rings), the object table, a close-up of every damaged object
//! (PNG rendered headless by the caller, inlined as a data URI), the notes and the
//! parameters used. No scripts, no external styles or fonts.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use image::RgbaImage;
use nalgebra::{Vector2, Vector3};

use super::html::{escape, hex, page_start};
use crate::algo::damage::footprint::convex_hull;
use crate::algo::damage::frame::WallFrame;
use crate::algo::damage::geometry::random_subset;
use crate::algo::damage::grades::{Grade, ReferenceSource, grade_color};
use crate::algo::damage::{DamageReport, ObjectGeometry, ObjectStatus, UpSource};
use crate::io::{FormatError, write_atomically};

/// Points per object used for its outline in the plan.
const OUTLINE_SAMPLES: usize = 600;
/// Width of the plan picture, pixels.
const PLAN_WIDTH: f64 = 960.0;

/// The close-ups to put in a report.
#[derive(Clone, Debug)]
pub enum ReportViews {
    /// Rendered pictures, by object id.
    Rendered(Vec<(u32, RgbaImage)>),
    /// Why there are none (e.g. no GPU adapter); printed in the report.
    Unavailable(String),
}

/// Writes the report to `path` atomically (see the module docs).
pub fn write_damage_report(
    path: &Path,
    scene_name: &str,
    report: &DamageReport,
    objects: &[ObjectGeometry],
    views: &ReportViews,
) -> Result<(), FormatError> {
    let html = damage_report_html(scene_name, report, objects, views)
        .map_err(|e| FormatError::file(path, format!("could not encode a picture: {e}")))?;
    write_atomically(path, |w| w.write_all(html.as_bytes()))
}

/// The report as HTML text.
pub fn damage_report_html(
    scene_name: &str,
    report: &DamageReport,
    objects: &[ObjectGeometry],
    views: &ReportViews,
) -> Result<String, image::ImageError> {
    let mut h = String::with_capacity(64 * 1024);
    h.push_str(&page_start(&format!("Damage review — {scene_name}")));
    statistics(&mut h, report);
    plan(&mut h, report, objects);
    table(&mut h, report);
    closeups(&mut h, report, views)?;
    notes_and_parameters(&mut h, report);
    h.push_str("</body>\n</html>\n");
    Ok(h)
}

/// The colour of an optional grade (ungraded: blue-grey).
fn grade_hex(grade: Option<Grade>) -> String {
    hex(grade_color(grade))
}

fn grade_name(grade: Option<Grade>) -> &'static str {
    grade.map_or("ungraded", Grade::as_str)
}

fn statistics(h: &mut String, report: &DamageReport) {
    h.push_str(
        "<h2>Grades</h2>\n<table id=\"grades\">\n<tr><th class=\"l\">grade</th><th>objects</th><th>percent</th></tr>\n",
    );
    for row in &report.statistics.rows {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\"><span class=\"sw\" style=\"background:{}\"></span>{}</td><td>{}</td><td>{:.1} %</td></tr>",
            grade_hex(Some(row.grade)),
            row.grade.as_str(),
            row.count,
            row.percent
        );
    }
    if report.statistics.ungraded > 0 {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\"><span class=\"sw\" style=\"background:{}\"></span>ungraded (unmatched shape)</td><td>{}</td><td></td></tr>",
            grade_hex(None),
            report.statistics.ungraded
        );
    }
    let _ = writeln!(
        h,
        "<tr><th class=\"l\">total</th><th>{}</th><th></th></tr>\n</table>",
        report.statistics.total
    );
}

/// The plan: outlines in the wall frame, `along` to the right, `across` up the page.
fn plan(h: &mut String, report: &DamageReport, objects: &[ObjectGeometry]) {
    let up = Vector3::from(report.up);
    let centroids: Vec<Vector3<f64>> = report
        .rows
        .iter()
        .map(|r| Vector3::from(r.centroid))
        .collect();
    let Some(frame) = WallFrame::from_centroids(&centroids, &up) else {
        return;
    };
    let flat = |p: &Vector3<f64>| {
        let l = frame.local(p);
        Vector2::new(l.x, l.y)
    };
    let outlines: Vec<(u32, Vec<Vector2<f64>>)> = objects
        .iter()
        .map(|o| {
            let pts = random_subset(o.positions(), OUTLINE_SAMPLES);
            (o.id, convex_hull(pts.iter().map(flat).collect()))
        })
        .collect();
    let mut lo = Vector2::repeat(f64::INFINITY);
    let mut hi = Vector2::repeat(f64::NEG_INFINITY);
    for p in outlines
        .iter()
        .flat_map(|o| &o.1)
        .chain(&centroids.iter().map(flat).collect::<Vec<_>>())
    {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let size = hi - lo;
    if size.x.is_nan() || size.x <= 0.0 {
        return;
    }
    let margin = 0.04 * size.x.max(size.y);
    let scale = (PLAN_WIDTH - 40.0) / (size.x + 2.0 * margin);
    let height = ((size.y + 2.0 * margin) * scale + 40.0).max(120.0);
    let to_px = |p: &Vector2<f64>| {
        (
            20.0 + (p.x - lo.x + margin) * scale,
            height - 20.0 - (p.y - lo.y + margin) * scale,
        )
    };
    let typical_radius = {
        let mut r: Vec<f64> = outlines
            .iter()
            .filter(|o| o.1.len() >= 3)
            .map(|o| {
                let c = o.1.iter().sum::<Vector2<f64>>() / o.1.len() as f64;
                o.1.iter().map(|q| (q - c).norm()).fold(0.0, f64::max)
            })
            .collect();
        r.sort_by(f64::total_cmp);
        r.get(r.len() / 2).copied().unwrap_or(0.02 * size.x)
    };
    let _ = writeln!(
        h,
        "<h2>Plan</h2>\n<p>Seen from above, the wall's direction to the right. Objects are \
         filled with their grade's colour; dashed rings mark missing objects.</p>\n\
         <svg id=\"plan\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{PLAN_WIDTH}\" \
         height=\"{height:.0}\" viewBox=\"0 0 {PLAN_WIDTH} {height:.0}\">"
    );
    for row in &report.rows {
        let (x, y) = to_px(&flat(&Vector3::from(row.centroid)));
        match row.status {
            ObjectStatus::Present => {
                let Some((_, hull)) = outlines.iter().find(|o| o.0 == row.object_id) else {
                    continue;
                };
                let points: Vec<String> = hull
                    .iter()
                    .map(|p| {
                        let (x, y) = to_px(p);
                        format!("{x:.1},{y:.1}")
                    })
                    .collect();
                let _ = writeln!(
                    h,
                    "<polygon class=\"object\" data-id=\"{}\" points=\"{}\" fill=\"{}\" stroke=\"#333\" stroke-width=\"1\"><title>object {} — {}</title></polygon>",
                    row.object_id,
                    points.join(" "),
                    grade_hex(row.grade),
                    row.object_id,
                    grade_name(row.grade)
                );
            }
            ObjectStatus::Missing => {
                let _ = writeln!(
                    h,
                    "<circle class=\"missing\" data-id=\"{}\" cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{:.1}\" fill=\"none\" stroke=\"{}\" stroke-width=\"2\" stroke-dasharray=\"5,3\"><title>missing object {}</title></circle>",
                    row.object_id,
                    (typical_radius * scale).max(4.0),
                    grade_hex(Some(Grade::Destroyed)),
                    row.object_id
                );
            }
        }
        let _ = writeln!(
            h,
            "<text x=\"{x:.1}\" y=\"{:.1}\" font-size=\"10\" text-anchor=\"middle\">{}</text>",
            y + 3.0,
            row.object_id
        );
    }
    h.push_str("</svg>\n");
}

fn table(h: &mut String, report: &DamageReport) {
    h.push_str(
        "<h2>Objects</h2>\n<table id=\"objects\">\n<tr><th>id</th><th class=\"l\">shape</th>\
         <th class=\"l\">status</th><th>volume m³</th><th>reference m³</th><th>reduction %</th>\
         <th class=\"l\">grade</th><th>paired with</th></tr>\n",
    );
    let opt =
        |v: Option<f64>, digits: usize| v.map_or_else(String::new, |x| format!("{x:.digits$}"));
    for r in &report.rows {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td class=\"l\"><span class=\"sw\" style=\"background:{}\"></span>{}</td><td>{}</td></tr>",
            r.object_id,
            escape(&r.shape),
            r.status.as_str(),
            opt(r.volume_m3, 4),
            opt(r.reference_volume_m3, 4),
            opt(r.volume_reduction_pct, 1),
            grade_hex(r.grade),
            grade_name(r.grade),
            r.paired_with.map_or_else(String::new, |p| p.to_string())
        );
    }
    h.push_str("</table>\n");
}

fn closeups(
    h: &mut String,
    report: &DamageReport,
    views: &ReportViews,
) -> Result<(), image::ImageError> {
    h.push_str("<h2>Damaged objects</h2>\n");
    match views {
        ReportViews::Unavailable(why) => {
            let _ = writeln!(h, "<p>No close-ups: {}</p>", escape(why));
        }
        ReportViews::Rendered(images) if images.is_empty() => {
            h.push_str("<p>No object is moderately or severely damaged.</p>\n");
        }
        ReportViews::Rendered(images) => {
            for (id, image) in images {
                let mut png = Vec::new();
                image.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
                let row = report.rows.iter().find(|r| r.object_id == *id);
                let caption = row.map_or_else(String::new, |r| {
                    format!(
                        "object {} ({}): {} — {} % of its volume lost",
                        r.object_id,
                        escape(&r.shape),
                        grade_name(r.grade),
                        r.volume_reduction_pct
                            .map_or_else(|| "?".into(), |p| format!("{p:.0}"))
                    )
                });
                let _ = writeln!(
                    h,
                    "<figure class=\"closeup\"><img alt=\"object {id}\" width=\"{}\" height=\"{}\" src=\"data:image/png;base64,{}\"><figcaption>{caption}</figcaption></figure>",
                    image.width(),
                    image.height(),
                    crate::util::base64::encode(&png)
                );
            }
        }
    }
    Ok(())
}

fn notes_and_parameters(h: &mut String, report: &DamageReport) {
    if !report.notes.is_empty() {
        h.push_str("<h2>Notes</h2>\n<ul>\n");
        for note in &report.notes {
            let _ = writeln!(h, "<li>{}</li>", escape(note));
        }
        h.push_str("</ul>\n");
    }
    h.push_str("<h2>Parameters</h2>\n<table id=\"parameters\">\n");
    let mut row = |name: &str, value: String| {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{name}</td><td class=\"l\">{}</td></tr>",
            escape(&value)
        );
    };
    let up = report.up;
    row(
        "up axis",
        format!(
            "{:.3}, {:.3}, {:.3} ({})",
            up[0],
            up[1],
            up[2],
            match report.up_source {
                UpSource::Given => "given".to_owned(),
                UpSource::Detected { score } =>
                    format!("detected from the objects, score {score:.2}"),
                UpSource::Assumed => "assumed: not detectable".to_owned(),
            }
        ),
    );
    if let Some(p) = &report.params {
        row("scene unit", format!("{} m", p.scene_unit_m));
        row(
            "grade thresholds",
            format!(
                "moderate from {} %, severe above {} %",
                p.grades.moderate_from_pct, p.grades.severe_above_pct
            ),
        );
        row(
            "shape classes",
            format!(
                "footprints alike within {:.0} %, at least {} objects per class",
                100.0 * p.shapes.tolerance,
                p.shapes.min_class_size
            ),
        );
        row("pairing overlap", format!("{}", p.symmetry.pair_overlap));
    }
    for r in &report.references {
        let how = match &r.source {
            ReferenceSource::Auto { object_id } => {
                format!("object {object_id}, the median of the class's largest third (automatic)")
            }
            ReferenceSource::Objects(_) => r.source.describe(),
        };
        row(
            &format!("reference of {}", escape(&r.shape)),
            format!("{:.4} m³: {how}", r.volume_m3),
        );
    }
    if let Some(w) = report.wall_width_m {
        row("wall width", format!("{w:.3} (scene units)"));
    }
    h.push_str("</table>\n");
}
