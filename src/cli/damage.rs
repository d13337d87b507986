//! `ashlar damage`: objects from instance labels (masks on photos → mesh, a labelled cloud,
//! or a labelled mesh), sealed volumes, damage grades, pairs and missing objects, written
//! as the SPEC §8 damage table.

use std::path::PathBuf;

use anyhow::{Context, bail};

use super::SceneArgs;
use nalgebra::Vector3;

use crate::algo::damage::grades::{ANY_SHAPE, GradeParams, ShapeReference};
use crate::algo::damage::object::{
    ObjectGeometry, objects_from_point_instances, objects_from_triangle_labels,
};
use crate::algo::damage::pipeline::{MaskPipelineParams, MaskedView, mesh_objects_from_masks};
use crate::algo::damage::shapes::ShapeParams;
use crate::algo::damage::{DamageParams, DamageReport, UpSource, assess_damage};
use crate::export::damage_report::{ReportViews, write_damage_report};
use crate::io::damage_table::{damage_csv, write_damage_csv, write_damage_json};
use crate::io::masks::read_mask_dir;
use crate::model::{PointCloud, Scene};

/// Arguments of `ashlar damage`.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("objects").required(true).args(["instances", "masks", "mesh_labels"])))]
pub struct DamageArgs {
    /// The scene and part overrides.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// A point cloud with per-point instance ids (e.g. from `ashlar propagate`).
    #[arg(long, value_name = "CLOUD")]
    pub instances: Option<PathBuf>,
    /// A masks folder whose `instances/` PNGs label objects on the photos (needs a mesh).
    #[arg(long, value_name = "DIR")]
    pub masks: Option<PathBuf>,
    /// A mesh with per-triangle instance ids.
    #[arg(long, value_name = "FILE")]
    pub mesh_labels: Option<PathBuf>,
    /// Ids of undamaged reference objects (per shape class; others get an automatic one).
    #[arg(long, value_name = "IDS", value_delimiter = ',')]
    pub reference: Vec<u32>,
    /// Grade thresholds in percent: moderate from the first, severe above the second.
    #[arg(long, value_name = "LOW,HIGH", value_delimiter = ',', num_args = 2, default_values_t = [30.0, 60.0])]
    pub thresholds: Vec<f64>,
    /// The scene's up direction, e.g. `0,1,0` for a +y-up export (default: detected from
    /// the objects, +z when that fails).
    #[arg(
        long,
        value_name = "X,Y,Z",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub up: Vec<f64>,
    /// The scene's length unit, for the volumes in m³: m, dm, cm, mm, ft, in, or metres per
    /// unit as a number.
    #[arg(long, default_value = "m", value_parser = parse_unit)]
    pub unit: f64,
    /// Fewest objects of a shape class; smaller groups join a class or stay unmatched.
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub min_class_size: usize,
    /// The damage table (CSV).
    #[arg(long, value_name = "TABLE.csv")]
    pub out: PathBuf,
    /// Also write the whole report as JSON.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Also write the inspection report: one self-contained HTML file.
    #[arg(long, value_name = "F.html")]
    pub report: Option<PathBuf>,
}

/// Metres per unit for a `--unit` value.
pub fn parse_unit(text: &str) -> Result<f64, String> {
    let known = [
        ("m", 1.0),
        ("dm", 0.1),
        ("cm", 0.01),
        ("mm", 0.001),
        ("ft", 0.3048),
        ("in", 0.0254),
    ];
    if let Some((_, k)) = known.iter().find(|(name, _)| *name == text) {
        return Ok(*k);
    }
    match text.parse::<f64>() {
        Ok(k) if k.is_finite() && k > 0.0 => Ok(k),
        _ => Err(format!(
            "unknown unit {text:?}: use m, dm, cm, mm, ft, in or metres per unit (e.g. 0.01)"
        )),
    }
}

/// Runs `ashlar damage`.
pub fn run(args: &DamageArgs) -> anyhow::Result<()> {
    let [moderate, severe] = args.thresholds[..] else {
        bail!("--thresholds takes two percentages, e.g. 30,60");
    };
    if !(0.0..=100.0).contains(&moderate) || !(moderate..=100.0).contains(&severe) {
        bail!("--thresholds must satisfy 0 ≤ {moderate} ≤ {severe} ≤ 100");
    }
    let up = match args.up[..] {
        [] => None,
        [x, y, z] => {
            let v = Vector3::new(x, y, z);
            if v.norm().is_nan() || v.norm() <= 1e-12 {
                bail!("--up must be a non-zero direction, e.g. 0,0,1");
            }
            Some(v.normalize())
        }
        _ => bail!("--up takes three numbers, e.g. 0,1,0"),
    };
    let scene = args.scene.load()?;
    let (objects, instance_cloud) = load_objects(args, &scene)?;
    if objects.is_empty() {
        bail!("no objects: the instance labels are all zero");
    }
    let params = DamageParams {
        up,
        scene_unit_m: args.unit,
        shapes: ShapeParams {
            min_class_size: args.min_class_size.max(1),
            ..ShapeParams::default()
        },
        grades: GradeParams {
            moderate_from_pct: moderate,
            severe_above_pct: severe,
            references: if args.reference.is_empty() {
                Vec::new()
            } else {
                vec![ShapeReference {
                    shape: ANY_SHAPE.to_owned(),
                    object_ids: args.reference.clone(),
                }]
            },
        },
        ..DamageParams::default()
    };
    let report = assess_damage(&objects, &params);
    write_damage_csv(&args.out, &report)?;
    if let Some(json) = &args.json {
        write_damage_json(json, &report)?;
    }
    if let Some(path) = &args.report {
        let views = report_views(&scene, instance_cloud.as_ref(), &objects, &report);
        write_damage_report(path, &scene.name, &report, &objects, &views)?;
    }
    print!("{}", summary(&report));
    Ok(())
}

/// Close-ups of the damaged objects for the report, rendered headless on the instance
/// cloud (else the scene's cloud and mesh); without a renderer or adapter, the reason.
fn report_views(
    scene: &Scene,
    instance_cloud: Option<&PointCloud>,
    objects: &[ObjectGeometry],
    report: &DamageReport,
) -> ReportViews {
    #[cfg(feature = "gpu")]
    {
        let geometry = crate::render::DamageGeometry {
            cloud: instance_cloud.or(scene.cloud.as_ref()),
            mesh: scene.mesh.as_ref(),
        };
        crate::render::report_closeups(&geometry, report, objects)
    }
    #[cfg(not(feature = "gpu"))]
    {
        let _ = (scene, instance_cloud, objects, report);
        ReportViews::Unavailable("this build has no renderer (the gpu feature)".into())
    }
}

/// The objects named by whichever of `--instances`, `--mesh-labels`, `--masks` was given,
/// and for `--instances` the cloud with the ids of one object on several photos merged.
fn load_objects(
    args: &DamageArgs,
    scene: &Scene,
) -> anyhow::Result<(Vec<ObjectGeometry>, Option<PointCloud>)> {
    if let Some(path) = &args.instances {
        let mut cloud = crate::io::read_point_cloud(path, &scene.labels)?;
        let (objects, merged) = objects_from_point_instances(&cloud, &cloud.labels.instance);
        cloud.labels.instance = merged;
        return Ok((objects, Some(cloud)));
    }
    if let Some(path) = &args.mesh_labels {
        let mesh = crate::io::read_mesh(path)?;
        if mesh.triangle_instance.is_empty() {
            bail!(
                "{}: the mesh has no per-triangle instance ids",
                path.display()
            );
        }
        return Ok((objects_from_triangle_labels(&mesh), None));
    }
    let dir = args
        .masks
        .as_ref()
        .context("one of --instances, --masks, --mesh-labels is required")?;
    let Some(mesh) = &scene.mesh else {
        bail!(
            "{}: the scene has no mesh; damage from photo masks needs one (or pass --instances CLOUD)",
            scene.source.display()
        );
    };
    let folder = read_mask_dir(dir, scene, &scene.labels)?;
    for warning in &folder.warnings {
        eprintln!("warning: {warning}");
    }
    let masks = folder.masks;
    let instance_masks: Vec<(usize, Vec<u32>)> = masks
        .iter()
        .filter_map(|m| m.instances.as_ref().map(|i| (m.image, i.to_u32())))
        .collect();
    if instance_masks.is_empty() {
        bail!(
            "{}: no instance masks (expected PNGs in {}/instances/)",
            dir.display(),
            dir.display()
        );
    }
    let views: Vec<MaskedView<'_>> = instance_masks
        .iter()
        .map(|(image, ids)| MaskedView {
            camera: &scene.images[*image].camera,
            instances: ids,
        })
        .collect();
    let result = mesh_objects_from_masks(mesh, &views, &MaskPipelineParams::default());
    Ok((result.objects, None))
}

/// The table and the grade statistics (seed 000 Table 4) for the terminal.
pub fn summary(report: &DamageReport) -> String {
    let mut out = damage_csv(report);
    out += "\ngrade         count  percent\n";
    for row in &report.statistics.rows {
        out += &format!(
            "{:<12} {:>6} {:>7.1} %\n",
            row.grade.as_str(),
            row.count,
            row.percent
        );
    }
    if report.statistics.ungraded > 0 {
        out += &format!("ungraded     {:>6}\n", report.statistics.ungraded);
    }
    out += &format!("total        {:>6}\n", report.statistics.total);
    out += &format!(
        "up           {:.3},{:.3},{:.3} ({})\n",
        report.up[0],
        report.up[1],
        report.up[2],
        match report.up_source {
            UpSource::Given => "given".to_owned(),
            UpSource::Detected { score } => format!("detected, score {score:.2}"),
            UpSource::Assumed => "assumed".to_owned(),
        }
    );
    for reference in &report.references {
        out += &format!(
            "reference    {}: {:.4} m³ ({})\n",
            reference.shape,
            reference.volume_m3,
            reference.source.describe()
        );
    }
    for note in &report.notes {
        out += &format!("note         {note}\n");
    }
    out
}
