//! Damage tables: the SPEC §8 CSV and a JSON document ([`DamageReport`]), both written
//! atomically, and the CSV read back ([`read_damage_csv`]) for `ashlar evaluate`.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use super::csv::{csv_field, data_records, split_csv_line};
use super::{FormatError, write_atomically};
use crate::algo::damage::grades::Grade;
use crate::algo::damage::{DamageReport, DamageRow, ObjectStatus};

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

/// Whether `header` (a CSV's first line) starts with the SPEC §8 damage columns.
pub fn is_damage_header(header: &str) -> bool {
    split_csv_line(header.trim_start_matches('\u{feff}')).is_ok_and(|fields| {
        let names: Vec<&str> = DAMAGE_CSV_HEADER.split(',').collect();
        fields.len() >= names.len() && fields.iter().zip(&names).all(|(f, n)| f.trim() == *n)
    })
}

/// Reads a damage table: the SPEC §8 columns in their order, then any others (the demo's
/// `gt/objects.csv` adds three), which are ignored. Every error names the line and the
/// column.
pub fn read_damage_csv(path: &Path) -> Result<Vec<DamageRow>, FormatError> {
    let text = std::fs::read_to_string(path).map_err(|e| FormatError::file(path, e.to_string()))?;
    let names: Vec<&str> = DAMAGE_CSV_HEADER.split(',').collect();
    let header = text
        .lines()
        .next()
        .map(|l| l.trim_start_matches('\u{feff}'))
        .unwrap_or("");
    let header_fields = split_csv_line(header).map_err(|e| FormatError::line(path, 1, e))?;
    for (k, name) in names.iter().enumerate() {
        let found = header_fields.get(k).map(|f| f.trim());
        if found != Some(*name) {
            return Err(FormatError::line(
                path,
                1,
                format!(
                    "not a damage table: column {} is {}, the damage columns are {DAMAGE_CSV_HEADER} (SPEC §8)",
                    k + 1,
                    found.map_or_else(|| "missing".to_owned(), |f| format!("`{f}`"))
                ),
            ));
        }
    }
    let mut rows = Vec::new();
    for record in data_records(path, &text) {
        let (number, fields) = record?;
        if fields.len() < names.len() {
            return Err(FormatError::line(
                path,
                number,
                format!(
                    "{} fields, the header has {}",
                    fields.len(),
                    header_fields.len()
                ),
            ));
        }
        let bad = |column: usize, what: &str| {
            FormatError::line(
                path,
                number,
                format!(
                    "column {}: `{}` is not {what}",
                    names[column], fields[column]
                ),
            )
        };
        let number_at = |column: usize| -> Result<Option<f64>, FormatError> {
            let f = fields[column].trim();
            if f.is_empty() {
                return Ok(None);
            }
            f.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .map(Some)
                .ok_or_else(|| bad(column, "a number"))
        };
        let id_at = |column: usize| -> Result<Option<u32>, FormatError> {
            let f = fields[column].trim();
            if f.is_empty() {
                return Ok(None);
            }
            f.parse::<u32>()
                .map(Some)
                .map_err(|_| bad(column, "an object id"))
        };
        let object_id = id_at(0)?.ok_or_else(|| bad(0, "an object id"))?;
        let status = match fields[2].trim() {
            "present" => ObjectStatus::Present,
            "missing" => ObjectStatus::Missing,
            _ => return Err(bad(2, "`present` or `missing`")),
        };
        let mut centroid = [0.0; 3];
        for (k, c) in centroid.iter_mut().enumerate() {
            *c = number_at(3 + k)?.ok_or_else(|| bad(3 + k, "a number"))?;
        }
        let grade = match fields[9].trim() {
            "" => None,
            g => Some(
                Grade::ALL
                    .into_iter()
                    .find(|a| a.as_str() == g)
                    .ok_or_else(|| bad(9, "a grade (none_slight, moderate, severe, destroyed)"))?,
            ),
        };
        rows.push(DamageRow {
            object_id,
            shape: fields[1].clone(),
            status,
            centroid,
            volume_m3: number_at(6)?,
            reference_volume_m3: number_at(7)?,
            volume_reduction_pct: number_at(8)?,
            grade,
            paired_with: id_at(10)?,
            side: None,
        });
    }
    Ok(rows)
}

/// Writes the whole report (rows, statistics, references, notes) as pretty JSON, atomically.
pub fn write_damage_json(path: &Path, report: &DamageReport) -> Result<(), FormatError> {
    write_atomically(path, |w| {
        serde_json::to_writer_pretty(&mut *w, report).map_err(std::io::Error::other)?;
        w.write_all(b"\n")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report() -> DamageReport {
        let row = |id: u32, status, reduction: Option<f64>, grade| DamageRow {
            object_id: id,
            shape: "long bar, north".into(),
            status,
            centroid: [1.25, -2.5, 10.0],
            volume_m3: reduction.map(|r| 0.5 * (1.0 - r / 100.0)),
            reference_volume_m3: reduction.map(|_| 0.5),
            volume_reduction_pct: reduction,
            grade,
            paired_with: (id == 1).then_some(2),
            side: None,
        };
        DamageReport {
            rows: vec![
                row(1, ObjectStatus::Present, Some(42.5), Some(Grade::Moderate)),
                row(2, ObjectStatus::Present, Some(0.0), None),
                row(3, ObjectStatus::Missing, None, Some(Grade::Destroyed)),
            ],
            ..DamageReport::default()
        }
    }

    /// `text` read as the file `name` in a temporary folder of this process.
    fn read_text(name: &str, text: &str) -> Result<Vec<DamageRow>, FormatError> {
        let path = crate::testing::scratch::dir("damage-csv").join(name);
        std::fs::write(&path, text).unwrap();
        let rows = read_damage_csv(&path);
        let _ = std::fs::remove_file(&path);
        rows
    }

    #[test]
    fn a_written_table_reads_back_as_its_rows() {
        let report = report();
        let text = damage_csv(&report);
        assert!(is_damage_header(text.lines().next().unwrap()));
        assert_eq!(read_text("written.csv", &text).unwrap(), report.rows);
        // Extra trailing columns (the demo's objects.csv) are ignored.
        let extended: String = text.lines().map(|l| format!("{l},extra\n")).collect();
        assert_eq!(read_text("extended.csv", &extended).unwrap(), report.rows);
    }

    #[test]
    fn other_columns_and_bad_values_name_the_line_and_column() {
        let err = read_text("other.csv", "id,x,y,z\n1,0,0,0\n").unwrap_err();
        assert_eq!(err.location, crate::io::Location::Line(1));
        assert!(err.reason.contains("column 1 is `id`"), "{}", err.reason);
        assert!(!is_damage_header("id,x,y,z"));
        let good = damage_csv(&report());
        let bad_grade = good.replace("moderate", "medium");
        let err = read_text("grade.csv", &bad_grade).unwrap_err();
        assert_eq!(err.location, crate::io::Location::Line(2));
        assert!(
            err.reason.contains("column grade: `medium`"),
            "{}",
            err.reason
        );
        let bad_number = good.replace("1.2500", "1,2500");
        let err = read_text("number.csv", &bad_number).unwrap_err();
        assert!(err.reason.contains("column"), "{}", err.reason);
    }
}
