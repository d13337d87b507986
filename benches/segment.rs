//! Pre/post-processing overhead of one SAM decoder call on a 20 MP photo (5472 × 3648),
//! beyond the model itself (target ≤ 5 ms) for both mask readouts, plus the thresholding
//! step alone and the weight-free segmenter for scale.
//!
//! Needs Python with `onnx` and `onnxruntime` (`ASHLAR_PYTHON`, else `python3`) to write the
//! tiny test models: `cargo bench --features sam --bench segment`.

use std::path::PathBuf;
use std::process::Command;
use std::sync::Arc;
use std::time::{Duration, Instant};

use ashlar::algo::segment::classic::ClassicSegmenter;
use ashlar::algo::segment::{Prompt, Segmenter};
use ashlar::inference::decoder::threshold_logits;
use ashlar::inference::upsample::mask_from_low_res;
use ashlar::inference::{Embedding, SamDecoder};

const W: u32 = 5472;
const H: u32 = 3648;

fn median(mut samples: Vec<Duration>) -> Duration {
    samples.sort();
    samples[samples.len() / 2]
}

fn main() {
    let logits: Vec<f32> = (0..W as usize * H as usize)
        .map(|i| ((i % 977) as f32) - 488.0)
        .collect();
    let runs: Vec<Duration> = (0..20)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(threshold_logits(&logits, W, H));
            t.elapsed()
        })
        .collect();
    println!("threshold_logits 20 MP: median {:?}", median(runs));
    drop(logits);
    let low_res: Vec<f32> = (0..256 * 256)
        .map(|i| 900.0 - ((i % 256) as f32 - 100.0).powi(2) - ((i / 256) as f32 - 80.0).powi(2))
        .collect();
    let runs: Vec<Duration> = (0..20)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(mask_from_low_res(&low_res, W, H));
            t.elapsed()
        })
        .collect();
    println!("mask_from_low_res 20 MP: median {:?}", median(runs));

    let dir = std::env::temp_dir().join(format!("ashlar-bench-sam-{}", std::process::id()));
    let python = std::env::var_os("ASHLAR_PYTHON").unwrap_or_else(|| "python3".into());
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scripts/make_test_sam.py");
    let ok = Command::new(python)
        .arg(&script)
        .arg(&dir)
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        eprintln!(
            "cannot write the test models (install onnx + onnxruntime); skipping the decoder bench"
        );
        return;
    }
    let embedding = Embedding {
        shape: vec![1, 256, 64, 64],
        data: vec![0.0; 256 * 64 * 64],
        image_size: (W, H),
    };
    let prompt = Prompt::click(2000.0, 1500.0, true);
    // decoder_single: masks unrelated to its low-res output, so the full-size logits are
    // read; decoder_post: masks made by SAM's post-processing, so the low-res path is used
    // after the first (checking) call.
    for (file, label) in [
        ("decoder_single.onnx", "full-size readout"),
        ("decoder_post.onnx", "low-res readout"),
    ] {
        let mut decoder = match SamDecoder::load(&dir.join(file)) {
            Ok(d) => d,
            Err(e) => {
                eprintln!("{e}; skipping the decoder bench");
                return;
            }
        };
        decoder.decode(&embedding, &prompt).expect("decode");
        let (mut totals, mut models, mut overheads) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..8 {
            let masks = decoder.decode(&embedding, &prompt).expect("decode");
            std::hint::black_box(masks);
            let t = decoder.last_timing();
            totals.push(t.total);
            models.push(t.model);
            overheads.push(t.overhead());
        }
        println!(
            "SAM decode 20 MP ({label}, {:?}): total {:?}, model {:?}, overhead {:?} (median of 8)",
            decoder.readout(),
            median(totals),
            median(models),
            median(overheads)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);

    let image = Arc::new(image::RgbImage::from_fn(W, H, |x, y| {
        image::Rgb([(x % 251) as u8, (y % 241) as u8, 120])
    }));
    let t = Instant::now();
    let out = ClassicSegmenter::default().segment(&image, &Prompt::click(2736.0, 1824.0, true));
    println!(
        "classic segmenter 20 MP: {:?} ({} masks)",
        t.elapsed(),
        out.map_or(0, |m| m.len())
    );
}
