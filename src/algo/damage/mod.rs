//! Repetitive objects and their damage (seed 000 §3.2.2–3.4, SPEC §5).
//!
//! The story, stage by stage:
//! 1. [`triangle_ids`]: per photo, the closest visible mesh triangle of every pixel (the
//!    paper's ray casting, as CPU z-buffer rasterization through the real lens model).
//! 2. [`mesh_instances`]: instance masks vote on triangles (majority of each triangle's
//!    visible pixels); per image and instance the largest edge-connected component
//!    ([`adjacency`]) is one *fragment* (Fig. 5).
//! 3. [`fragments`]: fragments from all views merge into objects by shared elements, then by
//!    bounding-box IoU (Fig. 6); elements may be mesh triangles or cloud points.
//!    [`pipeline`] runs 1–3 in one call; [`object`] also builds objects straight from
//!    triangle or point instance labels.
//! 4. [`seal`] closes each open surface down to its base plane and [`volume`] integrates it
//!    (divergence theorem); point objects use [`heightfield`].
//! 5. [`up_axis`] finds up when the caller does not give it; [`shapes`] classifies objects
//!    by their [`footprint`] when the caller gives no shape; [`grades`] compares volumes
//!    with a reference per shape and grades them (Table 4 statistics).
//! 6. [`frame`] + [`symmetry`]: the wall frame (PCA), quadric facades, width, symmetry
//!    surface, local axes and pairs; [`missing`] mirrors single objects and fills gaps where
//!    both sides are missing.
//! 7. [`assess`] ties 4–6 together into the SPEC §8 damage table (`io::damage_table` writes it).
//!
//! [`synthetic`] builds walls with exact ground truth for tests and benchmarks.

pub mod adjacency;
pub mod assess;
pub mod footprint;
pub mod fragments;
pub mod frame;
pub mod geometry;
pub mod grades;
pub mod heightfield;
pub mod mesh_instances;
pub mod missing;
pub mod object;
pub mod pipeline;
pub mod seal;
pub mod shapes;
pub mod symmetry;
pub mod synthetic;
pub mod triangle_ids;
pub mod up_axis;
pub mod volume;

#[cfg(test)]
mod wall_tests;

pub use assess::{DamageParams, DamageReport, DamageRow, ObjectStatus, UpSource, assess_damage};
pub use object::{ObjectGeometry, ObjectSurface};
