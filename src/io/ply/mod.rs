//! PLY point clouds and meshes (Greg Turk's Polygon File Format, as described in Paul
//! Bourke's "PLY - Polygon File Format").
//!
//! How reading works:
//! 1. A binary point cloud whose elements all have fixed-size rows is read piece by
//!    piece (`stream`: the file is never in memory whole). Any other file is read into
//!    memory whole (large reads, in parallel). `header` parses the text header
//!    (`ascii`, `binary_little_endian` or `binary_big_endian` 1.0, all scalar types and
//!    their sized aliases, lists, `comment` / `obj_info`).
//! 2. Binary data is used in place; ASCII data is re-encoded into the same little-endian
//!    row layout (`read_ascii`), so the decoders below serve all three formats. A body
//!    maps problems back to a byte offset (binary) or a text line (ASCII).
//! 3. The byte range of every element is computed, checking the data really holds what
//!    the header declares (elements the caller does not need are skipped this way).
//! 4. `vertex` decodes the vertex element in parallel into [`PointCloud`] columns;
//!    `face` fan-triangulates polygons for [`Mesh`]es.
//!
//! Vertex properties Ashlar understands: `x y z`; colours `red green blue` (or `r g b`,
//! `diffuse_red …`; `uchar` as is, `ushort` scaled by 255/65535, `float`/`double` from
//! [0, 1]); normals `nx ny nz` (or `normal_x …`); the annotation columns `class`,
//! `instance`, `source`, `confidence`. Every other vertex property is kept in
//! [`PointCloud::extras`] with its type and written back by [`write_point_cloud`].

mod body;
mod columns;
mod face;
mod header;
mod read_ascii;
mod scalar;
#[cfg(unix)]
mod stream;
mod vertex;
mod write;

#[cfg(test)]
mod tests;

use std::ops::Range;
use std::path::Path;

use crate::io::FormatError;
use crate::model::{Mesh, PointCloud, ScalarArray};
use body::Body;
use header::{Format, Header};

pub use write::{LabelNaming, PlyWriteOptions, PositionType, write_mesh, write_point_cloud};

/// The label properties of an annotated cloud (SPEC §8).
pub const LABEL_NAMES: [&str; 4] = ["class", "instance", "source", "confidence"];

/// The same properties as CloudCompare names its scalar fields.
pub const CLOUDCOMPARE_LABELS: [&str; 4] = [
    "scalar_class",
    "scalar_instance",
    "scalar_source",
    "scalar_confidence",
];

/// Accepted spellings of per-vertex texture coordinates.
const UV_NAMES: [[&str; 2]; 3] = [["s", "t"], ["u", "v"], ["texture_u", "texture_v"]];

/// Reads the `vertex` element of a PLY file as a point cloud (other elements are skipped).
pub fn read_point_cloud(path: &Path) -> Result<PointCloud, FormatError> {
    read_point_cloud_reporting(path, &mut |_: f32| {})
}

/// [`read_point_cloud`], telling `progress` the share of the cloud read (0..=1) as it
/// goes: after each piece of a binary file (with the preview sample of the piece), at the
/// end for the others.
pub fn read_point_cloud_reporting(
    path: &Path,
    progress: &mut dyn crate::io::ReadListener,
) -> Result<PointCloud, FormatError> {
    #[cfg(unix)]
    if let Some(cloud) = stream::read_point_cloud(path, progress)? {
        return Ok(cloud);
    }
    let file = read_whole(path)?;
    let cloud = with_body(path, &file, vertex::decode)?;
    progress.progress(1.0);
    Ok(cloud)
}

/// Whether a PLY file holds faces (a mesh) rather than only vertices (a cloud), from its
/// header alone.
pub fn has_faces(path: &Path) -> Result<bool, FormatError> {
    use std::io::Read as _;
    const HEADER_LIMIT: u64 = 1 << 20;
    let file = std::fs::File::open(path).map_err(|e| FormatError::io(path, &e))?;
    let mut head = Vec::new();
    file.take(HEADER_LIMIT)
        .read_to_end(&mut head)
        .map_err(|e| FormatError::io(path, &e))?;
    let header = header::parse(path, &head)?;
    Ok(header.element("face").is_some_and(|(_, e)| e.count > 0))
}

/// Reads a PLY mesh: vertices (positions, colours, texture coordinates) and faces, with
/// polygons fan-triangulated and optional per-face `class` / `instance` per triangle.
pub fn read_mesh(path: &Path) -> Result<Mesh, FormatError> {
    let file = read_whole(path)?;
    with_body(path, &file, |body, header, ranges| {
        let mut cloud = vertex::decode(body, header, ranges)?;
        let faces = face::decode(body, header, ranges, cloud.len())?;
        let uvs = UV_NAMES.iter().find_map(|[u, v]| {
            let column = |name: &str| cloud.extras.iter().find(|e| e.name == name);
            Some(
                to_f32(&column(u)?.values)
                    .zip(to_f32(&column(v)?.values))
                    .map(|(u, v)| [u, v])
                    .collect(),
            )
        });
        let texture = header.comments.iter().find_map(|c| {
            let name = c.strip_prefix("TextureFile")?.trim();
            (!name.is_empty()).then(|| path.parent().unwrap_or(Path::new("")).join(name))
        });
        Ok(Mesh {
            origin: cloud.origin,
            positions: std::mem::take(&mut cloud.positions),
            triangles: faces.triangles,
            uvs,
            vertex_colors: cloud.colors,
            texture,
            triangle_class: faces.class,
            triangle_instance: faces.instance,
        })
    })
}

/// Reads the whole file into memory. On Unix it is read as large positional reads in
/// parallel, since copying out of the page cache is the largest single cost of reading a
/// binary cloud; elsewhere with one `std::fs::read`.
fn read_whole(path: &Path) -> Result<Vec<u8>, FormatError> {
    let io = |e: std::io::Error| FormatError::io(path, &e);
    #[cfg(unix)]
    {
        use rayon::prelude::*;
        use std::os::unix::fs::FileExt;
        const PIECE: usize = 8 << 20;
        let file = std::fs::File::open(path).map_err(io)?;
        let len = usize::try_from(file.metadata().map_err(io)?.len())
            .map_err(|_| FormatError::file(path, "the file is too large for this machine"))?;
        let mut bytes = vec![0u8; len];
        bytes
            .par_chunks_mut(PIECE)
            .enumerate()
            .try_for_each(|(i, piece)| file.read_exact_at(piece, (i * PIECE) as u64))
            .map_err(io)?;
        Ok(bytes)
    }
    #[cfg(not(unix))]
    std::fs::read(path).map_err(io)
}

/// Parses the header, brings the data into binary row form and runs `decode` on it.
fn with_body<T>(
    path: &Path,
    file: &[u8],
    decode: impl FnOnce(&Body, &Header, &[Range<usize>]) -> Result<T, FormatError>,
) -> Result<T, FormatError> {
    let header = header::parse(path, file)?;
    let ascii;
    let body = match header.format {
        Format::Binary(order) => Body::binary(path, file, &header, order),
        Format::Ascii => {
            let data = read_ascii::encode(path, file, &header)?;
            ascii = data.bytes;
            Body::ascii(path, &ascii, data.first_lines)
        }
    };
    let ranges = body.element_ranges(&header)?;
    decode(&body, &header, &ranges)
}

/// The values of a column as `f32` (texture coordinates may be stored as any type).
fn to_f32(values: &ScalarArray) -> Box<dyn Iterator<Item = f32> + '_> {
    match values {
        ScalarArray::I8(v) => Box::new(v.iter().map(|&x| f32::from(x))),
        ScalarArray::U8(v) => Box::new(v.iter().map(|&x| f32::from(x))),
        ScalarArray::I16(v) => Box::new(v.iter().map(|&x| f32::from(x))),
        ScalarArray::U16(v) => Box::new(v.iter().map(|&x| f32::from(x))),
        ScalarArray::I32(v) => Box::new(v.iter().map(|&x| x as f32)),
        ScalarArray::U32(v) => Box::new(v.iter().map(|&x| x as f32)),
        ScalarArray::F32(v) => Box::new(v.iter().copied()),
        ScalarArray::F64(v) => Box::new(v.iter().map(|&x| x as f32)),
    }
}
