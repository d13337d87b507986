//! Damage table writers: the SPEC §8 CSV and a JSON document ([`DamageReport`]), both
//! written atomically.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use super::csv::csv_field;
use super::{FormatError, write_atomically};
use crate::algo::damage::DamageReport;

/// The CSV header (SPEC §8, in this order).
pub const DAMAGE_CSV_HEADER: &str = "object_id,shape,status,centroid_x,centroid_y,centroid_z,volume_m3,reference_volume_m3,volume_reduction_pct,grade,paired_with";

/// The damage table as CSV text (empty fields for missing values and for the grade of an
/// unmatched object; `\n` line ends).
pub fn damage_csv(report: &DamageReport) -> String {
    let mut out = String::with_capacity(128 * (report.rows.len() + 1));
    out.push_str(DAMAGE_CSV_HEADER);
    out.push('\n');
    let opt =
        |v: Option<f64>, digits: usize| v.map_or_else(String::new, |x| format!("{x:.digits$}"));
    for r in &report.rows {
        let _ = writeln!(
            out,
            "{},{},{},{:.4},{:.4},{:.4},{},{},{},{},{}",
            r.object_id,
            csv_field(&r.shape),
            r.status.as_str(),
            r.centroid[0],
            r.centroid[1],
            r.centroid[2],
            opt(r.volume_m3, 6),
            opt(r.reference_volume_m3, 6),
            opt(r.volume_reduction_pct, 2),
            r.grade.map_or("", |g| g.as_str()),
            r.paired_with.map_or_else(String::new, |p| p.to_string()),
        );
    }
    out
}

/// Writes the CSV table to `path` atomically.
pub fn write_damage_csv(path: &Path, report: &DamageReport) -> Result<(), FormatError> {
    let text = damage_csv(report);
    write_atomically(path, |w| w.write_all(text.as_bytes()))
}

/// Writes the whole report (rows, statistics, references, notes) as pretty JSON, atomically.
pub fn write_damage_json(path: &Path, report: &DamageReport) -> Result<(), FormatError> {
    write_atomically(path, |w| {
        serde_json::to_writer_pretty(&mut *w, report).map_err(std::io::Error::other)?;
        w.write_all(b"\n")
    })
}
