//! The bounded pool heavy requests run on: at most `workers` at once on tokio's blocking
//! threads, at most `queue` more waiting; past that a request is refused with 503 at once, so a
//! burst costs a queue slot each, never a render's memory.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use tokio::sync::Semaphore;

use crate::serve::ApiError;

/// The pool.
pub struct Pool {
    running: Arc<Semaphore>,
    admitted: AtomicUsize,
    capacity: usize,
}

/// A place in the pool's queue, given back when dropped.
struct Admission<'a>(&'a AtomicUsize);

impl Drop for Admission<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::AcqRel);
    }
}

impl Pool {
    /// A pool of `workers` (at least 1) with `queue` waiting places.
    pub fn new(workers: usize, queue: usize) -> Self {
        let workers = workers.max(1);
        Pool {
            running: Arc::new(Semaphore::new(workers)),
            admitted: AtomicUsize::new(0),
            capacity: workers + queue,
        }
    }

    /// Runs `job` on a worker once one is free; 503 when the queue is full, 500 when the job
    /// panicked (the server goes on).
    pub async fn run<T: Send + 'static>(
        &self,
        job: impl FnOnce() -> Result<T, ApiError> + Send + 'static,
    ) -> Result<T, ApiError> {
        let _place = self.admit()?;
        let permit = self
            .running
            .clone()
            .acquire_owned()
            .await
            .map_err(|_| ApiError::internal("the worker pool is closed".into()))?;
        tokio::task::spawn_blocking(move || {
            let _permit = permit;
            job()
        })
        .await
        .unwrap_or_else(|_| Err(ApiError::internal("the request's worker failed".into())))
    }

    /// A place in the queue, or 503.
    fn admit(&self) -> Result<Admission<'_>, ApiError> {
        let before = self.admitted.fetch_add(1, Ordering::AcqRel);
        let place = Admission(&self.admitted);
        if before >= self.capacity {
            return Err(ApiError {
                status: 503,
                message: format!(
                    "busy: {} heavy requests are running or waiting; try again",
                    self.capacity
                ),
            });
        }
        Ok(place)
    }
}
