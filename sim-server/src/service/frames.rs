//! The server-wide budget of frame bytes, and the kept responses that
//! hold some.

use super::*;

/// How long a response's frames are kept for a retry of its request
/// (unless the budget needs them sooner); a retry after that is answered
/// FAILED_PRECONDITION, its request having run once.
pub const RETRY_WINDOW: Duration = Duration::from_secs(60);

/// The bytes of frames the server may hold at once, as permits of one byte,
/// and the kept responses that hold some, oldest first (so that they can
/// be let go after [`RETRY_WINDOW`], or when a new request needs the bytes).
#[derive(Clone)]
pub struct FrameBudget {
    bytes: Arc<Semaphore>,
    mib: usize,
    kept: Arc<Mutex<VecDeque<KeptFrames>>>,
}

/// A kept response holding frames: when, whose, under which request id.
pub(crate) struct KeptFrames {
    at: Instant,
    memo: Weak<Mutex<LastRequest>>,
    id: u64,
}

impl crate::metrics::FrameUsage for FrameBudget {
    fn usage(&self) -> (usize, usize) {
        FrameBudget::usage(self)
    }
}

impl FrameBudget {
    /// The bytes held now, and the whole budget's.
    pub fn usage(&self) -> (usize, usize) {
        let total = self.mib << 20;
        (total.saturating_sub(self.bytes.available_permits()), total)
    }

    /// A budget of `mib` MiB (at least 1, at most 4095).
    pub fn new(mib: usize) -> Self {
        let mib = mib.clamp(1, 4095);
        FrameBudget {
            bytes: Arc::new(Semaphore::new(mib << 20)),
            mib,
            kept: Arc::default(),
        }
    }

    /// Notes that `memo` now keeps a response with frames.
    pub(crate) fn keeping(&self, memo: &Memo, id: u64) {
        self.kept_list().push_back(KeptFrames {
            at: Instant::now(),
            memo: Arc::downgrade(memo),
            id,
        });
    }

    fn kept_list(&self) -> std::sync::MutexGuard<'_, VecDeque<KeptFrames>> {
        self.kept.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Lets kept responses' frames go, oldest first, while `more` says so
    /// (a session busy with a request keeps its own).
    fn release_while(&self, mut more: impl FnMut(&KeptFrames) -> bool) -> usize {
        let mut kept = self.kept_list();
        let mut released = 0;
        // Kept responses of sessions busy now (a retry reading its response,
        // the request that asks for the bytes): kept, in their order.
        let mut busy = Vec::new();
        while let Some(k) = kept.front() {
            if !more(k) {
                break;
            }
            let k = kept.pop_front().expect("a front");
            let Some(memo) = k.memo.upgrade() else {
                continue;
            };
            let Ok(mut last) = memo.try_lock() else {
                busy.push(k);
                continue;
            };
            // Its response is still the one with frames while the session's
            // last id is its own (a retry never makes another).
            if last.id == k.id && last.response.take().is_some() {
                released += 1;
            }
        }
        for k in busy.into_iter().rev() {
            kept.push_front(k);
        }
        released
    }

    /// Lets go the frames of responses kept longer than `window`; how many.
    pub fn release_older_than(&self, window: Duration) -> usize {
        self.release_while(|k| k.at.elapsed() > window)
    }

    /// Takes `bytes` from the budget at once, or says how much is free.
    pub fn take(&self, bytes: usize) -> Result<OwnedSemaphorePermit, Fault> {
        let mib = |b: usize| b as f64 / f64::from(1u32 << 20);
        if bytes > self.mib << 20 {
            return Err(Fault::FrameTooBig {
                need_mib: mib(bytes),
                budget_mib: self.mib,
            });
        }
        let n = u32::try_from(bytes).unwrap_or(u32::MAX);
        let mut permit = Arc::clone(&self.bytes).try_acquire_many_owned(n).ok();
        if permit.is_none() {
            // Kept responses give their frames back before a request is
            // refused for want of them.
            self.release_while(|_| self.bytes.available_permits() < bytes);
            permit = Arc::clone(&self.bytes).try_acquire_many_owned(n).ok();
        }
        permit.ok_or_else(|| Fault::FrameBudget {
            need_mib: mib(bytes),
            free_mib: mib(self.bytes.available_permits()),
            budget_mib: self.mib,
        })
    }

    /// Bytes free now.
    pub fn available(&self) -> usize {
        self.bytes.available_permits()
    }
}

/// Keeps at most `bytes` of `permit` (what a response really holds).
pub(crate) fn shrink(mut permit: OwnedSemaphorePermit, bytes: usize) -> OwnedSemaphorePermit {
    let excess = permit.num_permits().saturating_sub(bytes);
    if excess > 0 {
        drop(permit.split(excess));
    }
    permit
}

/// Raw bytes of the most frames one behavior may draw with `camera`.
pub(crate) fn frame_bytes(camera: &Camera) -> usize {
    frame_capacity(camera) * camera.width() as usize * camera.height() as usize * 3
}
