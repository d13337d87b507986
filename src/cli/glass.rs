//! `ashlar glass`: glass panes from window masks on images synthesized from scans, and the
//! points of glass-embedded objects (doors with glass panels) with what was seen through
//! their glass removed (SPEC §6, seed 001 §3.2).
//!
//! Windows are the glass class's instances (the masks' `instances/` PNGs, else the class
//! mask's connected components); every object class's instances are checked for
//! see-through points. Both need the images' pixel ↔ point index (`ashlar panoramas`).

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{Context, bail};
use nalgebra::Vector3;
use serde::Serialize;

use super::SceneArgs;
use crate::algo::glass::see_through::keep_own_plane;
use crate::algo::glass::{
    GlassPane, GlassParams, PaneOutline, PanePlane, WindowView, extract_pane, merge_panes,
};
use crate::algo::segment::edit::morph::components;
use crate::io::glass_table::{glass_csv, write_glass_csv};
use crate::io::masks::read_mask_dir;
use crate::io::pixel_index::read_scene_image_index;
use crate::io::write_atomically;
use crate::model::{Camera, CameraModel, LabelImage, Mask, PixelIndex, PointCloud, Scene};

/// Arguments of `ashlar glass`.
#[derive(Debug, clap::Args)]
pub struct GlassArgs {
    /// A scene written by `ashlar panoramas` (its images carry pixel ↔ point indices).
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Masks folder (class PNGs; `instances/` separates windows and objects).
    #[arg(long, value_name = "DIR")]
    pub masks: PathBuf,
    /// The glass table to write (SPEC §6 columns).
    #[arg(long, value_name = "CSV")]
    pub out: PathBuf,
    /// Also write the panes and the see-through check of every object as JSON.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Class id of glass (default: the scene's class named "glass").
    #[arg(long, value_name = "ID")]
    pub glass_class: Option<u16>,
    /// Where each pane's plane sits: `glass` (on the scanner's returns from the glass,
    /// else the frame's plane) or `skeleton` (seed 001's: through the frame skeleton).
    #[arg(long, value_enum, default_value_t = PlaneArg::Glass)]
    pub plane: PlaneArg,
    /// What outlines each pane: `mask` (the mask's edge cut by the pane's plane: the area
    /// follows the mask) or `skeleton` (seed 001's: the frame skeleton's hull).
    #[arg(long, value_enum, default_value_t = OutlineArg::Mask)]
    pub outline: OutlineArg,
}

/// `--outline`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OutlineArg {
    /// The mask's boundary rays cut by the pane's plane.
    Mask,
    /// Seed 001's: the convex hull of the frame skeleton.
    Skeleton,
}

impl From<OutlineArg> for PaneOutline {
    fn from(arg: OutlineArg) -> Self {
        match arg {
            OutlineArg::Mask => PaneOutline::Mask,
            OutlineArg::Skeleton => PaneOutline::Skeleton,
        }
    }
}

/// `--plane`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PlaneArg {
    /// On the glass where the scanner returned from it, else the frame's plane.
    Glass,
    /// Seed 001's: through the mean of the frame skeleton.
    Skeleton,
}

impl From<PlaneArg> for PanePlane {
    fn from(arg: PlaneArg) -> Self {
        match arg {
            PlaneArg::Glass => PanePlane::OnGlass,
            PlaneArg::Skeleton => PanePlane::Skeleton,
        }
    }
}

/// An object's points before and after removing what its glass let through.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ObjectPoints {
    /// Instance id.
    pub instance: u32,
    /// Class id.
    pub class: u16,
    /// Points its masks collected (over all images).
    pub points: usize,
    /// Points removed as lying behind its surface: seen through its glass, or the wall
    /// the pixels along its outline show.
    pub removed: usize,
    /// Centroid of all collected points.
    pub centroid_all: [f64; 3],
    /// Centroid of the kept points.
    pub centroid: [f64; 3],
}

#[derive(Serialize)]
struct GlassJson<'a> {
    panes: &'a [GlassPane],
    objects: &'a [ObjectPoints],
}

/// Runs `ashlar glass`.
pub fn run(args: &GlassArgs) -> anyhow::Result<()> {
    let scene = args.scene.load()?;
    let Some(cloud) = scene.cloud.as_ref() else {
        bail!(
            "{}: the scene has no point cloud",
            args.scene.scene.display()
        );
    };
    let glass = match args.glass_class {
        Some(id) => id,
        None => scene
            .labels
            .classes
            .iter()
            .find(|c| c.name == "glass")
            .map(|c| c.id)
            .context("the scene's classes have none named \"glass\": pass --glass-class")?,
    };
    let folder = read_mask_dir(&args.masks, &scene, &scene.labels)?;
    for warning in &folder.warnings {
        eprintln!("warning: {warning}");
    }
    let params = GlassParams {
        plane: args.plane.into(),
        outline: args.outline.into(),
        ..GlassParams::default()
    };
    let mut panes = Vec::new();
    // Votes from images that show an object whole, and from those whose edge cuts it.
    let mut objects: BTreeMap<u32, ObjectVotes> = BTreeMap::new();
    let mut cut_objects: BTreeMap<u32, ObjectVotes> = BTreeMap::new();
    let mut indexed = 0;
    let mut windows_seen = std::collections::BTreeSet::new();
    for masks in &folder.masks {
        let image = &scene.images[masks.image];
        let Some(classes) = masks.classes.as_ref() else {
            continue;
        };
        let Some(index) = read_scene_image_index(&scene, image, cloud.len())? else {
            eprintln!(
                "warning: {}: no pixel index (not an image synthesized by `ashlar panoramas`), skipped",
                image.name
            );
            continue;
        };
        indexed += 1;
        let up = camera_up(&image.camera);
        for (instance, mask) in windows(classes, masks.instances.as_ref(), glass) {
            windows_seen.insert(instance);
            let view = WindowView {
                instance,
                identified: masks.instances.is_some(),
                mask: &mask,
                camera: &image.camera,
                index: &index,
            };
            panes.extend(extract_pane(&view, cloud, &up, &params));
        }
        if let Some(instances) = masks.instances.as_ref() {
            let view = ObjectView {
                classes,
                instances,
                index: &index,
                camera: &image.camera,
            };
            let votes = (&mut objects, &mut cut_objects);
            collect_objects(&scene, &view, glass, cloud, &params, votes);
        }
    }
    if indexed == 0 {
        bail!(
            "{}: none of the masked images has a pixel index; run `ashlar panoramas` on the scan \
             and draw the masks on its images",
            args.masks.display()
        );
    }
    let mut panes = merge_panes(panes);
    panes.sort_by_key(|p| p.object_id);
    for id in windows_seen
        .iter()
        .filter(|id| !panes.iter().any(|p| p.object_id == **id))
    {
        eprintln!(
            "warning: window {id}: no pane (too few frame points in its band, its mask within \
             its band of the image's border, or its region mostly in front of its plane, in \
             every image)"
        );
    }
    for (instance, votes) in cut_objects {
        objects.entry(instance).or_insert(votes);
    }
    let objects = object_points(objects, cloud);
    write_glass_csv(&args.out, &panes)?;
    if let Some(path) = &args.json {
        let json = serde_json::to_string_pretty(&GlassJson {
            panes: &panes,
            objects: &objects,
        })?;
        write_atomically(path, |w| std::io::Write::write_all(w, json.as_bytes()))?;
    }
    print!("{}", glass_csv(&panes));
    for o in objects.iter().filter(|o| o.removed > 0) {
        println!(
            "object {} (class {}): {} of {} points lay behind its surface (seen through its \
             glass, or the wall along its outline) and were removed",
            o.instance, o.class, o.removed, o.points
        );
    }
    Ok(())
}

/// The world direction of the image's "up": the scanner's z for a panorama, −y for a
/// frame camera.
fn camera_up(camera: &Camera) -> Vector3<f64> {
    let up = match camera.model {
        CameraModel::Equirectangular => Vector3::z(),
        _ => -Vector3::y(),
    };
    camera.camera_from_world.direction_to_world(&up)
}

/// Each window's mask: glass pixels grouped by instance id, else by connected component.
fn windows(classes: &LabelImage, instances: Option<&LabelImage>, glass: u16) -> Vec<(u32, Mask)> {
    let (w, h) = (classes.width, classes.height);
    let is_glass = |i: usize| classes.values[i] == glass;
    match instances {
        Some(ids) => {
            let mut by_id: BTreeMap<u16, Mask> = BTreeMap::new();
            for i in (0..classes.values.len()).filter(|&i| is_glass(i) && ids.values[i] != 0) {
                by_id
                    .entry(ids.values[i])
                    .or_insert_with(|| Mask::new(w, h))
                    .as_mut_slice()[i] = 1;
            }
            by_id
                .into_iter()
                .map(|(id, m)| (u32::from(id), m))
                .collect()
        }
        None => {
            let all = Mask::from_fn(w, h, |x, y| is_glass((y * w + x) as usize));
            let parts = components(&all);
            (1..=parts.sizes.len() as u32)
                .map(|k| {
                    let bytes = parts.labels.iter().map(|&l| u8::from(l == k)).collect();
                    (k, Mask::from_raw(w, h, bytes).expect("same size"))
                })
                .collect()
        }
    }
}

/// One object's points over the images: its class and, per point, whether an image kept
/// it as its own (a point seen by several images is kept if any image kept it).
type ObjectVotes = (u16, BTreeMap<u32, bool>);

/// An image's masks with its index.
struct ObjectView<'a> {
    classes: &'a LabelImage,
    instances: &'a LabelImage,
    index: &'a PixelIndex,
    camera: &'a Camera,
}

/// One image's points of one object instance: its class, the points and their world
/// positions.
type InstanceView = (u16, Vec<u32>, Vec<Vector3<f64>>);

/// Adds the points of every non-glass object instance of one image to `out`, each
/// instance's see-through points found by where they lie behind its surface seen from this
/// image's centre ([`keep_own_plane`]). An instance the image's edge cuts goes to
/// `partial` instead, to count only where no image shows it whole: its points are then a
/// part of the object and the wall beside it, in shares its plane cannot be told from
/// (half of a board's points were its wall's in such a view of the scan demo).
fn collect_objects(
    scene: &Scene,
    view: &ObjectView<'_>,
    glass: u16,
    cloud: &PointCloud,
    params: &GlassParams,
    (out, partial): (
        &mut BTreeMap<u32, ObjectVotes>,
        &mut BTreeMap<u32, ObjectVotes>,
    ),
) {
    let centre = view.camera.center_in_world();
    let mut here: BTreeMap<u16, InstanceView> = BTreeMap::new();
    for &(point, pixel) in &view.index.point_pixel {
        let class = view.classes.values[pixel as usize];
        let instance = view.instances.values[pixel as usize];
        let is_object = scene.labels.get(class).is_some_and(|c| c.is_object);
        if instance == 0 || class == glass || !is_object {
            continue;
        }
        let entry = here
            .entry(instance)
            .or_insert_with(|| (class, Vec::new(), Vec::new()));
        entry.1.push(point);
        entry.2.push(cloud.world_position(point as usize));
    }
    let cut_off = instances_on_edge(view.instances);
    for (instance, (class, points, positions)) in here {
        let colours: Option<Vec<[u8; 3]>> = cloud
            .colors
            .as_ref()
            .map(|c| points.iter().map(|&p| c[p as usize]).collect());
        let kept = keep_own_plane(
            &positions,
            colours.as_deref(),
            centre,
            params.depth_eps_fraction,
            params.min_points,
        );
        let into = if cut_off.contains(&instance) {
            &mut *partial
        } else {
            &mut *out
        };
        let votes = &mut into
            .entry(u32::from(instance))
            .or_insert_with(|| (class, BTreeMap::new()))
            .1;
        for &p in &points {
            votes.entry(p).or_insert(false);
        }
        for k in kept {
            votes.insert(points[k], true);
        }
    }
}

/// The instances of an image's instance mask that reach its edge.
fn instances_on_edge(instances: &LabelImage) -> std::collections::BTreeSet<u16> {
    let (w, h) = (instances.width as usize, instances.height as usize);
    if w == 0 || h == 0 {
        return Default::default();
    }
    let at = |x: usize, y: usize| instances.values[y * w + x];
    let rows = (0..w).flat_map(|x| [at(x, 0), at(x, h - 1)]);
    let columns = (0..h).flat_map(|y| [at(0, y), at(w - 1, y)]);
    rows.chain(columns).filter(|&id| id != 0).collect()
}

/// Each object's centroid with and without the points no image kept.
fn object_points(objects: BTreeMap<u32, ObjectVotes>, cloud: &PointCloud) -> Vec<ObjectPoints> {
    objects
        .into_iter()
        .map(|(instance, (class, votes))| {
            let centroid = |select: &dyn Fn(bool) -> bool| {
                let chosen: Vec<Vector3<f64>> = votes
                    .iter()
                    .filter(|(_, kept)| select(**kept))
                    .map(|(&p, _)| cloud.world_position(p as usize))
                    .collect();
                let n = chosen.len().max(1) as f64;
                (chosen.iter().sum::<Vector3<f64>>() / n).into()
            };
            ObjectPoints {
                instance,
                class,
                points: votes.len(),
                removed: votes.values().filter(|k| !**k).count(),
                centroid_all: centroid(&|_| true),
                centroid: centroid(&|kept| kept),
            }
        })
        .collect()
}
