//! Opening a real-size scene in the app and orbiting it, through the real app in an
//! egui_kittest harness on wgpu (lavapipe without a GPU): when each loading stage starts,
//! when the sample of the cloud being read is first drawn, when the workspace and its
//! first picture appear, when the photo on screen is decoded, the cloud is on the GPU,
//! the 3D view draws by its octree, the strip's thumbnails are made and the photo's pixel
//! map (with the cloud's point spacing) is built; then the frame times of 40 orbiting
//! frames (app, render and read-back of the 1600 × 1000 window) and the peak resident
//! memory.
//!
//! `ASHLAR_BENCH_SCENE=DIR cargo bench --features ui-tests --bench app_open` (e.g. a scene
//! of `ashlar demo --headless --points 50000000 --images 100 --size 5472x3648`); without it,
//! a 2 M-point demo is generated first. Caches (thumbnails, octrees) are the user's: run
//! twice to see a first and a second open.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use ashlar::demo::{DemoParams, generate};
use ashlar::ui::view3d::LodState;
use ashlar::ui::{AppOptions, AshlarApp, OpenRequest};
use egui::{Event, Modifiers, PointerButton, Pos2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;

fn main() {
    let scene = std::env::var_os("ASHLAR_BENCH_SCENE").map_or_else(small_demo, PathBuf::from);
    println!("app_open: {}", scene.display());
    let options = AppOptions {
        open: Some(OpenRequest::Scene(scene)),
        settings_path: None,
        autosave_dir: None,
        frame_log: None,
        ..AppOptions::default()
    };
    let start = Instant::now();
    let mut harness = Harness::builder()
        .with_size([1600.0, 1000.0])
        .wgpu()
        .build_eframe(move |cc| AshlarApp::new(cc, options));
    let at = |start: Instant| start.elapsed().as_secs_f64();
    let mut stage = String::new();
    let mut previewed = false;
    while harness.state().workspace().is_none() {
        if let Some(now) = harness.state().loading_stage()
            && now != stage
        {
            stage = now.to_owned();
            println!("{:8.1} s  loading: {stage}", at(start));
        }
        if !previewed && let Some(points) = harness.state().loading_preview_points() {
            previewed = true;
            harness.render().expect("render");
            println!(
                "{:8.1} s  first picture of the cloud being read ({points} points of its sample)",
                at(start)
            );
        }
        harness.step();
        std::thread::sleep(Duration::from_millis(20));
    }
    println!("{:8.1} s  workspace up", at(start));
    harness.step();
    harness.render().expect("render");
    println!("{:8.1} s  first picture (3D view drawn)", at(start));
    let mut pending = [
        "photo on screen",
        "cloud on the GPU",
        "level of detail",
        "thumbnails made",
        "pixel map of the photo",
    ]
    .to_vec();
    let deadline = Instant::now() + Duration::from_secs(900);
    while !pending.is_empty() && Instant::now() < deadline {
        harness.step();
        let ws = harness.state().workspace().expect("workspace");
        let lod = ws.lod_state();
        let uploaded = !ws.is_cloud_uploading();
        let done = |what: &str| match what {
            "photo on screen" => !ws.is_photo_pending(),
            "cloud on the GPU" => uploaded,
            "level of detail" => uploaded && !matches!(lod, LodState::Building),
            "thumbnails made" => !ws.is_making_thumbnails(),
            _ => !ws.is_pixel_map_pending(),
        };
        let finished: Vec<&str> = pending.iter().copied().filter(|w| done(w)).collect();
        for what in finished {
            match (what, lod) {
                ("level of detail", LodState::Ready { source, seconds }) => println!(
                    "{:8.1} s  3D view draws by its octree ({source:?} in {seconds:.1} s)",
                    at(start)
                ),
                ("level of detail", other) => {
                    println!("{:8.1} s  level of detail: {other:?}", at(start));
                }
                _ => println!("{:8.1} s  {what}", at(start)),
            }
            pending.retain(|w| *w != what);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    harness.render().expect("render");
    orbit(&mut harness);
    println!("peak resident memory {:.2} GB", peak_rss_gb());
}

/// Drags across the 3D view for 40 frames, printing the frame-time percentiles.
fn orbit(harness: &mut Harness<'static, AshlarApp>) {
    let rect = harness
        .get_by_role_and_label(egui::accesskit::Role::Canvas, "3D view")
        .rect();
    let from = rect.center();
    harness.event(Event::PointerMoved(from));
    harness.event(Event::PointerButton {
        pos: from,
        button: PointerButton::Primary,
        pressed: true,
        modifiers: Modifiers::NONE,
    });
    let mut times = Vec::new();
    for k in 1..=40 {
        let pos = from + egui::vec2(4.0 * k as f32, 0.0);
        harness.event(Event::PointerMoved(pos));
        let t = Instant::now();
        harness.step();
        harness.render().expect("render");
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    harness.event(Event::PointerButton {
        pos: Pos2::new(from.x + 160.0, from.y),
        button: PointerButton::Primary,
        pressed: false,
        modifiers: Modifiers::NONE,
    });
    times.sort_by(f64::total_cmp);
    let pct = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize];
    println!(
        "orbit, {} frames: median {:.0} ms, p95 {:.0} ms, max {:.0} ms (app + render + read-back)",
        times.len(),
        pct(0.5),
        pct(0.95),
        pct(1.0)
    );
}

/// Peak resident memory of this process (Linux `VmHWM`), GB.
fn peak_rss_gb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))?
                .split_whitespace()
                .nth(1)?
                .parse::<f64>()
                .ok()
        })
        .map_or(f64::NAN, |kb| kb / 1e6)
}

/// A 2 M-point, 8-photo demo in the system temp folder (generated once).
fn small_demo() -> PathBuf {
    let out = std::env::temp_dir().join("ashlar-app-open-bench");
    if !out.join("scene.json").is_file() {
        let params = DemoParams {
            out: out.clone(),
            points: 2_000_000,
            images: 8,
            ..DemoParams::default()
        };
        generate(&params, &mut |_| {}).expect("demo");
    }
    out
}
