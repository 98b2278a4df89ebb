//! The sessions of a server: many independent worlds, each on a thread of
//! its own (so its memory stays warm on one thread, and sessions run in
//! parallel off the async executor), in a registry bounded in size, with
//! idle sessions expiring. Knows nothing of the network.

use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, mpsc};
use std::time::{Duration, Instant};

use crate::world::World;

/// A session request the registry refuses.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SessionError {
    /// No such session: never created, closed, or expired.
    #[error(
        "session {0:?} does not exist (it was never created, was closed, or expired after being idle); create one with CreateSession"
    )]
    NotFound(String),
    /// The server holds as many sessions as it may.
    #[error(
        "the server already holds its maximum of {0} sessions; close one with CloseSession or wait for idle ones to expire"
    )]
    Full(usize),
    /// A request crashed this session's world.
    #[error("session {0:?} failed with an internal error; reset it to go on")]
    Broken(String),
    /// The thread for a new session could not start.
    #[error(
        "cannot start a thread for a new session: {0}; close idle sessions or lower --max-sessions"
    )]
    Thread(String),
}

/// A request for a session's world, run on the session's thread.
type Job = Box<dyn FnOnce(&mut World) + Send>;

/// One session: the thread that owns its world, and when it was last used.
pub struct Session {
    jobs: Mutex<mpsc::Sender<Job>>,
    in_flight: AtomicUsize,
    last_used: Mutex<Instant>,
}

impl Session {
    fn start(world: World, name: String) -> std::io::Result<Self> {
        let (tx, rx) = mpsc::channel::<Job>();
        std::thread::Builder::new().name(name).spawn(move || {
            let mut world = world;
            // Ends when the session is dropped (the sender with it).
            while let Ok(job) = rx.recv() {
                if catch_unwind(AssertUnwindSafe(|| job(&mut world))).is_err() {
                    // The world may be half-updated: refuse it until Reset.
                    world.mark_diverged();
                }
            }
        })?;
        Ok(Session {
            jobs: Mutex::new(tx),
            in_flight: AtomicUsize::new(0),
            last_used: Mutex::new(Instant::now()),
        })
    }

    /// Runs `f` on the session's world, on its thread, and waits for it
    /// without blocking the executor.
    pub async fn run<T: Send + 'static>(
        &self,
        id: &str,
        f: impl FnOnce(&mut World) -> T + Send + 'static,
    ) -> Result<T, SessionError> {
        self.touch();
        self.in_flight.fetch_add(1, Ordering::SeqCst);
        let (tx, rx) = tokio::sync::oneshot::channel();
        let job: Job = Box::new(move |w| {
            let _ = tx.send(f(w));
        });
        let sent = self
            .jobs
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .send(job)
            .is_ok();
        // A job that panicked drops its sender: the world is broken.
        let result = if sent { rx.await.ok() } else { None };
        self.in_flight.fetch_sub(1, Ordering::SeqCst);
        self.touch();
        result.ok_or_else(|| SessionError::Broken(id.to_string()))
    }

    fn touch(&self) {
        *self.last_used.lock().unwrap_or_else(|p| p.into_inner()) = Instant::now();
    }

    fn idle_for(&self, now: Instant) -> Duration {
        now.saturating_duration_since(*self.last_used.lock().unwrap_or_else(|p| p.into_inner()))
    }
}

/// The registry of sessions.
pub struct Sessions {
    map: Mutex<HashMap<String, Arc<Session>>>,
    max: usize,
    counter: AtomicU64,
    salt: u64,
}

impl Sessions {
    /// A registry holding at most `max` sessions. `salt` makes session ids
    /// hard to guess across server runs.
    pub fn new(max: usize, salt: u64) -> Self {
        Sessions {
            map: Mutex::new(HashMap::new()),
            max,
            counter: AtomicU64::new(0),
            salt,
        }
    }

    fn map(&self) -> MutexGuard<'_, HashMap<String, Arc<Session>>> {
        self.map.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Fails when no new session fits.
    pub fn check_capacity(&self) -> Result<(), SessionError> {
        if self.map().len() >= self.max {
            Err(SessionError::Full(self.max))
        } else {
            Ok(())
        }
    }

    /// Adds a world; returns its session id.
    pub fn insert(&self, world: World) -> Result<String, SessionError> {
        let mut map = self.map();
        if map.len() >= self.max {
            return Err(SessionError::Full(self.max));
        }
        let n = self.counter.fetch_add(1, Ordering::Relaxed);
        let id = format!("s{n}-{:016x}", mix(self.salt ^ n));
        let session = Session::start(world, format!("world-{n}"))
            .map_err(|e| SessionError::Thread(e.to_string()))?;
        map.insert(id.clone(), Arc::new(session));
        Ok(id)
    }

    /// The session with this id.
    pub fn get(&self, id: &str) -> Result<Arc<Session>, SessionError> {
        self.map()
            .get(id)
            .cloned()
            .ok_or_else(|| SessionError::NotFound(id.to_string()))
    }

    /// Removes a session at once.
    pub fn remove(&self, id: &str) -> Result<(), SessionError> {
        self.map()
            .remove(id)
            .map(|_| ())
            .ok_or_else(|| SessionError::NotFound(id.to_string()))
    }

    /// Removes the sessions idle for longer than `timeout` that no request
    /// is using; returns how many.
    pub fn expire(&self, timeout: Duration) -> usize {
        let now = Instant::now();
        let mut map = self.map();
        let before = map.len();
        map.retain(|_, s| s.idle_for(now) <= timeout || s.in_flight.load(Ordering::SeqCst) > 0);
        before - map.len()
    }

    /// Number of sessions.
    pub fn len(&self) -> usize {
        self.map().len()
    }

    /// Whether there is no session.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// SplitMix64: spreads a counter into an id suffix.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ObjectKind;

    fn world() -> World {
        World::new(ObjectKind::Stick, 1, 0, None).unwrap()
    }

    #[test]
    fn the_registry_is_bounded_and_frees_on_close_and_expiry() {
        let s = Sessions::new(2, 7);
        let a = s.insert(world()).unwrap();
        let b = s.insert(world()).unwrap();
        assert_ne!(a, b);
        assert_eq!(s.insert(world()).unwrap_err(), SessionError::Full(2));
        s.remove(&a).unwrap();
        assert_eq!(s.remove(&a).unwrap_err(), SessionError::NotFound(a.clone()));
        assert!(s.get(&b).is_ok());
        std::thread::sleep(Duration::from_millis(20));
        assert_eq!(s.expire(Duration::from_millis(5)), 1);
        assert!(s.is_empty());
    }

    #[test]
    fn a_request_that_panics_breaks_only_its_world_until_reset() {
        let rt = tokio::runtime::Builder::new_current_thread()
            .build()
            .unwrap();
        let s = Sessions::new(4, 1);
        let a = s.insert(world()).unwrap();
        let b = s.insert(world()).unwrap();
        let sa = s.get(&a).unwrap();
        let sb = s.get(&b).unwrap();
        rt.block_on(async {
            let r: Result<(), _> = sa.run(&a, |_| panic!("a bug")).await;
            assert_eq!(r.unwrap_err(), SessionError::Broken(a.clone()));
            assert!(sa.run(&a, |w| w.diverged()).await.unwrap());
            assert!(
                !sb.run(&b, |w| w.diverged()).await.unwrap(),
                "the other session was disturbed"
            );
            sa.run(&a, |w| w.reset(None, None, None))
                .await
                .unwrap()
                .unwrap();
            assert!(!sa.run(&a, |w| w.diverged()).await.unwrap());
        });
    }
}
