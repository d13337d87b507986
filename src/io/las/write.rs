//! [`PointCloud`] → LAS 1.4 (point format 7 with colours, 6 without), or LAZ when the
//! path ends in `.laz`.

use std::io::{BufWriter, Write};
use std::path::Path;

use las::point::{Classification, Format};
use las::{Builder, Color, Point, Transform, Vector, Vlr};

use super::extra_bytes::{self, ScalarType};
use super::{CLASSIFICATION, CONFIDENCE, INSTANCE, INTENSITY, SCALE_M, SOURCE};
use crate::io::{FormatError, extension, write_atomically};
use crate::model::labels::class_id;
use crate::model::{ExtraProperty, LabelSet, PointCloud, ScalarArray};

/// ASPRS code 12 ("overlap") is reserved in point formats 6–10, which flag overlap instead.
const OVERLAP_CODE: u8 = 12;

/// Writes `cloud` as LAS 1.4 (or LAZ for a `.laz` path) with classification =
/// `asprs_code` of each point's class in `labels` and the labels as extra bytes.
pub fn write_las(path: &Path, cloud: &PointCloud, labels: &LabelSet) -> Result<(), FormatError> {
    let n = cloud.len();
    let fail = |reason: String| FormatError::file(path, reason);
    let codes = classification_codes(cloud, labels).map_err(fail)?;
    check_column_len("instance", cloud.labels.instance.len(), n).map_err(fail)?;
    check_column_len("source", cloud.labels.source.len(), n).map_err(fail)?;
    check_column_len("confidence", cloud.labels.confidence.len(), n).map_err(fail)?;
    if let Some(colors) = &cloud.colors {
        check_column_len("colour", colors.len(), n).map_err(fail)?;
    }
    let limit = f64::from(i32::MAX) * SCALE_M;
    if let Some(p) = cloud.positions.iter().find(|p| {
        p.iter()
            .any(|c| !c.is_finite() || f64::from(c.abs()) >= limit)
    }) {
        return Err(fail(format!(
            "position {p:?} is not finite or more than {limit:.0} m from the origin"
        )));
    }
    let intensity = cloud.extras.iter().find_map(|e| match &e.values {
        ScalarArray::U16(v) if e.name == INTENSITY && v.len() == n => Some(v),
        _ => None,
    });
    let extras: Vec<&ExtraProperty> = cloud
        .extras
        .iter()
        .filter(|e| {
            ![INTENSITY, CLASSIFICATION, INSTANCE, SOURCE, CONFIDENCE].contains(&e.name.as_str())
        })
        .collect();
    for e in &extras {
        check_column_len(&format!("extra property \"{}\"", e.name), e.values.len(), n)
            .map_err(fail)?;
    }

    let mut descriptors = Vec::new();
    descriptors.extend(extra_bytes::descriptor(
        INSTANCE,
        ScalarType::U32,
        "Ashlar instance id",
    ));
    descriptors.extend(extra_bytes::descriptor(
        SOURCE,
        ScalarType::U8,
        "Ashlar label source",
    ));
    descriptors.extend(extra_bytes::descriptor(
        CONFIDENCE,
        ScalarType::F32,
        "Ashlar label confidence",
    ));
    for e in &extras {
        descriptors.extend(extra_bytes::descriptor(
            &e.name,
            ScalarType::of(&e.values),
            "",
        ));
    }
    let extra_len = 4 + 1 + 4 + extras.iter().map(|e| e.values.value_size()).sum::<usize>();

    let mut builder = Builder::from((1, 4));
    builder.point_format =
        Format::new(if cloud.colors.is_some() { 7 } else { 6 }).map_err(|e| fail(e.to_string()))?;
    builder.point_format.extra_bytes = u16::try_from(extra_len).map_err(|_| {
        fail(format!(
            "{extra_len} extra bytes per point exceed the LAS limit"
        ))
    })?;
    builder.point_format.is_compressed = extension(path) == "laz";
    builder.generating_software = format!("Ashlar {}", env!("CARGO_PKG_VERSION"));
    let transform = |offset| Transform {
        scale: SCALE_M,
        offset,
    };
    builder.transforms = Vector {
        x: transform(cloud.origin.x),
        y: transform(cloud.origin.y),
        z: transform(cloud.origin.z),
    };
    builder.vlrs.push(Vlr {
        user_id: extra_bytes::USER_ID.to_owned(),
        record_id: extra_bytes::RECORD_ID,
        description: "Extra Bytes".to_owned(),
        data: descriptors,
    });
    let header = builder.into_header().map_err(|e| fail(e.to_string()))?;

    let point = |i: usize| -> las::Result<Point> {
        let p = cloud.positions[i];
        let mut extra = Vec::with_capacity(extra_len);
        extra.extend_from_slice(&cloud.labels.instance[i].to_le_bytes());
        extra.push(cloud.labels.source[i] as u8);
        extra.extend_from_slice(&cloud.labels.confidence[i].to_le_bytes());
        for e in &extras {
            push_le(&e.values, i, &mut extra);
        }
        Ok(Point {
            x: cloud.origin.x + f64::from(p[0]),
            y: cloud.origin.y + f64::from(p[1]),
            z: cloud.origin.z + f64::from(p[2]),
            intensity: intensity.map_or(0, |v| v[i]),
            return_number: 1,
            number_of_returns: 1,
            classification: Classification::new(codes[i])?,
            gps_time: Some(0.0),
            color: cloud.colors.as_ref().map(|c| {
                let [r, g, b] = c[i].map(|v| u16::from(v) * 257);
                Color::new(r, g, b)
            }),
            extra_bytes: extra,
            ..Point::default()
        })
    };

    write_atomically(path, |out| {
        let file = out.get_ref().try_clone()?;
        // Points go one at a time, which the parallel LAZ compressor only buffers: on 8 M
        // points it wrote in 4.7 s against the serial one's 3.3 s.
        let options = las::WriterOptions::default().with_laz_parallelism(las::LazParallelism::No);
        let mut writer = las::Writer::with_options(BufWriter::new(file), header, options)
            .map_err(std::io::Error::other)?;
        let result = (0..n)
            .try_for_each(|i| writer.write_point(point(i)?))
            .and_then(|()| writer.close());
        if let Err(e) = result {
            // The writer's `Drop` closes it again and panics when that fails too; an
            // aborted write leaks the handle instead (the temp file is removed anyway).
            std::mem::forget(writer);
            return Err(std::io::Error::other(e));
        }
        writer.into_inner().map_err(std::io::Error::other)?.flush()
    })
}

/// The LAS classification of every point. Class 0 keeps a foreign code read from the
/// source file (the `classification` extra) when no class of `labels` claims that code.
fn classification_codes(cloud: &PointCloud, labels: &LabelSet) -> Result<Vec<u8>, String> {
    let n = cloud.len();
    check_column_len("class", cloud.labels.class.len(), n)?;
    let mut by_id = vec![None; usize::from(u16::MAX) + 1];
    let mut claimed = [false; 256];
    for class in labels.classes.iter().rev() {
        by_id[usize::from(class.id)] = Some(class.asprs_code);
        claimed[usize::from(class.asprs_code)] = true;
    }
    let foreign = cloud.extras.iter().find_map(|e| match &e.values {
        ScalarArray::U8(v) if e.name == CLASSIFICATION && v.len() == n => Some(v),
        _ => None,
    });
    (0..n)
        .map(|i| {
            let id = cloud.labels.class[i];
            let code = match (by_id[usize::from(id)], foreign.map(|f| f[i])) {
                (_, Some(raw)) if id == class_id::UNLABELED && !claimed[usize::from(raw)] => raw,
                (Some(code), _) => code,
                (None, _) if id == class_id::UNLABELED => 0,
                (None, _) => return Err(format!("point {i} has class {id}, which the label set does not define")),
            };
            if code == OVERLAP_CODE {
                return Err(format!(
                    "class {id} maps to ASPRS code 12 (overlap), which LAS 1.4 point formats 6-10 reserve"
                ));
            }
            Ok(code)
        })
        .collect()
}

fn check_column_len(what: &str, len: usize, n: usize) -> Result<(), String> {
    if len == n {
        Ok(())
    } else {
        Err(format!("the cloud has {n} points but {len} {what} values"))
    }
}

/// Appends value `i` of `values` in little-endian order.
fn push_le(values: &ScalarArray, i: usize, out: &mut Vec<u8>) {
    match values {
        ScalarArray::I8(v) => out.extend_from_slice(&v[i].to_le_bytes()),
        ScalarArray::U8(v) => out.push(v[i]),
        ScalarArray::I16(v) => out.extend_from_slice(&v[i].to_le_bytes()),
        ScalarArray::U16(v) => out.extend_from_slice(&v[i].to_le_bytes()),
        ScalarArray::I32(v) => out.extend_from_slice(&v[i].to_le_bytes()),
        ScalarArray::U32(v) => out.extend_from_slice(&v[i].to_le_bytes()),
        ScalarArray::F32(v) => out.extend_from_slice(&v[i].to_le_bytes()),
        ScalarArray::F64(v) => out.extend_from_slice(&v[i].to_le_bytes()),
    }
}
