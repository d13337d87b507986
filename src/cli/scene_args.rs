//! The SCENE argument and the part overrides every scene-taking command accepts (SPEC §8).

use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressStyle};

use crate::io::scene::SceneOverrides;

/// Steps of the cloud-reading bar.
const BAR_STEPS: u64 = 1000;

/// `SCENE [--cloud FILE] [--mesh FILE] [--cameras FILE] [--images DIR]`.
#[derive(Debug, Clone, clap::Args)]
pub struct SceneArgs {
    /// Scene folder (scene.json, COLMAP workspace or Metashape export) or a scene.json file.
    pub scene: PathBuf,
    /// Use this point cloud (PLY, LAS, LAZ) instead of the scene's.
    #[arg(long, value_name = "FILE")]
    pub cloud: Option<PathBuf>,
    /// Use this mesh (GLB, glTF, OBJ, PLY) instead of the scene's.
    #[arg(long, value_name = "FILE")]
    pub mesh: Option<PathBuf>,
    /// Use these cameras (COLMAP sparse folder, Metashape XML, cameras.json) instead.
    #[arg(long, value_name = "FILE")]
    pub cameras: Option<PathBuf>,
    /// Look for the images in this folder.
    #[arg(long, value_name = "DIR")]
    pub images: Option<PathBuf>,
}

impl SceneArgs {
    /// The overrides as the scene loader takes them.
    pub fn overrides(&self) -> SceneOverrides {
        SceneOverrides {
            cloud: self.cloud.clone(),
            mesh: self.mesh.clone(),
            cameras: self.cameras.clone(),
            images: self.images.clone(),
        }
    }

    /// Loads the scene these arguments name, with a bar on stderr while the cloud is read
    /// (drawn only on a terminal). What loading left out is said on stderr.
    pub fn load(&self) -> anyhow::Result<crate::model::Scene> {
        let bar = ProgressBar::new(BAR_STEPS).with_style(
            ProgressStyle::with_template("reading the point cloud [{bar:40}] {percent}% {elapsed}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        let loaded =
            crate::io::scene::load_scene_reporting(&self.scene, &self.overrides(), &mut |f| {
                bar.set_position((f64::from(f) * BAR_STEPS as f64) as u64);
            });
        bar.finish_and_clear();
        let scene = loaded?;
        for note in &scene.notes {
            eprintln!("warning: {note}");
        }
        Ok(scene)
    }
}
