//! Requests answered once: the kept response of a session's last
//! numbered request, and the rules a retry or an older id meets.

use super::*;

/// A response kept for a retry of its request, with the request's
/// fingerprint and the frame bytes it holds.
pub(crate) struct Kept<R> {
    response: R,
    fingerprint: u64,
    _frames: Option<OwnedSemaphorePermit>,
}

/// A request's fingerprint: a retry is the same request, byte for byte.
pub(crate) fn fingerprint(request: &impl prost::Message) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    request.encode_to_vec().hash(&mut h);
    h.finish()
}

/// The kept response of request `request_id` with fingerprint `print`, if
/// it is a retry of the session's last request; `None` for a new request;
/// an error for an id older than the last, one that was another request's,
/// or a retry whose response was let go.
pub(crate) fn kept<R: Clone + 'static>(
    last: &LastRequest,
    request_id: u64,
    print: u64,
) -> Result<Option<R>, Fault> {
    if request_id == 0 || request_id > last.id {
        return Ok(None);
    }
    if request_id < last.id {
        return Err(Fault::StaleId {
            given: request_id,
            last: last.id,
        });
    }
    let previous = last.response.as_ref().ok_or(Fault::NotKept(request_id))?;
    previous
        .downcast_ref::<Kept<R>>()
        .filter(|k| k.fingerprint == print)
        .map(|k| Some(k.response.clone()))
        .ok_or(Fault::ReusedId(request_id))
}

/// Answers a request numbered `request_id` (0: none) with fingerprint
/// `print` once, on the world's thread (so after the first try of a retry):
/// a repeat of the session's previous request gets its kept response again;
/// any other request first lets the kept response go (its frames given back
/// before new ones are drawn), then runs `run`, whose response is kept,
/// with the frame bytes it holds, when it is numbered.
pub(crate) fn answer_once<R: Clone + Send + 'static>(
    memo: &Memo,
    budget: &FrameBudget,
    request_id: u64,
    print: u64,
    run: impl FnOnce() -> Result<(R, Option<OwnedSemaphorePermit>), Fault>,
) -> Result<R, Fault> {
    let mut last = memo.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(r) = kept::<R>(&last, request_id, print)? {
        return Ok(r);
    }
    last.response = None;
    let (response, frames) = run()?;
    if request_id != 0 {
        last.id = request_id;
        if frames.is_some() {
            budget.keeping(memo, request_id);
        }
        last.response = Some(Box::new(Kept {
            response: response.clone(),
            fingerprint: print,
            _frames: frames,
        }));
    }
    Ok(response)
}
