//! `ashlar bench`: times the propagate hot paths on the demo scene at benchmark size
//! (issue targets: mapping + depth per 20 MP image, region growing, normals, load, write,
//! peak memory per point). Figures go to BENCHMARKS.md by hand, never into tests.

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use serde::Serialize;

use crate::algo::propagate::{PropagateParams, propagate};
use crate::demo::{DemoParams, generate};
use crate::io::masks::read_mask_dir;
use crate::io::scene::{SceneOverrides, load_scene};

/// Arguments of `ashlar bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Points in the benchmark cloud.
    #[arg(long, default_value_t = 8_000_000)]
    pub points: usize,
    /// Photos in the benchmark scene (each is mapped once).
    #[arg(long, default_value_t = 2)]
    pub images: usize,
    /// Photo size (20 MP by default, as the camera).
    #[arg(long, default_value = "5472x3648", value_parser = super::demo::parse_size)]
    pub size: (u32, u32),
    /// Scene folder: reused when it holds a scene, else the demo is generated there.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The measured figures (also the JSON schema).
#[derive(Debug, Default, Serialize)]
pub struct BenchReport {
    /// Points in the cloud.
    pub points: usize,
    /// Photo size.
    pub image_size: String,
    /// Scene generation (0 when reused).
    pub generate_secs: f64,
    /// Loading the scene (PLY cloud, cameras, image headers).
    pub load_secs: f64,
    /// Spatial index build.
    pub index_secs: f64,
    /// PCA normals, k = 16, oriented towards the cameras.
    pub normals_secs: f64,
    /// Local spacing for the splat footprints (0: measured with the normals).
    pub spacing_secs: f64,
    /// Mapping + depth buffer, per image.
    pub mapping_secs_per_image: Vec<f64>,
    /// Multi-view fusion.
    pub fusion_secs: f64,
    /// Region growing.
    pub growing_secs: f64,
    /// Positions and estimated normals back into cloud order.
    pub restore_secs: f64,
    /// Waves and points grown.
    pub grown_points: usize,
    /// Writing the annotated PLY.
    pub write_secs: f64,
    /// Peak resident memory of the process, bytes per point.
    pub peak_bytes_per_point: f64,
    /// The class masks' share of that peak, bytes per point (the memory target
    /// is per point *plus* the image buffers).
    pub mask_bytes_per_point: f64,
    /// The other image buffers: the depth grids one image's mapping held at once, bytes
    /// per point.
    pub depth_grid_bytes_per_point: f64,
    /// Threads used.
    pub threads: usize,
}

/// Runs `ashlar bench`.
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    let dir = args.scene.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!(
            "ashlar-bench-r{}-{}-{}x{}-{}",
            crate::model::demo_revision::GENERATOR_REVISION,
            args.points,
            args.size.0,
            args.size.1,
            args.images
        ))
    });
    let mut report = BenchReport {
        points: args.points,
        image_size: format!("{}x{}", args.size.0, args.size.1),
        threads: rayon::current_num_threads(),
        ..BenchReport::default()
    };
    if !dir.join("scene.json").is_file() {
        eprintln!("generating the benchmark scene in {} …", dir.display());
        let clock = Instant::now();
        let params = DemoParams {
            out: dir.clone(),
            points: args.points,
            images: args.images,
            width: args.size.0,
            height: args.size.1,
            ..DemoParams::default()
        };
        generate(&params, &mut |_| {}).with_context(|| format!("generating {}", dir.display()))?;
        report.generate_secs = clock.elapsed().as_secs_f64();
    }

    let clock = Instant::now();
    let mut scene = load_scene(&dir, &SceneOverrides::default())?;
    report.load_secs = clock.elapsed().as_secs_f64();
    let gsd_m = scene.gsd_median().context("no camera sees the cloud")?;
    let Some(mut cloud) = scene.cloud.take() else {
        bail!("{}: the benchmark scene has no cloud", dir.display());
    };
    report.points = cloud.len();
    cloud.normals = None;
    let mut masks = read_mask_dir(&dir.join("gt/masks"), &scene, &scene.labels)?.masks;
    // Only the class masks are mapped; the instance masks would stay resident unused
    // (10 B/point for two 20 MP photos over 8 M points).
    for m in &mut masks {
        m.instances = None;
    }
    let mask_bytes: usize = masks
        .iter()
        .filter_map(|m| m.classes.as_ref())
        .map(|c| std::mem::size_of_val(c.values.as_slice()))
        .sum();
    let images = super::propagate::masked_images(&scene, &masks, false);
    let mut params = PropagateParams::default();
    params.growing.gsd_m = gsd_m as f32;
    let result = propagate(&mut cloud, &images, &scene.labels, &params, |_| {
        ControlFlow::Continue(())
    })?;
    let t = &result.timings;
    report.index_secs = t.index_secs;
    report.normals_secs = t.normals_secs;
    report.spacing_secs = t.spacing_secs;
    report.mapping_secs_per_image = t.mapping_secs.clone();
    report.fusion_secs = t.fusion_secs;
    report.growing_secs = t.growing_secs;
    report.restore_secs = t.restore_secs;
    report.grown_points = result.growing.map_or(0, |g| g.grown);

    let out = std::env::temp_dir().join(format!("ashlar-bench-out-{}.ply", std::process::id()));
    let clock = Instant::now();
    crate::io::write_point_cloud(&out, &cloud, &scene.labels)?;
    report.write_secs = clock.elapsed().as_secs_f64();
    let _ = std::fs::remove_file(&out);
    report.peak_bytes_per_point =
        peak_rss_bytes().unwrap_or(0) as f64 / report.points.max(1) as f64;
    report.mask_bytes_per_point = mask_bytes as f64 / report.points.max(1) as f64;
    report.depth_grid_bytes_per_point =
        result.depth_grid_bytes as f64 / report.points.max(1) as f64;

    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", table(&report));
    }
    Ok(())
}

/// Peak resident set size of this process (Linux `VmHWM`).
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

fn table(r: &BenchReport) -> String {
    let mapping = r
        .mapping_secs_per_image
        .iter()
        .map(|s| format!("{s:.3}"))
        .collect::<Vec<_>>()
        .join(", ");
    let mut out = format!(
        "benchmark: {} points, {} photos of {}, {} threads\n",
        r.points,
        r.mapping_secs_per_image.len(),
        r.image_size,
        r.threads
    );
    if r.generate_secs > 0.0 {
        out += &format!("generate            {:8.2} s\n", r.generate_secs);
    }
    out += &format!("load                {:8.3} s\n", r.load_secs);
    out += &format!("index               {:8.3} s\n", r.index_secs);
    out += &format!("normals (k=16)      {:8.3} s\n", r.normals_secs);
    if r.spacing_secs > 0.0 {
        out += &format!("spacing             {:8.3} s\n", r.spacing_secs);
    }
    out += &format!("mapping+depth       {mapping} s per image\n");
    out += &format!("fusion              {:8.3} s\n", r.fusion_secs);
    out += &format!(
        "region growing      {:8.3} s ({} points grown)\n",
        r.growing_secs, r.grown_points
    );
    out += &format!("back to cloud order {:8.3} s\n", r.restore_secs);
    out += &format!("write PLY           {:8.3} s\n", r.write_secs);
    out += &format!(
        "peak memory         {:8.1} B/point (image buffers: masks {:.1}, depth grids {:.1})\n",
        r.peak_bytes_per_point, r.mask_bytes_per_point, r.depth_grid_bytes_per_point
    );
    out
}
