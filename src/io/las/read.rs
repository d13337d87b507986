//! LAS/LAZ → [`PointCloud`].

use std::path::Path;

use las::Header;

use super::extra_bytes::{self, ExtraDim, ScalarType};
use super::header_check;
use super::{CLASSIFICATION, CONFIDENCE, INSTANCE, INTENSITY, SOURCE};
use crate::io::FormatError;
use crate::io::ReadListener;
use crate::io::read_listener::{preview_stride, sampled};
use crate::model::cloud::choose_origin;
use crate::model::labels::class_id;
use crate::model::{ExtraProperty, LabelSet, LabelSource, PointCloud, PointLabels, ScalarArray};
use crate::util::quiet_panic::catch_quietly;

/// A corrupt LAZ chunk that does not trip the decoder decodes to garbage, which lands far
/// outside the header's bounds: the decoded points must stay within them, give or take
/// this share of the extent (writers round the bounds) and one scale step.
const BOUNDS_SLACK: f64 = 0.01;

/// Whether the decoded extent `[lo, hi]` fits the header's bounds (when the header has
/// real ones: min < max on every axis).
fn check_bounds(
    path: &Path,
    header: &Header,
    lo: [f64; 3],
    hi: [f64; 3],
) -> Result<(), FormatError> {
    let bounds = header.bounds();
    let (min, max) = (
        [bounds.min.x, bounds.min.y, bounds.min.z],
        [bounds.max.x, bounds.max.y, bounds.max.z],
    );
    let scale = header.transforms();
    let scales = [scale.x.scale, scale.y.scale, scale.z.scale];
    for a in 0..3 {
        let real = min[a] < max[a];
        if !real || lo[a] > hi[a] {
            continue;
        }
        let slack = BOUNDS_SLACK * (max[a] - min[a]) + scales[a].abs();
        if lo[a] < min[a] - slack || hi[a] > max[a] + slack {
            return Err(FormatError::file(
                path,
                format!(
                    "corrupt compressed point data: {} decodes to [{}, {}], outside the header's bounds [{}, {}]",
                    ["x", "y", "z"][a],
                    lo[a],
                    hi[a],
                    min[a],
                    max[a]
                ),
            ));
        }
    }
    Ok(())
}

/// Reads a LAS 1.0–1.4 or LAZ file; classification codes become class ids of `labels`
/// (see the module docs for codes no class claims).
pub fn read_las(path: &Path, labels: &LabelSet) -> Result<PointCloud, FormatError> {
    read_las_reporting(path, labels, &mut |_: f32| {})
}

/// Points decoded per batch of [`read_las_reporting`]: the progress moves every 1 M points
/// (about a second of LAZ decoding on one core).
const BATCH_POINTS: u64 = 1 << 20;

/// [`read_las`], telling `progress` the share of the points read (0..=1) after each batch
/// of [`BATCH_POINTS`], with the batch's preview sample.
pub fn read_las_reporting(
    path: &Path,
    labels: &LabelSet,
    progress: &mut dyn ReadListener,
) -> Result<PointCloud, FormatError> {
    read_in_batches(path, labels, BATCH_POINTS, progress)
}

/// [`read_las_reporting`] in batches of `batch` points.
pub(super) fn read_in_batches(
    path: &Path,
    labels: &LabelSet,
    batch: u64,
    progress: &mut dyn ReadListener,
) -> Result<PointCloud, FormatError> {
    let file_len = header_check::check(path)?;
    let las_error = |e| header_check::from_las(path, file_len, e);
    let mut reader = las::Reader::from_path(path).map_err(las_error)?;
    let dims = extra_dims(path, reader.header())?;
    let expected = reader.header().number_of_points();
    let compressed = reader.header().laz_vlr().is_ok();
    // The LAZ decoder asserts on a corrupt chunk: its panic is the file's error.
    let data = catch_quietly(|| read_records(&mut reader, batch, progress))
        .map_err(|panic| {
            FormatError::file(path, format!("corrupt compressed point data ({panic})"))
        })?
        .map_err(las_error)?;
    let n = data.len();
    if (n as u64) < expected {
        return Err(FormatError::byte(
            path,
            file_len,
            format!("truncated point data: {n} of {expected} points could be read"),
        ));
    }

    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let world = || {
        data.x()
            .zip(data.y())
            .zip(data.z())
            .map(|((x, y), z)| [x, y, z])
    };
    for p in world() {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    if compressed {
        check_bounds(path, reader.header(), lo, hi)?;
    }
    let origin = if n == 0 {
        choose_origin(&[])
    } else {
        choose_origin(&[lo, hi])
    };
    let positions = world()
        .map(|p| {
            [
                (p[0] - origin.x) as f32,
                (p[1] - origin.y) as f32,
                (p[2] - origin.z) as f32,
            ]
        })
        .collect();

    let mut cloud = PointCloud {
        origin,
        positions,
        colors: data.rgb().map(|rgb| colors_to_u8(rgb.collect())),
        labels: PointLabels::unlabeled(n),
        ..PointCloud::default()
    };

    let lookup = class_lookup(labels);
    let codes: Vec<u8> = data.classification().collect();
    cloud.labels.class = codes
        .iter()
        .map(|&c| lookup[usize::from(c)].unwrap_or(class_id::UNLABELED))
        .collect();
    if codes.iter().any(|&c| lookup[usize::from(c)].is_none()) {
        cloud.extras.push(ExtraProperty {
            name: CLASSIFICATION.to_owned(),
            values: ScalarArray::U8(codes),
        });
    }
    let intensity: Vec<u16> = data.intensity().collect();
    if intensity.iter().any(|&v| v != 0) {
        cloud.extras.push(ExtraProperty {
            name: INTENSITY.to_owned(),
            values: ScalarArray::U16(intensity),
        });
    }

    let record_len = data.record_len();
    let extra_len = usize::from(reader.header().point_format().extra_bytes);
    let records: Vec<&[u8]> = data
        .raw_bytes()
        .chunks_exact(record_len)
        .map(|r| &r[record_len - extra_len..])
        .collect();
    for dim in &dims {
        let values = || records.iter().map(|r| dim.value(r).unwrap_or(0.0));
        match (dim.name.as_str(), dim.kind) {
            (_, None) => {}
            (INSTANCE, Some(_)) => cloud.labels.instance = instances(path, values())?,
            (SOURCE, Some(_)) => {
                cloud.labels.source = values()
                    .map(|v| LabelSource::from_u8(v as u8).unwrap_or_default())
                    .collect();
            }
            (CONFIDENCE, Some(_)) => cloud.labels.confidence = values().map(|v| v as f32).collect(),
            (_, Some(kind)) => cloud.extras.push(ExtraProperty {
                name: dim.name.clone(),
                values: column(dim, kind, &records),
            }),
        }
    }
    Ok(cloud)
}

/// Every point record of `reader`, read `batch` at a time into one buffer.
fn read_records(
    reader: &mut las::Reader,
    batch: u64,
    progress: &mut dyn ReadListener,
) -> las::Result<las::PointData> {
    let expected = reader.header().number_of_points();
    let record_len = reader.header().point_format().len() as usize;
    let mut bytes = Vec::with_capacity(usize::try_from(expected).unwrap_or(0) * record_len);
    let mut read = 0u64;
    while read < expected {
        let part = reader.read_points(batch.max(1).min(expected - read))?;
        if part.is_empty() {
            break;
        }
        bytes.extend_from_slice(part.raw_bytes());
        preview_batch(progress, expected, read, &part);
        read += part.len() as u64;
        progress.progress(read as f32 / expected as f32);
    }
    las::PointDataBuilder::new()
        .for_header(reader.header())
        .build_from_bytes(bytes)
}

/// Hands `listener` the preview sample of `part`, the batch of points from `first` of a
/// file of `total`. Colours are scaled by the batch's own range (8 or 16 bits).
fn preview_batch(listener: &mut dyn ReadListener, total: u64, first: u64, part: &las::PointData) {
    let (total, first) = (total as usize, first as usize);
    let Some(stride) = preview_stride(total, listener.preview_budget()) else {
        return;
    };
    let Some(start) = sampled(first..first + part.len(), stride).next() else {
        return;
    };
    let skip = start - first;
    let world: Vec<[f64; 3]> = part
        .x()
        .zip(part.y())
        .zip(part.z())
        .skip(skip)
        .step_by(stride)
        .map(|((x, y), z)| [x, y, z])
        .collect();
    let colors = part
        .rgb()
        .map(|rgb| colors_to_u8(rgb.skip(skip).step_by(stride).collect()));
    listener.preview(&world, colors.as_deref());
}

/// The extra dimensions declared by the Extra Bytes VLR, checked against the record size.
fn extra_dims(path: &Path, header: &Header) -> Result<Vec<ExtraDim>, FormatError> {
    let Some(vlr) = header
        .all_vlrs()
        .find(|v| v.user_id == extra_bytes::USER_ID && v.record_id == extra_bytes::RECORD_ID)
    else {
        return Ok(Vec::new());
    };
    let dims = extra_bytes::parse(&vlr.data).map_err(|reason| FormatError::file(path, reason))?;
    let declared: usize = dims.iter().map(|d| d.size).sum();
    let available = usize::from(header.point_format().extra_bytes);
    if declared > available {
        return Err(FormatError::file(
            path,
            format!(
                "the Extra Bytes VLR declares {declared} bytes per point, the records carry {available}"
            ),
        ));
    }
    Ok(dims)
}

/// Class id for every ASPRS code: the first class of `labels` with that `asprs_code`.
fn class_lookup(labels: &LabelSet) -> [Option<u16>; 256] {
    let mut lookup = [None; 256];
    for class in &labels.classes {
        lookup[usize::from(class.asprs_code)].get_or_insert(class.id);
    }
    lookup
}

/// LAS colours are 16-bit; files whose channels never exceed 255 stored 8-bit values in
/// them (a common writer mistake, which PDAL and CloudCompare also detect this way).
/// 16-bit values map to 8 bits as `round(v / 257)`, the inverse of `v8 * 257`.
fn colors_to_u8(rgb: Vec<(u16, u16, u16)>) -> Vec<[u8; 3]> {
    let max = rgb
        .iter()
        .map(|&(r, g, b)| r.max(g).max(b))
        .max()
        .unwrap_or(0);
    let to_u8 = |v: u16| {
        if max <= 255 {
            v as u8
        } else {
            ((u32::from(v) + 128) / 257) as u8
        }
    };
    rgb.into_iter()
        .map(|(r, g, b)| [to_u8(r), to_u8(g), to_u8(b)])
        .collect()
}

/// Instance ids must be whole numbers that fit a `u32`.
fn instances(path: &Path, values: impl Iterator<Item = f64>) -> Result<Vec<u32>, FormatError> {
    values
        .enumerate()
        .map(|(i, v)| {
            if v.fract() == 0.0 && (0.0..=f64::from(u32::MAX)).contains(&v) {
                Ok(v as u32)
            } else {
                Err(FormatError::file(
                    path,
                    format!("point {i}: instance {v} is not a whole number in 0..=4294967295"),
                ))
            }
        })
        .collect()
}

/// A preserved extra dimension: raw values in their own type, or `f64` when the
/// descriptor scales them or the type has no [`ScalarArray`] counterpart (64-bit ints).
fn column(dim: &ExtraDim, kind: ScalarType, records: &[&[u8]]) -> ScalarArray {
    let scaled = dim.scale != 1.0 || dim.add != 0.0;
    let values = records.iter().map(|r| dim.value(r).unwrap_or(0.0));
    match kind {
        _ if scaled => ScalarArray::F64(values.collect()),
        ScalarType::U8 => ScalarArray::U8(values.map(|v| v as u8).collect()),
        ScalarType::I8 => ScalarArray::I8(values.map(|v| v as i8).collect()),
        ScalarType::U16 => ScalarArray::U16(values.map(|v| v as u16).collect()),
        ScalarType::I16 => ScalarArray::I16(values.map(|v| v as i16).collect()),
        ScalarType::U32 => ScalarArray::U32(values.map(|v| v as u32).collect()),
        ScalarType::I32 => ScalarArray::I32(values.map(|v| v as i32).collect()),
        ScalarType::F32 => ScalarArray::F32(values.map(|v| v as f32).collect()),
        ScalarType::U64 | ScalarType::I64 | ScalarType::F64 => ScalarArray::F64(values.collect()),
    }
}
