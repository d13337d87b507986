//! A frame-time log, so frame times can be measured on real projects
//! (`ASHLAR_FRAME_LOG=frames.tsv ashlar open …`): one line per frame with the time since
//! the previous frame and the time the app spent building this one, in milliseconds,
//! tab-separated under a header. Writing fails quietly after the first error (the log must
//! never stop the app).

use std::io::Write;
use std::path::Path;
use std::time::Instant;

/// The environment variable naming the log file.
pub const FRAME_LOG_VAR: &str = "ASHLAR_FRAME_LOG";

/// An open frame-time log.
pub struct FrameLog {
    out: Option<std::io::BufWriter<std::fs::File>>,
    previous: Option<Instant>,
}

impl FrameLog {
    /// A log written to `path` (created or truncated); `None` when it cannot be created.
    pub fn create(path: &Path) -> Option<Self> {
        let mut out = std::io::BufWriter::new(std::fs::File::create(path).ok()?);
        writeln!(out, "interval_ms\tbuild_ms").ok()?;
        Some(Self {
            out: Some(out),
            previous: None,
        })
    }

    /// Records a frame that started at `start` and ends now.
    pub fn frame(&mut self, start: Instant) {
        let now = Instant::now();
        let interval = self
            .previous
            .map_or(0.0, |p| (start - p).as_secs_f64() * 1e3);
        self.previous = Some(start);
        let build = (now - start).as_secs_f64() * 1e3;
        if let Some(out) = &mut self.out
            && writeln!(out, "{interval:.3}\t{build:.3}")
                .and_then(|()| out.flush())
                .is_err()
        {
            self.out = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_frame_is_one_line_of_two_times() {
        let path = std::env::temp_dir().join(format!("ashlar-frames-{}.tsv", std::process::id()));
        let mut log = FrameLog::create(&path).unwrap();
        for _ in 0..3 {
            let start = Instant::now();
            std::thread::sleep(std::time::Duration::from_millis(2));
            log.frame(start);
        }
        drop(log);
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "interval_ms\tbuild_ms");
        assert_eq!(lines.len(), 4);
        for (k, line) in lines[1..].iter().enumerate() {
            let [interval, build]: [f64; 2] = line
                .split('\t')
                .map(|v| v.parse().unwrap())
                .collect::<Vec<f64>>()
                .try_into()
                .unwrap();
            assert!(build >= 2.0, "{line}");
            assert!(
                if k == 0 {
                    interval == 0.0
                } else {
                    interval >= 2.0
                },
                "{line}"
            );
        }
        std::fs::remove_file(&path).unwrap();
    }
}
