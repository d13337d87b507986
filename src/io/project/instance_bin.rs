//! `masks/<stem>.instance.bin`: instance masks whose ids do not fit 16 bits.
//!
//! Instance masks are normally stored as 16-bit PNG (compressed, viewable); only a mask
//! with an id above 65535 falls back to this raw form. Little-endian:
//! magic `ASHLRINS` (8 bytes), version `u32` = 1, width `u32`, height `u32`, then
//! `width × height` `u32` ids row by row from the top; `20 + 4 w h` bytes in all.

use std::io::Write;
use std::path::Path;

use crate::io::{FormatError, write_atomically};
use crate::model::InstanceImage;

/// First bytes of every instance file.
const MAGIC: &[u8; 8] = b"ASHLRINS";
/// The layout version.
const VERSION: u32 = 1;
/// Header length in bytes.
const HEADER_LEN: usize = 20;

/// Writes the raw instance file.
pub fn write(path: &Path, image: &InstanceImage) -> Result<(), FormatError> {
    if image.values.len() != image.width as usize * image.height as usize {
        return Err(FormatError::file(
            path,
            "instance buffer does not match the image size",
        ));
    }
    write_atomically(path, |w| {
        w.write_all(MAGIC)?;
        for v in [VERSION, image.width, image.height] {
            w.write_all(&v.to_le_bytes())?;
        }
        let body: Vec<u8> = image.values.iter().flat_map(|v| v.to_le_bytes()).collect();
        w.write_all(&body)
    })
}

/// Reads a raw instance file, which must be `width × height` (from the manifest).
pub fn read(path: &Path, width: u32, height: u32) -> Result<InstanceImage, FormatError> {
    let bytes = std::fs::read(path).map_err(|e| FormatError::io(path, &e))?;
    let u32_at =
        |o: usize| u32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    if bytes.len() < HEADER_LEN {
        return Err(FormatError::byte(
            path,
            bytes.len() as u64,
            format!("truncated header: {} of {HEADER_LEN} bytes", bytes.len()),
        ));
    }
    if &bytes[..8] != MAGIC {
        return Err(FormatError::byte(
            path,
            0,
            "not an Ashlar instance file (bad magic)",
        ));
    }
    if u32_at(8) != VERSION {
        return Err(FormatError::byte(
            path,
            8,
            format!(
                "instance file version {}; this Ashlar reads {VERSION}",
                u32_at(8)
            ),
        ));
    }
    if (u32_at(12), u32_at(16)) != (width, height) {
        return Err(FormatError::byte(
            path,
            12,
            format!(
                "instance mask is {}×{} but the manifest says {width}×{height}",
                u32_at(12),
                u32_at(16)
            ),
        ));
    }
    let expected = HEADER_LEN as u64 + 4 * u64::from(width) * u64::from(height);
    super::byte_len::expect_len(path, bytes.len() as u64, expected, "")?;
    Ok(InstanceImage {
        width,
        height,
        values: bytes[HEADER_LEN..]
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::Location;

    #[test]
    fn wide_ids_round_trip_and_truncation_is_located() {
        let dir = std::env::temp_dir().join(format!("ashlar-instbin-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.instance.bin");
        let mut image = InstanceImage::empty(3, 2);
        image.values[5] = 70_000;
        write(&path, &image).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(bytes.len(), 20 + 24);
        // 70000 = 0x00011170, little-endian, in the last slot.
        assert_eq!(&bytes[40..44], &[0x70, 0x11, 0x01, 0x00]);
        assert_eq!(read(&path, 3, 2).unwrap(), image);
        assert_eq!(read(&path, 2, 3).unwrap_err().location, Location::Byte(12));
        std::fs::write(&path, &bytes[..30]).unwrap();
        assert_eq!(read(&path, 3, 2).unwrap_err().location, Location::Byte(30));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
