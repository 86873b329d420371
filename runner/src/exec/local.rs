//! The local executor: each job on its own thread of this process, at most `jobs` at once.

use super::{Executor, Job, Outcome, materialize};
use crate::cache::Cache;
use crate::registry::Registry;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc;
use std::time::Duration;

pub struct LocalExecutor {
    cache: Cache,
    registry: Registry,
    cancel: Arc<AtomicBool>,
    jobs: usize,
    tx: mpsc::Sender<(usize, Outcome)>,
    rx: mpsc::Receiver<(usize, Outcome)>,
}

impl LocalExecutor {
    pub fn new(cache: Cache, registry: Registry, jobs: usize, cancel: Arc<AtomicBool>) -> Self {
        let (tx, rx) = mpsc::channel();
        LocalExecutor {
            cache,
            registry,
            cancel,
            jobs: jobs.max(1),
            tx,
            rx,
        }
    }
}

impl Executor for LocalExecutor {
    fn capacity(&self) -> usize {
        self.jobs
    }

    fn submit(&mut self, job: Job) {
        let tx = self.tx.clone();
        let cache = self.cache.clone();
        let cancel = self.cancel.clone();
        let stage = self.registry.get(&job.kind).cloned();
        let id = job.id;
        let spawned = std::thread::Builder::new()
            .name(format!("mefi-stage-{}", job.id))
            .spawn(move || {
                let outcome = match stage {
                    Some(stage) => materialize(&cache, stage.as_ref(), &job, &cancel),
                    None => Outcome::Failed {
                        message: format!("stage kind `{}` is not registered", job.kind),
                        log: Default::default(),
                    },
                };
                let _ = tx.send((job.id, outcome));
            });
        if let Err(e) = spawned {
            let _ = self.tx.send((
                id,
                Outcome::Failed {
                    message: format!("cannot start a thread: {e}"),
                    log: Default::default(),
                },
            ));
        }
    }

    fn wait(&mut self, timeout: Duration) -> Option<(usize, Outcome)> {
        self.rx.recv_timeout(timeout).ok()
    }
}
