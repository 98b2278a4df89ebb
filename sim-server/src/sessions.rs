//! The sessions of a server: many independent worlds, each behind its own
//! lock, in a registry bounded in size, with idle sessions expiring. Knows
//! nothing of the network; the gRPC service runs the worlds on the blocking
//! pool through it.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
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
    /// An earlier request on this session crashed its world.
    #[error("session {0:?} is broken by an internal error in an earlier request; reset it")]
    Broken(String),
}

/// One session: a world and when it was last used.
pub struct Session {
    world: Mutex<World>,
    last_used: Mutex<Instant>,
}

impl Session {
    /// Locks the world for one request. A world whose lock was poisoned by a
    /// panic is returned only when `resetting`, so that Reset can repair it.
    pub fn lock(&self, id: &str, resetting: bool) -> Result<MutexGuard<'_, World>, SessionError> {
        *self.last_used.lock().unwrap_or_else(|p| p.into_inner()) = Instant::now();
        match self.world.lock() {
            Ok(w) => Ok(w),
            Err(poisoned) if resetting => {
                self.world.clear_poison();
                Ok(poisoned.into_inner())
            }
            Err(_) => Err(SessionError::Broken(id.to_string())),
        }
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
        map.insert(
            id.clone(),
            Arc::new(Session {
                world: Mutex::new(world),
                last_used: Mutex::new(Instant::now()),
            }),
        );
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
        map.retain(|_, s| s.idle_for(now) <= timeout || s.world.try_lock().is_err());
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
}
