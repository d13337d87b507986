//! Point clouds in structure-of-arrays form.
//!
//! Positions are `f32` relative to an `f64` [`PointCloud::origin`], so UTM-sized
//! coordinates (millions of metres) keep sub-millimetre precision. Resident size with
//! xyz + rgb + normal + class + instance + source + confidence is 38 bytes per point.

use nalgebra::Vector3;

use super::labels::LabelSource;

/// A typed column of per-point (or per-vertex) scalars, for properties Ashlar does not
/// interpret but must preserve (e.g. PLY `intensity`, `scalar_*`).
#[derive(Clone, Debug, PartialEq)]
pub enum ScalarArray {
    /// `char` / `int8`.
    I8(Vec<i8>),
    /// `uchar` / `uint8`.
    U8(Vec<u8>),
    /// `short` / `int16`.
    I16(Vec<i16>),
    /// `ushort` / `uint16`.
    U16(Vec<u16>),
    /// `int` / `int32`.
    I32(Vec<i32>),
    /// `uint` / `uint32`.
    U32(Vec<u32>),
    /// `float` / `float32`.
    F32(Vec<f32>),
    /// `double` / `float64`.
    F64(Vec<f64>),
}

impl ScalarArray {
    /// Number of values in the column.
    pub fn len(&self) -> usize {
        match self {
            Self::I8(v) => v.len(),
            Self::U8(v) => v.len(),
            Self::I16(v) => v.len(),
            Self::U16(v) => v.len(),
            Self::I32(v) => v.len(),
            Self::U32(v) => v.len(),
            Self::F32(v) => v.len(),
            Self::F64(v) => v.len(),
        }
    }

    /// Whether the column holds no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Bytes per value.
    pub fn value_size(&self) -> usize {
        match self {
            Self::I8(_) | Self::U8(_) => 1,
            Self::I16(_) | Self::U16(_) => 2,
            Self::I32(_) | Self::U32(_) | Self::F32(_) => 4,
            Self::F64(_) => 8,
        }
    }
}

/// A named extra property carried through from the input file.
#[derive(Clone, Debug, PartialEq)]
pub struct ExtraProperty {
    /// Property name as in the source file.
    pub name: String,
    /// One value per point.
    pub values: ScalarArray,
}

/// Per-point annotation columns (all the same length as the cloud).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PointLabels {
    /// Class id (0 = unlabeled), see [`super::LabelSet`].
    pub class: Vec<u16>,
    /// Instance id (0 = none).
    pub instance: Vec<u32>,
    /// Where the label came from.
    pub source: Vec<LabelSource>,
    /// Confidence in [0, 1].
    pub confidence: Vec<f32>,
}

impl PointLabels {
    /// All points unlabeled.
    pub fn unlabeled(len: usize) -> Self {
        Self {
            class: vec![0; len],
            instance: vec![0; len],
            source: vec![LabelSource::None; len],
            confidence: vec![0.0; len],
        }
    }

    /// Whether any point has a class or an instance.
    pub fn is_labeled(&self) -> bool {
        self.class.iter().any(|&c| c != 0) || self.instance.iter().any(|&i| i != 0)
    }
}

/// A point cloud with optional colours/normals, labels and preserved extra properties.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PointCloud {
    /// World position of the local frame's origin; `world = origin + position`.
    pub origin: Vector3<f64>,
    /// Positions relative to `origin`, metres.
    pub positions: Vec<[f32; 3]>,
    /// 8-bit RGB colours, if the source had them.
    pub colors: Option<Vec<[u8; 3]>>,
    /// Unit normals, if known.
    pub normals: Option<Vec<[f32; 3]>>,
    /// Annotation columns.
    pub labels: PointLabels,
    /// Properties of the source file that Ashlar carries through untouched.
    pub extras: Vec<ExtraProperty>,
}

impl PointCloud {
    /// Builds a cloud from world positions, choosing the origin so `f32` offsets stay small.
    pub fn from_world_positions(world: &[[f64; 3]]) -> Self {
        let origin = choose_origin(world);
        let positions = world
            .iter()
            .map(|p| {
                [
                    (p[0] - origin.x) as f32,
                    (p[1] - origin.y) as f32,
                    (p[2] - origin.z) as f32,
                ]
            })
            .collect::<Vec<_>>();
        let len = positions.len();
        Self {
            origin,
            positions,
            labels: PointLabels::unlabeled(len),
            ..Self::default()
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether the cloud has no points.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// World position of point `i` in `f64`.
    pub fn world_position(&self, i: usize) -> Vector3<f64> {
        let p = self.positions[i];
        self.origin + Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))
    }

    /// Axis-aligned bounds in world coordinates, `None` for an empty cloud.
    pub fn bounds_world(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let (lo, hi) = bounds_f32(&self.positions)?;
        let to_world = |p: [f32; 3]| {
            self.origin + Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))
        };
        Some((to_world(lo), to_world(hi)))
    }

    /// A new cloud holding the points `indices` (in that order) with all their columns.
    pub fn select(&self, indices: &[usize]) -> Self {
        let pick = |v: &[[f32; 3]]| indices.iter().map(|&i| v[i]).collect::<Vec<_>>();
        let take = |values: &ScalarArray| match values {
            ScalarArray::I8(v) => ScalarArray::I8(indices.iter().map(|&i| v[i]).collect()),
            ScalarArray::U8(v) => ScalarArray::U8(indices.iter().map(|&i| v[i]).collect()),
            ScalarArray::I16(v) => ScalarArray::I16(indices.iter().map(|&i| v[i]).collect()),
            ScalarArray::U16(v) => ScalarArray::U16(indices.iter().map(|&i| v[i]).collect()),
            ScalarArray::I32(v) => ScalarArray::I32(indices.iter().map(|&i| v[i]).collect()),
            ScalarArray::U32(v) => ScalarArray::U32(indices.iter().map(|&i| v[i]).collect()),
            ScalarArray::F32(v) => ScalarArray::F32(indices.iter().map(|&i| v[i]).collect()),
            ScalarArray::F64(v) => ScalarArray::F64(indices.iter().map(|&i| v[i]).collect()),
        };
        let labels = &self.labels;
        Self {
            origin: self.origin,
            positions: pick(&self.positions),
            colors: self
                .colors
                .as_ref()
                .map(|c| indices.iter().map(|&i| c[i]).collect()),
            normals: self.normals.as_deref().map(pick),
            labels: PointLabels {
                class: indices.iter().map(|&i| labels.class[i]).collect(),
                instance: indices.iter().map(|&i| labels.instance[i]).collect(),
                source: indices.iter().map(|&i| labels.source[i]).collect(),
                confidence: indices.iter().map(|&i| labels.confidence[i]).collect(),
            },
            extras: self
                .extras
                .iter()
                .map(|e| ExtraProperty {
                    name: e.name.clone(),
                    values: take(&e.values),
                })
                .collect(),
        }
    }

    /// Bytes held per point by the resident columns (excluding preserved extras).
    pub fn resident_bytes_per_point(&self) -> f64 {
        let n = self.len().max(1) as f64;
        let bytes = self.positions.capacity() * size_of::<[f32; 3]>()
            + self
                .colors
                .as_ref()
                .map_or(0, |c| c.capacity() * size_of::<[u8; 3]>())
            + self
                .normals
                .as_ref()
                .map_or(0, |c| c.capacity() * size_of::<[f32; 3]>())
            + self.labels.class.capacity() * size_of::<u16>()
            + self.labels.instance.capacity() * size_of::<u32>()
            + self.labels.source.capacity() * size_of::<LabelSource>()
            + self.labels.confidence.capacity() * size_of::<f32>();
        bytes as f64 / n
    }
}

/// Min/max corners of a set of `f32` positions.
pub fn bounds_f32(positions: &[[f32; 3]]) -> Option<([f32; 3], [f32; 3])> {
    let first = *positions.first()?;
    Some(
        positions
            .iter()
            .fold((first, first), |(mut lo, mut hi), p| {
                for a in 0..3 {
                    lo[a] = lo[a].min(p[a]);
                    hi[a] = hi[a].max(p[a]);
                }
                (lo, hi)
            }),
    )
}

/// An origin for `f32` offsets: the bounding-box centre rounded to whole metres, so the
/// offsets of every point stay within the extent of the data.
pub fn choose_origin(world: &[[f64; 3]]) -> Vector3<f64> {
    let Some(first) = world.first() else {
        return Vector3::zeros();
    };
    let mut lo = *first;
    let mut hi = *first;
    for p in world {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    origin_of_bounds(lo, hi)
}

/// The origin [`choose_origin`] picks for data with these world bounds (for readers that
/// stream bounds instead of holding `f64` positions).
pub fn origin_of_bounds(lo: [f64; 3], hi: [f64; 3]) -> Vector3<f64> {
    Vector3::new(
        (0.5 * (lo[0] + hi[0])).round(),
        (0.5 * (lo[1] + hi[1])).round(),
        (0.5 * (lo[2] + hi[2])).round(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utm_sized_coordinates_keep_millimetre_precision() {
        // A 200 m tile at UTM zone 50N magnitudes (easting ~ 4.5e5, northing ~ 4.4e6).
        let world: Vec<[f64; 3]> = (0..1000)
            .map(|i| {
                let t = f64::from(i) * 0.2001;
                [451_234.567 + t, 4_412_345.678 - 0.5 * t, 812.345 + 0.01 * t]
            })
            .collect();
        let cloud = PointCloud::from_world_positions(&world);
        for (i, p) in world.iter().enumerate() {
            let back = cloud.world_position(i);
            for a in 0..3 {
                assert!(
                    (back[a] - p[a]).abs() < 1e-4,
                    "axis {a}: {} vs {}",
                    back[a],
                    p[a]
                );
            }
        }
        // Storing the same coordinates directly as f32 would lose them (ulp at 4.4e6 is 0.5 m).
        let naive = world[1][1] as f32;
        assert!((f64::from(naive) - world[1][1]).abs() > 1e-3);
    }

    #[test]
    fn full_annotated_point_fits_in_48_bytes() {
        let n = 10_000;
        let mut cloud = PointCloud::from_world_positions(&vec![[1.0, 2.0, 3.0]; n]);
        cloud.colors = Some(vec![[0; 3]; n]);
        cloud.normals = Some(vec![[0.0; 3]; n]);
        let per_point = cloud.resident_bytes_per_point();
        assert!(per_point <= 48.0, "{per_point} B/pt");
        assert!(
            per_point >= 38.0,
            "all columns must be counted, got {per_point}"
        );
    }
}
