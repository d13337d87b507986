//! Stable names for cache entries derived from files: a hash of what identifies a file's
//! content cheaply (its canonical path, size and modification time), so an edited or
//! replaced file gets a new entry.

use std::path::Path;

/// FNV-1a, 64 bits (Fowler, Noll, Vo): a stable hash for file names.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The canonical path, size and modification time of `path` as bytes to hash (`None` when
/// the file cannot be read).
pub fn file_identity(path: &Path) -> Option<Vec<u8>> {
    let meta = std::fs::metadata(path).ok()?;
    let modified = meta
        .modified()
        .ok()
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_nanos());
    let canonical = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
    let mut key = canonical.to_string_lossy().into_owned().into_bytes();
    key.extend_from_slice(&meta.len().to_le_bytes());
    key.extend_from_slice(&modified.to_le_bytes());
    Some(key)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_the_published_test_vectors() {
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }
}
