//! Where a project's scene is on disk: its folder, or for a demo project the demo scene
//! regenerated into a cache (the generator is deterministic, so the same parameters give
//! the same scene, and a cached copy is as good as the original).
//!
//! The cache is `$XDG_CACHE_HOME/ashlar/demo/` (else `$HOME/.cache/ashlar/demo/`), one
//! folder per generator revision and parameter set, written atomically by the generator; a
//! folder that exists is therefore complete and is reused.

use std::path::{Path, PathBuf};

use super::{DemoError, DemoParams, Progress, generate};
use crate::model::SceneSource;
use crate::model::demo_revision::GENERATOR_REVISION;

/// The scene folder of `source`: the folder itself, or the cached demo scene under
/// `cache_root/demo/`, generated first if it is not there yet.
pub fn scene_folder(
    source: &SceneSource,
    cache_root: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<PathBuf, DemoError> {
    match source {
        SceneSource::Folder(path) => Ok(path.clone()),
        &SceneSource::Demo {
            seed,
            points,
            images,
            width,
            height,
        } => {
            let out = cache_root.join("demo").join(format!(
                "r{GENERATOR_REVISION}-seed{seed}-{points}pts-{images}img-{width}x{height}"
            ));
            if !out.join("scene.json").is_file() {
                let params = DemoParams {
                    out: out.clone(),
                    points,
                    images,
                    width,
                    height,
                    seed,
                    contrast: crate::demo::Contrast::Normal,
                };
                generate(&params, progress)?;
            }
            Ok(out)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn demo_sources_are_generated_once_and_folders_pass_through() {
        let root = std::env::temp_dir().join(format!("ashlar-demo-cache-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let folder = SceneSource::Folder(PathBuf::from("/data/scene"));
        assert_eq!(
            scene_folder(&folder, &root, &mut |_| {}).unwrap(),
            Path::new("/data/scene")
        );
        let demo = SceneSource::Demo {
            seed: 5,
            points: 2000,
            images: 1,
            width: 64,
            height: 48,
        };
        let out = scene_folder(&demo, &root, &mut |_| {}).unwrap();
        assert!(out.join("images/IMG_0001.jpg").is_file());
        let stamp = std::fs::metadata(out.join("cloud.ply"))
            .unwrap()
            .modified()
            .unwrap();
        let mut called = false;
        assert_eq!(
            scene_folder(&demo, &root, &mut |_| called = true).unwrap(),
            out
        );
        assert!(!called, "a cached scene must not be regenerated");
        let again = std::fs::metadata(out.join("cloud.ply"))
            .unwrap()
            .modified()
            .unwrap();
        assert_eq!(stamp, again);
        std::fs::remove_dir_all(&root).unwrap();
    }
}
