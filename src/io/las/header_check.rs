//! Checks of the raw public header block before the `las` crate sees the file, so a wrong
//! signature, an unsupported version, a truncated file or a LAZ point count no file of
//! that size can hold is reported with the byte where the problem lies (and before any
//! allocation sized by it), and the translation of the `las` crate's own errors.
//!
//! Offsets follow LAS 1.4 R15 Table 3: signature at 0, version at 24–25, header size at
//! 94, offset to point data at 96, point format at 104, record length at 105, legacy point
//! count at 107, 64-bit point count at 247. The header is 227 bytes in 1.0–1.2, 235 in 1.3
//! and 375 in 1.4.

use std::io::Read;
use std::path::Path;

use crate::io::FormatError;

/// Most points a byte of LAZ point data can hold (a quarter bit each; LASzip takes bytes
/// per point on real scans), the plausibility bound on a LAZ header's point count.
const MAX_LAZ_POINTS_PER_BYTE: u64 = 32;

/// Bytes of the public header block of LAS 1.`minor`.
fn header_len(minor: u8) -> u64 {
    match minor {
        0..=2 => 227,
        3 => 235,
        _ => 375,
    }
}

/// Validates signature, version and length of `path`; returns the file length.
pub fn check(path: &Path) -> Result<u64, FormatError> {
    let file = std::fs::File::open(path).map_err(|e| FormatError::io(path, &e))?;
    let file_len = file
        .metadata()
        .map_err(|e| FormatError::io(path, &e))?
        .len();
    let mut head = Vec::with_capacity(375);
    file.take(375)
        .read_to_end(&mut head)
        .map_err(|e| FormatError::io(path, &e))?;
    let truncated = |need: u64, what: &str| {
        FormatError::byte(
            path,
            file_len,
            format!("truncated LAS header: {what} needs {need} bytes, the file has {file_len}"),
        )
    };
    if head.len() < 4 {
        return Err(truncated(4, "the signature"));
    }
    if &head[..4] != b"LASF" {
        return Err(FormatError::byte(
            path,
            0,
            format!(
                "not a LAS file: the signature is {:?}, expected \"LASF\"",
                String::from_utf8_lossy(&head[..4])
            ),
        ));
    }
    if head.len() < 26 {
        return Err(truncated(26, "the version"));
    }
    let (major, minor) = (head[24], head[25]);
    if major != 1 || minor > 4 {
        return Err(FormatError::byte(
            path,
            24,
            format!("unsupported LAS version {major}.{minor} (1.0 to 1.4 are read)"),
        ));
    }
    let need = header_len(minor);
    if (head.len() as u64) < need {
        return Err(truncated(need, &format!("a LAS 1.{minor} header")));
    }
    let u16_at = |at: usize| u16::from_le_bytes([head[at], head[at + 1]]);
    let u32_at =
        |at: usize| u32::from_le_bytes([head[at], head[at + 1], head[at + 2], head[at + 3]]);
    let offset_to_points = u64::from(u32_at(96));
    let is_compressed = head[104] & 0x80 != 0;
    let record_len = u64::from(u16_at(105));
    let legacy_count = u64::from(u32_at(107));
    let count = if minor >= 4 && legacy_count == 0 {
        let mut b = [0u8; 8];
        b.copy_from_slice(&head[247..255]);
        u64::from_le_bytes(b)
    } else {
        legacy_count
    };
    if is_compressed {
        // LASzip needs more than a quarter bit per point (real scans take bytes): a header
        // promising more points than that is corrupt, and must not size an allocation.
        let compressed = file_len.saturating_sub(offset_to_points);
        if count > compressed.saturating_mul(MAX_LAZ_POINTS_PER_BYTE) {
            return Err(FormatError::byte(
                path,
                if minor >= 4 && legacy_count == 0 {
                    247
                } else {
                    107
                },
                format!(
                    "the header promises {count} points, more than {compressed} compressed \
                     bytes can hold: the point count is corrupt"
                ),
            ));
        }
    } else {
        let end = count
            .checked_mul(record_len)
            .and_then(|n| n.checked_add(offset_to_points));
        match end {
            Some(end) if end <= file_len => {}
            _ => {
                return Err(FormatError::byte(
                    path,
                    file_len,
                    format!(
                        "truncated point data: the header promises {count} records of \
                         {record_len} bytes from byte {offset_to_points}, the file has {file_len} bytes"
                    ),
                ));
            }
        }
    }
    Ok(file_len)
}

/// Turns an error of the `las` crate into a [`FormatError`] naming `path`.
pub fn from_las(path: &Path, file_len: u64, error: las::Error) -> FormatError {
    match error {
        las::Error::InvalidFileSignature(signature) => FormatError::byte(
            path,
            0,
            format!(
                "not a LAS file: the signature is {:?}, expected \"LASF\"",
                String::from_utf8_lossy(&signature)
            ),
        ),
        las::Error::Io(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => FormatError::byte(
            path,
            file_len,
            "the file ends early (truncated header, VLRs or point data)",
        ),
        las::Error::Io(e) => FormatError::io(path, &e),
        las::Error::LasZipError(e) => FormatError::file(
            path,
            format!("the LAZ point data cannot be decompressed (truncated or corrupt file): {e}"),
        ),
        other => FormatError::file(path, format!("invalid LAS file: {other}")),
    }
}
