//! The damage review on a worker thread: objects from the cloud's current instance labels
//! (one object outlined on several photos merged), then [`assess_damage`] (volumes, shape classes, grades, symmetry, missing objects). The
//! UI polls for the answer and shows which stage runs meanwhile.

use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use crate::algo::damage::object::objects_from_point_instances;
use crate::algo::damage::{DamageParams, DamageReport, ObjectGeometry, assess_damage};
use crate::model::Scene;

/// A finished review: the table and the objects it measured (for close-ups and bounds).
pub struct DamageRun {
    /// The damage table, statistics, references and notes.
    pub report: DamageReport,
    /// The objects, in the table's order of present rows.
    pub objects: Vec<ObjectGeometry>,
    /// Each point's object id (the instance ids with those of one object merged).
    pub instances: Vec<u32>,
}

/// One review in flight.
pub struct DamageJob {
    /// When it started (the panel shows the elapsed time).
    pub started: Instant,
    stage: Arc<Mutex<&'static str>>,
    answer: Receiver<Result<Box<DamageRun>, String>>,
}

impl DamageJob {
    /// Starts the review of `scene`'s cloud with `instances` (one id per point, 0 = none);
    /// `wake` is called after each stage and when done.
    pub fn spawn(
        scene: Arc<Scene>,
        instances: Vec<u32>,
        params: DamageParams,
        wake: impl Fn() + Send + 'static,
    ) -> Result<Self, String> {
        let (tx, answer) = channel();
        let stage = Arc::new(Mutex::new("collecting the objects"));
        let shared = stage.clone();
        std::thread::Builder::new()
            .name("ashlar-damage".into())
            .spawn(move || {
                let set_stage = |name: &'static str| {
                    if let Ok(mut s) = shared.lock() {
                        *s = name;
                    }
                    wake();
                };
                let result = match &scene.cloud {
                    None => Err("the scene has no point cloud to review".to_owned()),
                    Some(cloud) => {
                        let (objects, instances) = objects_from_point_instances(cloud, &instances);
                        if objects.is_empty() {
                            Err("no objects: accept object masks (e.g. merlons) on the \
                                 photos and propagate first"
                                .to_owned())
                        } else {
                            set_stage("measuring volumes, classes and symmetry");
                            let report = assess_damage(&objects, &params);
                            Ok(Box::new(DamageRun {
                                report,
                                objects,
                                instances,
                            }))
                        }
                    }
                };
                let _ = tx.send(result);
                wake();
            })
            .map_err(|e| format!("could not start the damage review: {e}"))?;
        Ok(Self {
            started: Instant::now(),
            stage,
            answer,
        })
    }

    /// What the worker is doing now.
    pub fn stage(&self) -> &'static str {
        self.stage.lock().map_or("working", |s| *s)
    }

    /// The answer once finished; `None` while it runs.
    pub fn poll(&self) -> Option<Result<Box<DamageRun>, String>> {
        match self.answer.try_recv() {
            Ok(answer) => Some(answer),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some(Err("the damage review stopped".into())),
        }
    }
}
