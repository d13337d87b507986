//! Binary point clouds read piece by piece, so the file is never in memory whole.
//!
//! An annotated cloud's file is as large as the cloud it decodes to (38 B/point), so
//! holding both would double the memory peak of loading. When every element of a binary
//! file has fixed-size rows, the vertex rows sit at a known offset: they are read in
//! pieces of about [`PIECE_BYTES`] (large positional reads in parallel) and each piece is
//! decoded while the next one is read. Coordinates stored as other than `float` need the
//! bounds of all rows for their origin first, which costs one more pass over the file.
//!
//! Anything else (ASCII, list properties, a header longer than [`HEAD_BYTES`], data
//! shorter than the header declares) is left to the whole-file reader, which also gives
//! the exact error.

use std::fs::File;
use std::ops::Range;
use std::os::unix::fs::FileExt;
use std::path::Path;

use rayon::prelude::*;

use super::header::{self, Element, Format};
use super::vertex::{self, NO_BOUNDS, Plan, merge_bounds};
use crate::io::read_listener::preview_range;
use crate::io::{FormatError, Location, ReadListener};
use crate::model::PointCloud;

/// The bytes read to find the header.
const HEAD_BYTES: usize = 64 << 10;

/// Bytes of vertex rows per piece (two pieces are held at once).
const PIECE_BYTES: usize = 16 << 20;

/// Bytes per positional read; a piece's reads run in parallel.
const READ_BYTES: usize = 4 << 20;

/// Reads the vertex element of a binary PLY piece by piece, telling `progress` the share
/// of the rows read after each piece and handing it the piece's preview sample; `None`
/// when the file is not one this reader handles (see the module doc).
pub fn read_point_cloud(
    path: &Path,
    progress: &mut dyn ReadListener,
) -> Result<Option<PointCloud>, FormatError> {
    read_in_pieces(path, PIECE_BYTES, progress)
}

/// [`read_point_cloud`] in pieces of about `piece_bytes`.
fn read_in_pieces(
    path: &Path,
    piece_bytes: usize,
    progress: &mut dyn ReadListener,
) -> Result<Option<PointCloud>, FormatError> {
    let io = |e: std::io::Error| FormatError::io(path, &e);
    let file = File::open(path).map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    let mut head = vec![0u8; HEAD_BYTES.min(usize::try_from(len).unwrap_or(HEAD_BYTES))];
    file.read_exact_at(&mut head, 0).map_err(io)?;
    let Ok(header) = header::parse(path, &head) else {
        return Ok(None);
    };
    let Format::Binary(order) = header.format else {
        return Ok(None);
    };
    let Some((vertex_index, element)) = header.element("vertex") else {
        return Ok(None);
    };
    let mut end = header.data_start as u64;
    let mut vertex_start = end;
    for (index, e) in header.elements.iter().enumerate() {
        let bytes = e
            .fixed_stride()
            .and_then(|stride| (stride as u64).checked_mul(e.count as u64));
        let Some(bytes) = bytes else {
            return Ok(None);
        };
        if index == vertex_index {
            vertex_start = end;
        }
        end = end.saturating_add(bytes);
    }
    if end > len {
        return Ok(None);
    }
    let mut plan = vertex::plan(path, order, element)?;
    let stride = plan.stride().max(1);
    let pieces = Pieces {
        file: &file,
        start: vertex_start,
        stride,
        rows: element.count,
        rows_per_piece: (piece_bytes / stride).max(1),
    };
    // The origin pass, when there is one, is half of the work the progress counts.
    let passes = if plan.xyz_needs_origin() { 2 } else { 1 };
    let total = (element.count * passes).max(1) as f64;
    let share = |rows: usize| (rows as f64 / total) as f32;
    if passes == 2 {
        let mut bounds = NO_BOUNDS;
        let mut buffer = Vec::new();
        for rows in pieces.ranges() {
            let end = rows.end;
            pieces.read(rows, &mut buffer).map_err(io)?;
            bounds = merge_bounds(bounds, plan.bounds(&buffer));
            progress.progress(share(end));
        }
        plan.set_origin(bounds);
    }
    let done_before = element.count * (passes - 1);
    let mut decoded = |rows: Range<usize>, cloud: &PointCloud| {
        preview_range(&mut *progress, element.count, rows.clone(), |i| {
            let world = cloud.world_position(i).into();
            (world, cloud.colors.as_ref().map(|c| c[i]))
        });
        progress.progress(share(done_before + rows.end));
    };
    let mut cloud = plan.empty_cloud(element);
    decode(&pieces, &plan, element, &mut cloud, &mut decoded).map_err(|e| match e {
        PieceError::Io(e) => io(e),
        PieceError::Bad { message, offset } => FormatError {
            path: path.to_owned(),
            location: Location::Byte(vertex_start + offset as u64),
            reason: message,
        },
    })?;
    Ok(Some(cloud))
}

/// Why a piece could not be decoded.
enum PieceError {
    Io(std::io::Error),
    /// A value a column rejected, at `offset` bytes into the vertex rows.
    Bad {
        message: String,
        offset: usize,
    },
}

/// The vertex rows of an open file.
struct Pieces<'a> {
    file: &'a File,
    /// File offset of the first row.
    start: u64,
    stride: usize,
    rows: usize,
    rows_per_piece: usize,
}

impl Pieces<'_> {
    /// The row ranges of the pieces, in order.
    fn ranges(&self) -> impl Iterator<Item = Range<usize>> + '_ {
        let per_piece = self.rows_per_piece;
        (0..self.rows)
            .step_by(per_piece)
            .map(move |first| first..(first + per_piece).min(self.rows))
    }

    /// Reads rows `rows` into `buffer`.
    fn read(&self, rows: Range<usize>, buffer: &mut Vec<u8>) -> std::io::Result<()> {
        buffer.resize(rows.len() * self.stride, 0);
        let at = self.start + (rows.start * self.stride) as u64;
        buffer
            .par_chunks_mut(READ_BYTES)
            .enumerate()
            .try_for_each(|(i, part)| self.file.read_exact_at(part, at + (i * READ_BYTES) as u64))
    }
}

/// Decodes every piece into `cloud`, reading the next piece while one is decoded; `done`
/// hears the rows of each piece decoded, with the cloud they were decoded into.
fn decode(
    pieces: &Pieces,
    plan: &Plan,
    element: &Element,
    cloud: &mut PointCloud,
    done: &mut dyn FnMut(Range<usize>, &PointCloud),
) -> Result<(), PieceError> {
    let ranges: Vec<Range<usize>> = pieces.ranges().collect();
    let (mut current, mut next) = (Vec::new(), Vec::new());
    if let Some(first) = ranges.first() {
        pieces
            .read(first.clone(), &mut current)
            .map_err(PieceError::Io)?;
    }
    for (k, rows) in ranges.iter().enumerate() {
        let (read, decoded) = rayon::join(
            || match ranges.get(k + 1) {
                Some(following) => pieces.read(following.clone(), &mut next),
                None => Ok(()),
            },
            || plan.decode_into(&current, rows.start, cloud),
        );
        decoded.map_err(|bad| {
            let (message, offset) = plan.reject(element, &bad, &current, rows.start);
            PieceError::Bad { message, offset }
        })?;
        read.map_err(PieceError::Io)?;
        done(rows.clone(), cloud);
        std::mem::swap(&mut current, &mut next);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::ply::tests::{annotated_cloud, binary_file, temp};
    use crate::io::ply::{PlyWriteOptions, PositionType, read_whole, with_body, write_point_cloud};
    use crate::io::read_listener::tests::Heard;

    /// What the whole-file reader makes of `path`.
    fn whole(path: &Path) -> Result<PointCloud, FormatError> {
        with_body(path, &read_whole(path)?, vertex::decode)
    }

    /// A cloud with every column the reader fills, 1001 points.
    fn annotated(origin: nalgebra::Vector3<f64>) -> PointCloud {
        let mut cloud = annotated_cloud(1001);
        cloud.origin = origin;
        cloud.normals = Some((0..1001).map(|i| [0.0, (i as f32).cos(), 1.0]).collect());
        cloud
    }

    /// Pieces of one row, of a few rows and of more than the file give the whole-file
    /// reader's cloud, with `float` and with `double` (origin pass) coordinates; the
    /// progress rises after every piece (of both passes) and ends at 1.
    #[test]
    fn pieces_give_the_whole_file_readers_cloud() {
        let layouts = [
            (PositionType::Float, nalgebra::Vector3::zeros()),
            (
                PositionType::Double,
                nalgebra::Vector3::new(451_000.0, 4_412_000.0, 800.0),
            ),
        ];
        for (positions, origin) in layouts {
            let path = temp(&format!("pieces_{positions:?}.ply"));
            write_point_cloud(
                &path,
                &annotated(origin),
                &PlyWriteOptions {
                    positions,
                    ..PlyWriteOptions::default()
                },
            )
            .unwrap();
            let want = whole(&path).unwrap();
            let passes = if positions == PositionType::Float {
                1
            } else {
                2
            };
            // One row per piece, a few rows, the whole file in one.
            for (piece_bytes, pieces) in [(1, Some(1001)), (7 * 41, None), (64 << 20, Some(1))] {
                let mut heard = Vec::new();
                let got = read_in_pieces(&path, piece_bytes, &mut |f| heard.push(f)).unwrap();
                assert_eq!(got.as_ref(), Some(&want), "{positions:?}, {piece_bytes} B");
                if let Some(pieces) = pieces {
                    assert_eq!(
                        heard.len(),
                        pieces * passes,
                        "{positions:?}, {piece_bytes} B"
                    );
                }
                assert!(heard.windows(2).all(|w| w[0] < w[1]), "{heard:?}");
                assert_eq!(heard.last(), Some(&1.0));
            }
        }
    }

    /// Pieces hand over every stride-th point in world coordinates, also when the origin
    /// comes from a first pass over `double` coordinates far from zero.
    #[test]
    fn pieces_hand_over_every_stride_th_point_for_a_preview() {
        let origin = nalgebra::Vector3::new(451_000.0, 4_412_000.0, 800.0);
        let path = temp("pieces_preview.ply");
        let written = annotated(origin);
        let options = PlyWriteOptions {
            positions: PositionType::Double,
            ..PlyWriteOptions::default()
        };
        write_point_cloud(&path, &written, &options).unwrap();
        let mut heard = Heard {
            budget: 100,
            ..Heard::default()
        };
        read_in_pieces(&path, 7 * 41, &mut heard).unwrap();
        let stride = 1001usize.div_ceil(100);
        let expected: Vec<usize> = (0..1001).step_by(stride).collect();
        assert_eq!(heard.world.len(), expected.len());
        assert!(heard.batches > 1, "one batch per piece");
        for (p, &i) in heard.world.iter().zip(&expected) {
            let gap = (nalgebra::Vector3::from(*p) - written.world_position(i)).amax();
            assert!(gap < 1e-3, "point {i}: {p:?}");
        }
        let colors = heard.colors.expect("the file has colours");
        let truth = written.colors.as_ref().unwrap();
        assert!(expected.iter().zip(&colors).all(|(&i, c)| *c == truth[i]));
    }

    /// A bad value in a later piece is reported as the whole-file reader reports it.
    #[test]
    fn a_bad_value_in_a_later_piece_names_the_same_vertex_and_byte() {
        let mut data = Vec::new();
        for i in 0..500u32 {
            let x = if i == 321 { f32::NAN } else { i as f32 };
            for v in [x, 1.0, 2.0] {
                data.extend_from_slice(&v.to_le_bytes());
            }
            data.push(if i == 400 { 9 } else { 1 });
        }
        let elements = "element vertex 500\nproperty float x\nproperty float y\n\
                        property float z\nproperty uchar source\n";
        let (file, _) = binary_file("binary_little_endian", elements, &data);
        let path = temp("bad_in_piece.ply");
        std::fs::write(&path, &file).unwrap();
        let want = whole(&path).unwrap_err();
        let got = read_in_pieces(&path, 13 * 50, &mut |_| {}).unwrap_err();
        assert_eq!((got.location, &got.reason), (want.location, &want.reason));
        assert!(got.reason.contains("vertex 321"), "{got}");
    }

    /// ASCII, list properties and data shorter than the header are left to the whole-file
    /// reader; a header longer than the first read is too.
    #[test]
    fn files_it_does_not_handle_are_left_to_the_whole_file_reader() {
        let cases: [(&str, Vec<u8>); 3] = [
            (
                "ascii.ply",
                b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n\
                  property float y\nproperty float z\nend_header\n1 2 3\n"
                    .to_vec(),
            ),
            (
                "list.ply",
                binary_file(
                    "binary_little_endian",
                    "element vertex 1\nproperty float x\nproperty float y\nproperty float z\n\
                     element face 1\nproperty list uchar int vertex_indices\n",
                    &[0; 12 + 1],
                )
                .0,
            ),
            (
                "short.ply",
                binary_file(
                    "binary_little_endian",
                    "element vertex 2\nproperty float x\nproperty float y\nproperty float z\n",
                    &[0; 20],
                )
                .0,
            ),
        ];
        for (name, bytes) in cases {
            let path = temp(name);
            std::fs::write(&path, bytes).unwrap();
            assert_eq!(
                read_in_pieces(&path, PIECE_BYTES, &mut |_| {}).unwrap(),
                None,
                "{name}"
            );
        }
        let comment = format!("comment {}\n", "x".repeat(HEAD_BYTES));
        let (file, _) = binary_file(
            "binary_little_endian",
            &format!(
                "{comment}element vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
            ),
            &[0; 12],
        );
        let path = temp("long_header.ply");
        std::fs::write(&path, file).unwrap();
        assert_eq!(
            read_in_pieces(&path, PIECE_BYTES, &mut |_| {}).unwrap(),
            None
        );
        assert_eq!(
            crate::io::ply::read_point_cloud(&path).unwrap().positions,
            [[0.0; 3]]
        );
    }
}
