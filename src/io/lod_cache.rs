//! The 3D view's octrees kept on disk (`$XDG_CACHE_HOME/ashlar/lod/KEY.lod`), so that
//! opening a 50 M-point cloud again does not sort it again.
//!
//! The key hashes what the octrees depend on: the point count, the chunk ranges, the leaf
//! size and an even sample of the positions. A cloud that changed where the sample does
//! not look still cannot be drawn with stale octrees: every octree read is checked against
//! the positions ([`LodOctree::check`]) and rebuilt when it does not fit.
//!
//! Little-endian: the magic `ASHLARLO`, `u32` version (1), `u32` chunk count; per chunk
//! `u64` points, `u64` leaves, the leaves (`u32` start, `u32` count, 3 `f32` lower corner,
//! 3 `f32` upper corner), then the order (`u32` per point).

use std::io::Write;
use std::ops::Range;
use std::path::{Path, PathBuf};

use super::{FormatError, write_atomically};
use crate::algo::lod_octree::{LEAF_POINTS, LodLeaf, LodOctree, build_chunk_octrees};
use crate::model::PointCloud;
use crate::util::cache_root::user_cache_root;
use crate::util::file_key::fnv1a;

const MAGIC: &[u8; 8] = b"ASHLARLO";
const VERSION: u32 = 1;
/// Positions hashed into the key, evenly spaced over the cloud.
const KEY_SAMPLES: usize = 1 << 16;
const LEAF_BYTES: usize = 32;

/// Where the octrees came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LodSource {
    /// Read from the cache and checked.
    Cache,
    /// Built now (and written to the cache when it has a folder).
    Built,
}

/// The cache file of `cloud` cut into `ranges`, under `root` (the user's cache folder when
/// `None`); `None` when there is no cache folder at all.
pub fn lod_cache_file(
    cloud: &PointCloud,
    ranges: &[Range<usize>],
    root: Option<&Path>,
) -> Option<PathBuf> {
    let root = root.map(Path::to_owned).or_else(user_cache_root)?;
    let mut key = Vec::with_capacity(16 * KEY_SAMPLES);
    for v in [VERSION as usize, LEAF_POINTS, cloud.len(), ranges.len()] {
        key.extend_from_slice(&(v as u64).to_le_bytes());
    }
    for r in ranges {
        key.extend_from_slice(&(r.start as u64).to_le_bytes());
        key.extend_from_slice(&(r.end as u64).to_le_bytes());
    }
    for v in cloud.origin.iter() {
        key.extend_from_slice(&v.to_le_bytes());
    }
    let step = cloud.len().div_ceil(KEY_SAMPLES).max(1);
    for p in cloud
        .positions
        .iter()
        .step_by(step)
        .chain(cloud.positions.last())
    {
        for v in p {
            key.extend_from_slice(&v.to_le_bytes());
        }
    }
    Some(root.join("lod").join(format!("{:016x}.lod", fnv1a(&key))))
}

/// The octrees of `cloud` cut into `ranges`: from `file` when it holds octrees that fit the
/// positions, else built and written there (a cache that cannot be written is not an error:
/// the octrees are returned all the same).
pub fn load_or_build_octrees(
    cloud: &PointCloud,
    ranges: &[Range<usize>],
    file: Option<&Path>,
) -> (Vec<LodOctree>, LodSource) {
    if let Some(trees) = file.and_then(|f| read_lod_cache(f).ok()) {
        let fits = trees.len() == ranges.len()
            && trees
                .iter()
                .zip(ranges)
                .all(|(t, r)| t.check(&cloud.positions[r.clone()]).is_ok());
        if fits {
            return (trees, LodSource::Cache);
        }
    }
    let trees = build_chunk_octrees(&cloud.positions, ranges);
    if let Some(file) = file {
        let written = file
            .parent()
            .is_some_and(|dir| std::fs::create_dir_all(dir).is_ok())
            && write_lod_cache(file, &trees).is_ok();
        if !written {
            eprintln!(
                "note: the 3D view's octree could not be cached in {}",
                file.display()
            );
        }
    }
    (trees, LodSource::Built)
}

/// Writes `trees` to `path` atomically.
pub fn write_lod_cache(path: &Path, trees: &[LodOctree]) -> Result<(), FormatError> {
    write_atomically(path, |out| {
        out.write_all(MAGIC)?;
        out.write_all(&VERSION.to_le_bytes())?;
        out.write_all(&(trees.len() as u32).to_le_bytes())?;
        for tree in trees {
            out.write_all(&(tree.order.len() as u64).to_le_bytes())?;
            out.write_all(&(tree.leaves.len() as u64).to_le_bytes())?;
            for leaf in &tree.leaves {
                out.write_all(&leaf.start.to_le_bytes())?;
                out.write_all(&leaf.count.to_le_bytes())?;
                for v in leaf.lo.iter().chain(&leaf.hi) {
                    out.write_all(&v.to_le_bytes())?;
                }
            }
            for i in &tree.order {
                out.write_all(&i.to_le_bytes())?;
            }
        }
        Ok(())
    })
}

/// Reads a cache file; damage is named with its byte offset. The octrees are not checked
/// against any cloud here ([`load_or_build_octrees`] does).
pub fn read_lod_cache(path: &Path) -> Result<Vec<LodOctree>, FormatError> {
    let bytes = std::fs::read(path).map_err(|e| FormatError::io(path, &e))?;
    let mut at = 0usize;
    let mut take = |n: usize, what: &str| -> Result<&[u8], FormatError> {
        let end = at.checked_add(n).filter(|&end| end <= bytes.len());
        let Some(end) = end else {
            return Err(FormatError::byte(
                path,
                at as u64,
                format!("file ends inside {what}"),
            ));
        };
        let head = &bytes[at..end];
        at = end;
        Ok(head)
    };
    if take(8, "the magic")? != MAGIC {
        return Err(FormatError::byte(path, 0, "not an Ashlar octree cache"));
    }
    let u32s = |b: &[u8]| -> Vec<u32> {
        b.chunks_exact(4)
            .map(|w| u32::from_le_bytes(w.try_into().expect("4 bytes")))
            .collect()
    };
    let u64_of = |b: &[u8]| u64::from_le_bytes(b.try_into().expect("8 bytes"));
    let version = u32s(take(4, "the header")?)[0];
    if version != VERSION {
        return Err(FormatError::byte(
            path,
            8,
            format!("version {version}, expected {VERSION}"),
        ));
    }
    let chunks = u32s(take(4, "the header")?)[0];
    let mut trees = Vec::new();
    for _ in 0..chunks {
        let points = usize::try_from(u64_of(take(8, "a chunk header")?)).unwrap_or(usize::MAX);
        let leaves = usize::try_from(u64_of(take(8, "a chunk header")?)).unwrap_or(usize::MAX);
        let leaf_bytes = take(leaves.saturating_mul(LEAF_BYTES), "the leaves")?;
        let leaves = leaf_bytes
            .chunks_exact(LEAF_BYTES)
            .map(|b| {
                let w = u32s(b);
                let f = |k: usize| f32::from_bits(w[k]);
                LodLeaf {
                    start: w[0],
                    count: w[1],
                    lo: [f(2), f(3), f(4)],
                    hi: [f(5), f(6), f(7)],
                }
            })
            .collect();
        let order = u32s(take(points.saturating_mul(4), "the draw order")?);
        trees.push(LodOctree { order, leaves });
    }
    if at != bytes.len() {
        return Err(FormatError::byte(
            path,
            at as u64,
            "bytes after the last chunk",
        ));
    }
    Ok(trees)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::PointLabels;

    /// An empty folder of this test process.
    fn scratch(name: &str) -> PathBuf {
        crate::testing::scratch::dir(&format!("lod-{name}"))
    }

    fn cloud(n: usize) -> PointCloud {
        let positions: Vec<[f32; 3]> = (0..n)
            .map(|i| [(i % 97) as f32, (i / 97) as f32, ((i * 7) % 13) as f32])
            .collect();
        PointCloud {
            labels: PointLabels::unlabeled(n),
            positions,
            ..PointCloud::default()
        }
    }

    #[test]
    fn octrees_round_trip_and_a_second_open_reads_them() {
        let dir = scratch("round-trip");
        let cloud = cloud(5000);
        let ranges = [0..3000, 3000..5000];
        let file = lod_cache_file(&cloud, &ranges, Some(&dir)).unwrap();
        let (built, source) = load_or_build_octrees(&cloud, &ranges, Some(&file));
        assert_eq!(source, LodSource::Built);
        assert_eq!(read_lod_cache(&file).unwrap(), built);
        let (again, source) = load_or_build_octrees(&cloud, &ranges, Some(&file));
        assert_eq!((again, source), (built, LodSource::Cache));
    }

    #[test]
    fn a_changed_cloud_gets_another_key_or_fails_the_check() {
        let dir = scratch("changed");
        // More points than the key samples: every fourth is hashed.
        let mut cloud = cloud(200_000);
        let whole = 0..200_000;
        let ranges = [whole];
        let file = lod_cache_file(&cloud, &ranges, Some(&dir)).unwrap();
        load_or_build_octrees(&cloud, &ranges, Some(&file));
        cloud.positions[0][2] += 100.0;
        assert_ne!(
            lod_cache_file(&cloud, &ranges, Some(&dir)).unwrap(),
            file,
            "a sampled point moved"
        );
        // A point the key does not sample moved: the cache at the old key is refused.
        cloud.positions[0][2] -= 100.0;
        cloud.positions[1][2] += 100.0;
        assert_eq!(lod_cache_file(&cloud, &ranges, Some(&dir)).unwrap(), file);
        let (trees, source) = load_or_build_octrees(&cloud, &ranges, Some(&file));
        assert_eq!(source, LodSource::Built);
        assert_eq!(trees[0].check(&cloud.positions), Ok(()));
    }

    #[test]
    fn damage_is_named_with_its_offset() {
        let dir = scratch("damage");
        let cloud = cloud(500);
        let file = dir.join("x.lod");
        let whole = 0..500;
        write_lod_cache(&file, &build_chunk_octrees(&cloud.positions, &[whole])).unwrap();
        let bytes = std::fs::read(&file).unwrap();
        std::fs::write(&file, &bytes[..bytes.len() - 3]).unwrap();
        let err = read_lod_cache(&file).unwrap_err().to_string();
        assert!(err.contains("draw order"), "{err}");
        std::fs::write(&file, b"nonsense").unwrap();
        assert!(read_lod_cache(&file).is_err());
    }
}
