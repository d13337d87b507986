//! `ashlar propagate`: project image masks into the scene's point cloud, grow the labels,
//! and write the annotated cloud (SPEC §8 contract), per-class clouds and the summary.

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};

use super::SceneArgs;
use crate::algo::growing::NormalReference;
use crate::algo::outliers::OutlierParams;
use crate::algo::propagate::{
    Criteria, MaskPixels, MaskReader, MaskedImage, PropagateParams, PropagateProgress,
    PropagateReport, propagate,
};
use crate::algo::summary::PropagationSummary;
use crate::export::write_split_classes;
use crate::io::masks::{ImageMaskFiles, ImageMasks, MaskFile, list_mask_dir, read_mask_file};
use crate::io::pixel_index::read_scene_image_index;
use crate::io::scene::read_label_set;
use crate::io::summary_csv::write_summary_csv;
use crate::model::{PixelIndex, Scene};

/// Arguments of `ashlar propagate`.
#[derive(Debug, clap::Args)]
pub struct PropagateArgs {
    /// The scene and part overrides.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Masks folder: one PNG per labelled image (same stem), pixel = class id.
    #[arg(long, value_name = "DIR")]
    pub masks: PathBuf,
    /// The annotated cloud to write (.ply, .las or .laz).
    #[arg(long, value_name = "CLOUD")]
    pub out: PathBuf,
    /// Class list (JSON label set) instead of the heritage default.
    #[arg(long, value_name = "JSON")]
    pub classes: Option<PathBuf>,
    /// Growth radius in multiples of the GSD (seed 002: 5).
    #[arg(long, value_name = "K", default_value_t = 5.0)]
    pub radius_gsd: f32,
    /// Largest angle between a candidate's normal and the class normal, degrees.
    #[arg(long, value_name = "DEG")]
    pub normal_angle: Option<f32>,
    /// Largest angle between the expansion vector and the class plane, degrees.
    #[arg(long, value_name = "DEG")]
    pub plane_angle: Option<f32>,
    /// Largest CIELAB colour difference to the class colour (uniform classes).
    #[arg(long, value_name = "X")]
    pub delta_e: Option<f32>,
    /// Textured classes may grow within this many RMS ΔE of their seeds' colour spread
    /// (0 = one threshold for every class).
    #[arg(long, value_name = "K")]
    pub delta_e_spread: Option<f32>,
    /// Largest colour threshold a textured class may reach.
    #[arg(long, value_name = "X")]
    pub textured_delta_e: Option<f32>,
    /// Compare normals with the class's mean normal instead of the local one.
    #[arg(long)]
    pub global_normal: bool,
    /// Mask border erosion in pixels (0 = off; mask borders already vote at reduced
    /// weight).
    #[arg(long, value_name = "PX", default_value_t = 0)]
    pub erode: u32,
    /// Photos annotated only in part (their keys: the path in the images folder without
    /// the extension, comma-separated): their unlabeled pixels mean "not annotated", so
    /// they do not vote against the classes.
    #[arg(long, value_name = "KEYS", value_delimiter = ',')]
    pub partial: Vec<String>,
    /// Growth criteria: `robust` (SPEC §4.4) or `seed002` (the paper's three, for
    /// comparison).
    #[arg(long, value_enum, default_value_t = CriteriaArg::Robust)]
    pub criteria: CriteriaArg,
    /// Stop growth after this many waves.
    #[arg(long, value_name = "N")]
    pub max_waves: Option<usize>,
    /// Remove statistical outliers (k = 16, 2σ) from growth.
    #[arg(long)]
    pub outliers: bool,
    /// Only project, do not grow.
    #[arg(long)]
    pub no_grow: bool,
    /// Also write one cloud per class into this folder (seed 002).
    #[arg(long, value_name = "DIR")]
    pub split_classes: Option<PathBuf>,
    /// Write the per-class summary (seed 002 Table 2) as CSV.
    #[arg(long, value_name = "CSV")]
    pub summary: Option<PathBuf>,
    /// Print the time spent per stage.
    #[arg(long)]
    pub timings: bool,
}

/// The `--criteria` choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum CriteriaArg {
    /// Normal, plane, class-versus-surroundings colour, and the photos' evidence.
    Robust,
    /// Seed 002: normal, plane and a colour threshold.
    Seed002,
}

impl From<CriteriaArg> for Criteria {
    fn from(arg: CriteriaArg) -> Self {
        match arg {
            CriteriaArg::Robust => Criteria::Robust,
            CriteriaArg::Seed002 => Criteria::Seed002,
        }
    }
}

/// Runs `ashlar propagate`.
pub fn run(args: &PropagateArgs) -> anyhow::Result<()> {
    let clock = Instant::now();
    let mut scene = args.scene.load()?;
    let labels = match &args.classes {
        Some(path) => read_label_set(path)?,
        None => scene.labels.clone(),
    };
    let gsd_m = scene.gsd_median();
    // Taken, not copied: the cloud is the largest thing in memory.
    let Some(mut cloud) = scene.cloud.take() else {
        bail!(
            "{}: the scene has no point cloud (pass --cloud FILE)",
            scene.source.display()
        );
    };
    // Headers are checked now; each mask is read when its image is mapped.
    let listing = list_mask_dir(&args.masks, &scene)?;
    for warning in &listing.warnings {
        eprintln!("warning: {warning}");
    }
    let labelled: Vec<&ImageMaskFiles> = listing
        .images
        .iter()
        .filter(|m| m.classes.is_some())
        .collect();
    let indices = pixel_indices(&scene, &labelled, cloud.len())?;
    let readers: Vec<(Box<MaskReader>, Option<Box<MaskReader>>)> = labelled
        .iter()
        .filter_map(|files| {
            let reader = |file: &MaskFile| -> Box<MaskReader> {
                let (file, labels) = (file.clone(), &labels);
                Box::new(move || read_mask_file(&file, labels).map_err(|e| e.to_string()))
            };
            Some((
                reader(files.classes.as_ref()?),
                files.instances.as_ref().map(reader),
            ))
        })
        .collect();
    let mut images: Vec<MaskedImage> = labelled
        .iter()
        .zip(&readers)
        .zip(&indices)
        .map(|((files, (classes, instances)), index)| MaskedImage {
            camera: &scene.images[files.image].camera,
            classes: MaskPixels::Deferred(classes.as_ref()),
            instances: instances.as_deref().map(MaskPixels::Deferred),
            confidence: 1.0,
            partial: false,
            pixel_index: index.as_ref(),
        })
        .collect();
    mark_partial(&mut images, &scene, &labelled, &args.partial)?;
    if images.is_empty() {
        bail!(
            "{}: no class masks found (one PNG per image, same stem)",
            args.masks.display()
        );
    }
    let gsd_m = gsd_m.context("no camera sees the point cloud, so the GSD is unknown")?;
    let load_secs = clock.elapsed().as_secs_f64();

    let params = params(args, gsd_m as f32);
    eprintln!(
        "propagating {} masked image(s) over {} points (GSD {:.1} mm, growth radius {:.1} mm)",
        images.len(),
        cloud.len(),
        gsd_m * 1e3,
        params.growing.radius_m() * 1e3
    );
    let bar = ProgressBar::new_spinner().with_style(
        ProgressStyle::with_template("{spinner} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    let report = propagate(&mut cloud, &images, &labels, &params, |progress| {
        bar.set_message(match progress {
            PropagateProgress::Mapping { done, total } => {
                format!("mapping the masks: image {done} of {total}")
            }
            PropagateProgress::Wave(wave) => match wave.estimate {
                Some(fraction) => format!(
                    "growing: wave {}, +{} points, about {:.0} % (forecast from the shrinking waves)",
                    wave.wave,
                    wave.added.len(),
                    fraction * 100.0
                ),
                None => format!("growing: wave {}, +{} points", wave.wave, wave.added.len()),
            },
        });
        bar.tick();
        ControlFlow::Continue(())
    })?;
    bar.finish_and_clear();

    let clock = Instant::now();
    crate::io::write_point_cloud(&args.out, &cloud, &labels)?;
    if let Some(dir) = &args.split_classes {
        let extension = crate::io::extension(&args.out);
        write_split_classes(dir, &cloud, &labels, &extension)?;
    }
    if let Some(path) = &args.summary {
        write_summary_csv(path, &report.summary)?;
    }
    let write_secs = clock.elapsed().as_secs_f64();
    print!("{}", summary_table(&report.summary));
    if let Some(growing) = &report.growing {
        println!(
            "grown {} points in {} waves{}; {} uncertain projected labels taken back for their colour",
            growing.grown,
            growing.waves,
            if growing.cancelled {
                " (cancelled)"
            } else {
                ""
            },
            growing.reopened
        );
    }
    for warning in &report.warnings {
        eprintln!("warning: {warning}");
    }
    println!("wrote {}", args.out.display());
    if args.timings {
        print!("{}", timings_table(&report, load_secs, write_secs));
    }
    Ok(())
}

/// The pixel ↔ point index of each of the `labelled` photos, for images synthesized from
/// scans.
fn pixel_indices(
    scene: &Scene,
    labelled: &[&ImageMaskFiles],
    cloud_len: usize,
) -> anyhow::Result<Vec<Option<PixelIndex>>> {
    let indices = labelled
        .iter()
        .map(|m| read_scene_image_index(scene, &scene.images[m.image], cloud_len))
        .collect::<Result<_, _>>()?;
    Ok(indices)
}

/// Marks the photos named in `stems` as partly annotated; a stem that names no photo
/// with a class mask is an error (a typo would otherwise silently change the result).
fn mark_partial(
    images: &mut [MaskedImage<'_>],
    scene: &Scene,
    labelled: &[&ImageMaskFiles],
    stems: &[String],
) -> anyhow::Result<()> {
    for stem in stems {
        let position = labelled
            .iter()
            .position(|m| scene.images[m.image].key() == stem)
            .with_context(|| format!("--partial {stem}: no photo of that key has a class mask"))?;
        images[position].partial = true;
    }
    Ok(())
}

/// The photos with a class mask among `masks`, with their instance masks when
/// `with_instances`.
pub fn masked_images<'a>(
    scene: &'a Scene,
    masks: &'a [ImageMasks],
    with_instances: bool,
) -> Vec<MaskedImage<'a>> {
    let labelled = masks.iter().filter_map(|m| {
        let instances = m.instances.as_ref().filter(|_| with_instances);
        Some((m.image, m.classes.as_ref()?, instances))
    });
    MaskedImage::of_scene(scene, labelled)
}

fn params(args: &PropagateArgs, gsd_m: f32) -> PropagateParams {
    let mut params = PropagateParams {
        border_erosion_px: args.erode,
        skip_growing: args.no_grow,
        outliers: args.outliers.then(OutlierParams::default),
        criteria: args.criteria.into(),
        ..PropagateParams::default()
    };
    let growing = &mut params.growing;
    if let Some(v) = args.max_waves {
        growing.max_waves = v;
    }
    growing.gsd_m = gsd_m;
    growing.radius_gsd_factor = args.radius_gsd;
    if let Some(v) = args.normal_angle {
        growing.max_normal_angle_deg = v;
    }
    if let Some(v) = args.plane_angle {
        growing.max_plane_angle_deg = v;
    }
    if let Some(v) = args.delta_e {
        growing.max_delta_e = v;
    }
    if let Some(v) = args.delta_e_spread {
        growing.delta_e_per_spread = v;
    }
    if let Some(v) = args.textured_delta_e {
        growing.max_textured_delta_e = v;
    }
    if args.global_normal {
        growing.normal_reference = NormalReference::Global;
    }
    params
}

/// Seed 002 Table 2 for the terminal.
pub fn summary_table(summary: &PropagationSummary) -> String {
    let mut out = format!(
        "{:<24} {:>12} {:>14}\n",
        "class", "from images", "after growing"
    );
    for row in &summary.rows {
        out += &format!(
            "{:<24} {:>12} {:>14}\n",
            row.name, row.from_images, row.after_growing
        );
    }
    out
}

fn timings_table(report: &PropagateReport, load_secs: f64, write_secs: f64) -> String {
    let t = &report.timings;
    let mapping: f64 = t.mapping_secs.iter().sum();
    let per_image = mapping / t.mapping_secs.len().max(1) as f64;
    let mut out = format!("load        {load_secs:8.3} s\n");
    out += &format!("index       {:8.3} s\n", t.index_secs);
    if report.estimated_normals {
        out += &format!("normals     {:8.3} s\n", t.normals_secs);
    }
    if t.spacing_secs > 0.0 {
        out += &format!("spacing     {:8.3} s\n", t.spacing_secs);
    }
    out += &format!("mapping     {mapping:8.3} s ({per_image:.3} s per image)\n");
    out += &format!("fusion      {:8.3} s\n", t.fusion_secs);
    if report.outliers > 0 || t.outliers_secs > 0.0 {
        out += &format!(
            "outliers    {:8.3} s ({} removed)\n",
            t.outliers_secs, report.outliers
        );
    }
    out += &format!("growing     {:8.3} s\n", t.growing_secs);
    out += &format!(
        "restore     {:8.3} s (back into cloud order)\n",
        t.restore_secs
    );
    out += &format!("write       {write_secs:8.3} s\n");
    out
}
