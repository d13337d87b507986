//! Glass tables (SPEC §6): one row per glass pane, written by `ashlar glass`, by the scan
//! demo's truth, and read back by `ashlar evaluate`.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use super::csv::{data_records, split_csv_line};
use super::{FormatError, write_atomically};
use crate::algo::glass::GlassPane;

/// The CSV header (SPEC §6, in this order).
pub const GLASS_HEADER: &str = "object_id,centroid_x,centroid_y,centroid_z,normal_x,normal_y,normal_z,area_m2,width_m,height_m,points";

/// The table as CSV text.
pub fn glass_csv(rows: &[GlassPane]) -> String {
    let mut out = String::from(GLASS_HEADER);
    out.push('\n');
    for r in rows {
        let [cx, cy, cz] = r.centroid;
        let [nx, ny, nz] = r.normal;
        let _ = writeln!(
            out,
            "{},{cx:.6},{cy:.6},{cz:.6},{nx:.6},{ny:.6},{nz:.6},{:.6},{:.6},{:.6},{}",
            r.object_id, r.area_m2, r.width_m, r.height_m, r.points
        );
    }
    out
}

/// Writes the table atomically.
pub fn write_glass_csv(path: &Path, rows: &[GlassPane]) -> Result<(), FormatError> {
    let text = glass_csv(rows);
    write_atomically(path, |w| w.write_all(text.as_bytes()))
}

/// Whether a CSV's first line is the glass header.
pub fn is_glass_header(header: &str) -> bool {
    split_csv_line(header.trim_start_matches('\u{feff}')).is_ok_and(|fields| {
        let names: Vec<&str> = GLASS_HEADER.split(',').collect();
        fields.len() == names.len() && fields.iter().zip(&names).all(|(f, n)| f.trim() == *n)
    })
}

/// Reads a glass table; every error names the line and the column.
pub fn read_glass_csv(path: &Path) -> Result<Vec<GlassPane>, FormatError> {
    let text = std::fs::read_to_string(path).map_err(|e| FormatError::io(path, &e))?;
    let header = text.lines().next().unwrap_or("");
    if !is_glass_header(header) {
        return Err(FormatError::line(
            path,
            1,
            format!("not a glass table: the header must be {GLASS_HEADER} (SPEC §6)"),
        ));
    }
    let names: Vec<&str> = GLASS_HEADER.split(',').collect();
    let mut rows = Vec::new();
    for record in data_records(path, &text) {
        let (number, fields) = record?;
        if fields.len() != names.len() {
            return Err(FormatError::line(
                path,
                number,
                format!("{} fields, the header has {}", fields.len(), names.len()),
            ));
        }
        let bad = |k: usize, what: &str| {
            FormatError::line(
                path,
                number,
                format!("column {}: `{}` is not {what}", names[k], fields[k]),
            )
        };
        let number_at = |k: usize| {
            fields[k]
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(k, "a number"))
        };
        let count_at = |k: usize| {
            fields[k]
                .trim()
                .parse::<usize>()
                .map_err(|_| bad(k, "a count"))
        };
        rows.push(GlassPane {
            object_id: fields[0]
                .trim()
                .parse()
                .map_err(|_| bad(0, "an object id"))?,
            centroid: [number_at(1)?, number_at(2)?, number_at(3)?],
            normal: [number_at(4)?, number_at(5)?, number_at(6)?],
            area_m2: number_at(7)?,
            width_m: number_at(8)?,
            height_m: number_at(9)?,
            points: count_at(10)?,
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::scratch;

    #[test]
    fn a_table_round_trips_and_a_bad_value_names_its_line_and_column() {
        let dir = scratch::dir("glass_table");
        let path = dir.join("glass.csv");
        let rows = vec![GlassPane {
            object_id: 3,
            centroid: [1.5, -0.15, 1.7],
            normal: [0.0, 1.0, 0.0],
            area_m2: 1.68,
            width_m: 1.2,
            height_m: 1.4,
            points: 812,
        }];
        write_glass_csv(&path, &rows).unwrap();
        assert_eq!(read_glass_csv(&path).unwrap(), rows);
        let text = glass_csv(&rows).replace("1.680000", "wide");
        std::fs::write(&path, text).unwrap();
        let e = read_glass_csv(&path).unwrap_err().to_string();
        assert!(
            e.contains("glass.csv:2:") && e.contains("area_m2") && e.contains("wide"),
            "{e}"
        );
        std::fs::write(&path, "object_id,shape\n").unwrap();
        assert!(
            read_glass_csv(&path)
                .unwrap_err()
                .to_string()
                .contains("not a glass table")
        );
    }
}
