//! The length check shared by the project's binary files (labels, instance images).

use std::path::Path;

use crate::io::FormatError;

/// Fails unless the file at `path` of `len` bytes has exactly `expected` bytes; `per_what`
/// ends the message (e.g. " for 12 points").
pub(super) fn expect_len(
    path: &Path,
    len: u64,
    expected: u64,
    per_what: &str,
) -> Result<(), FormatError> {
    if len == expected {
        return Ok(());
    }
    let what = if len < expected {
        "truncated"
    } else {
        "trailing bytes"
    };
    Err(FormatError::byte(
        path,
        len.min(expected),
        format!("{what}: {len} bytes, {expected} expected{per_what}"),
    ))
}
