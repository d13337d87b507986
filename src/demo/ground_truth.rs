//! Ground-truth objects: every merlon slot with its shape, true intact volume, true
//! volume after erosion, damage grade and — for missing merlons — the true position.
//!
//! Volumes are the divergence-theorem volumes of the closed merlon solids (exact for the
//! mesh that is written); the analytic intact volume is reported beside them. The
//! reference volume of a merlon is the intact volume of its shape, so
//! `volume_reduction_pct = 100·(1 − volume / reference)`. Grades follow seed 000: below
//! 30 % `none_slight`, 30–60 % `moderate`, above 60 % `severe`, missing `destroyed`.
//! The centroid of a present merlon is its solid's centroid; that of a missing merlon is
//! where the intact one's centroid would be.
//!
//! `paired_with` is the merlon opposite across the walkway when both exist; for a
//! missing merlon it is the present merlon opposite it (the "single object" from which
//! seed 000 localizes it), and empty when both are gone.

use std::fmt::Write as _;

use nalgebra::Vector3;
use serde_json::{Value, json};

use super::merlons::{Merlon, Shape, analytic_intact_volume};
use super::params::Layout;
use super::site::Site;
use crate::model::LabelSet;

/// Damage grade of a volume reduction in percent (seed 000's three levels).
pub fn grade(reduction_pct: f64) -> &'static str {
    if reduction_pct < 30.0 {
        "none_slight"
    } else if reduction_pct <= 60.0 {
        "moderate"
    } else {
        "severe"
    }
}

/// The true state of one merlon slot.
#[derive(Clone, Debug, PartialEq)]
pub struct MerlonTruth {
    /// Object (instance) id.
    pub id: u32,
    /// `outer` or `inner`.
    pub side: &'static str,
    /// Position along its row.
    pub index: usize,
    /// `convex` or `long_bar`.
    pub shape: Shape,
    /// Whether the merlon exists.
    pub present: bool,
    /// Centroid in world coordinates.
    pub centroid: Vector3<f64>,
    /// Closed-mesh volume of the intact shape (m³).
    pub intact_volume_m3: f64,
    /// Closed-mesh volume as built (m³), `None` when missing.
    pub volume_m3: Option<f64>,
    /// `none_slight`, `moderate`, `severe` or `destroyed`.
    pub grade: &'static str,
    /// See the module docs.
    pub paired_with: Option<u32>,
}

impl MerlonTruth {
    /// Volume reduction against the intact shape, in percent.
    pub fn reduction_pct(&self) -> Option<f64> {
        self.volume_m3
            .map(|v| 100.0 * (1.0 - v / self.intact_volume_m3))
    }
}

/// The truth of every merlon slot, by object id.
pub fn merlon_truths(site: &Site) -> Vec<MerlonTruth> {
    let n = site.layout.merlons_per_side;
    site.merlons
        .iter()
        .map(|m| {
            let opposite = if (m.id as usize) <= n {
                m.id + n as u32
            } else {
                m.id - n as u32
            };
            let opposite_present = site.merlon(opposite).is_some_and(Merlon::is_present);
            let (intact_volume, intact_centroid) = m.intact.volume_and_centroid();
            let (volume, centroid) = match &m.solid {
                Some(solid) => {
                    let (v, c) = solid.volume_and_centroid();
                    (Some(v), c)
                }
                None => (None, intact_centroid),
            };
            let reduction = volume.map(|v| 100.0 * (1.0 - v / intact_volume));
            MerlonTruth {
                id: m.id,
                side: m.side.name(),
                index: m.index,
                shape: m.shape,
                present: m.is_present(),
                centroid: m.placement.to_world(&centroid),
                intact_volume_m3: intact_volume,
                volume_m3: volume,
                grade: reduction.map_or("destroyed", grade),
                paired_with: opposite_present.then_some(opposite),
            }
        })
        .collect()
}

/// `gt/objects.csv`: SPEC §8's damage columns, then `intact_volume_m3,side,index`.
pub fn objects_csv(truths: &[MerlonTruth]) -> String {
    let mut out = String::from(
        "object_id,shape,status,centroid_x,centroid_y,centroid_z,volume_m3,reference_volume_m3,\
         volume_reduction_pct,grade,paired_with,intact_volume_m3,side,index\n",
    );
    let opt = |v: Option<f64>, digits: usize| v.map_or(String::new(), |v| format!("{v:.digits$}"));
    for t in truths {
        let reference = t.present.then_some(t.intact_volume_m3);
        let _ = writeln!(
            out,
            "{},{},{},{:.6},{:.6},{:.6},{},{},{},{},{},{:.9},{},{}",
            t.id,
            t.shape.name(),
            if t.present { "present" } else { "missing" },
            t.centroid.x,
            t.centroid.y,
            t.centroid.z,
            opt(t.volume_m3, 9),
            opt(reference, 9),
            opt(t.reduction_pct(), 4),
            t.grade,
            t.paired_with.map_or(String::new(), |p| p.to_string()),
            t.intact_volume_m3,
            t.side,
            t.index,
        );
    }
    out
}

/// The bounding box of every instance (merlon) seen in one photo, as a detector would
/// report it: `(instance id, [x0, y0, x1, y1])` in pixels, the far edges exclusive,
/// ascending by id.
pub fn instance_boxes(instance: &[u16], width: usize) -> Vec<(u16, [usize; 4])> {
    let mut boxes: std::collections::BTreeMap<u16, [usize; 4]> = Default::default();
    for (i, &id) in instance.iter().enumerate() {
        if id == 0 {
            continue;
        }
        let (x, y) = (i % width, i / width);
        let b = boxes.entry(id).or_insert([x, y, x + 1, y + 1]);
        *b = [b[0].min(x), b[1].min(y), b[2].max(x + 1), b[3].max(y + 1)];
    }
    boxes.into_iter().collect()
}

/// What `gt/boxes.json` lists for one photo: its file name, width, height and
/// [`instance_boxes`].
pub type PhotoBoxes = (String, usize, usize, Vec<(u16, [usize; 4])>);

/// `gt/boxes.json`: the merlons' boxes in every photo as COCO detections (`category_id`
/// the merlon class), the input of `ashlar segment images --boxes`.
pub fn boxes_coco(photos: &[PhotoBoxes]) -> Value {
    let images: Vec<Value> = photos
        .iter()
        .enumerate()
        .map(
            |(k, (name, w, h, _))| json!({"id": k + 1, "file_name": name, "width": w, "height": h}),
        )
        .collect();
    let annotations: Vec<Value> = photos
        .iter()
        .enumerate()
        .flat_map(|(k, (_, _, _, boxes))| {
            boxes.iter().map(move |(id, [x0, y0, x1, y1])| {
                json!({
                    "image_id": k + 1,
                    "category_id": crate::model::labels::class_id::MERLON,
                    "bbox": [x0, y0, x1 - x0, y1 - y0],
                    "area": (x1 - x0) * (y1 - y0),
                    "merlon": id,
                })
            })
        })
        .enumerate()
        .map(|(n, mut a)| {
            a["id"] = json!(n + 1);
            a
        })
        .collect();
    json!({
        "images": images,
        "annotations": annotations,
        "categories": [{"id": crate::model::labels::class_id::MERLON, "name": "merlon"}],
    })
}

/// `gt/objects.json`: the merlons plus everything else a test may want to know.
pub fn objects_json(site: &Site, truths: &[MerlonTruth], image_names: &[String]) -> Value {
    let layout: &Layout = &site.layout;
    let labels = LabelSet::heritage_default();
    let v3 = |v: &Vector3<f64>| json!([v.x, v.y, v.z]);
    let merlons: Vec<Value> = truths
        .iter()
        .map(|t| {
            json!({
                "object_id": t.id, "side": t.side, "index": t.index, "shape": t.shape.name(),
                "status": if t.present { "present" } else { "missing" },
                "centroid": v3(&t.centroid),
                "intact_volume_m3": t.intact_volume_m3,
                "volume_m3": t.volume_m3,
                "reference_volume_m3": t.present.then_some(t.intact_volume_m3),
                "volume_reduction_pct": t.reduction_pct(),
                "grade": t.grade, "paired_with": t.paired_with,
            })
        })
        .collect();
    let shape = |s: Shape| {
        let intact = super::merlons::intact_solid(s, layout).volume();
        json!({ "intact_volume_m3": intact, "analytic_intact_volume_m3": analytic_intact_volume(s, layout) })
    };
    let patches: Vec<Value> = site
        .patches
        .iter()
        .enumerate()
        .map(|(k, p)| {
            json!({
                "index": k, "class": p.class,
                "class_name": labels.get(p.class).map_or("", |c| c.name.as_str()),
                "structure": format!("{:?}", p.structure),
                "centre": v3(&p.centre), "radius_m": p.radius, "roughness": p.roughness, "note": p.note,
            })
        })
        .collect();
    let missing: Vec<Value> = truths
        .iter()
        .filter(|t| !t.present)
        .map(|t| json!({ "object_id": t.id, "shape": t.shape.name(), "centroid": v3(&t.centroid) }))
        .collect();
    let b = &site.bridge;
    json!({
        "format": "ashlar-demo-truth",
        "version": 1,
        "seed": site.seed,
        "frame": "world metres, z up, right-handed",
        "grade_thresholds_pct": [30.0, 60.0],
        "labelling_rule": "class = first anomaly patch of the point's structure containing it, else MERLON on merlons, STONE on wall and bridge, 0 on ground and sky; instance = merlon object id on merlons, else 0 (independent of class); mesh triangles use the rule at their centroid",
        "classes": labels.classes.iter().map(|c| json!({ "id": c.id, "name": c.name, "color": c.color })).collect::<Vec<_>>(),
        "shapes": { "convex": shape(Shape::Convex), "long_bar": shape(Shape::LongBar) },
        "merlons": merlons,
        "missing": missing,
        "patches": patches,
        "wall": {
            "centreline_radius_m": layout.radius, "grade": layout.grade, "length_m": layout.length(),
            "width_m": layout.wall_width, "walkway_height_m": layout.body_height,
            "parapet_height_m": layout.parapet_height, "parapet_thickness_m": layout.parapet_thickness,
        },
        "bridge": {
            "origin": v3(&b.origin), "span_axis": v3(&b.span_axis), "depth_axis": v3(&b.depth_axis),
            "vault_radius_m": b.radius, "springing_height_m": b.springing, "deck_height_m": b.deck,
        },
        "images": image_names,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two instances in a 4 × 3 picture, boxes worked out by hand.
    #[test]
    fn instance_boxes_span_each_instance_and_are_exclusive_at_the_far_edge() {
        #[rustfmt::skip]
        let instance = [
            0, 5, 5, 0,
            0, 5, 0, 2,
            0, 0, 0, 2,
        ];
        assert_eq!(
            instance_boxes(&instance, 4),
            vec![(2, [3, 1, 4, 3]), (5, [1, 0, 3, 2])]
        );
        let coco = boxes_coco(&[("a.jpg".into(), 4, 3, instance_boxes(&instance, 4))]);
        assert_eq!(coco["annotations"][1]["bbox"], json!([1, 0, 2, 2]));
        assert_eq!(coco["annotations"][1]["id"], 2);
    }

    #[test]
    fn grades_follow_seed_000_thresholds() {
        assert_eq!(grade(0.0), "none_slight");
        assert_eq!(grade(29.9), "none_slight");
        assert_eq!(grade(30.0), "moderate");
        assert_eq!(grade(60.0), "moderate");
        assert_eq!(grade(60.1), "severe");
    }
}
