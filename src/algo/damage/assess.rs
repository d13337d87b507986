//! The whole damage assessment: objects → up axis, volumes, shape classes, references,
//! grades, symmetry, missing objects → one table (SPEC §8 damage CSV) and grade statistics.
//!
//! Nothing here assumes metres or z up: the up axis is given or detected ([`super::up_axis`]),
//! every tolerance is a ratio of the objects' own sizes, and volumes are converted to m³
//! with the scene's unit (`scene_unit_m`, metres per scene unit) only when reported.

use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::footprint::footprint;
use super::geometry::random_subset;
use super::grades::{
    Grade, GradeParams, GradeStatistics, ReferenceSource, ReferenceVolume, grade_for,
    grade_statistics, reference_volumes, volume_reduction_pct,
};
use super::missing::MissingSource;
use super::object::ObjectGeometry;
use super::seal::SealParams;
use super::shapes::{ShapeClass, ShapeParams, classify_shapes};
use super::symmetry::{Side, SymmetryObject, SymmetryParams, analyze_symmetry};
use super::up_axis::detect_up;
use super::volume::{ObjectMeasurement, measure_object};

/// All options of [`assess_damage`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DamageParams {
    /// The scene's up direction; `None` detects it from the objects.
    pub up: Option<Vector3<f64>>,
    /// Metres per scene unit (0.01 for a scene in centimetres), for the reported volumes.
    pub scene_unit_m: f64,
    /// Sealing and base plane.
    pub seal: SealParams,
    /// Automatic shape classes.
    pub shapes: ShapeParams,
    /// Thresholds and reference objects.
    pub grades: GradeParams,
    /// Symmetry surface and missing objects.
    pub symmetry: SymmetryParams,
    /// Skip the symmetry analysis (no pairs, no missing objects).
    pub skip_symmetry: bool,
}

impl Default for DamageParams {
    fn default() -> Self {
        Self {
            up: None,
            scene_unit_m: 1.0,
            seal: SealParams::default(),
            shapes: ShapeParams::default(),
            grades: GradeParams::default(),
            symmetry: SymmetryParams::default(),
            skip_symmetry: false,
        }
    }
}

/// Where the up axis of a report came from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UpSource {
    /// Given by the caller (`--up`).
    Given,
    /// Detected from the objects, with the detector's score.
    Detected {
        /// Median open-below score (see `up_axis`).
        score: f64,
    },
    /// Not detectable: world +z assumed.
    #[default]
    Assumed,
}

/// Whether an object was measured or inferred.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectStatus {
    /// Segmented and measured.
    Present,
    /// Inferred from the wall's symmetry or spacing.
    Missing,
}

impl ObjectStatus {
    /// The CSV spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Present => "present",
            Self::Missing => "missing",
        }
    }
}

/// One row of the damage table (SPEC §8 column order, plus the side for JSON).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DamageRow {
    /// Object id (input id; missing objects get ids above the largest input id).
    pub object_id: u32,
    /// Shape class (`unmatched` when like no class).
    pub shape: String,
    /// Present or missing.
    pub status: ObjectStatus,
    /// Centroid (missing: estimated), world.
    pub centroid: [f64; 3],
    /// Sealed volume, m³ (missing: none).
    pub volume_m3: Option<f64>,
    /// Reference volume of the shape class, m³ (missing: none).
    pub reference_volume_m3: Option<f64>,
    /// Volume reduction, percent (missing: none).
    pub volume_reduction_pct: Option<f64>,
    /// Damage grade (`None` for an unmatched object: there is nothing to compare it with).
    pub grade: Option<Grade>,
    /// The paired object on the other side (missing: the object it was mirrored from).
    pub paired_with: Option<u32>,
    /// Side of the wall, when the symmetry analysis ran.
    pub side: Option<Side>,
}

/// The result of [`assess_damage`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DamageReport {
    /// Present objects in input order, then missing ones along the wall.
    pub rows: Vec<DamageRow>,
    /// Seed 000 Table 4 (with destroyed = missing).
    pub statistics: GradeStatistics,
    /// Reference volume per shape class.
    pub references: Vec<ReferenceVolume>,
    /// Wall width between the facades, metres.
    pub wall_width_m: Option<f64>,
    /// Things the user should know (skipped objects, no symmetry, …).
    pub notes: Vec<String>,
    /// The up axis used.
    pub up: [f64; 3],
    /// How it was chosen.
    pub up_source: UpSource,
    /// The options the report was made with (thresholds, references, classes, units).
    pub params: Option<DamageParams>,
}

/// Samples kept per object for extents in the symmetry analysis.
const SYMMETRY_SAMPLES: usize = 2000;

/// Assesses the damage of a set of objects (see the module docs of `algo::damage`).
pub fn assess_damage(objects: &[ObjectGeometry], params: &DamageParams) -> DamageReport {
    let mut report = DamageReport::default();
    let usable: Vec<&ObjectGeometry> = objects
        .iter()
        .filter(|o| {
            let ok = !o.positions().is_empty();
            if !ok {
                report
                    .notes
                    .push(format!("object {} has no geometry and was skipped", o.id));
            }
            ok
        })
        .collect();
    let (up, up_source) = resolve_up(&usable, params.up, &mut report.notes);
    let mut params = params.clone();
    params.up = Some(up);
    params.seal.up = up;
    params.symmetry.up = up;
    let volume_scale = params.scene_unit_m.powi(3);
    let measured: Vec<ObjectMeasurement> = usable
        .par_iter()
        .map(|o| measure_object(o, &params.seal))
        .collect();
    let shapes = object_shapes(&usable, &measured, &up, &params.shapes);
    let unmatched = shapes
        .iter()
        .filter(|s| matches!(s, ShapeClass::Unmatched))
        .count();
    if unmatched > 0 {
        report.notes.push(format!(
            "{unmatched} object(s) match no shape class (footprint unlike every class of at \
             least {} objects): listed as unmatched, without a grade",
            params.shapes.min_class_size
        ));
    }
    let volumes: Vec<(u32, String, f64)> = usable
        .iter()
        .zip(&measured)
        .zip(&shapes)
        .filter_map(|((o, m), s)| match s {
            ShapeClass::Class(name) => Some((o.id, name.clone(), m.volume.volume_m3)),
            ShapeClass::Unmatched => None,
        })
        .collect();
    report.references = reference_volumes(&volumes, &params.grades);
    for r in &mut report.references {
        r.volume_m3 *= volume_scale;
    }
    for ((o, m), shape) in usable.iter().zip(&measured).zip(&shapes) {
        let volume = m.volume.volume_m3 * volume_scale;
        let reference = report
            .references
            .iter()
            .find(|r| matches!(shape, ShapeClass::Class(name) if *name == r.shape))
            .map(|r| r.volume_m3);
        let reduction = reference.and_then(|r| volume_reduction_pct(volume, r));
        report.rows.push(DamageRow {
            object_id: o.id,
            shape: shape.name().to_owned(),
            status: ObjectStatus::Present,
            centroid: m.volume.centroid.into(),
            volume_m3: Some(volume),
            reference_volume_m3: reference,
            volume_reduction_pct: reduction,
            grade: reduction.map(|r| grade_for(r, &params.grades)),
            paired_with: None,
            side: None,
        });
    }
    if !params.skip_symmetry {
        let names: Vec<String> = shapes.iter().map(|s| s.name().to_owned()).collect();
        add_symmetry(&mut report, &usable, &measured, &names, &params.symmetry);
    }
    let grades: Vec<Option<Grade>> = report.rows.iter().map(|r| r.grade).collect();
    report.statistics = grade_statistics(&grades);
    report.up = up.into();
    report.up_source = up_source;
    report.params = Some(params);
    report
}

/// The given up axis, else the detected one, else +z with a note.
fn resolve_up(
    objects: &[&ObjectGeometry],
    given: Option<Vector3<f64>>,
    notes: &mut Vec<String>,
) -> (Vector3<f64>, UpSource) {
    if let Some(up) = given.and_then(|u| u.try_normalize(1e-12)) {
        return (up, UpSource::Given);
    }
    let surfaces: Vec<&[Vector3<f64>]> = objects.iter().map(|o| o.positions()).collect();
    match detect_up(&surfaces) {
        Some(found) => (found.up, UpSource::Detected { score: found.score }),
        None => {
            notes.push(
                "the up axis could not be told from the objects: +z assumed (pass --up X,Y,Z)"
                    .into(),
            );
            (Vector3::z(), UpSource::Assumed)
        }
    }
}

fn object_shapes(
    objects: &[&ObjectGeometry],
    measured: &[ObjectMeasurement],
    up: &Vector3<f64>,
    params: &ShapeParams,
) -> Vec<ShapeClass> {
    let unknown: Vec<usize> = (0..objects.len())
        .filter(|&i| objects[i].shape.is_none())
        .collect();
    let footprints: Vec<_> = unknown
        .iter()
        .map(|&i| {
            footprint(
                objects[i].positions(),
                up,
                measured[i].base_plane.as_ref(),
                params.footprint_band,
            )
        })
        .collect();
    let classified = classify_shapes(&footprints, params);
    let mut shapes: Vec<ShapeClass> = objects
        .iter()
        .map(|o| ShapeClass::Class(o.shape.clone().unwrap_or_default()))
        .collect();
    for (&i, class) in unknown.iter().zip(classified) {
        shapes[i] = class;
    }
    shapes
}

/// Per object, the centroid height above the base of its shape class's reference objects
/// (their mean): how high an intact member's centroid stands. `None` for an object of no
/// class or whose reference has no measured height.
fn intact_heights(
    report: &DamageReport,
    objects: &[&ObjectGeometry],
    measured: &[ObjectMeasurement],
    shapes: &[String],
) -> Vec<Option<f64>> {
    let height_of = |id: u32| {
        objects
            .iter()
            .position(|o| o.id == id)
            .and_then(|k| measured[k].centroid_height_m)
    };
    shapes
        .iter()
        .map(|shape| {
            let reference = report.references.iter().find(|r| r.shape == *shape)?;
            let ids = match &reference.source {
                ReferenceSource::Auto { object_id } => vec![*object_id],
                ReferenceSource::Objects(ids) => ids.clone(),
            };
            let heights: Vec<f64> = ids.into_iter().filter_map(height_of).collect();
            (!heights.is_empty()).then(|| heights.iter().sum::<f64>() / heights.len() as f64)
        })
        .collect()
}

fn add_symmetry(
    report: &mut DamageReport,
    objects: &[&ObjectGeometry],
    measured: &[ObjectMeasurement],
    shapes: &[String],
    params: &SymmetryParams,
) {
    let intact = intact_heights(report, objects, measured, shapes);
    let inputs: Vec<SymmetryObject> = objects
        .iter()
        .zip(measured)
        .zip(intact)
        .map(|((o, m), intact_height_m)| SymmetryObject {
            centroid: m.volume.centroid,
            points: random_subset(o.positions(), SYMMETRY_SAMPLES),
            centroid_height_m: m.centroid_height_m,
            intact_height_m,
        })
        .collect();
    let sym = analyze_symmetry(&inputs, params);
    if sym.surface.is_none() {
        report.notes.push(
            "no symmetry surface (objects do not form two rows): missing objects were not located"
                .into(),
        );
    }
    report.wall_width_m = sym.width_m;
    for (i, row) in report.rows.iter_mut().enumerate() {
        row.side = sym.sides.get(i).copied();
        row.paired_with = sym
            .partners
            .get(i)
            .copied()
            .flatten()
            .map(|j| objects[j].id);
    }
    let first_id = objects.iter().map(|o| o.id).max().unwrap_or(0) + 1;
    for (next_id, m) in (first_id..).zip(&sym.missing) {
        let shape = m.shape_from.map_or_else(String::new, |j| shapes[j].clone());
        report.rows.push(DamageRow {
            object_id: next_id,
            shape,
            status: ObjectStatus::Missing,
            centroid: m.centroid.into(),
            volume_m3: None,
            reference_volume_m3: None,
            volume_reduction_pct: None,
            grade: Some(Grade::Destroyed),
            paired_with: match m.source {
                MissingSource::Mirrored(j) => Some(objects[j].id),
                MissingSource::Spacing => None,
            },
            side: Some(m.side),
        });
    }
}
