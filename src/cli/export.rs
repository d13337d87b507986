//! `ashlar export PROJECT --format (ply|las|split|masks|coco) --out PATH` (SPEC §8): load
//! a project, load the scene it names, and write the chosen export atomically.
//!
//! The scene is the project's folder (or `--scene`); a demo project's scene is
//! regenerated once into the cache (`$XDG_CACHE_HOME/ashlar/demo/`, see
//! [`crate::demo::cache`]). The masks export does not read the scene unless `--scene` is
//! given (then stems and sizes are checked against its images).

use std::path::PathBuf;

use anyhow::Context as _;

use crate::demo::cache::scene_folder;
use crate::export::{ExportFormat, export_project};
use crate::io::project::load_project;
use crate::io::scene::{SceneOverrides, load_scene};
use crate::model::{Project, Scene, SceneSource};
use crate::util::cache_root::user_cache_root;

/// Arguments of `ashlar export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// The project folder (`NAME.ashlar`) or its `project.json`.
    #[arg(value_name = "PROJECT")]
    pub project: PathBuf,
    /// What to write: the annotated cloud (ply, las), one cloud per class (split), a
    /// `--masks` folder (masks) or COCO JSON (coco).
    #[arg(long, value_enum)]
    pub format: ExportFormat,
    /// The file (ply, las, coco) or folder (split, masks) to write.
    #[arg(long, value_name = "PATH")]
    pub out: PathBuf,
    /// Use this scene instead of the one the project names (e.g. after moving it).
    #[arg(long, value_name = "SCENE")]
    pub scene: Option<PathBuf>,
}

/// Runs `ashlar export`.
pub fn run(args: &ExportArgs) -> anyhow::Result<()> {
    let project = load_project(&args.project)?;
    let needs_scene = args.format != ExportFormat::Masks || args.scene.is_some();
    let scene = if needs_scene {
        Some(project_scene(&project, args)?)
    } else {
        None
    };
    let written = export_project(&project, scene.as_ref(), args.format, &args.out)
        .with_context(|| format!("exporting {}", args.project.display()))?;
    println!("wrote {} file(s) to {}", written.len(), args.out.display());
    Ok(())
}

/// Loads the scene the project names (or `--scene`).
fn project_scene(project: &Project, args: &ExportArgs) -> anyhow::Result<Scene> {
    let folder = match (&args.scene, &project.scene_source) {
        (Some(scene), _) => scene.clone(),
        (None, SceneSource::Folder(path)) => {
            if !path.exists() {
                anyhow::bail!(
                    "{}: the project's scene is missing (pass --scene SCENE)",
                    path.display()
                );
            }
            path.clone()
        }
        (None, source @ SceneSource::Demo { .. }) => {
            let cache = user_cache_root().context(
                "neither XDG_CACHE_HOME nor HOME is set, so the demo scene has no cache folder (pass --scene SCENE)",
            )?;
            eprintln!(
                "using the demo scene cached in {}",
                cache.join("demo").display()
            );
            scene_folder(source, &cache, &mut |_| {})?
        }
    };
    Ok(load_scene(&folder, &SceneOverrides::default())?)
}
