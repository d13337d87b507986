//! Shape classes of repetitive objects when the caller supplies none (seed 000 §4.1.2: a
//! curved merlon row and a long-bar row), from what damage does not change (SPEC §5.8).
//!
//! Each object is described by its [`Footprint`]: the length and depth of its base. Erosion
//! lowers and rounds an object but leaves its base, so an eroded merlon keeps the footprint
//! of its intact neighbours. Two objects are alike when both sides differ by at most
//! `tolerance` (relative); classes are the groups linked by likeness (single linkage). A
//! group smaller than `min_class_size` is not a class: its members join the nearest class
//! within twice the tolerance, or stay *unmatched* — reported as such, never made their own
//! reference. (When no group reaches the minimum, as on a wall of very few objects, every
//! group is a class.) A class is called `long_bar` when its median length is at least
//! `long_bar_aspect` times its tallest member's height, else `merlon`; repeated names get
//! `_2`, `_3`, … in order of increasing length.

use serde::{Deserialize, Serialize};

use super::footprint::Footprint;
use super::geometry::median;

/// Options of [`classify_shapes`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShapeParams {
    /// Largest relative difference of length and of depth between two alike objects.
    pub tolerance: f64,
    /// Fewest members of a class.
    pub min_class_size: usize,
    /// Length / height ratio from which a class is a long bar.
    pub long_bar_aspect: f64,
    /// Height band (fraction of the object's height) whose outline is the footprint.
    pub footprint_band: f64,
}

impl Default for ShapeParams {
    fn default() -> Self {
        Self {
            tolerance: 0.2,
            min_class_size: 3,
            long_bar_aspect: 2.0,
            footprint_band: 0.25,
        }
    }
}

/// Where an object was classified.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ShapeClass {
    /// A member of this class.
    Class(String),
    /// Like no class (see the module docs).
    Unmatched,
}

/// The name written for unmatched objects.
pub const UNMATCHED: &str = "unmatched";

impl ShapeClass {
    /// The class name, or [`UNMATCHED`].
    pub fn name(&self) -> &str {
        match self {
            Self::Class(name) => name,
            Self::Unmatched => UNMATCHED,
        }
    }
}

/// Distance between two footprints: the larger log-ratio of their lengths and depths.
fn unlikeness(a: &Footprint, b: &Footprint) -> f64 {
    let log_ratio = |x: f64, y: f64| (x.max(1e-300) / y.max(1e-300)).ln().abs();
    log_ratio(a.length, b.length).max(log_ratio(a.depth, b.depth))
}

/// One class per object (see the module docs); `None` footprints (degenerate objects) are
/// unmatched.
pub fn classify_shapes(footprints: &[Option<Footprint>], params: &ShapeParams) -> Vec<ShapeClass> {
    let valid: Vec<usize> = (0..footprints.len())
        .filter(|&i| footprints[i].is_some())
        .collect();
    let fp = |i: usize| {
        footprints[i]
            .as_ref()
            .expect("filtered to valid footprints")
    };
    let alike = (1.0 + params.tolerance).ln();
    let groups = single_linkage(&valid, |a, b| unlikeness(fp(a), fp(b)) <= alike);
    let big: Vec<&Vec<usize>> = groups
        .iter()
        .filter(|g| g.len() >= params.min_class_size)
        .collect();
    let classes: Vec<Vec<usize>> = if big.is_empty() {
        groups.clone()
    } else {
        let mut classes: Vec<Vec<usize>> = big.into_iter().cloned().collect();
        let typical: Vec<Footprint> = classes.iter().map(|c| median_footprint(c, &fp)).collect();
        let mut joins: Vec<(usize, usize)> = Vec::new();
        for group in groups.iter().filter(|g| g.len() < params.min_class_size) {
            for &i in group {
                let nearest = typical
                    .iter()
                    .enumerate()
                    .map(|(c, t)| (c, unlikeness(fp(i), t)))
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                if let Some((c, d)) = nearest
                    && d <= (1.0 + 2.0 * params.tolerance).ln()
                {
                    joins.push((c, i));
                }
            }
        }
        for (c, i) in joins {
            classes[c].push(i);
        }
        classes
    };
    let mut named: Vec<(f64, &Vec<usize>)> = classes
        .iter()
        .map(|c| (median_footprint(c, &fp).length, c))
        .collect();
    named.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = vec![ShapeClass::Unmatched; footprints.len()];
    let mut used: Vec<&str> = Vec::new();
    for (length, class) in named {
        let height = class.iter().map(|&i| fp(i).height).fold(0.0, f64::max);
        let base = if height > 0.0 && length >= params.long_bar_aspect * height {
            "long_bar"
        } else {
            "merlon"
        };
        let repeats = used.iter().filter(|u| **u == base).count();
        used.push(base);
        let name = if repeats == 0 {
            base.to_owned()
        } else {
            format!("{base}_{}", repeats + 1)
        };
        for &i in class {
            out[i] = ShapeClass::Class(name.clone());
        }
    }
    out
}

/// Median length, depth and height of some objects' footprints.
fn median_footprint<'a>(members: &[usize], fp: &impl Fn(usize) -> &'a Footprint) -> Footprint {
    let pick = |f: fn(&Footprint) -> f64| {
        let values: Vec<f64> = members.iter().map(|&i| f(fp(i))).collect();
        median(&values).unwrap_or(0.0)
    };
    Footprint {
        length: pick(|f| f.length),
        depth: pick(|f| f.depth),
        fill: pick(|f| f.fill),
        height: pick(|f| f.height),
    }
}

/// Connected groups of `items` under the `linked` relation, each in input order, groups in
/// order of their first member.
fn single_linkage(items: &[usize], linked: impl Fn(usize, usize) -> bool) -> Vec<Vec<usize>> {
    let mut parent: Vec<usize> = (0..items.len()).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for a in 0..items.len() {
        for b in a + 1..items.len() {
            if linked(items[a], items[b]) {
                let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
                parent[ra.max(rb)] = ra.min(rb);
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut group_of_root: Vec<Option<usize>> = vec![None; items.len()];
    for (a, &item) in items.iter().enumerate() {
        let r = root(&mut parent, a);
        let g = *group_of_root[r].get_or_insert_with(|| {
            groups.push(Vec::new());
            groups.len() - 1
        });
        groups[g].push(item);
    }
    groups
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(length: f64, depth: f64, height: f64) -> Option<Footprint> {
        Some(Footprint {
            length,
            depth,
            fill: 1.0,
            height,
        })
    }

    fn names(classes: &[ShapeClass]) -> Vec<&str> {
        classes.iter().map(ShapeClass::name).collect()
    }

    #[test]
    fn eroded_objects_stay_in_the_class_of_their_footprint() {
        // Two merlon shapes; the third object lost two thirds of its height.
        let fps = [
            f(1.0, 0.5, 0.8),
            f(2.0, 0.6, 0.6),
            f(1.02, 0.49, 0.27),
            f(1.97, 0.61, 0.2),
            f(0.98, 0.5, 0.79),
            f(2.02, 0.6, 0.59),
        ];
        let classes = classify_shapes(&fps, &ShapeParams::default());
        assert_eq!(
            names(&classes),
            [
                "merlon", "long_bar", "merlon", "long_bar", "merlon", "long_bar"
            ]
        );
    }

    #[test]
    fn an_object_like_no_class_is_unmatched_not_a_class_of_its_own() {
        let mut fps = vec![f(1.0, 0.5, 0.8); 4];
        fps.push(f(3.0, 1.5, 0.8)); // a buttress labelled by mistake
        fps.push(f(1.3, 0.55, 0.5)); // a chipped merlon: within twice the tolerance
        fps.push(None);
        let classes = classify_shapes(&fps, &ShapeParams::default());
        assert_eq!(
            names(&classes),
            [
                "merlon", "merlon", "merlon", "merlon", UNMATCHED, "merlon", UNMATCHED
            ]
        );
    }

    #[test]
    fn small_walls_keep_their_groups_and_names_repeat_in_length_order() {
        let fps = [f(1.0, 0.5, 0.8), f(1.5, 0.5, 0.8), f(3.5, 0.5, 0.8)];
        let classes = classify_shapes(&fps, &ShapeParams::default());
        assert_eq!(names(&classes), ["merlon", "merlon_2", "long_bar"]);
        assert!(classify_shapes(&[], &ShapeParams::default()).is_empty());
    }
}
