//! `ashlar info SCENE [--json]`: what a scene holds, for a quick check before working on it.

use std::collections::BTreeMap;

use serde::Serialize;

use super::SceneArgs;
use crate::model::Scene;

/// Arguments of `ashlar info`.
#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// The scene and part overrides.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Print machine-readable JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The facts `ashlar info` reports (also its JSON schema).
#[derive(Debug, Serialize, PartialEq)]
pub struct SceneInfo {
    /// Scene name.
    pub name: String,
    /// Detected layout.
    pub layout: String,
    /// Number of calibrated images.
    pub images: usize,
    /// The images' paths relative to the images folder (what masks and projects key them by).
    pub image_paths: Vec<String>,
    /// Number of distinct intrinsic calibrations.
    pub cameras: usize,
    /// Images per camera model name.
    pub camera_models: BTreeMap<String, usize>,
    /// Image sizes as `WxH` with their counts.
    pub image_sizes: BTreeMap<String, usize>,
    /// Point count (0 without a cloud).
    pub points: usize,
    /// Points that carry a class (an annotated cloud opened as a scene).
    pub labelled_points: usize,
    /// Whether the cloud has colours.
    pub point_colors: bool,
    /// Whether the cloud has normals.
    pub point_normals: bool,
    /// Mesh triangle count (0 without a mesh).
    pub triangles: usize,
    /// Mesh vertex count.
    pub vertices: usize,
    /// World bounding box `[min, max]` of cloud and mesh together.
    pub bounds: Option<[[f64; 3]; 2]>,
    /// Ground sampling distance range in millimetres per pixel.
    pub gsd_mm: Option<[f64; 2]>,
    /// Laser-scanner set-ups (E57 scans).
    pub stations: Vec<StationInfo>,
}

/// One scanner set-up.
#[derive(Debug, Serialize, PartialEq)]
pub struct StationInfo {
    /// The scan's name.
    pub name: String,
    /// Optic centre, world.
    pub centre: [f64; 3],
    /// Points of the scan.
    pub points: usize,
    /// `[rows, columns]` of a structured scan's grid.
    pub grid: Option<[u32; 2]>,
}

impl SceneInfo {
    /// Gathers the facts about a loaded scene.
    pub fn of(scene: &Scene) -> Self {
        let mut camera_models = BTreeMap::new();
        let mut image_sizes = BTreeMap::new();
        let mut intrinsics: Vec<String> = Vec::new();
        for image in &scene.images {
            let camera = &image.camera;
            *camera_models
                .entry(camera.model.name().to_owned())
                .or_insert(0) += 1;
            *image_sizes
                .entry(format!("{}x{}", camera.width, camera.height))
                .or_insert(0) += 1;
            let key = format!("{}x{} {:?}", camera.width, camera.height, camera.model);
            if !intrinsics.contains(&key) {
                intrinsics.push(key);
            }
        }
        let cloud = scene.cloud.as_ref();
        let mesh = scene.mesh.as_ref();
        let mut bounds: Option<[[f64; 3]; 2]> = None;
        let mut extend = |p: nalgebra::Vector3<f64>| {
            let b = bounds.get_or_insert([[p.x, p.y, p.z]; 2]);
            for a in 0..3 {
                b[0][a] = b[0][a].min(p[a]);
                b[1][a] = b[1][a].max(p[a]);
            }
        };
        if let Some((lo, hi)) = cloud.and_then(|c| c.bounds_world()) {
            extend(lo);
            extend(hi);
        }
        if let Some(mesh) = mesh {
            (0..mesh.positions.len()).for_each(|i| extend(mesh.world_position(i)));
        }
        Self {
            name: scene.name.clone(),
            layout: scene.layout.clone(),
            images: scene.images.len(),
            image_paths: scene.images.iter().map(|i| i.name.clone()).collect(),
            cameras: intrinsics.len(),
            camera_models,
            image_sizes,
            points: cloud.map_or(0, |c| c.len()),
            labelled_points: cloud
                .map_or(0, |c| c.labels.class.iter().filter(|&&k| k != 0).count()),
            point_colors: cloud.is_some_and(|c| c.colors.is_some()),
            point_normals: cloud.is_some_and(|c| c.normals.is_some()),
            triangles: mesh.map_or(0, |m| m.triangles.len()),
            vertices: mesh.map_or(0, |m| m.positions.len()),
            bounds,
            gsd_mm: scene.gsd_range().map(|(lo, hi)| [lo * 1e3, hi * 1e3]),
            stations: scene
                .stations
                .iter()
                .map(|s| StationInfo {
                    name: s.name.clone(),
                    centre: s.scanner_from_world.center_in_world().into(),
                    points: s.points.len(),
                    grid: s.grid.map(|g| [g.rows, g.columns]),
                })
                .collect(),
        }
    }

    /// The human-readable report.
    pub fn to_text(&self) -> String {
        let list = |m: &BTreeMap<String, usize>| {
            m.iter()
                .map(|(k, n)| format!("{k} ×{n}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut out = format!("scene      {} ({})\n", self.name, self.layout);
        out += &format!(
            "images     {} from {} camera calibration(s)\n",
            self.images, self.cameras
        );
        if self.images > 0 {
            out += &format!("models     {}\n", list(&self.camera_models));
            out += &format!("sizes      {}\n", list(&self.image_sizes));
        }
        let extras = match (self.point_colors, self.point_normals) {
            (true, true) => " with colours and normals",
            (true, false) => " with colours",
            (false, true) => " with normals",
            (false, false) => "",
        };
        out += &format!("points     {}{extras}\n", self.points);
        out += &format!(
            "mesh       {} triangles, {} vertices\n",
            self.triangles, self.vertices
        );
        if let Some([lo, hi]) = self.bounds {
            out += &format!(
                "bounds     [{:.3}, {:.3}, {:.3}] – [{:.3}, {:.3}, {:.3}] (size {:.3} × {:.3} × {:.3} m)\n",
                lo[0],
                lo[1],
                lo[2],
                hi[0],
                hi[1],
                hi[2],
                hi[0] - lo[0],
                hi[1] - lo[1],
                hi[2] - lo[2]
            );
        }
        if let Some([lo, hi]) = self.gsd_mm {
            out += &format!("GSD        {lo:.2} – {hi:.2} mm/px\n");
        }
        for s in &self.stations {
            let [x, y, z] = s.centre;
            let grid = s
                .grid
                .map_or_else(String::new, |[r, c]| format!(", {r}×{c} grid"));
            out += &format!(
                "station    {} at ({x:.3}, {y:.3}, {z:.3}): {} points{grid}\n",
                s.name, s.points
            );
        }
        out
    }
}

/// Runs `ashlar info`.
pub fn run(args: &InfoArgs) -> anyhow::Result<()> {
    let scene = args.scene.load()?;
    let info = SceneInfo::of(&scene);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&info)?);
    } else {
        print!("{}", info.to_text());
    }
    Ok(())
}
