//! Helpers shared by the CLI tests: scratch folders, small files, running the binary.

use std::path::{Path, PathBuf};
use std::process::Output;

/// A scratch folder removed when dropped.
pub struct Scratch(pub PathBuf);

impl Scratch {
    /// A fresh empty folder unique to this test.
    pub fn new(name: &str) -> Self {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("ashlar-cli-{name}"));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }

    /// A path inside the folder.
    pub fn path(&self, rel: &str) -> PathBuf {
        self.0.join(rel)
    }

    /// Writes a file (creating parent folders) and returns its path.
    pub fn write(&self, rel: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
        let path = self.path(rel);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, bytes).unwrap();
        path
    }

    /// Writes a grey PNG of the given size.
    pub fn png(&self, rel: &str, width: u32, height: u32) -> PathBuf {
        let path = self.path(rel);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        image::RgbImage::from_pixel(width, height, image::Rgb([90, 90, 90]))
            .save(&path)
            .unwrap();
        path
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs the ashlar binary with arguments.
pub fn ashlar(args: &[&str]) -> Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_ashlar"))
        .args(args)
        .output()
        .unwrap()
}

/// Runs ashlar with a path argument first and further arguments.
pub fn ashlar_on(sub: &str, path: &Path, rest: &[&str]) -> Output {
    let path = path.to_str().unwrap();
    let mut args = vec![sub, path];
    args.extend_from_slice(rest);
    ashlar(&args)
}

/// stdout as text.
pub fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// stderr as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A COLMAP text model with two PINHOLE images of 64×48 looking at the origin from z = -5.
pub fn colmap_text_model(dir: &Scratch, sparse: &str) {
    dir.write(
        &format!("{sparse}/cameras.txt"),
        "# Camera list\n1 PINHOLE 64 48 50 50 32 24\n",
    );
    dir.write(
        &format!("{sparse}/images.txt"),
        "# Image list\n1 1 0 0 0 0 0 5 1 img1.png\n\n2 1 0 0 0 0.5 0 5 1 img2.png\n\n",
    );
    dir.write(
        &format!("{sparse}/points3D.txt"),
        "1 0.1 0.2 0.3 255 0 0 0.5 1 0\n2 -0.1 0.0 0.2 0 255 0 0.5 2 0\n",
    );
}

/// An ASCII PLY cloud of `n` coloured points on a small grid around the origin.
pub fn ascii_cloud(n: usize) -> String {
    let mut ply = format!(
        "ply\nformat ascii 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n"
    );
    for i in 0..n {
        ply += &format!(
            "{} {} 0 10 20 30\n",
            (i % 10) as f32 * 0.1 - 0.5,
            (i / 10) as f32 * 0.1 - 0.5
        );
    }
    ply
}

/// Checks that the HTML report `page` is one self-contained page (no outside references,
/// no scripts), that html5lib parses it in strict mode and that headless Chromium renders
/// it in a `width × height` window; returns the screenshot.
pub fn rendered_report(dir: &Scratch, page: &Path, window: (u32, u32)) -> image::RgbImage {
    let html = std::fs::read_to_string(page).unwrap();
    let outside = html.replace("xmlns=\"http://www.w3.org/2000/svg\"", "");
    for external in ["http://", "https://", "<script", "<link"] {
        assert!(
            !outside.contains(external),
            "the report refers outside itself: {external}"
        );
    }
    let python = std::env::var("ASHLAR_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let parse = std::process::Command::new(python)
        .args([
            "-c",
            "import sys, html5lib; html5lib.HTMLParser(strict=True).parse(open(sys.argv[1], 'rb'))",
        ])
        .arg(page)
        .output()
        .expect("python runs");
    assert!(parse.status.success(), "html5lib: {}", stderr(&parse));
    let shot = dir.path("report.png");
    let chromium = std::process::Command::new("chromium")
        .args(["--headless", "--no-sandbox", "--disable-gpu"])
        .arg(format!("--window-size={},{}", window.0, window.1))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("chromium is installed by scripts/test.sh");
    assert!(chromium.status.success(), "{}", stderr(&chromium));
    image::open(&shot).unwrap().to_rgb8()
}
