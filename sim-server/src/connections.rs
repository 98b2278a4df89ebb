//! The client connections a server holds, and who may hold them.
//!
//! Connections are capped in total and per peer address. A connection is
//! *proven* once a simulator rpc on it has passed the token check (any
//! simulator rpc, on a server without a token). At a cap, a newcomer takes
//! the place of the oldest connection not yet proven (within that cap's
//! scope), so idle connections that never authenticate cannot lock out
//! clients that do. When every place is held by proven connections, the
//! newcomer goes into a small reserve: health and reflection are answered
//! there, and a simulator rpc is refused at once (UNAVAILABLE, saying which
//! cap) so that the client fails fast instead of waiting. A reserve holds
//! at most [`HEALTH_RESERVE`] connections (a newcomer replaces the oldest),
//! and each lives for the auth grace only.
//!
//! A connection is closed when:
//! - it sent fewer bytes than an HTTP/2 preface within the handshake
//!   timeout (it never spoke HTTP/2, or TLS);
//! - a token is set and no simulator rpc on it passed the check within the
//!   auth grace (a connection refused UNAUTHENTICATED never passes, so it is
//!   closed at the grace);
//! - it is in the reserve, at the end of the auth grace;
//! - no byte came from it for the silence timeout;
//! - a newcomer took its place.

use std::collections::HashMap;
use std::io;
use std::net::SocketAddr;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::task::{Context, Poll};
use std::time::Duration;

use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::TcpStream;
use tokio::time::{Instant, Sleep};
use tokio_util::sync::{CancellationToken, WaitForCancellationFutureOwned};
use tonic::transport::server::{Connected, TcpConnectInfo};

/// Connections beyond the caps that are admitted for health and reflection
/// only (a newcomer replaces the oldest of them).
pub const HEALTH_RESERVE: usize = 4;

/// Bytes of the HTTP/2 connection preface (RFC 9113 §3.4); a TLS
/// ClientHello is longer.
const PREFACE_BYTES: usize = 24;

/// The limits on connections (see the module's documentation).
#[derive(Clone, Debug)]
pub struct Limits {
    /// Most connections open at once, the reserve aside.
    pub max: usize,
    /// Most connections open at once from one IP address.
    pub per_peer: usize,
    /// Whether simulator rpcs need a token (then unproven connections
    /// close at the grace).
    pub token: bool,
    /// How long a connection may stay unproven (with a token), and how long
    /// a reserve connection lives.
    pub auth_grace: Duration,
    /// How long a connection may take to send its first
    /// 24 bytes (the HTTP/2 preface's length).
    pub handshake: Duration,
    /// A connection from which no byte has come for this long is closed.
    pub silence: Duration,
}

/// Which cap put a connection into the reserve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cap {
    /// The total, `--max-connections`.
    Total(usize),
    /// The per-peer cap, `--max-connections-per-peer`.
    PerPeer(usize),
}

/// One open connection, as the registry and its interceptor see it.
#[derive(Debug)]
struct Entry {
    /// Order of opening.
    serial: u64,
    peer: SocketAddr,
    /// In the reserve, and because of which cap.
    reserve: Option<Cap>,
    proven: AtomicBool,
    close: CancellationToken,
}

/// The open connections, by peer address (one TCP connection per address
/// and port).
#[derive(Debug)]
pub struct Registry {
    limits: Limits,
    inner: Mutex<Inner>,
}

#[derive(Debug, Default)]
struct Inner {
    serial: u64,
    open: HashMap<SocketAddr, Arc<Entry>>,
}

/// What the token check may do with a connection's rpc.
#[derive(Debug, PartialEq, Eq)]
pub enum Admitted {
    /// A regular connection.
    Yes,
    /// A reserve connection: refuse simulator rpcs, saying which cap.
    Reserve(Cap),
}

impl Registry {
    /// An empty registry with `limits`.
    pub fn new(limits: Limits) -> Arc<Self> {
        Arc::new(Registry {
            limits,
            inner: Mutex::default(),
        })
    }

    fn inner(&self) -> MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Admits a new connection from `peer` (see the module's rules),
    /// closing the one whose place it takes, if any.
    pub fn admit(self: &Arc<Self>, tcp: TcpStream, peer: SocketAddr) -> Conn {
        let limits = &self.limits;
        let mut inner = self.inner();
        let regular = |e: &&Arc<Entry>| e.reserve.is_none();
        let unproven = |e: &&Arc<Entry>| e.reserve.is_none() && !e.proven.load(Ordering::Acquire);
        let same_peer = |e: &&Arc<Entry>| e.peer.ip() == peer.ip();
        let oldest =
            |it: &mut dyn Iterator<Item = &Arc<Entry>>| it.min_by_key(|e| e.serial).map(|e| e.peer);
        let from_peer = inner
            .open
            .values()
            .filter(regular)
            .filter(same_peer)
            .count();
        let total = inner.open.values().filter(regular).count();
        let mut reserve = None;
        let mut evict = None;
        if from_peer >= limits.per_peer.max(1) {
            evict = oldest(&mut inner.open.values().filter(unproven).filter(same_peer));
            if evict.is_none() {
                reserve = Some(Cap::PerPeer(limits.per_peer));
            }
        } else if total >= limits.max.max(1) {
            evict = oldest(&mut inner.open.values().filter(unproven));
            if evict.is_none() {
                reserve = Some(Cap::Total(limits.max));
            }
        }
        if reserve.is_some()
            && inner.open.values().filter(|e| e.reserve.is_some()).count() >= HEALTH_RESERVE
        {
            evict = oldest(&mut inner.open.values().filter(|e| e.reserve.is_some()));
        }
        if let Some(e) = evict.and_then(|p| inner.open.remove(&p)) {
            tracing::debug!(peer = %e.peer, newcomer = %peer, "a connection's place taken by a newcomer");
            e.close.cancel();
        }
        inner.serial += 1;
        let entry = Arc::new(Entry {
            serial: inner.serial,
            peer,
            reserve,
            proven: AtomicBool::new(false),
            close: CancellationToken::new(),
        });
        inner.open.insert(peer, Arc::clone(&entry));
        drop(inner);
        Conn::new(tcp, entry, Arc::clone(self))
    }

    /// What the connection from `peer` may do; a regular one becomes
    /// proven when `passed` (its rpc passed the token check).
    pub fn rpc(&self, peer: Option<SocketAddr>, passed: bool) -> Admitted {
        // Under the registry's lock, so that a newcomer cannot take the
        // place of a connection whose first call has just passed.
        let inner = self.inner();
        let Some(entry) = peer.and_then(|p| inner.open.get(&p)) else {
            return Admitted::Yes;
        };
        match entry.reserve {
            Some(cap) => Admitted::Reserve(cap),
            None => {
                if passed {
                    entry.proven.store(true, Ordering::Release);
                }
                Admitted::Yes
            }
        }
    }

    fn remove(&self, entry: &Arc<Entry>) {
        let mut inner = self.inner();
        if inner
            .open
            .get(&entry.peer)
            .is_some_and(|e| Arc::ptr_eq(e, entry))
        {
            inner.open.remove(&entry.peer);
        }
    }
}

impl Cap {
    /// What a client refused in the reserve is told.
    pub fn refusal(self) -> String {
        match self {
            Cap::Total(n) => format!(
                "the server holds its most connections ({n}, --max-connections), all in use by clients that have called it: try again later"
            ),
            Cap::PerPeer(n) => format!(
                "the server holds its most connections from your address ({n}, --max-connections-per-peer), all in use: close some, or try again later"
            ),
        }
    }
}

/// An accepted client connection: holds its place in the [`Registry`]
/// while it lives, and closes by the module's rules.
pub struct Conn {
    tcp: TcpStream,
    entry: Arc<Entry>,
    registry: Arc<Registry>,
    silence: Pin<Box<Sleep>>,
    /// Until the preface's bytes came.
    handshake: Option<Pin<Box<Sleep>>>,
    /// While it is unproven with a token, or in the reserve.
    grace: Option<Pin<Box<Sleep>>>,
    closing: Pin<Box<WaitForCancellationFutureOwned>>,
    got: usize,
}

impl Conn {
    fn new(tcp: TcpStream, entry: Arc<Entry>, registry: Arc<Registry>) -> Self {
        // Dead peers are found by the kernel too, behind NATs that forget.
        let keepalive = socket2::TcpKeepalive::new().with_time(Duration::from_secs(60));
        let _ = socket2::SockRef::from(&tcp).set_tcp_keepalive(&keepalive);
        // Nagle's algorithm with delayed ACKs costs 40 ms a call.
        let _ = tcp.set_nodelay(true);
        let limits = &registry.limits;
        let graced = limits.token || entry.reserve.is_some();
        Conn {
            tcp,
            silence: Box::pin(tokio::time::sleep_until(later(limits.silence))),
            handshake: Some(Box::pin(tokio::time::sleep_until(later(limits.handshake)))),
            grace: graced.then(|| Box::pin(tokio::time::sleep_until(later(limits.auth_grace)))),
            closing: Box::pin(entry.close.clone().cancelled_owned()),
            got: 0,
            entry,
            registry,
        }
    }

    /// Why the connection must close now, if it must (registering the
    /// waker of every timer still running).
    fn must_close(&mut self, cx: &mut Context<'_>) -> Option<&'static str> {
        if self.closing.as_mut().poll(cx).is_ready() {
            return Some("a newcomer took the connection's place at the server's cap");
        }
        if self.silence.as_mut().poll(cx).is_ready() {
            return Some("the client sent nothing for too long");
        }
        if self.got >= PREFACE_BYTES {
            self.handshake = None;
        } else if self
            .handshake
            .as_mut()
            .is_some_and(|h| h.as_mut().poll(cx).is_ready())
        {
            return Some("the client did not begin HTTP/2 (or TLS) in time");
        }
        if self.entry.reserve.is_none() && self.entry.proven.load(Ordering::Acquire) {
            self.grace = None;
        } else if self
            .grace
            .as_mut()
            .is_some_and(|g| g.as_mut().poll(cx).is_ready())
        {
            return Some(if self.entry.reserve.is_some() {
                "a connection beyond the cap lives for the auth grace only"
            } else {
                "no authenticated call within the auth grace"
            });
        }
        None
    }
}

/// `after` from now, or a year if that overflows (a timeout of
/// `Duration::MAX` is for ever).
fn later(after: Duration) -> Instant {
    let now = Instant::now();
    now.checked_add(after)
        .unwrap_or(now + Duration::from_secs(365 * 86_400))
}

impl Drop for Conn {
    fn drop(&mut self) {
        self.registry.remove(&self.entry);
    }
}

impl Connected for Conn {
    type ConnectInfo = TcpConnectInfo;

    fn connect_info(&self) -> TcpConnectInfo {
        self.tcp.connect_info()
    }
}

impl AsyncRead for Conn {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let this = &mut *self;
        let before = buf.filled().len();
        match Pin::new(&mut this.tcp).poll_read(cx, buf) {
            Poll::Ready(Ok(())) => {
                let n = buf.filled().len() - before;
                if n > 0 {
                    this.got = this.got.saturating_add(n);
                    let quiet = this.registry.limits.silence;
                    this.silence.as_mut().reset(later(quiet));
                }
                Poll::Ready(Ok(()))
            }
            Poll::Pending => match this.must_close(cx) {
                Some(why) => Poll::Ready(Err(io::Error::new(io::ErrorKind::TimedOut, why))),
                None => Poll::Pending,
            },
            other => other,
        }
    }
}

impl AsyncWrite for Conn {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let this = &mut *self;
        match Pin::new(&mut this.tcp).poll_write(cx, buf) {
            // A client that does not read holds the server's writes: the
            // rules close it all the same.
            Poll::Pending => match this.must_close(cx) {
                Some(why) => Poll::Ready(Err(io::Error::new(io::ErrorKind::TimedOut, why))),
                None => Poll::Pending,
            },
            other => other,
        }
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        Pin::new(&mut self.tcp).poll_write_vectored(cx, bufs)
    }

    fn is_write_vectored(&self) -> bool {
        self.tcp.is_write_vectored()
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.tcp).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.tcp).poll_shutdown(cx)
    }
}
