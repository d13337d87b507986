//! Scene loading: auto-detect a scene folder's layout, read its parts, apply the
//! `--cloud/--mesh/--cameras/--images` overrides, and check the images exist.
//!
//! Layouts, tried in this order:
//! 1. `scene.json` (a folder containing one, or the file itself): Ashlar's manifest,
//!    `{"format":"ashlar-scene","version":1,"images":"images","cameras":"cameras.json",
//!    "cloud":"cloud.ply","mesh":"mesh.glb"}` with paths relative to the manifest.
//! 2. A COLMAP workspace: `images/` plus `sparse/0/` or `sparse/` holding cameras.{txt,bin};
//!    the dense cloud at `dense/fused.ply` or `dense/0/fused.ply` (COLMAP's own layout),
//!    otherwise the sparse points.
//! 3. A folder with Ashlar's `cameras.json` (images in `images/` or beside it).
//! 4. A Metashape export: a cameras `.xml` in the folder, the cloud/mesh beside it, images
//!    in `images/` or the folder itself (labels matched by `image_lookup`: stems, or paths
//!    of the machine that ran Metashape).
//! 5. RealityCapture: `.xmp` sidecars beside the photos in `images/` or the folder.
//! 6. Bundler: `bundle.out` (in the folder or `bundle/`) with `list.txt`.
//! 7. A folder holding only a cloud and/or a mesh (SPEC §8): a scene without photos, e.g. a
//!    scan or a labelled cloud handed over for the damage review. A PLY with faces is the
//!    mesh; `classes.json` beside them is the class list.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::cameras::{CalibratedImage, read_cameras};
use super::image_lookup::ImageFolder;
use super::{FormatError, ReadListener, read_mesh, read_point_cloud_reporting};
use crate::model::{LabelSet, PixelGrid, Scene, SceneImage};

/// Parts given on the command line that replace the detected ones.
#[derive(Clone, Debug, Default)]
pub struct SceneOverrides {
    /// Point cloud file.
    pub cloud: Option<PathBuf>,
    /// Mesh file.
    pub mesh: Option<PathBuf>,
    /// Cameras file or COLMAP sparse folder.
    pub cameras: Option<PathBuf>,
    /// Images folder.
    pub images: Option<PathBuf>,
}

impl SceneOverrides {
    /// Whether any part is overridden.
    pub fn any(&self) -> bool {
        self.cloud.is_some()
            || self.mesh.is_some()
            || self.cameras.is_some()
            || self.images.is_some()
    }
}

/// The files that make up a scene, before reading them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneParts {
    /// Display name (the manifest's, else the folder's).
    pub name: String,
    /// Which layout was detected.
    pub layout: String,
    /// Cameras file or folder.
    pub cameras: Option<PathBuf>,
    /// Images folder.
    pub images: Option<PathBuf>,
    /// Point cloud file.
    pub cloud: Option<PathBuf>,
    /// Mesh file.
    pub mesh: Option<PathBuf>,
    /// Class list (`classes.json`, a [`LabelSet`]).
    pub labels: Option<PathBuf>,
    /// Folder of pixel ↔ point indices (`KEY.pxi`) of images synthesized from scans.
    pub pixel_index: Option<PathBuf>,
}

/// The `scene.json` manifest.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    format: String,
    version: u32,
    #[serde(default)]
    name: Option<String>,
    images: Option<PathBuf>,
    cameras: Option<PathBuf>,
    cloud: Option<PathBuf>,
    mesh: Option<PathBuf>,
    labels: Option<PathBuf>,
    #[serde(default)]
    pixel_index: Option<PathBuf>,
}

/// Loads the scene at `path` (folder or scene.json) with overrides applied.
pub fn load_scene(path: &Path, overrides: &SceneOverrides) -> Result<Scene, FormatError> {
    load_scene_reporting(path, overrides, &mut |_: f32| {})
}

/// [`load_scene`], telling `cloud_progress` the share of the point cloud read (0..=1) as
/// it is read, the longest part of opening a real-size scene, and handing it the preview
/// sample it asks for ([`ReadListener`]).
pub fn load_scene_reporting(
    path: &Path,
    overrides: &SceneOverrides,
    cloud_progress: &mut dyn ReadListener,
) -> Result<Scene, FormatError> {
    let mut parts = match detect_scene(path) {
        Ok(parts) => parts,
        // A plain folder is fine when the command line names the parts.
        Err(_) if path.is_dir() && overrides.any() => SceneParts {
            name: folder_name(path),
            layout: "files".into(),
            images: Some(images_folder(path)),
            ..SceneParts::default()
        },
        Err(error) => return Err(error),
    };
    apply_overrides(&mut parts, overrides);
    read_parts(path, &parts, cloud_progress)
}

/// Works out which files make up the scene at `path`.
pub fn detect_scene(path: &Path) -> Result<SceneParts, FormatError> {
    if !path.exists() {
        return Err(FormatError::file(path, "no such file or folder"));
    }
    if path.is_file() {
        return match super::extension(path).as_str() {
            "json" => read_manifest(path),
            "e57" => Ok(SceneParts {
                name: path
                    .file_stem()
                    .map_or_else(|| "scan".into(), |s| s.to_string_lossy().into_owned()),
                layout: "e57".into(),
                cloud: Some(path.to_owned()),
                ..SceneParts::default()
            }),
            _ => Err(FormatError::file(
                path,
                "a scene is a folder, a scene.json manifest or an .e57 scan",
            )),
        };
    }
    let manifest = path.join("scene.json");
    if manifest.is_file() {
        return read_manifest(&manifest);
    }
    if let Some(parts) = detect_colmap(path) {
        return Ok(parts);
    }
    let cameras_json = path.join("cameras.json");
    if cameras_json.is_file() {
        return Ok(SceneParts {
            name: folder_name(path),
            layout: "files".into(),
            cameras: Some(cameras_json),
            images: Some(images_folder(path)),
            ..SceneParts::default()
        });
    }
    if let Some(parts) = detect_metashape(path)? {
        return Ok(parts);
    }
    if let Some(parts) = detect_realitycapture(path)? {
        return Ok(parts);
    }
    if let Some(parts) = detect_bundler(path)? {
        return Ok(parts);
    }
    if let Some(parts) = detect_loose_files(path)? {
        return Ok(parts);
    }
    Err(FormatError::file(
        path,
        "no scene found: expected scene.json, a COLMAP workspace (images/ + sparse/0/), a Metashape cameras .xml, RealityCapture .xmp sidecars, a Bundler bundle.out with list.txt, or a point cloud (.ply, .las, .laz, .e57) or mesh (.glb, .gltf, .obj, .ply)",
    ))
}

/// Whether `path` is an E57 scan or a folder of them (the cloud of a folder of scans).
fn is_e57(path: &Path) -> bool {
    super::extension(path) == "e57" || (path.is_dir() && !super::e57::e57_files(path).is_empty())
}

/// Layout 5: the one cloud and/or the one mesh in `dir`; `None` when it has neither, an
/// error naming the files when it has several of a kind.
fn detect_loose_files(dir: &Path) -> Result<Option<SceneParts>, FormatError> {
    let entries = std::fs::read_dir(dir).map_err(|e| FormatError::io(dir, &e))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    let (mut clouds, mut meshes) = (Vec::new(), Vec::new());
    for file in files {
        match super::extension(&file).as_str() {
            "las" | "laz" | "e57" => clouds.push(file),
            "glb" | "gltf" | "obj" => meshes.push(file),
            "ply" if super::ply::has_faces(&file)? => meshes.push(file),
            "ply" => clouds.push(file),
            _ => {}
        }
    }
    let one = |found: Vec<PathBuf>, what: &str| match found.len() {
        0 | 1 => Ok(found.into_iter().next()),
        _ => Err(FormatError::file(
            dir,
            format!(
                "several {what} files ({}): name one with --{what} or write a scene.json",
                found
                    .iter()
                    .filter_map(|p| p.file_name()?.to_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )),
    };
    // Several scans of one site come as several .e57 files: the folder is their cloud.
    let cloud = if clouds.len() > 1 && clouds.iter().all(|c| is_e57(c)) {
        Some(dir.to_owned())
    } else {
        one(clouds, "cloud")?
    };
    let mesh = one(meshes, "mesh")?;
    if cloud.is_none() && mesh.is_none() {
        return Ok(None);
    }
    let labels = Some(dir.join("classes.json")).filter(|p| p.is_file());
    Ok(Some(SceneParts {
        name: folder_name(dir),
        layout: "cloud/mesh only".into(),
        cloud,
        mesh,
        labels,
        ..SceneParts::default()
    }))
}

fn read_manifest(path: &Path) -> Result<SceneParts, FormatError> {
    let text = std::fs::read_to_string(path).map_err(|e| FormatError::io(path, &e))?;
    let manifest: Manifest = serde_json::from_str(&text)
        .map_err(|e| FormatError::line(path, e.line(), e.to_string()))?;
    if manifest.format != "ashlar-scene" || manifest.version != 1 {
        return Err(FormatError::file(
            path,
            format!(
                "expected format \"ashlar-scene\" version 1, found \"{}\" version {}",
                manifest.format, manifest.version
            ),
        ));
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let resolve = |p: Option<PathBuf>| p.map(|p| base.join(p));
    Ok(SceneParts {
        name: manifest.name.unwrap_or_else(|| folder_name(base)),
        layout: "scene.json".into(),
        cameras: resolve(manifest.cameras),
        images: resolve(manifest.images),
        cloud: resolve(manifest.cloud),
        mesh: resolve(manifest.mesh),
        labels: resolve(manifest.labels),
        pixel_index: resolve(manifest.pixel_index),
    })
}

fn detect_colmap(dir: &Path) -> Option<SceneParts> {
    let has_model = |d: &Path| d.join("cameras.txt").is_file() || d.join("cameras.bin").is_file();
    let sparse = [dir.join("sparse/0"), dir.join("sparse")]
        .into_iter()
        .find(|d| has_model(d))?;
    let cloud = [dir.join("dense/fused.ply"), dir.join("dense/0/fused.ply")]
        .into_iter()
        .find(|p| p.is_file());
    Some(SceneParts {
        name: folder_name(dir),
        layout: "colmap".into(),
        cameras: Some(sparse),
        images: Some(dir.join("images")),
        cloud,
        ..SceneParts::default()
    })
}

fn detect_metashape(dir: &Path) -> Result<Option<SceneParts>, FormatError> {
    let mut xmls: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| FormatError::io(dir, &e))?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && super::extension(p) == "xml")
        .collect();
    xmls.sort();
    let Some(xml) = xmls.into_iter().next() else {
        return Ok(None);
    };
    let (cloud, mesh) = cloud_and_mesh(dir)?;
    Ok(Some(SceneParts {
        name: folder_name(dir),
        layout: "metashape".into(),
        cameras: Some(xml),
        images: Some(images_folder(dir)),
        cloud,
        mesh,
        labels: None,
        pixel_index: None,
    }))
}

/// The cloud and mesh files directly in `dir` (the first of each kind by name).
fn cloud_and_mesh(dir: &Path) -> Result<(Option<PathBuf>, Option<PathBuf>), FormatError> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| FormatError::io(dir, &e))?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    let with_ext = |exts: &[&str]| {
        files
            .iter()
            .find(|p| exts.contains(&super::extension(p).as_str()))
            .cloned()
    };
    Ok((
        with_ext(&["ply", "las", "laz", "e57"]),
        with_ext(&["glb", "gltf", "obj"]),
    ))
}

/// Layout 6: RealityCapture `.xmp` sidecars beside the photos in `images/` or the folder.
fn detect_realitycapture(dir: &Path) -> Result<Option<SceneParts>, FormatError> {
    let images = images_folder(dir);
    if super::realitycapture::sidecars(&images).is_empty() {
        return Ok(None);
    }
    let (cloud, mesh) = cloud_and_mesh(dir)?;
    Ok(Some(SceneParts {
        name: folder_name(dir),
        layout: "realitycapture".into(),
        cameras: Some(images.clone()),
        images: Some(images),
        cloud,
        mesh,
        labels: None,
        pixel_index: None,
    }))
}

/// Layout 7: a Bundler `bundle.out` (in the folder or `bundle/`) with its `list.txt`,
/// whose paths are relative to the list's folder.
fn detect_bundler(dir: &Path) -> Result<Option<SceneParts>, FormatError> {
    let Some(bundle) = [dir.join("bundle.out"), dir.join("bundle/bundle.out")]
        .into_iter()
        .find(|p| p.is_file())
    else {
        return Ok(None);
    };
    let images = super::bundler::list_for(&bundle)
        .and_then(|list| list.parent().map(Path::to_owned))
        .unwrap_or_else(|| dir.to_owned());
    let (cloud, mesh) = cloud_and_mesh(dir)?;
    Ok(Some(SceneParts {
        name: folder_name(dir),
        layout: "bundler".into(),
        cameras: Some(bundle),
        images: Some(images),
        cloud,
        mesh,
        labels: None,
        pixel_index: None,
    }))
}

/// `DIR/images` when it exists, else `DIR` itself.
fn images_folder(dir: &Path) -> PathBuf {
    let images = dir.join("images");
    if images.is_dir() {
        images
    } else {
        dir.to_owned()
    }
}

fn folder_name(dir: &Path) -> String {
    let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_owned());
    dir.file_name()
        .map_or_else(|| "scene".to_owned(), |n| n.to_string_lossy().into_owned())
}

fn apply_overrides(parts: &mut SceneParts, overrides: &SceneOverrides) {
    let replace = |slot: &mut Option<PathBuf>, with: &Option<PathBuf>| {
        if with.is_some() {
            slot.clone_from(with);
        }
    };
    replace(&mut parts.cloud, &overrides.cloud);
    replace(&mut parts.mesh, &overrides.mesh);
    replace(&mut parts.cameras, &overrides.cameras);
    replace(&mut parts.images, &overrides.images);
}

fn read_parts(
    source: &Path,
    parts: &SceneParts,
    cloud_progress: &mut dyn ReadListener,
) -> Result<Scene, FormatError> {
    let labels = match &parts.labels {
        Some(path) => read_label_set(path)?,
        None => LabelSet::heritage_default(),
    };
    let mut scene = Scene {
        name: parts.name.clone(),
        source: source.to_owned(),
        layout: parts.layout.clone(),
        labels,
        pixel_index: parts.pixel_index.clone(),
        ..Scene::default()
    };
    if let Some(cameras) = &parts.cameras {
        let set = read_cameras(cameras)?;
        let images_dir = parts.images.clone().unwrap_or_else(|| source.to_owned());
        let mut folder = None;
        let mut notes = set.notes;
        scene.images = set
            .images
            .into_iter()
            .map(|image| locate_image(&images_dir, &mut folder, image, &mut notes))
            .collect::<Result<_, _>>()?;
        check_unique_images(&scene.images)?;
        scene.notes = notes;
        if set.unaligned > 0 {
            scene.notes.push(format!(
                "{} cameras the reconstruction did not align were left out",
                set.unaligned
            ));
        }
        if parts.cloud.is_none() {
            scene.cloud = set.points.filter(|p| !p.is_empty());
        }
    }
    if let Some(cloud) = &parts.cloud {
        scene.cloud = Some(if is_e57(cloud) {
            let read = super::e57::read_e57_reporting(cloud, true, cloud_progress)?;
            if read.skipped > 0 {
                scene.notes.push(format!(
                    "{}: {} points without a valid position (no range) were left out",
                    cloud.display(),
                    read.skipped
                ));
            }
            scene.stations = read.stations;
            scene.notes.extend(read.images.notes);
            // A scene that names its own photos keeps them; a scan alone opens with the
            // photos it embeds.
            if scene.images.is_empty() {
                scene.images = read.images.images;
            } else if !read.images.images.is_empty() {
                scene.notes.push(format!(
                    "{}: its {} embedded photos are not used (the scene names its own)",
                    cloud.display(),
                    read.images.images.len()
                ));
            }
            read.cloud
        } else {
            read_point_cloud_reporting(cloud, &scene.labels, cloud_progress)?
        });
    }
    if let Some(mesh) = &parts.mesh {
        scene.mesh = Some(read_mesh(mesh)?);
    }
    Ok(scene)
}

/// Two cameras resolving to the same file (or to files of one key, `a.jpg` and `a.png`)
/// would share their masks: an error naming both.
fn check_unique_images(images: &[SceneImage]) -> Result<(), FormatError> {
    let mut keys: Vec<(&str, &SceneImage)> = images.iter().map(|i| (i.key(), i)).collect();
    keys.sort_by_key(|(key, _)| *key);
    match keys.windows(2).find(|w| w[0].0 == w[1].0) {
        Some(w) => Err(FormatError::file(
            &w[1].1.path,
            format!(
                "two cameras name images of key \"{}\" ({} and {}): their masks would collide",
                w[0].0, w[0].1.name, w[1].1.name
            ),
        )),
        None => Ok(()),
    }
}

/// Reads a `classes.json` label set.
pub fn read_label_set(path: &Path) -> Result<LabelSet, FormatError> {
    let text = std::fs::read_to_string(path).map_err(|e| FormatError::io(path, &e))?;
    let set: LabelSet = serde_json::from_str(&text)
        .map_err(|e| FormatError::line(path, e.line(), e.to_string()))?;
    let mut ids: Vec<u16> = set.classes.iter().map(|c| c.id).collect();
    ids.sort_unstable();
    if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
        return Err(FormatError::file(
            path,
            format!("class id {} is listed twice", w[0]),
        ));
    }
    Ok(set)
}

/// Finds the image file of a calibrated image (its name as a relative path, else matched
/// through `folder`, scanned on first need) and checks its size against the camera. A photo
/// whose EXIF orientation turns it by 180° or flips it fits its calibration either way: it
/// is used as stored, as COLMAP does, and `notes` says so.
fn locate_image(
    dir: &Path,
    folder: &mut Option<ImageFolder>,
    image: CalibratedImage,
    notes: &mut Vec<String>,
) -> Result<SceneImage, FormatError> {
    let exact = dir.join(&image.name);
    let relative = if Path::new(&image.name).is_relative() && exact.is_file() {
        image.name.replace('\\', "/")
    } else {
        let folder = match folder {
            Some(folder) => folder,
            None => folder.insert(ImageFolder::scan(dir)?),
        };
        folder.find(&image.name)?
    };
    let path = dir.join(&relative);
    let super::photo::PhotoSize {
        stored,
        upright,
        oriented,
    } = super::photo::photo_dimensions(&path)
        .map_err(|e| FormatError::file(&path, format!("cannot read the image: {e}")))?;
    if stored.0 == 0 || stored.1 == 0 {
        return Err(FormatError::file(&path, "image has zero size"));
    }
    let calibrated = (image.camera.width, image.camera.height);
    // The stored grid first, as SfM tools calibrate it; the upright one when only it fits.
    let grid = if stored == calibrated {
        if oriented && upright == calibrated {
            notes.push(format!(
                "{relative}: its EXIF orientation turns or flips it without changing its size; \
                 used as stored, as COLMAP calibrates it (re-export it without the tag if the \
                 reconstruction used the turned photo)"
            ));
        }
        PixelGrid::Stored
    } else if upright == calibrated {
        PixelGrid::Upright
    } else {
        return Err(FormatError::file(
            &path,
            format!(
                "image is {}×{} but its camera is calibrated for {}×{}",
                stored.0, stored.1, calibrated.0, calibrated.1
            ),
        ));
    };
    Ok(SceneImage {
        name: relative,
        path,
        grid,
        camera: image.camera,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::PointCloud;

    /// A scene of a cloud alone reports the cloud's read as it goes, ending at 1, and
    /// gives the cloud [`load_scene`] gives.
    #[test]
    fn the_cloud_read_is_reported_up_to_one() {
        let dir = crate::testing::scratch::dir("scene-progress");
        let world: Vec<[f64; 3]> = (0..5000).map(|i| [f64::from(i) * 0.01, 0.0, 1.0]).collect();
        let cloud = PointCloud::from_world_positions(&world);
        for name in ["cloud.ply", "cloud.las"] {
            let folder = dir.join(name.replace('.', "-"));
            std::fs::create_dir_all(&folder).unwrap();
            crate::io::write_point_cloud(&folder.join(name), &cloud, &LabelSet::heritage_default())
                .unwrap();
            let mut heard = Vec::new();
            let scene =
                load_scene_reporting(&folder, &SceneOverrides::default(), &mut |f| heard.push(f))
                    .unwrap();
            assert!(!heard.is_empty(), "{name}");
            assert!(heard.windows(2).all(|w| w[0] <= w[1]), "{name}: {heard:?}");
            assert_eq!(heard.last(), Some(&1.0), "{name}");
            let plain = load_scene(&folder, &SceneOverrides::default()).unwrap();
            assert_eq!(scene.cloud, plain.cloud, "{name}");
            assert_eq!(scene.cloud.map(|c| c.len()), Some(5000), "{name}");
        }
    }
}
