//! Writing structured E57 scans (the scan demo's stations): Cartesian points in the
//! scanner frame with the scan's pose, 8-bit colour, intensity and the row/column grid,
//! through the `e57` crate's writer. The file is written beside its target and renamed
//! into place once finalized.

use std::path::Path;

use e57::{
    ColorLimits, E57Writer, IntensityLimits, Quaternion, Record, RecordDataType, RecordName,
    RecordValue, Transform, Translation,
};

use super::FormatError;

/// One scanner set-up to write.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct E57Scan {
    /// The scan's name.
    pub name: String,
    /// `x_world = R · x_scanner + t` as a unit quaternion `[w, x, y, z]`.
    pub rotation_wxyz: [f64; 4],
    /// `t`, metres.
    pub translation: [f64; 3],
    /// Grid rows (the row index of every point is below it).
    pub rows: u32,
    /// Grid columns.
    pub columns: u32,
    /// The returns, in the scanner frame.
    pub points: Vec<E57Point>,
}

/// One return of a structured scan.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct E57Point {
    /// Scanner-frame position, metres.
    pub xyz: [f64; 3],
    /// sRGB colour.
    pub rgb: [u8; 3],
    /// Intensity in [0, 1].
    pub intensity: f32,
    /// Grid row.
    pub row: u32,
    /// Grid column.
    pub column: u32,
}

/// Writes `scans` as one E57 file at `path`.
pub fn write_e57(path: &Path, scans: &[E57Scan]) -> Result<(), FormatError> {
    let temp = path.with_extension("e57.tmp");
    let result = write_to(&temp, path, scans);
    match result {
        Ok(()) => std::fs::rename(&temp, path).map_err(|e| FormatError::io(path, &e)),
        Err(e) => {
            let _ = std::fs::remove_file(&temp);
            Err(e)
        }
    }
}

fn write_to(temp: &Path, path: &Path, scans: &[E57Scan]) -> Result<(), FormatError> {
    let bad = |e: e57::Error| FormatError::file(path, format!("cannot write E57: {e}"));
    let guid = |what: &str| format!("ashlar-{}-{what}", file_stem(path));
    let mut writer = E57Writer::from_file(temp, &guid("file")).map_err(bad)?;
    for (k, scan) in scans.iter().enumerate() {
        let integer = |max: i64| RecordDataType::Integer { min: 0, max };
        let coordinate = RecordDataType::Double {
            min: None,
            max: None,
        };
        let prototype = vec![
            record(RecordName::CartesianX, coordinate.clone()),
            record(RecordName::CartesianY, coordinate.clone()),
            record(RecordName::CartesianZ, coordinate),
            record(RecordName::ColorRed, integer(255)),
            record(RecordName::ColorGreen, integer(255)),
            record(RecordName::ColorBlue, integer(255)),
            record(
                RecordName::Intensity,
                RecordDataType::Single {
                    min: Some(0.0),
                    max: Some(1.0),
                },
            ),
            record(
                RecordName::RowIndex,
                integer(i64::from(scan.rows.max(1)) - 1),
            ),
            record(
                RecordName::ColumnIndex,
                integer(i64::from(scan.columns.max(1)) - 1),
            ),
        ];
        let mut pc = writer
            .add_pointcloud(&guid(&format!("scan{k}")), prototype)
            .map_err(bad)?;
        pc.set_name(Some(scan.name.clone()));
        let [w, x, y, z] = scan.rotation_wxyz;
        let [tx, ty, tz] = scan.translation;
        pc.set_transform(Some(Transform {
            rotation: Quaternion { w, x, y, z },
            translation: Translation {
                x: tx,
                y: ty,
                z: tz,
            },
        }));
        let colour = |v: i64| Some(RecordValue::Integer(v));
        pc.set_color_limits(Some(ColorLimits {
            red_min: colour(0),
            red_max: colour(255),
            green_min: colour(0),
            green_max: colour(255),
            blue_min: colour(0),
            blue_max: colour(255),
        }));
        pc.set_intensity_limits(Some(IntensityLimits {
            intensity_min: Some(RecordValue::Single(0.0)),
            intensity_max: Some(RecordValue::Single(1.0)),
        }));
        for p in &scan.points {
            let [r, g, b] = p.rgb.map(|c| RecordValue::Integer(i64::from(c)));
            pc.add_point(vec![
                RecordValue::Double(p.xyz[0]),
                RecordValue::Double(p.xyz[1]),
                RecordValue::Double(p.xyz[2]),
                r,
                g,
                b,
                RecordValue::Single(p.intensity.clamp(0.0, 1.0)),
                RecordValue::Integer(i64::from(p.row)),
                RecordValue::Integer(i64::from(p.column)),
            ])
            .map_err(bad)?;
        }
        pc.finalize().map_err(bad)?;
    }
    writer.finalize().map_err(bad)
}

fn record(name: RecordName, data_type: RecordDataType) -> Record {
    Record { name, data_type }
}

fn file_stem(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| "scan".into(), |s| s.to_string_lossy().into_owned())
}
