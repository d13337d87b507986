//! Damage grades from volume reduction (seed 000 §2.3, §3.3, Table 4).
//!
//! `reduction = 100 · (1 − V / V_ref)`, clamped to `[0, 100]`, against a reference undamaged
//! volume per shape class: the mean volume of user-chosen objects, or, automatically, one of
//! the class's most complete members — the median member of its largest third by volume
//! (intact objects are the large ones, and the median skips a few oversized segmentation
//! errors); a damaged member is never the reference of a class where a third is intact.
//! Grades:
//! `< moderate_from_pct` none/slight, up to `severe_above_pct` moderate, above it severe;
//! missing objects are destroyed.

use serde::{Deserialize, Serialize};

/// Damage degree of one object.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Grade {
    /// Volume reduction below 30 %.
    NoneSlight,
    /// 30–60 %.
    Moderate,
    /// Above 60 %.
    Severe,
    /// Missing (collapsed) object.
    Destroyed,
}

impl Grade {
    /// All grades in table order.
    pub const ALL: [Grade; 4] = [
        Self::NoneSlight,
        Self::Moderate,
        Self::Severe,
        Self::Destroyed,
    ];

    /// The colour the table, the report and the 3D view show the grade in (sRGB).
    pub fn color(self) -> [u8; 3] {
        match self {
            Self::NoneSlight => [67, 160, 71],
            Self::Moderate => [251, 192, 45],
            Self::Severe => [229, 57, 53],
            Self::Destroyed => [94, 53, 177],
        }
    }

    /// The CSV spelling (SPEC §8).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::NoneSlight => "none_slight",
            Self::Moderate => "moderate",
            Self::Severe => "severe",
            Self::Destroyed => "destroyed",
        }
    }
}

/// The colour an ungraded (unmatched) object is shown in (sRGB, blue-grey).
pub const UNGRADED_COLOR: [u8; 3] = [96, 125, 139];

/// The colour of a grade, or of no grade ([`UNGRADED_COLOR`]).
pub fn grade_color(grade: Option<Grade>) -> [u8; 3] {
    grade.map_or(UNGRADED_COLOR, Grade::color)
}

/// A user-chosen reference for one shape class.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShapeReference {
    /// Shape class name.
    pub shape: String,
    /// Ids of undamaged objects whose mean volume is the reference.
    pub object_ids: Vec<u32>,
}

/// Thresholds and references.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GradeParams {
    /// Reductions from this percentage on are moderate.
    pub moderate_from_pct: f64,
    /// Reductions above this percentage are severe.
    pub severe_above_pct: f64,
    /// User-chosen references; shapes without one get the automatic reference.
    pub references: Vec<ShapeReference>,
}

impl Default for GradeParams {
    fn default() -> Self {
        Self {
            moderate_from_pct: 30.0,
            severe_above_pct: 60.0,
            references: Vec::new(),
        }
    }
}

/// Where a reference volume came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceSource {
    /// This member: the median of the class's largest third.
    Auto {
        /// The reference object.
        object_id: u32,
    },
    /// Mean of these objects.
    Objects(Vec<u32>),
}

impl ReferenceSource {
    /// For people: `object 7 (automatic)`, `objects 3, 4 (chosen)`.
    pub fn describe(&self) -> String {
        match self {
            Self::Auto { object_id } => format!("object {object_id} (automatic)"),
            Self::Objects(ids) => {
                let list: Vec<String> = ids.iter().map(u32::to_string).collect();
                format!("objects {} (chosen)", list.join(", "))
            }
        }
    }
}

/// The reference volume of one shape class.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReferenceVolume {
    /// Shape class name.
    pub shape: String,
    /// Reference (undamaged) volume, m³.
    pub volume_m3: f64,
    /// How it was chosen.
    pub source: ReferenceSource,
}

/// A [`ShapeReference::shape`] that applies to every shape: each shape class takes the
/// listed ids that belong to it (what `ashlar damage --reference IDS` passes).
pub const ANY_SHAPE: &str = "*";

/// The automatic reference: the index of the median member of the largest `⌈n/3⌉`
/// volumes (the larger of the two middle ones for an even count).
pub fn auto_reference(volumes: &[f64]) -> Option<usize> {
    let mut order: Vec<usize> = (0..volumes.len())
        .filter(|&i| volumes[i].is_finite() && volumes[i] > 0.0)
        .collect();
    order.sort_by(|&a, &b| volumes[b].total_cmp(&volumes[a]).then(a.cmp(&b)));
    let top = order.len().div_ceil(3);
    (top > 0).then(|| order[(top - 1) / 2])
}

/// Reference volumes for every shape of `objects` (`(id, shape, volume)`), sorted by shape.
/// A user reference whose ids match no object falls back to the automatic one.
pub fn reference_volumes(
    objects: &[(u32, String, f64)],
    params: &GradeParams,
) -> Vec<ReferenceVolume> {
    let mut shapes: Vec<&String> = objects.iter().map(|o| &o.1).collect();
    shapes.sort();
    shapes.dedup();
    shapes
        .into_iter()
        .filter_map(|shape| {
            let user = params
                .references
                .iter()
                .find(|r| &r.shape == shape || r.shape == ANY_SHAPE)
                .and_then(|r| {
                    let chosen: Vec<f64> = objects
                        .iter()
                        .filter(|o| r.object_ids.contains(&o.0) && &o.1 == shape && o.2 > 0.0)
                        .map(|o| o.2)
                        .collect();
                    (!chosen.is_empty()).then(|| ReferenceVolume {
                        shape: shape.clone(),
                        volume_m3: chosen.iter().sum::<f64>() / chosen.len() as f64,
                        source: ReferenceSource::Objects(r.object_ids.clone()),
                    })
                });
            user.or_else(|| {
                let class: Vec<&(u32, String, f64)> =
                    objects.iter().filter(|o| &o.1 == shape).collect();
                let volumes: Vec<f64> = class.iter().map(|o| o.2).collect();
                auto_reference(&volumes).map(|i| ReferenceVolume {
                    shape: shape.clone(),
                    volume_m3: class[i].2,
                    source: ReferenceSource::Auto {
                        object_id: class[i].0,
                    },
                })
            })
        })
        .collect()
}

/// Volume reduction in percent, clamped to `[0, 100]`; `None` without a usable reference.
pub fn volume_reduction_pct(volume_m3: f64, reference_m3: f64) -> Option<f64> {
    (reference_m3 > 0.0 && volume_m3.is_finite())
        .then(|| (100.0 * (1.0 - volume_m3 / reference_m3)).clamp(0.0, 100.0))
}

/// The grade of a present object with this reduction.
pub fn grade_for(reduction_pct: f64, params: &GradeParams) -> Grade {
    if reduction_pct < params.moderate_from_pct {
        Grade::NoneSlight
    } else if reduction_pct <= params.severe_above_pct {
        Grade::Moderate
    } else {
        Grade::Severe
    }
}

/// One row of the statistics table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GradeCount {
    /// The grade.
    pub grade: Grade,
    /// Number of objects.
    pub count: usize,
    /// Share of all objects (present and missing), percent.
    pub percent: f64,
}

/// Seed 000 Table 4, with the destroyed (missing) objects as a fourth row.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GradeStatistics {
    /// Number of objects in the table, graded or not.
    pub total: usize,
    /// One row per grade, in [`Grade::ALL`] order.
    pub rows: Vec<GradeCount>,
    /// Objects without a grade (their shape matched no class).
    pub ungraded: usize,
}

/// Counts and percentages per grade; `None` is an ungraded object.
pub fn grade_statistics(grades: &[Option<Grade>]) -> GradeStatistics {
    let total = grades.len();
    let rows = Grade::ALL
        .iter()
        .map(|&g| {
            let count = grades.iter().filter(|&&x| x == Some(g)).count();
            GradeCount {
                grade: g,
                count,
                percent: if total > 0 {
                    100.0 * count as f64 / total as f64
                } else {
                    0.0
                },
            }
        })
        .collect();
    GradeStatistics {
        total,
        rows,
        ungraded: grades.iter().filter(|g| g.is_none()).count(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds_follow_the_paper() {
        let p = GradeParams::default();
        assert_eq!(grade_for(29.99, &p), Grade::NoneSlight);
        assert_eq!(grade_for(30.0, &p), Grade::Moderate);
        assert_eq!(grade_for(60.0, &p), Grade::Moderate);
        assert_eq!(grade_for(60.01, &p), Grade::Severe);
        assert_eq!(volume_reduction_pct(0.75, 1.0), Some(25.0));
        assert_eq!(volume_reduction_pct(1.2, 1.0), Some(0.0));
        assert_eq!(volume_reduction_pct(1.0, 0.0), None);
    }

    #[test]
    fn auto_reference_is_the_median_of_the_top_third() {
        // Nine volumes: top third {1.3 (outlier), 1.01, 1.0} → median 1.01, index 7.
        let v = [0.5, 1.0, 0.98, 0.2, 1.3, 0.9, 0.97, 1.01, 0.7];
        assert_eq!(auto_reference(&v), Some(7));
        assert_eq!(auto_reference(&[]), None);
        assert_eq!(auto_reference(&[2.0]), Some(0));
        // A class of three with one eroded member: the reference is an intact one.
        assert_eq!(auto_reference(&[1.0, 0.33, 0.99]), Some(0));
        // Six: top two {1.0, 0.99} → the larger.
        assert_eq!(auto_reference(&[0.2, 0.99, 0.5, 1.0, 0.4, 0.3]), Some(3));
    }

    #[test]
    fn user_references_win_and_unknown_ids_fall_back() {
        let objects = vec![
            (1, "a".to_string(), 1.0),
            (2, "a".to_string(), 0.5),
            (3, "b".to_string(), 2.0),
        ];
        let params = GradeParams {
            references: vec![
                ShapeReference {
                    shape: "a".into(),
                    object_ids: vec![2],
                },
                ShapeReference {
                    shape: "b".into(),
                    object_ids: vec![99],
                },
            ],
            ..GradeParams::default()
        };
        let refs = reference_volumes(&objects, &params);
        assert_eq!(refs[0].volume_m3, 0.5);
        assert_eq!(refs[0].source, ReferenceSource::Objects(vec![2]));
        assert_eq!(refs[1].volume_m3, 2.0);
        assert_eq!(refs[1].source, ReferenceSource::Auto { object_id: 3 });
    }

    #[test]
    fn statistics_match_table_4_layout() {
        // Seed 000 Table 4: 33 / 2 / 1 of 36.
        let mut grades = vec![Some(Grade::NoneSlight); 33];
        grades.extend([
            Some(Grade::Moderate),
            Some(Grade::Moderate),
            Some(Grade::Severe),
        ]);
        let s = grade_statistics(&grades);
        assert_eq!(s.total, 36);
        assert_eq!(s.rows[0].count, 33);
        assert!((s.rows[0].percent - 91.67).abs() < 0.01);
        assert!((s.rows[1].percent - 5.56).abs() < 0.01);
        assert!((s.rows[2].percent - 2.78).abs() < 0.01);
        assert_eq!((s.rows[3].count, s.ungraded), (0, 0));
        let s = grade_statistics(&[Some(Grade::Destroyed), None]);
        assert_eq!((s.total, s.rows[3].count, s.ungraded), (2, 1, 1));
        assert!((s.rows[3].percent - 50.0).abs() < 1e-12);
    }
}
