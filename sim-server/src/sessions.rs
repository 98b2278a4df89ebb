//! The sessions of a server: many independent worlds, each on a thread of
//! its own (so its memory stays warm on one thread, and sessions run in
//! parallel off the async executor), in a registry bounded in size, with
//! idle sessions expiring. A session runs one request at a time: a second
//! one is refused at once ([`SessionError::Busy`]), except a retry of the
//! running request by its id, which waits for it; a request whose caller
//! has gone before it starts is not run. Knows nothing of the network.

use std::any::Any;
use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, mpsc};
use std::time::{Duration, Instant};

use affordance_world::world::World;

/// A session request the registry refuses.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SessionError {
    /// No such session: never created, closed, or expired.
    #[error(
        "session {0} does not exist (it was never created, was closed, or expired after being idle); create one with CreateSession"
    )]
    NotFound(String),
    /// The session is running another request.
    #[error(
        "session {0} is running another request, and a session runs one at a time: wait for its answer (a retry with the same request_id waits for it)"
    )]
    Busy(String),
    /// The server holds as many sessions as it may.
    #[error(
        "the server already holds its maximum of {0} sessions; close one with CloseSession or wait for idle ones to expire"
    )]
    Full(usize),
    /// A request crashed this session's world.
    #[error("session {0} failed with an internal error; reset it to go on")]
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
    turn: Arc<Mutex<Turn>>,
    /// The CreateSession request id that made it (0: none).
    created_by: u64,
}

/// Retries of the running request that may wait behind it.
pub const MAX_WAITING_RETRIES: usize = 2;

/// Whose turn it is on a session's world.
#[derive(Default)]
struct Turn {
    /// The request id of the request that holds the world (0: unnumbered).
    running: Option<u64>,
    /// Retries of it queued behind it.
    waiting: usize,
}

/// A request's turn on the world: held by its job until the job is done
/// (not by the caller, who may go away while the world is still busy).
struct TurnGuard {
    turn: Arc<Mutex<Turn>>,
    owner: bool,
}

impl Drop for TurnGuard {
    fn drop(&mut self) {
        let mut t = self.turn.lock().unwrap_or_else(|p| p.into_inner());
        if self.owner {
            t.running = None;
        } else {
            t.waiting -= 1;
        }
    }
}

/// The session's last numbered Step, StepSequence or Reset: its request id
/// and, while kept for a retry, its response.
#[derive(Default)]
pub struct LastRequest {
    /// The request id of the session's last numbered request that ran (0:
    /// none); an older one is refused.
    pub id: u64,
    /// Its response (the service's own type, kept opaque here), until the
    /// next request, a Restore, or the frame budget's need lets it go.
    pub response: Option<Box<dyn Any + Send>>,
}

/// A session's [`LastRequest`], shared with the frame budget.
pub type Memo = Arc<Mutex<LastRequest>>;

/// How long a session's thread keeps watching for its next request after
/// answering one, before it sleeps, when a core is spare (see [`Cores`]).
/// A client that asks again at once (a learner, an RL loop) is answered
/// without the wake-up of a sleeping thread, about 70 µs of a Step's round
/// trip on a small virtual machine. After a behavior of a few milliseconds
/// the client's and the network's threads have gone to sleep as well, and
/// the next request comes 0.2–0.5 ms after the answer (p10–p90, loopback,
/// one client): 1 ms covers that. With 250 µs the thread slept about half
/// the time, and through the API a client got 4 % fewer physics steps per
/// second (six rounds in turn, each won by 1 ms). A watch costs up to 1 ms
/// of a spare core per request.
pub const WATCH_FOR_NEXT: Duration = Duration::from_millis(1);

/// The cores that session threads may take: a thread that has answered a
/// request starts watching for the next one (instead of sleeping at once)
/// only while fewer threads than `spare` are running or watching, so that
/// watching does not take a core another session's world, or the network,
/// needs (a watch already under way runs its time out). Running threads
/// are counted however many there are.
#[derive(Debug)]
pub struct Cores {
    taken: AtomicUsize,
    spare: usize,
    watch: Duration,
    /// Times a thread went to sleep waiting for its next job (tests only).
    #[cfg(test)]
    sleeps: AtomicUsize,
}

impl Cores {
    /// For this machine: one core less than it has (one for the network;
    /// so on one core no thread watches, as it would hold the core the next
    /// request has to come through).
    pub fn of_this_machine() -> Arc<Self> {
        let n = std::thread::available_parallelism().map_or(1, |n| n.get());
        Self::new(n.saturating_sub(1))
    }

    /// Threads start watching, for [`WATCH_FOR_NEXT`], only while fewer
    /// than `spare` are running or watching (0: none watch).
    pub fn new(spare: usize) -> Arc<Self> {
        Self::with_watch(spare, WATCH_FOR_NEXT)
    }

    /// As [`Cores::new`], each watch lasting `watch`.
    pub fn with_watch(spare: usize, watch: Duration) -> Arc<Self> {
        Arc::new(Cores {
            taken: AtomicUsize::new(0),
            spare,
            watch,
            #[cfg(test)]
            sleeps: AtomicUsize::new(0),
        })
    }

    /// The next job from `rx`, watching for it for up to the watch's time
    /// while a core is spare, then sleeping until it comes; `None` once the
    /// session is gone. The caller holds a core while it runs the job, and
    /// gives it back with [`Cores::release`].
    fn next_job(&self, rx: &mpsc::Receiver<Job>) -> Option<Job> {
        if self.taken.fetch_add(1, Ordering::AcqRel) < self.spare {
            let start = Instant::now();
            loop {
                match rx.try_recv() {
                    Ok(job) => return Some(job),
                    Err(mpsc::TryRecvError::Disconnected) => {
                        self.release();
                        return None;
                    }
                    Err(mpsc::TryRecvError::Empty) if start.elapsed() < self.watch => {
                        std::hint::spin_loop();
                    }
                    Err(mpsc::TryRecvError::Empty) => break,
                }
            }
        }
        self.release();
        #[cfg(test)]
        self.sleeps.fetch_add(1, Ordering::AcqRel);
        let job = rx.recv().ok()?;
        self.taken.fetch_add(1, Ordering::AcqRel);
        Some(job)
    }

    fn release(&self) {
        self.taken.fetch_sub(1, Ordering::AcqRel);
    }

    /// Threads running or watching now.
    #[cfg(test)]
    fn taken(&self) -> usize {
        self.taken.load(Ordering::Acquire)
    }

    /// Times a thread went to sleep waiting for its next job (its core
    /// given back before).
    #[cfg(test)]
    fn sleeps(&self) -> usize {
        self.sleeps.load(Ordering::Acquire)
    }
}

impl Session {
    fn start(
        world: World,
        name: String,
        created_by: u64,
        cores: Arc<Cores>,
    ) -> std::io::Result<Self> {
        let (tx, rx) = mpsc::channel::<Job>();
        std::thread::Builder::new().name(name).spawn(move || {
            let mut world = world;
            // Ends when the session is dropped (the sender with it).
            while let Some(job) = cores.next_job(&rx) {
                let crashed = catch_unwind(AssertUnwindSafe(|| job(&mut world))).is_err();
                cores.release();
                if crashed {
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
            turn: Arc::default(),
            created_by,
        })
    }

    /// Takes the world for a request numbered `request_id` (0: none), or
    /// refuses when another request holds it.
    fn claim(&self, id: &str, request_id: u64) -> Result<TurnGuard, SessionError> {
        let mut t = self.turn.lock().unwrap_or_else(|p| p.into_inner());
        let owner = match t.running {
            None => {
                t.running = Some(request_id);
                true
            }
            // A retry of the running request waits for it: the memo of
            // its response then answers the retry.
            Some(running)
                if running == request_id && request_id != 0 && t.waiting < MAX_WAITING_RETRIES =>
            {
                t.waiting += 1;
                false
            }
            Some(_) => return Err(SessionError::Busy(affordance_world::text::excerpt(id))),
        };
        Ok(TurnGuard {
            turn: Arc::clone(&self.turn),
            owner,
        })
    }

    /// The slot for the previous Step's, StepSequence's or Reset's
    /// response; jobs on the session's thread read and write it in the order
    /// they run.
    pub fn last_step(&self) -> Memo {
        Arc::clone(&self.last_step)
    }

    /// Runs `f` on the session's world, on its thread, and waits for it
    /// without blocking the executor; `request_id` (0: none) numbers the
    /// request, so that a retry of a running one waits for it instead of
    /// being refused as [`SessionError::Busy`]. The session counts as in use
    /// until this returns or its future is dropped (a cancelled call, a
    /// deadline, a connection gone), so that idle expiry sees the truth; a
    /// request whose caller has gone before its turn comes is not run, and
    /// one that has started finishes, holding the world until it has.
    pub async fn run<T: Send + 'static>(
        &self,
        id: &str,
        request_id: u64,
        f: impl FnOnce(&mut World) -> T + Send + 'static,
    ) -> Result<T, SessionError> {
        self.touch();
        let _in_use = InUse::new(self);
        let turn = self.claim(id, request_id)?;
        let (tx, rx) = tokio::sync::oneshot::channel();
        let mut reply = Reply {
            turn: Some(turn),
            tx: Some(tx),
        };
        let job: Job = Box::new(move |w| {
            if reply.tx.as_ref().is_none_or(|tx| tx.is_closed()) {
                return;
            }
            let out = f(w);
            reply.turn = None;
            if let Some(tx) = reply.tx.take() {
                let _ = tx.send(out);
            }
        });
        let sent = self
            .jobs
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .send(job)
            .is_ok();
        // A job that panicked drops its sender: the world is broken.
        let result = if sent { rx.await.ok() } else { None };
        result.ok_or_else(|| SessionError::Broken(affordance_world::text::excerpt(id)))
    }

    fn touch(&self) {
        *self.last_used.lock().unwrap_or_else(|p| p.into_inner()) = Instant::now();
    }

    fn idle_for(&self, now: Instant) -> Duration {
        now.saturating_duration_since(*self.last_used.lock().unwrap_or_else(|p| p.into_inner()))
    }
}

/// A job's turn and its answer's channel: the turn is given back before
/// the answer goes out (or, when the job panics, before the caller learns
/// of it), since the caller's next request may come the moment it knows.
struct Reply<T> {
    turn: Option<TurnGuard>,
    tx: Option<tokio::sync::oneshot::Sender<T>>,
}

impl<T> Drop for Reply<T> {
    fn drop(&mut self) {
        self.turn = None;
        self.tx = None;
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
    /// CreateSession request ids and the session each made (None while it
    /// is being made): a retry of a CreateSession gets the same session.
    creations: Mutex<HashMap<u64, Creation>>,
    /// The cores the sessions' threads share.
    cores: Arc<Cores>,
}

/// The session a CreateSession request made, once it has, with the
/// request's fingerprint.
pub type Creation = Arc<tokio::sync::Mutex<Option<(String, u64)>>>;

impl Sessions {
    /// A registry holding at most `max` sessions, whose threads share this
    /// machine's cores.
    pub fn new(max: usize) -> Self {
        Self::with_cores(max, Cores::of_this_machine())
    }

    /// A registry holding at most `max` sessions, whose threads share `cores`.
    pub fn with_cores(max: usize, cores: Arc<Cores>) -> Self {
        Sessions {
            map: Mutex::new(HashMap::new()),
            max,
            counter: AtomicU64::new(0),
            creations: Mutex::default(),
            cores,
        }
    }

    fn creations(&self) -> MutexGuard<'_, HashMap<u64, Creation>> {
        self.creations.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The slot of CreateSession request `request_id` (non-zero): lock it
    /// while making the session, so that a retry waits and then finds it.
    pub fn creation(&self, request_id: u64) -> Creation {
        Arc::clone(self.creations().entry(request_id).or_default())
    }

    /// Forgets a CreateSession request id whose session was not made.
    pub fn forget_creation(&self, request_id: u64) {
        self.creations().remove(&request_id);
    }

    /// Whether `slot` is still request `request_id`'s.
    pub fn is_creation(&self, request_id: u64, slot: &Creation) -> bool {
        self.creations()
            .get(&request_id)
            .is_some_and(|s| Arc::ptr_eq(s, slot))
    }

    /// Forgets request `request_id` if `slot` is still its.
    pub fn forget_creation_of(&self, request_id: u64, slot: &Creation) {
        let mut c = self.creations();
        if c.get(&request_id).is_some_and(|s| Arc::ptr_eq(s, slot)) {
            c.remove(&request_id);
        }
    }

    fn forget_session(&self, s: &Session) {
        if s.created_by != 0 {
            self.forget_creation(s.created_by);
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
        self.insert_for(world, 0)
    }

    /// Adds a world made by CreateSession request `request_id` (0: none).
    pub fn insert_for(&self, world: World, request_id: u64) -> Result<String, SessionError> {
        let mut map = self.map();
        if map.len() >= self.max {
            return Err(SessionError::Full(self.max));
        }
        let n = self.counter.fetch_add(1, Ordering::Relaxed);
        let id = format!("s{n}-{}", random_hex()?);
        let session = Session::start(
            world,
            format!("world-{n}"),
            request_id,
            Arc::clone(&self.cores),
        )
        .map_err(|e| SessionError::Thread(e.to_string()))?;
        map.insert(id.clone(), Arc::new(session));
        Ok(id)
    }

    /// The session with this id.
    pub fn get(&self, id: &str) -> Result<Arc<Session>, SessionError> {
        self.map()
            .get(id)
            .cloned()
            .ok_or_else(|| SessionError::NotFound(affordance_world::text::excerpt(id)))
    }

    /// Removes a session at once.
    pub fn remove(&self, id: &str) -> Result<(), SessionError> {
        let removed = self.map().remove(id);
        match removed {
            Some(s) => {
                self.forget_session(&s);
                Ok(())
            }
            None => Err(SessionError::NotFound(affordance_world::text::excerpt(id))),
        }
    }

    /// Removes the sessions idle for longer than `timeout` that no request
    /// is using; returns how many.
    pub fn expire(&self, timeout: Duration) -> usize {
        let now = Instant::now();
        let mut gone = Vec::new();
        self.map().retain(|_, s| {
            let keep = s.idle_for(now) <= timeout || s.in_flight.load(Ordering::SeqCst) > 0;
            if !keep {
                gone.push(Arc::clone(s));
            }
            keep
        });
        for s in &gone {
            self.forget_session(s);
        }
        gone.len()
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
    use affordance_world::{ObjectKind, WorldConfig};

    fn world() -> World {
        World::new(WorldConfig::new(ObjectKind::Stick).seed(1)).unwrap()
    }

    fn runtime() -> tokio::runtime::Runtime {
        tokio::runtime::Builder::new_current_thread()
            .enable_time()
            .build()
            .unwrap()
    }

    #[test]
    fn the_registry_is_bounded_and_frees_on_close_and_expiry() {
        let s = Sessions::new(2);
        let a = s.insert(world()).unwrap();
        let b = s.insert(world()).unwrap();
        assert_ne!(a, b);
        assert_eq!(s.insert(world()).unwrap_err(), SessionError::Full(2));
        s.remove(&a).unwrap();
        assert_eq!(
            s.remove(&a).unwrap_err(),
            SessionError::NotFound(affordance_world::text::excerpt(&a))
        );
        assert!(s.get(&b).is_ok());
        std::thread::sleep(Duration::from_millis(20));
        assert_eq!(s.expire(Duration::from_millis(5)), 1);
        assert!(s.is_empty());
    }

    #[test]
    fn a_request_that_panics_breaks_only_its_world_until_reset() {
        let rt = runtime();
        let s = Sessions::new(4);
        let a = s.insert(world()).unwrap();
        let b = s.insert(world()).unwrap();
        let sa = s.get(&a).unwrap();
        let sb = s.get(&b).unwrap();
        rt.block_on(async {
            let r: Result<(), _> = sa.run(&a, 0, |_| panic!("a bug")).await;
            assert_eq!(
                r.unwrap_err(),
                SessionError::Broken(affordance_world::text::excerpt(&a))
            );
            assert!(sa.run(&a, 0, |w| w.diverged()).await.unwrap());
            assert!(
                !sb.run(&b, 0, |w| w.diverged()).await.unwrap(),
                "the other session was disturbed"
            );
            sa.run(&a, 0, |w| w.reset(None, None, None))
                .await
                .unwrap()
                .unwrap();
            assert!(!sa.run(&a, 0, |w| w.diverged()).await.unwrap());
        });
    }

    /// Waits up to a minute for at most `awake` session threads to be
    /// running or watching.
    fn settles_to(cores: &Cores, awake: usize) -> bool {
        let give_up = Instant::now() + Duration::from_secs(60);
        while cores.taken() > awake {
            if Instant::now() > give_up {
                return false;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        true
    }

    /// A job for [`Cores::next_job`] that does nothing.
    fn nothing() -> Job {
        Box::new(|_| {})
    }

    #[test]
    fn a_thread_watches_only_while_a_core_is_spare_and_counts_what_it_holds() {
        // Longer than any wait below: a thread that watches holds its core
        // throughout.
        let long = Duration::from_secs(3600);
        // A job already queued, or the session gone, with and without a
        // spare core: the job is held until released; gone takes nothing.
        for spare in [0, 1] {
            let cores = Cores::with_watch(spare, long);
            let (tx, rx) = mpsc::channel::<Job>();
            tx.send(nothing()).unwrap();
            assert!(cores.next_job(&rx).is_some());
            assert_eq!(cores.taken(), 1, "a running job holds a core");
            cores.release();
            drop(tx);
            assert!(cores.next_job(&rx).is_none());
            assert_eq!(cores.taken(), 0, "spare {spare}: gone, nothing held");
        }
        // With a core spare, a thread waiting for its next job watches
        // (holds a core); with none spare (another thread running), it
        // sleeps (holds none); either way the job it gets is held.
        for (spare, busy) in [(1, 0), (1, 1), (2, 1)] {
            let cores = Cores::with_watch(spare, long);
            for _ in 0..busy {
                cores.taken.fetch_add(1, Ordering::AcqRel);
            }
            let (tx, rx) = mpsc::channel::<Job>();
            let waiting = {
                let cores = Arc::clone(&cores);
                std::thread::spawn(move || {
                    let got = cores.next_job(&rx).is_some();
                    (got, cores.taken())
                })
            };
            // Until the thread waits: watching, it holds a core (for its
            // whole long watch); sleeping, it has said so.
            let watching = busy < spare;
            let t = Instant::now();
            while !(if watching {
                cores.taken() == busy + 1
            } else {
                cores.sleeps() == 1
            }) {
                assert!(
                    t.elapsed() < Duration::from_secs(60),
                    "spare {spare}, {busy} busy: not waiting (watching {watching}) after 60 s: {} taken, {} sleeps",
                    cores.taken(),
                    cores.sleeps()
                );
                std::thread::sleep(Duration::from_millis(1));
            }
            assert_eq!(
                cores.sleeps(),
                usize::from(!watching),
                "spare {spare}, {busy} busy: watching {watching}"
            );
            assert_eq!(
                cores.taken(),
                busy + usize::from(watching),
                "spare {spare}, {busy} busy: watching {watching}"
            );
            tx.send(nothing()).unwrap();
            assert_eq!(waiting.join().unwrap(), (true, busy + 1));
        }
    }

    #[test]
    fn session_threads_give_their_cores_back_after_requests_and_panics() {
        let rt = runtime();
        for spare in [0, 1, 2] {
            let cores = Cores::new(spare);
            let s = Sessions::with_cores(4, Arc::clone(&cores));
            let ids: Vec<String> = (0..3).map(|_| s.insert(world()).unwrap()).collect();
            rt.block_on(async {
                for round in 0..20 {
                    let mut runs = tokio::task::JoinSet::new();
                    for id in &ids {
                        let (session, id) = (s.get(id).unwrap(), id.clone());
                        runs.spawn(async move { session.run(&id, 0, |w| w.advance(2)).await });
                    }
                    while let Some(r) = runs.join_next().await {
                        r.unwrap().unwrap();
                    }
                    // Once every request is answered, at most the spare
                    // cores' threads watch.
                    assert!(
                        settles_to(&cores, spare),
                        "round {round}: {}",
                        cores.taken()
                    );
                }
                let a = s.get(&ids[0]).unwrap();
                let r: Result<(), _> = a.run(&ids[0], 0, |_| panic!("a bug")).await;
                assert!(r.is_err());
            });
            assert!(
                settles_to(&cores, 0),
                "spare {spare}: {} taken",
                cores.taken()
            );
            // A session still answers after its thread went to sleep.
            let b = s.get(&ids[1]).unwrap();
            rt.block_on(async { b.run(&ids[1], 0, |w| w.advance(1)).await })
                .unwrap();
            assert!(settles_to(&cores, 0));
            drop(b);
            for id in &ids {
                s.remove(id).unwrap();
            }
            assert!(settles_to(&cores, 0));
        }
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
        let rt = runtime();
        let s = Sessions::new(2);
        let a = s.insert(world()).unwrap();
        let sa = s.get(&a).unwrap();
        // The request says when it runs, and runs until released.
        let (started_tx, started) = tokio::sync::oneshot::channel::<()>();
        let (release, released) = mpsc::channel::<()>();
        rt.block_on(async {
            // The caller stops waiting (a cancel, a deadline, a dropped
            // connection) while the world is still busy.
            let slow = sa.run(&a, 0, move |_| {
                let _ = started_tx.send(());
                let _ = released.recv();
            });
            let mut slow = std::pin::pin!(slow);
            tokio::select! {
                r = started => r.unwrap(),
                r = &mut slow => panic!("the request ended while it was held: {r:?}"),
            }
            let gave_up = tokio::time::timeout(Duration::from_millis(20), slow).await;
            assert!(gave_up.is_err());
        });
        assert_eq!(sa.in_flight.load(Ordering::SeqCst), 0);
        drop(sa);
        // Idle for longer than the timeout, its world still busy.
        std::thread::sleep(Duration::from_millis(20));
        assert_eq!(s.expire(Duration::from_millis(10)), 1, "the session leaked");
        drop(release);
    }

    #[test]
    fn a_session_runs_one_request_at_a_time_and_a_retry_waits_for_its_first_try() {
        let rt = runtime();
        let s = Sessions::new(2);
        let a = s.insert(world()).unwrap();
        let sa = s.get(&a).unwrap();
        let runs = Arc::new(AtomicUsize::new(0));
        rt.block_on(async {
            let counted = Arc::clone(&runs);
            // The first request says when it runs, and runs until released.
            let (started_tx, started) = tokio::sync::oneshot::channel::<()>();
            let (release, released) = std::sync::mpsc::channel::<()>();
            let first = sa.run(&a, 7, move |_| {
                let _ = started_tx.send(());
                let _ = released.recv();
                counted.fetch_add(1, Ordering::SeqCst);
            });
            let others = async {
                started.await.unwrap();
                // Another request, numbered or not, is refused at once.
                for id in [0, 8] {
                    let r = sa.run(&a, id, |_| ()).await;
                    assert!(matches!(r, Err(SessionError::Busy(_))), "{r:?}");
                }
                // A retry of the running one waits behind it and runs after:
                // it claims its place when first polled, before the release.
                let retry = sa.run(&a, 7, |_| ());
                let (retried, ()) = tokio::join!(biased; retry, async {
                    release.send(()).unwrap();
                });
                retried
            };
            let (done, retried) = tokio::join!(first, others);
            done.unwrap();
            retried.unwrap();
            // The world is free again.
            sa.run(&a, 0, |_| ()).await.unwrap();
        });
        assert_eq!(runs.load(Ordering::SeqCst), 1);
        assert_eq!(sa.in_flight.load(Ordering::SeqCst), 0);
    }

    #[test]
    fn a_request_whose_caller_has_gone_before_its_turn_is_not_run() {
        let rt = runtime();
        let s = Sessions::new(2);
        let a = s.insert(world()).unwrap();
        let sa = s.get(&a).unwrap();
        let ran = Arc::new(AtomicUsize::new(0));
        rt.block_on(async {
            // The first try says when it runs, and runs until released.
            let (started_tx, started) = tokio::sync::oneshot::channel::<()>();
            let (release, released) = mpsc::channel::<()>();
            let slow = sa.run(&a, 5, move |_| {
                let _ = started_tx.send(());
                let _ = released.recv();
            });
            let retry = {
                let ran = Arc::clone(&ran);
                sa.run(&a, 5, move |_| {
                    ran.fetch_add(1, Ordering::SeqCst);
                })
            };
            // Both callers give up once the first try runs; it goes on, the
            // retry queued behind it never starts.
            tokio::select! {
                r = started => r.unwrap(),
                r = async { tokio::join!(slow, retry) } => {
                    panic!("the requests ended while the first was held: {r:?}")
                }
            }
            release.send(()).unwrap();
            // The world is free again once the first try has ended (a
            // request refused as busy until then), and its job queued
            // behind the retry's.
            let t = Instant::now();
            loop {
                match sa.run(&a, 0, |_| ()).await {
                    Ok(()) => break,
                    Err(SessionError::Busy(_)) => {
                        assert!(
                            t.elapsed() < Duration::from_secs(60),
                            "the first try still runs after 60 s"
                        );
                        tokio::time::sleep(Duration::from_millis(1)).await;
                    }
                    Err(e) => panic!("{e}"),
                }
            }
        });
        assert_eq!(ran.load(Ordering::SeqCst), 0);
    }

    #[test]
    fn a_retried_create_session_finds_the_session_its_first_try_made() {
        let s = Sessions::new(4);
        let slot = s.creation(42);
        let id = s.insert_for(world(), 42).unwrap();
        *slot.try_lock().unwrap() = Some((id.clone(), 7));
        let again = s.creation(42);
        assert!(s.is_creation(42, &again));
        assert_eq!(again.try_lock().unwrap().clone(), Some((id.clone(), 7)));
        // Closing the session forgets its request id.
        s.remove(&id).unwrap();
        assert!(s.creation(42).try_lock().unwrap().is_none());
    }
}
