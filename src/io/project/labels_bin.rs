//! `labels.bin`: the per-point labels of a project, column by column.
//!
//! Little-endian throughout:
//!
//! | offset | size | field |
//! |---|---|---|
//! | 0 | 8 | magic `ASHLRLBL` |
//! | 8 | 4 | version (`u32`, 1) |
//! | 12 | 4 | reserved (`u32`, 0) |
//! | 16 | 8 | point count `N` (`u64`) |
//! | 24 | 2N | `class` (`u16` each) |
//! | 24 + 2N | 4N | `instance` (`u32`) |
//! | 24 + 6N | N | `source` (`u8`: 0 none, 1 projected, 2 grown, 3 manual) |
//! | 24 + 7N | 4N | `confidence` (`f32`, in [0, 1]) |
//!
//! The file is exactly `24 + 11 N` bytes. The manifest records `N` and the CRC-32 of the
//! whole file, so a truncated, padded or bit-flipped file is refused before it is used.

use std::io::Write;
use std::path::Path;

use super::checksum::crc32;
use crate::io::{FormatError, write_atomically};
use crate::model::{LabelSource, PointLabels};

/// First bytes of every `labels.bin`.
pub const MAGIC: &[u8; 8] = b"ASHLRLBL";
/// The layout version this code writes and reads.
pub const VERSION: u32 = 1;
/// Header length in bytes.
const HEADER_LEN: u64 = 24;
/// Bytes per point over the four columns.
const BYTES_PER_POINT: u64 = 2 + 4 + 1 + 4;

/// Byte offset of point `i`'s class in the file (for error messages).
pub fn class_offset(i: usize) -> u64 {
    HEADER_LEN + 2 * i as u64
}

/// Encodes the labels; `None` if the four columns differ in length.
pub fn encode(labels: &PointLabels) -> Option<Vec<u8>> {
    let n = labels.class.len();
    if labels.instance.len() != n || labels.source.len() != n || labels.confidence.len() != n {
        return None;
    }
    let mut bytes = Vec::with_capacity(HEADER_LEN as usize + n * BYTES_PER_POINT as usize);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&VERSION.to_le_bytes());
    bytes.extend_from_slice(&0u32.to_le_bytes());
    bytes.extend_from_slice(&(n as u64).to_le_bytes());
    bytes.extend(labels.class.iter().flat_map(|v| v.to_le_bytes()));
    bytes.extend(labels.instance.iter().flat_map(|v| v.to_le_bytes()));
    bytes.extend(labels.source.iter().map(|&s| s as u8));
    bytes.extend(labels.confidence.iter().flat_map(|v| v.to_le_bytes()));
    Some(bytes)
}

/// Writes `labels.bin` and returns `(points, crc32)` for the manifest.
pub fn write(path: &Path, labels: &PointLabels) -> Result<(u64, u32), FormatError> {
    let bytes = encode(labels)
        .ok_or_else(|| FormatError::file(path, "point label columns differ in length"))?;
    write_atomically(path, |w| w.write_all(&bytes))?;
    Ok((labels.class.len() as u64, crc32(&bytes)))
}

/// Reads `labels.bin`, checking it against the manifest's point count and checksum.
pub fn read(path: &Path, points: u64, checksum: u32) -> Result<PointLabels, FormatError> {
    let bytes = std::fs::read(path).map_err(|e| FormatError::io(path, &e))?;
    decode(path, &bytes, points, checksum)
}

/// Decodes `bytes` (read from `path`, named in errors).
pub fn decode(
    path: &Path,
    bytes: &[u8],
    points: u64,
    checksum: u32,
) -> Result<PointLabels, FormatError> {
    let len = bytes.len() as u64;
    if len < HEADER_LEN {
        return Err(FormatError::byte(
            path,
            len,
            format!("truncated header: {len} of {HEADER_LEN} bytes"),
        ));
    }
    if &bytes[..8] != MAGIC {
        return Err(FormatError::byte(
            path,
            0,
            "not an Ashlar labels file (bad magic)",
        ));
    }
    let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
    if version != VERSION {
        return Err(FormatError::byte(
            path,
            8,
            format!("labels file version {version}; this Ashlar reads version {VERSION}"),
        ));
    }
    let mut count = [0u8; 8];
    count.copy_from_slice(&bytes[16..24]);
    let n = u64::from_le_bytes(count);
    if n != points {
        return Err(FormatError::byte(
            path,
            16,
            format!("holds {n} points but the manifest says {points}"),
        ));
    }
    let expected = n
        .checked_mul(BYTES_PER_POINT)
        .and_then(|b| b.checked_add(HEADER_LEN))
        .ok_or_else(|| FormatError::byte(path, 16, format!("point count {n} is too large")))?;
    super::byte_len::expect_len(path, len, expected, &format!(" for {n} points"))?;
    let actual = crc32(bytes);
    if actual != checksum {
        return Err(FormatError::file(
            path,
            format!(
                "checksum mismatch (CRC-32 {actual:08x}, manifest {checksum:08x}): the file is corrupt"
            ),
        ));
    }
    columns(path, &bytes[HEADER_LEN as usize..], n as usize)
}

/// Splits the body into the four columns, validating sources and confidences.
fn columns(path: &Path, body: &[u8], n: usize) -> Result<PointLabels, FormatError> {
    let (class, rest) = body.split_at(2 * n);
    let (instance, rest) = rest.split_at(4 * n);
    let (source, confidence) = rest.split_at(n);
    let at =
        |column_start: usize, i: usize, size: usize| HEADER_LEN + (column_start + i * size) as u64;
    let source = source
        .iter()
        .enumerate()
        .map(|(i, &s)| {
            LabelSource::from_u8(s).ok_or_else(|| {
                FormatError::byte(
                    path,
                    at(6 * n, i, 1),
                    format!("point {i}: source {s} is not 0..=3"),
                )
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let confidence = confidence
        .chunks_exact(4)
        .enumerate()
        .map(|(i, c)| {
            let v = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
            if (0.0..=1.0).contains(&v) {
                Ok(v)
            } else {
                Err(FormatError::byte(
                    path,
                    at(7 * n, i, 4),
                    format!("point {i}: confidence {v} is outside [0, 1]"),
                ))
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(PointLabels {
        class: class
            .chunks_exact(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]))
            .collect(),
        instance: instance
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect(),
        source,
        confidence,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::Location;

    fn sample() -> PointLabels {
        PointLabels {
            class: vec![0, 7, 65_535],
            instance: vec![0, 12, 4_000_000_000],
            source: vec![LabelSource::None, LabelSource::Grown, LabelSource::Manual],
            confidence: vec![0.0, 0.25, 1.0],
        }
    }

    #[test]
    fn layout_matches_the_documented_table() {
        let bytes = encode(&sample()).unwrap();
        assert_eq!(bytes.len(), 24 + 11 * 3);
        assert_eq!(&bytes[..8], b"ASHLRLBL");
        assert_eq!(bytes[16], 3);
        // class[1] = 7 at 24 + 2, instance[1] = 12 at 24 + 6 + 4, source[2] = 3 at 24 + 18 + 2.
        assert_eq!(&bytes[26..28], &[7, 0]);
        assert_eq!(&bytes[34..38], &[12, 0, 0, 0]);
        assert_eq!(bytes[44], 3);
        // confidence[1] = 0.25 = 0x3E800000 at 24 + 21 + 4.
        assert_eq!(&bytes[49..53], &[0, 0, 0x80, 0x3E]);
        let path = Path::new("labels.bin");
        let back = decode(path, &bytes, 3, crc32(&bytes)).unwrap();
        assert_eq!(back, sample());
    }

    #[test]
    fn truncated_corrupt_and_mismatched_files_name_the_offset() {
        let path = Path::new("p/labels.bin");
        let bytes = encode(&sample()).unwrap();
        let crc = crc32(&bytes);
        let err = decode(path, &bytes[..10], 3, crc).unwrap_err();
        assert_eq!(err.location, Location::Byte(10));
        let err = decode(path, &bytes[..50], 3, crc).unwrap_err();
        assert_eq!(err.location, Location::Byte(50));
        assert!(err.reason.contains("truncated"), "{}", err.reason);
        let err = decode(path, &bytes, 4, crc).unwrap_err();
        assert_eq!(err.location, Location::Byte(16));
        let mut bad = bytes.clone();
        bad[0] = b'X';
        assert_eq!(
            decode(path, &bad, 3, crc).unwrap_err().location,
            Location::Byte(0)
        );
        let mut flipped = bytes.clone();
        flipped[30] ^= 1;
        let err = decode(path, &flipped, 3, crc).unwrap_err();
        assert!(err.reason.contains("checksum"), "{}", err.reason);
        let mut source = bytes.clone();
        source[43] = 9;
        let err = decode(path, &source, 3, crc32(&source)).unwrap_err();
        assert_eq!(err.location, Location::Byte(43));
        assert!(err.to_string().contains("p/labels.bin (byte 43)"), "{err}");
    }
}
