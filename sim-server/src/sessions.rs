//! The sessions of a server: many independent worlds, each on a thread of
//! its own (so its memory stays warm on one thread, and sessions run in
//! parallel off the async executor), in a registry bounded in size, with
//! idle sessions expiring. Knows nothing of the network.

use std::any::Any;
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
    last_step: Memo,
}

/// What the session's previous Step answered, under its request id, for a
/// retry of it (the service's own type, kept opaque here).
pub type Memo = Arc<Mutex<Option<(u64, Box<dyn Any + Send>)>>>;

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
            last_step: Memo::default(),
        })
    }

    /// The slot for the previous Step's response; jobs on the session's
    /// thread read and write it in the order they run.
    pub fn last_step(&self) -> Memo {
        Arc::clone(&self.last_step)
    }

    /// Runs `f` on the session's world, on its thread, and waits for it
    /// without blocking the executor. The session counts as in use until
    /// this returns or its future is dropped (a cancelled call, a deadline,
    /// a connection gone), so that idle expiry sees the truth.
    pub async fn run<T: Send + 'static>(
        &self,
        id: &str,
        f: impl FnOnce(&mut World) -> T + Send + 'static,
    ) -> Result<T, SessionError> {
        self.touch();
        let _in_use = InUse::new(self);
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
        result.ok_or_else(|| SessionError::Broken(id.to_string()))
    }

    fn touch(&self) {
        *self.last_used.lock().unwrap_or_else(|p| p.into_inner()) = Instant::now();
    }

    fn idle_for(&self, now: Instant) -> Duration {
        now.saturating_duration_since(*self.last_used.lock().unwrap_or_else(|p| p.into_inner()))
    }
}

/// Marks a session in use while it lives: released however the request
/// ends, its future dropped included.
struct InUse<'a>(&'a Session);

impl<'a> InUse<'a> {
    fn new(s: &'a Session) -> Self {
        s.in_flight.fetch_add(1, Ordering::SeqCst);
        InUse(s)
    }
}

impl Drop for InUse<'_> {
    fn drop(&mut self) {
        self.0.in_flight.fetch_sub(1, Ordering::SeqCst);
        self.0.touch();
    }
}

/// The registry of sessions.
pub struct Sessions {
    map: Mutex<HashMap<String, Arc<Session>>>,
    max: usize,
    counter: AtomicU64,
}

impl Sessions {
    /// A registry holding at most `max` sessions.
    pub fn new(max: usize) -> Self {
        Sessions {
            map: Mutex::new(HashMap::new()),
            max,
            counter: AtomicU64::new(0),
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
        let id = format!("s{n}-{}", random_hex()?);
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

/// 128 bits from the operating system's random source, as 32 hex digits:
/// a session id that no other client can derive from its own.
fn random_hex() -> Result<String, SessionError> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes).map_err(|e| {
        SessionError::Thread(format!("the operating system's random source failed: {e}"))
    })?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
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
        let s = Sessions::new(2);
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
        let s = Sessions::new(4);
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

    #[test]
    fn session_ids_carry_128_random_bits() {
        let s = Sessions::new(8);
        let ids: Vec<String> = (0..4).map(|_| s.insert(world()).unwrap()).collect();
        for id in &ids {
            let (_, random) = id.split_once('-').expect("s<n>-<hex>");
            assert_eq!(random.len(), 32, "{id}");
            assert!(random.chars().all(|c| c.is_ascii_hexdigit()), "{id}");
        }
        // Consecutive ids share no suffix: nothing links one to the next.
        let suffixes: std::collections::HashSet<&str> =
            ids.iter().map(|id| id.split_once('-').unwrap().1).collect();
        assert_eq!(suffixes.len(), ids.len());
    }

    #[test]
    fn a_request_whose_caller_gave_up_does_not_keep_its_session_alive() {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_time()
            .build()
            .unwrap();
        let s = Sessions::new(2);
        let a = s.insert(world()).unwrap();
        let sa = s.get(&a).unwrap();
        rt.block_on(async {
            // The caller stops waiting (a cancel, a deadline, a dropped
            // connection) while the world is still busy.
            let slow = sa.run(&a, |_| std::thread::sleep(Duration::from_millis(200)));
            let gave_up = tokio::time::timeout(Duration::from_millis(20), slow).await;
            assert!(gave_up.is_err());
        });
        assert_eq!(sa.in_flight.load(Ordering::SeqCst), 0);
        drop(sa);
        std::thread::sleep(Duration::from_millis(250));
        assert_eq!(s.expire(Duration::from_millis(10)), 1, "the session leaked");
    }
}
