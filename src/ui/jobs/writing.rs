//! Autosaves and exports on a worker thread: writing a large project (label PNGs of every
//! photo, a cloud of millions of points) takes seconds, which the window must not freeze
//! for, least of all for an autosave the user did not ask for.

use std::sync::mpsc::{Receiver, TryRecvError, channel};

/// One write in flight: what it is (for the status line) and its answer.
pub struct WriteJob {
    /// What is being written, e.g. "autosave" or "export to /data/wall.las".
    pub what: String,
    answer: Receiver<Result<String, String>>,
}

impl WriteJob {
    /// Runs `work` on a new thread; `wake` is called when it is done. `work` returns the
    /// status line to show, or the error.
    pub fn spawn(
        what: String,
        work: impl FnOnce() -> Result<String, String> + Send + 'static,
        wake: impl Fn() + Send + 'static,
    ) -> Result<Self, String> {
        let (tx, answer) = channel();
        std::thread::Builder::new()
            .name("ashlar-write".into())
            .spawn(move || {
                let _ = tx.send(work());
                wake();
            })
            .map_err(|e| format!("could not start the {what}: {e}"))?;
        Ok(Self { what, answer })
    }

    /// The answer once the write has finished; `None` while it runs.
    pub fn poll(&self) -> Option<Result<String, String>> {
        match self.answer.try_recv() {
            Ok(answer) => Some(answer),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some(Err(format!("the {} stopped", self.what))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    fn wait(job: &WriteJob) -> Result<String, String> {
        let start = Instant::now();
        loop {
            if let Some(answer) = job.poll() {
                return answer;
            }
            assert!(
                start.elapsed() < Duration::from_secs(10),
                "the write never finished"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    #[test]
    fn the_answer_and_a_panicking_writer_both_come_back() {
        let ok = WriteJob::spawn("export".into(), || Ok("exported 1 file".into()), || {}).unwrap();
        assert_eq!(wait(&ok), Ok("exported 1 file".into()));
        let failed = WriteJob::spawn("autosave".into(), || panic!("disk on fire"), || {}).unwrap();
        assert_eq!(wait(&failed), Err("the autosave stopped".into()));
    }
}
