//! Property tests of the server and the sequence parser, with proptest.
//!
//! - Arbitrary traffic: sequences of rpcs (GetSpec, CreateSession, Reset,
//!   Step, StepSequence, Render, CloseSession, Snapshot, Restore of
//!   arbitrary, own, altered and cut states, and raw bodies that are not
//!   valid protobuf) with arbitrary field values, across a few sessions of an
//!   in-process server. Every answer is OK or a status whose code is one of
//!   INVALID_ARGUMENT, NOT_FOUND, RESOURCE_EXHAUSTED, FAILED_PRECONDITION,
//!   ABORTED, OUT_OF_RANGE or UNAUTHENTICATED, with a message that is not
//!   empty and shorter than 4 kB; the server answers GetSpec after every
//!   case. Meanwhile a clean session on the same server gets only valid
//!   traffic, and its twin on a second server (same object, seed,
//!   placement, same valid requests) gives bit-identical answers.
//! - The sequence parser: random bytes and near-valid text never make it
//!   panic, and every sequence it accepts prints as text that parses back
//!   to the same behaviors.
//!
//! The case counts are small enough for CI; `FUZZ_CASES` sets the count of
//! the server tests (the parser tests run 16 times as many). A night run:
//!
//! ```sh
//! FUZZ_CASES=5000 cargo test --release -p e2e-tests --test fuzz
//! ```
//!
//! What it found, and what became of it:
//!
//! 1. A request body that is not valid protobuf (bytes that do not parse,
//!    or a string field that is not UTF-8) is answered INTERNAL
//!    ("failed to decode Protobuf message: …"): tonic-prost's decoder maps
//!    every `prost::DecodeError` to `Status::internal`
//!    (`tonic_prost::codec::from_decode_error`), before the service sees
//!    the request, so the service's own error mapping never applies. Still
//!    so; allowed below where marked `FINDING`.
//! 2. A status message echoed the string it refused in full (a session
//!    id, an object or camera name): past the client's 16 KiB header
//!    limit the client could not read the answer at all. Fixed: echoes are
//!    cut to a short prefix (`affordance_world::text::excerpt`), and every
//!    message is held to 4 kB below, long input included.
//! 3. A yaw finite as a double but past f32's range (1e300) made the
//!    world's corners NaN. Fixed: a yaw past a full turn is brought within
//!    one first; every OK observation is checked to be finite below.
//!
//! A failure prints its smallest case; nothing is written beside the
//! sources.

// Requests are built with `..Default::default()`, so that fields the proto
// gains later do not break them.
#![allow(clippy::needless_update)]

use std::net::SocketAddr;
use std::sync::{Arc, LazyLock, Mutex};
use std::time::Duration;

use affordance_proto::v1::simulator_client::SimulatorClient;
use affordance_proto::v1::{self, step_request::Action};
use affordance_world::behavior::{BEHAVIORS, format_sequence};
use affordance_world::parse_sequence;
use proptest::prelude::*;
use proptest::test_runner::Config;
use prost::Message;
use sim_server::server::{Loopback, ServerConfig};
use tonic::transport::Channel;
use tonic::{Code, Response, Status};

/// The server tests' case count: `FUZZ_CASES`, or 64.
fn cases() -> u32 {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64)
}

fn config(cases: u32) -> Config {
    Config {
        cases,
        // A failure shrinks for a while, not for ever.
        max_shrink_iters: 256,
        failure_persistence: None,
        ..Config::default()
    }
}

/// Every code a bad request may get.
const ALLOWED: [Code; 7] = [
    Code::InvalidArgument,
    Code::NotFound,
    Code::ResourceExhausted,
    Code::FailedPrecondition,
    Code::Aborted,
    Code::OutOfRange,
    Code::Unauthenticated,
];

/// The objects of the catalogue.
const OBJECTS: [&str; 7] = [
    "stick", "spindle", "mallet", "dumbbell", "beam", "h-frame", "pi-frame",
];

/// Most sessions the fuzzed server holds; the cases' creates can fill it.
const MAX_SESSIONS: usize = 6;

/// How long any one answer may take.
const PATIENCE: Duration = Duration::from_secs(120);

static RUNTIME: LazyLock<tokio::runtime::Runtime> = LazyLock::new(|| {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap()
});

/// Two servers in this process: `fuzzed` gets the arbitrary traffic and a
/// clean session, `twin` only the clean session's twin. They run as long as
/// the test process (a static is never dropped, so neither is stopped).
struct Servers {
    fuzzed: Loopback,
    twin: Loopback,
}

static SERVERS: LazyLock<Servers> = LazyLock::new(|| {
    RUNTIME.block_on(async {
        let start = |max_sessions| async move {
            let config = ServerConfig {
                max_sessions,
                ..Default::default()
            };
            Loopback::start(config).await.unwrap()
        };
        Servers {
            fuzzed: start(MAX_SESSIONS).await,
            twin: start(64).await,
        }
    })
});

async fn open_channel(addr: SocketAddr) -> Channel {
    Channel::from_shared(format!("http://{addr}"))
        .unwrap()
        .connect()
        .await
        .unwrap()
}

async fn connect(addr: SocketAddr) -> SimulatorClient<Channel> {
    SimulatorClient::new(open_channel(addr).await).max_decoding_message_size(256 << 20)
}

fn patient<T>(message: T) -> tonic::Request<T> {
    let mut r = tonic::Request::new(message);
    r.set_timeout(PATIENCE);
    r
}

// ---------------------------------------------------------------- strategies

/// Any text: names and near-names, arbitrary characters (control
/// characters, the whole of Unicode), and now and then a long run of one
/// character (300 to 80 000 of them, some past the 64 KiB request bound).
fn text() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => prop::sample::select(&OBJECTS[..]).prop_map(str::to_string),
        1 => Just(String::new()),
        1 => prop::sample::select(&[" Stick ", "STICK", "h_frame", "stick\0", "stíck", "overhead", "oblique", "OBLIQUE "][..])
            .prop_map(str::to_string),
        3 => prop::collection::vec(any::<char>(), 0..40).prop_map(String::from_iter),
        1 => (any::<char>(), 300usize..80_000).prop_map(|(c, n)| c.to_string().repeat(n)),
    ]
}

/// Any double, the special ones often.
fn double() -> impl Strategy<Value = f64> {
    prop_oneof![
        2 => any::<f64>(),
        1 => prop::sample::select(&[
            f64::NAN, -f64::NAN, f64::INFINITY, f64::NEG_INFINITY, f64::MAX, f64::MIN,
            f64::MIN_POSITIVE, 5e-324, -0.0, 0.0, 1e300, -1e300,
        ][..]),
        2 => -1.0..1.0f64,
        2 => -200.0..200.0f64,
    ]
}

fn placement() -> impl Strategy<Value = Option<v1::Placement>> {
    let near = (0.0..0.6f64, -2.0..2.0f64, double()).prop_map(|(r, bearing, yaw)| v1::Placement {
        x: r * bearing.cos(),
        y: r * bearing.sin(),
        yaw,
    });
    let anywhere =
        (double(), double(), double()).prop_map(|(x, y, yaw)| v1::Placement { x, y, yaw });
    prop::option::of(prop_oneof![2 => valid_placement(), 1 => near, 1 => anywhere])
}

/// A small number now and then, any otherwise.
fn int_u32(small: u32) -> impl Strategy<Value = u32> {
    prop_oneof![0..=small, any::<u32>()]
}

fn int_i32(small: i32) -> impl Strategy<Value = i32> {
    prop_oneof![-1..=small, any::<i32>()]
}

/// Render settings of any sizes; the valid ones small (16..=40 pixels, or
/// the default 320 × 240 when `default_size`), so that cases stay quick.
fn settings(default_size: bool) -> impl Strategy<Value = Option<v1::RenderSettings>> {
    let size = prop_oneof![3 => 0..=40u32, 1 => any::<u32>()];
    let sizes = (size.clone(), size).prop_filter("the default size", move |&(w, h)| {
        default_size || (w, h) != (0, 0)
    });
    prop::option::of(
        (text(), sizes, int_i32(3)).prop_map(|(camera, (width, height), format)| {
            v1::RenderSettings {
                camera,
                width,
                height,
                format,
            }
        }),
    )
}

/// Which session a request names.
#[derive(Clone, Debug)]
enum Target {
    /// One of the case's sessions (by creation order, modulo their count).
    Slot(usize),
    /// Text that is no session.
    Text(String),
}

fn target() -> impl Strategy<Value = Target> {
    prop_oneof![
        4 => (0..4usize).prop_map(Target::Slot),
        1 => text().prop_map(Target::Text),
        1 => "s[0-9]{1,3}-[0-9a-f]{32}".prop_map(Target::Text),
    ]
}

/// The rpcs a raw body goes to.
const METHODS: [&str; 9] = [
    "GetSpec",
    "CreateSession",
    "Reset",
    "Step",
    "StepSequence",
    "Render",
    "CloseSession",
    "Snapshot",
    "Restore",
];

/// One request of the arbitrary traffic.
#[derive(Clone, Debug)]
enum Op {
    GetSpec,
    Create(v1::CreateSessionRequest),
    Reset(Target, v1::ResetRequest),
    Step(Target, v1::StepRequest),
    Sequence(Target, v1::StepSequenceRequest),
    Render(Target, v1::RenderRequest),
    Close(Target),
    Snapshot(Target),
    /// A Restore of a state: arbitrary bytes, or the session's own state
    /// taken just before, as it is or with one byte changed or cut short.
    Restore(Target, StateBytes),
    /// A body that need not be protobuf, to one of [`METHODS`].
    Raw(usize, Vec<u8>),
}

/// What a fuzzed Restore sends.
#[derive(Clone, Debug)]
enum StateBytes {
    Arbitrary(Vec<u8>),
    Own,
    Flipped(usize, u8),
    Cut(usize),
}

fn state_bytes() -> impl Strategy<Value = StateBytes> {
    prop_oneof![
        prop::collection::vec(any::<u8>(), 0..128).prop_map(StateBytes::Arbitrary),
        Just(StateBytes::Own),
        (any::<usize>(), 1..=255u8).prop_map(|(i, x)| StateBytes::Flipped(i, x)),
        any::<usize>().prop_map(StateBytes::Cut),
    ]
}

/// An object name: mostly one of the catalogue's, else any text.
fn object() -> impl Strategy<Value = String> {
    prop_oneof![
        5 => prop::sample::select(&OBJECTS[..]).prop_map(str::to_string),
        2 => text(),
    ]
}

fn create_request() -> impl Strategy<Value = v1::CreateSessionRequest> {
    let sample_every = prop_oneof![4 => Just(0), 2 => 1..=1000u32, 1 => any::<u32>()];
    (object(), any::<u64>(), sample_every, placement()).prop_map(
        |(object, seed, sample_every, placement)| v1::CreateSessionRequest {
            object,
            seed,
            sample_every,
            placement,
            ..Default::default()
        },
    )
}

fn action() -> impl Strategy<Value = Option<Action>> {
    prop::option::weighted(
        0.95,
        prop_oneof![
            4 => valid_behavior(),
            2 => int_u32(15).prop_map(Action::Discrete),
            2 => (int_i32(10), double())
                .prop_map(|(kind, parameter)| Action::Behavior(v1::Behavior { kind, parameter })),
        ],
    )
}

/// Mostly 1 to 4 behaviors (each as a Step's action), sometimes none or
/// more than the 64 a sequence may have.
fn step_sequence_request() -> impl Strategy<Value = v1::StepSequenceRequest> {
    let count = prop_oneof![8 => 1..=4usize, 1 => Just(0usize), 1 => Just(65usize)];
    let actions = count.prop_flat_map(|n| prop::collection::vec(action(), n));
    (actions, any::<bool>(), prop_oneof![0..3u64, any::<u64>()]).prop_map(
        |(actions, include_trajectory, request_id)| v1::StepSequenceRequest {
            actions: actions
                .into_iter()
                .map(|a| v1::SequenceAction {
                    action: a.map(|a| match a {
                        Action::Discrete(i) => v1::sequence_action::Action::Discrete(i),
                        Action::Behavior(b) => v1::sequence_action::Action::Behavior(b),
                    }),
                })
                .collect(),
            include_trajectory,
            request_id,
            ..Default::default()
        },
    )
}

fn step_request() -> impl Strategy<Value = v1::StepRequest> {
    let action = action();
    // Frames, when asked, are small or refused; few unless `every` is small.
    let frames = prop::option::weighted(
        0.15,
        (int_u32(8), settings(false))
            .prop_map(|(every, settings)| v1::FrameRequest { every, settings }),
    );
    (
        action,
        any::<bool>(),
        frames,
        prop_oneof![0..3u64, any::<u64>()],
    )
        .prop_map(
            |(action, include_trajectory, frames, request_id)| v1::StepRequest {
                action,
                include_trajectory,
                frames,
                request_id,
                ..Default::default()
            },
        )
}

/// A field of tag 1 holding any bytes (not UTF-8, most often), as the
/// first string field of every request is.
#[derive(Clone, PartialEq, prost::Message)]
struct Field1 {
    #[prost(bytes = "vec", tag = "1")]
    bytes: Vec<u8>,
}

fn raw_body() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        prop::collection::vec(any::<u8>(), 0..64),
        prop::collection::vec(any::<u8>(), 0..64)
            .prop_map(|bytes| Field1 { bytes }.encode_to_vec()),
    ]
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        1 => Just(Op::GetSpec),
        3 => create_request().prop_map(Op::Create),
        2 => (target(), prop::option::of(any::<u64>()), prop_oneof![Just(String::new()), object()], placement()).prop_map(
            |(t, seed, object, placement)| Op::Reset(t, v1::ResetRequest {
                seed,
                object,
                placement,
                ..Default::default()
            })
        ),
        4 => (target(), step_request()).prop_map(|(t, s)| Op::Step(t, s)),
        1 => (target(), step_sequence_request()).prop_map(|(t, s)| Op::Sequence(t, s)),
        1 => (target(), settings(true))
            .prop_map(|(t, settings)| Op::Render(t, v1::RenderRequest { settings, ..Default::default() })),
        1 => target().prop_map(Op::Close),
        1 => target().prop_map(Op::Snapshot),
        1 => (target(), state_bytes()).prop_map(|(t, b)| Op::Restore(t, b)),
        1 => (0..METHODS.len(), raw_body()).prop_map(|(m, body)| Op::Raw(m, body)),
    ]
}

/// A request the clean session and its twin both get; always valid.
#[derive(Clone, Debug)]
enum CleanOp {
    Step(Action, bool),
    Reset(Option<u64>, Option<&'static str>, Option<v1::Placement>),
    Render(&'static str, u32, u32, v1::ImageFormat),
}

fn valid_behavior() -> impl Strategy<Value = Action> {
    prop_oneof![
        (0..14u32).prop_map(Action::Discrete),
        (0..BEHAVIORS.len(), 0.0..=1.0f64).prop_map(|(i, t)| {
            let b = &BEHAVIORS[i];
            let [min, max] = b.range;
            Action::Behavior(v1::Behavior {
                kind: i as i32 + 1,
                parameter: min + (max - min) * t,
            })
        }),
    ]
}

/// A placement well inside the reachable zone.
fn valid_placement() -> impl Strategy<Value = v1::Placement> {
    (0.22..0.42f64, -0.8..0.8f64, -3.1..3.1f64).prop_map(|(r, bearing, yaw)| v1::Placement {
        x: r * bearing.cos(),
        y: r * bearing.sin(),
        yaw,
    })
}

fn clean_op() -> impl Strategy<Value = CleanOp> {
    prop_oneof![
        6 => (valid_behavior(), any::<bool>()).prop_map(|(a, t)| CleanOp::Step(a, t)),
        1 => (
            prop::option::of(any::<u64>()),
            prop::option::of(prop::sample::select(&OBJECTS[..])),
            prop::option::of(valid_placement()),
        )
            .prop_map(|(seed, object, placement)| CleanOp::Reset(seed, object, placement)),
        1 => (
            prop::sample::select(&["overhead", "oblique", ""][..]),
            16..=32u32,
            16..=32u32,
            prop::sample::select(&[v1::ImageFormat::Png, v1::ImageFormat::Rgb][..]),
        )
            .prop_map(|(c, w, h, f)| CleanOp::Render(c, w, h, f)),
    ]
}

/// The clean session: how it is created, and what it gets.
#[derive(Clone, Debug)]
struct Clean {
    object: &'static str,
    seed: u64,
    placement: Option<v1::Placement>,
    ops: Vec<CleanOp>,
}

fn clean() -> impl Strategy<Value = Clean> {
    (
        prop::sample::select(&OBJECTS[..]),
        any::<u64>(),
        prop::option::of(valid_placement()),
        prop::collection::vec(clean_op(), 1..=4),
    )
        .prop_map(|(object, seed, placement, ops)| Clean {
            object,
            seed,
            placement,
            ops,
        })
}

// ------------------------------------------------------------------- checks

/// Checks an observation of an OK answer: 149 values, all finite.
fn check_observation(op: &Op, o: Option<v1::Observation>) {
    let o = o.expect("an observation");
    assert_eq!(o.values.len(), 149);
    let bad = o.values.iter().filter(|v| !v.is_finite()).count();
    assert_eq!(bad, 0, "{bad} values not finite after {op:?}");
}

/// Checks one answer of the arbitrary traffic; returns its message when OK.
/// Sets `unreadable` when the client could not read the answer (finding 2),
/// so that the caller opens a new connection.
fn judge<T>(
    op: &Op,
    id: &str,
    answer: Result<Response<T>, Status>,
    unreadable: &mut bool,
) -> Option<T> {
    let status = match answer {
        Ok(r) => return Some(r.into_inner()),
        Err(status) => status,
    };
    let code = status.code();
    let message = status.message();
    let short_op = || {
        let mut s = format!("{op:?}");
        s.truncate(600);
        s
    };
    // FINDING 1 (see the file's doc): undecodable bodies get INTERNAL from
    // tonic-prost's decoder, before the service.
    let undecodable = matches!(op, Op::Raw(..))
        && code == Code::Internal
        && message.starts_with("failed to decode Protobuf message");
    *unreadable = false;
    assert!(
        ALLOWED.contains(&code) || undecodable,
        "{code:?} ({message:.600}) for {}",
        short_op()
    );
    assert!(
        !message.is_empty(),
        "{code:?} without a message for {}",
        short_op()
    );
    assert!(
        message.len() < 4096,
        "{code:?} with a message of {} bytes for {} (id of {} bytes)",
        message.len(),
        short_op(),
        id.len()
    );
    None
}

/// A raw body as the request of an rpc, and the raw answer.
#[derive(Clone, Default)]
struct RawCodec;

struct RawEncoder;
struct RawDecoder;

impl tonic::codec::Codec for RawCodec {
    type Encode = Vec<u8>;
    type Decode = Vec<u8>;
    type Encoder = RawEncoder;
    type Decoder = RawDecoder;
    fn encoder(&mut self) -> RawEncoder {
        RawEncoder
    }
    fn decoder(&mut self) -> RawDecoder {
        RawDecoder
    }
}

impl tonic::codec::Encoder for RawEncoder {
    type Item = Vec<u8>;
    type Error = Status;
    fn encode(
        &mut self,
        item: Vec<u8>,
        dst: &mut tonic::codec::EncodeBuf<'_>,
    ) -> Result<(), Status> {
        prost::bytes::BufMut::put_slice(dst, &item);
        Ok(())
    }
}

impl tonic::codec::Decoder for RawDecoder {
    type Item = Vec<u8>;
    type Error = Status;
    fn decode(&mut self, src: &mut tonic::codec::DecodeBuf<'_>) -> Result<Option<Vec<u8>>, Status> {
        use prost::bytes::Buf;
        let mut out = vec![0; src.remaining()];
        src.copy_to_slice(&mut out);
        Ok(Some(out))
    }
}

async fn raw(channel: Channel, method: &str, body: Vec<u8>) -> Result<Response<Vec<u8>>, Status> {
    let mut grpc = tonic::client::Grpc::new(channel);
    grpc.ready()
        .await
        .map_err(|e| Status::unavailable(e.to_string()))?;
    let path = format!("/affordance.v1.Simulator/{method}")
        .parse()
        .unwrap();
    grpc.unary(patient(body), path, RawCodec).await
}

/// Runs the arbitrary traffic; the ids of the sessions it created go to
/// `created` as they come, so that they are closed however the case ends.
async fn arbitrary_traffic(
    first: Vec<(&'static str, u64)>,
    ops: Vec<Op>,
    created: Arc<Mutex<Vec<String>>>,
) {
    let mut channel = open_channel(SERVERS.fuzzed.addr()).await;
    let mut c = SimulatorClient::new(channel.clone()).max_decoding_message_size(256 << 20);
    // A session or two to start with, for the traffic's slots.
    for (object, seed) in first {
        let r = v1::CreateSessionRequest {
            object: object.into(),
            seed,
            ..Default::default()
        };
        let id = c
            .create_session(patient(r))
            .await
            .expect("a valid CreateSession")
            .into_inner()
            .session_id;
        created.lock().unwrap().push(id);
    }
    let mut unreadable = false;
    for op in ops {
        if unreadable {
            // FINDING 2: the connection that could not read an answer may
            // cancel its next request; go on on a new one.
            channel = open_channel(SERVERS.fuzzed.addr()).await;
            c = SimulatorClient::new(channel.clone()).max_decoding_message_size(256 << 20);
        }
        let u = &mut unreadable;
        let id = |t: &Target| match t {
            Target::Slot(i) => {
                let ids = created.lock().unwrap();
                if ids.is_empty() {
                    String::new()
                } else {
                    ids[i % ids.len()].clone()
                }
            }
            Target::Text(s) => s.clone(),
        };
        match &op {
            Op::GetSpec => {
                judge(&op, "", c.get_spec(patient(v1::GetSpecRequest {})).await, u);
            }
            Op::Create(r) => {
                if let Some(r) = judge(&op, "", c.create_session(patient(r.clone())).await, u) {
                    check_observation(&op, r.observation);
                    created.lock().unwrap().push(r.session_id);
                }
            }
            Op::Reset(t, r) => {
                let session_id = id(t);
                let r = v1::ResetRequest {
                    session_id: session_id.clone(),
                    ..r.clone()
                };
                if let Some(r) = judge(&op, &session_id, c.reset(patient(r)).await, u) {
                    check_observation(&op, r.observation);
                }
            }
            Op::Step(t, r) => {
                let session_id = id(t);
                let r = v1::StepRequest {
                    session_id: session_id.clone(),
                    ..r.clone()
                };
                if let Some(r) = judge(&op, &session_id, c.step(patient(r)).await, u) {
                    check_observation(&op, r.observation);
                }
            }
            Op::Sequence(t, r) => {
                let session_id = id(t);
                let r = v1::StepSequenceRequest {
                    session_id: session_id.clone(),
                    ..r.clone()
                };
                let expected = r.actions.len();
                if let Some(r) = judge(&op, &session_id, c.step_sequence(patient(r)).await, u) {
                    // Checked whole before it runs: all of it ran, or the
                    // world diverged on the way.
                    assert!(
                        !r.steps.is_empty() && r.stopped.is_empty() == (r.steps.len() == expected),
                        "{op:?}: {} of {expected} behaviors, stopped {:?}",
                        r.steps.len(),
                        r.stopped
                    );
                    for step in r.steps {
                        check_observation(&op, step.observation);
                    }
                }
            }
            Op::Render(t, r) => {
                let session_id = id(t);
                let r = v1::RenderRequest {
                    session_id: session_id.clone(),
                    ..r.clone()
                };
                if let Some(r) = judge(&op, &session_id, c.render(patient(r)).await, u) {
                    assert!(r.image.is_some_and(|i| !i.data.is_empty()));
                }
            }
            Op::Close(t) => {
                let session_id = id(t);
                let r = v1::CloseSessionRequest {
                    session_id: session_id.clone(),
                };
                judge(&op, &session_id, c.close_session(patient(r)).await, u);
            }
            Op::Snapshot(t) => {
                let session_id = id(t);
                let r = v1::SnapshotRequest {
                    session_id: session_id.clone(),
                };
                if let Some(r) = judge(&op, &session_id, c.snapshot(patient(r)).await, u) {
                    assert!(!r.state.is_empty() && !r.format.is_empty(), "{op:?}");
                }
            }
            Op::Restore(t, bytes) => {
                let session_id = id(t);
                let own = || async {
                    let r = v1::SnapshotRequest {
                        session_id: session_id.clone(),
                    };
                    c.clone()
                        .snapshot(patient(r))
                        .await
                        .map(|r| r.into_inner().state)
                        .unwrap_or_default()
                };
                let state = match bytes {
                    StateBytes::Arbitrary(b) => b.clone(),
                    StateBytes::Own => own().await,
                    StateBytes::Flipped(i, x) => {
                        let mut s = own().await;
                        if !s.is_empty() {
                            let n = s.len();
                            s[i % n] ^= x;
                        }
                        s
                    }
                    StateBytes::Cut(i) => {
                        let mut s = own().await;
                        s.truncate(i % (s.len() + 1));
                        s
                    }
                };
                let r = v1::RestoreRequest {
                    session_id: session_id.clone(),
                    state,
                };
                if let Some(r) = judge(&op, &session_id, c.restore(patient(r)).await, u) {
                    check_observation(&op, r.observation);
                }
            }
            Op::Raw(method, body) => {
                judge(
                    &op,
                    "",
                    raw(channel.clone(), METHODS[*method], body.clone()).await,
                    u,
                );
            }
        }
    }
}

/// An observation as bits: values, corner count, sim_time.
fn bits(o: &Option<v1::Observation>) -> (Vec<u32>, u32, u64) {
    let o = o.as_ref().expect("an observation");
    (
        o.values.iter().map(|v| v.to_bits()).collect(),
        o.corner_count,
        o.sim_time.to_bits(),
    )
}

fn doubles(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// What of a Step's response must be bit-identical between twins.
type StepBits = (
    (Vec<u32>, u32, u64),
    Vec<(Vec<u32>, u32, u64)>,
    bool,
    i32,
    u32,
    Vec<Vec<u64>>,
);

fn step_bits(r: &v1::StepResponse) -> StepBits {
    let t = r.true_state.as_ref().expect("a true state");
    (
        bits(&r.observation),
        r.trajectory
            .iter()
            .map(|o| bits(&Some(o.clone())))
            .collect(),
        r.object_out_of_reach,
        r.outcome,
        r.steps,
        [
            &t.object_position,
            &t.object_rotation,
            &t.joints,
            &t.fingers,
            &t.grip_point,
        ]
        .iter()
        .map(|v| doubles(v))
        .collect(),
    )
}

/// Creates the clean session on the fuzzed server and its twin on the
/// other. The clean session's id goes to `created` (kept apart from the
/// arbitrary traffic's sessions, which that traffic addresses).
async fn create_twins(clean: Clean, created: Arc<Mutex<Vec<String>>>) -> CleanPair {
    let mut a = connect(SERVERS.fuzzed.addr()).await;
    let mut b = connect(SERVERS.twin.addr()).await;
    let create = v1::CreateSessionRequest {
        object: clean.object.into(),
        seed: clean.seed,
        placement: clean.placement,
        ..Default::default()
    };
    let ca = a
        .create_session(patient(create.clone()))
        .await
        .expect("the clean session")
        .into_inner();
    created.lock().unwrap().push(ca.session_id.clone());
    let cb = b
        .create_session(patient(create))
        .await
        .expect("the twin session")
        .into_inner();
    assert_eq!(
        bits(&ca.observation),
        bits(&cb.observation),
        "first observations"
    );
    CleanPair {
        a,
        b,
        ia: ca.session_id,
        ib: cb.session_id,
        ops: clean.ops,
    }
}

/// The clean session and its twin, created, with what they are to get.
struct CleanPair {
    a: SimulatorClient<Channel>,
    b: SimulatorClient<Channel>,
    ia: String,
    ib: String,
    ops: Vec<CleanOp>,
}

/// Sends the clean session and its twin the same valid requests and
/// compares their answers bit for bit.
async fn run_twins(pair: CleanPair) {
    let CleanPair {
        mut a,
        mut b,
        ia,
        ib,
        ops,
    } = pair;
    for (n, op) in ops.iter().enumerate() {
        match op {
            CleanOp::Step(action, include_trajectory) => {
                let req = |session_id: &str| v1::StepRequest {
                    session_id: session_id.into(),
                    action: Some(*action),
                    include_trajectory: *include_trajectory,
                    request_id: n as u64 + 1,
                    ..Default::default()
                };
                let ra = a
                    .step(patient(req(&ia)))
                    .await
                    .expect("a valid Step")
                    .into_inner();
                let rb = b
                    .step(patient(req(&ib)))
                    .await
                    .expect("the twin's Step")
                    .into_inner();
                assert_eq!(step_bits(&ra), step_bits(&rb), "Step {n}: {op:?}");
            }
            CleanOp::Reset(seed, object, placement) => {
                let req = |session_id: &str| v1::ResetRequest {
                    session_id: session_id.into(),
                    seed: *seed,
                    object: object.unwrap_or("").into(),
                    placement: *placement,
                    ..Default::default()
                };
                let ra = a
                    .reset(patient(req(&ia)))
                    .await
                    .expect("a valid Reset")
                    .into_inner();
                let rb = b
                    .reset(patient(req(&ib)))
                    .await
                    .expect("the twin's Reset")
                    .into_inner();
                assert_eq!(
                    bits(&ra.observation),
                    bits(&rb.observation),
                    "Reset {n}: {op:?}"
                );
            }
            CleanOp::Render(camera, width, height, format) => {
                let req = |session_id: &str| v1::RenderRequest {
                    session_id: session_id.into(),
                    settings: Some(v1::RenderSettings {
                        camera: camera.to_string(),
                        width: *width,
                        height: *height,
                        format: *format as i32,
                    }),
                };
                let ra = a
                    .render(patient(req(&ia)))
                    .await
                    .expect("a valid Render")
                    .into_inner();
                let rb = b
                    .render(patient(req(&ib)))
                    .await
                    .expect("the twin's Render")
                    .into_inner();
                let (ia, ib) = (ra.image.unwrap(), rb.image.unwrap());
                assert_eq!(
                    (
                        ia.width,
                        ia.height,
                        ia.format,
                        ia.sim_time.to_bits(),
                        &ia.data
                    ),
                    (
                        ib.width,
                        ib.height,
                        ib.format,
                        ib.sim_time.to_bits(),
                        &ib.data
                    ),
                    "Render {n}: {op:?}"
                );
            }
        }
    }
    let _ = b
        .close_session(patient(v1::CloseSessionRequest { session_id: ib }))
        .await;
}

/// One case: the clean session's traffic and the arbitrary traffic at the
/// same time; then every session the case made is closed and the server
/// must still answer.
fn run_case(first: Vec<(&'static str, u64)>, ops: Vec<Op>, clean: Clean) {
    // Start the servers outside the runtime's tasks.
    LazyLock::force(&SERVERS);
    let created = Arc::new(Mutex::new(Vec::new()));
    let clean_id = Arc::new(Mutex::new(Vec::new()));
    let outcome = RUNTIME.block_on({
        let (created, clean_id) = (Arc::clone(&created), Arc::clone(&clean_id));
        async move {
            // The clean session first, so that the arbitrary creates cannot
            // take its place; then both halves, each in a task of its own,
            // at the same time.
            let pair = match tokio::spawn(create_twins(clean, clean_id)).await {
                Ok(pair) => pair,
                Err(e) => return vec![Err(e)],
            };
            let clean_half = tokio::spawn(run_twins(pair));
            let bad_half = tokio::spawn(arbitrary_traffic(first, ops, created));
            vec![clean_half.await, bad_half.await]
        }
    });
    RUNTIME.block_on(async {
        let mut c = connect(SERVERS.fuzzed.addr()).await;
        let mut ids = std::mem::take(&mut *created.lock().unwrap());
        ids.append(&mut clean_id.lock().unwrap());
        for session_id in ids {
            let _ = c
                .close_session(patient(v1::CloseSessionRequest { session_id }))
                .await;
        }
        c.get_spec(patient(v1::GetSpecRequest {}))
            .await
            .expect("the server answers after the case");
    });
    for half in outcome {
        if let Err(e) = half {
            std::panic::resume_unwind(e.into_panic());
        }
    }
}

proptest! {
    #![proptest_config(config(cases()))]

    #[test]
    fn arbitrary_traffic_gets_defined_answers_and_leaves_clean_sessions_alone(
        first in prop::collection::vec((prop::sample::select(&OBJECTS[..]), any::<u64>()), 1..=2),
        ops in prop::collection::vec(op(), 1..=10),
        clean in clean(),
    ) {
        run_case(first, ops, clean);
    }
}

// ------------------------------------------------------------ the parser

/// A behavior as a user may type it: long or short name in any ASCII
/// case (β for b), and for those that take one a parameter inside its
/// range, with or without a sign, decimals and leading or trailing zeros.
fn valid_token() -> impl Strategy<Value = String> {
    (
        0..BEHAVIORS.len(),
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
        0.0..=1.0f64,
        0..4usize,
    )
        .prop_map(|(i, short, upper, beta, t, style)| {
            let b = &BEHAVIORS[i];
            let mut name = if short { b.short } else { b.name }.to_string();
            if upper {
                name = name.to_ascii_uppercase();
            }
            if beta && name.starts_with('b') {
                name = name.replacen('b', "β", 1);
            }
            if b.unit.is_none() {
                return match style {
                    0 => name + "()",
                    1 => name + "( )",
                    _ => name,
                };
            }
            let [min, max] = b.range;
            let value = min + (max - min) * t;
            let number = match style {
                0 => format!("{value}"),
                1 => format!("{:+}", value.round()),
                2 => format!("{value:.2}"),
                _ => format!("00{}.500", value.trunc().abs()),
            };
            format!("{name}({number})")
        })
}

/// Pieces of sequence text that are nearly valid.
fn junk_token() -> impl Strategy<Value = String> {
    let name = prop_oneof![
        prop::sample::select(
            BEHAVIORS
                .iter()
                .flat_map(|b| [b.name, b.short])
                .collect::<Vec<_>>()
        )
        .prop_map(str::to_string),
        prop::sample::select(
            &[
                "β0",
                "β7",
                "B3",
                "Touch-Object",
                "LIFT-ARM",
                "h1",
                "b8",
                "",
                "-",
                "β",
                "Β3"
            ][..]
        )
        .prop_map(str::to_string),
        "[a-zβ0-9-]{0,12}",
    ];
    let number = prop_oneof![
        "[+-]?[0-9]{0,3}(\\.[0-9]{0,4})?",
        (-100.0..100.0f64).prop_map(|v| v.to_string()),
        prop::sample::select(
            &[
                "+-1",
                "1e3",
                "nan",
                "inf",
                "0x10",
                "１２",
                "+",
                ".",
                "..",
                " 5 ",
                "5.",
                ".5",
                "-0",
                "0000020.5000"
            ][..]
        )
        .prop_map(str::to_string),
        "[0-9]{300,400}",
        "0\\.[0-9]{1,330}",
    ];
    let arg = prop_oneof![
        1 => Just(String::new()),
        4 => number.prop_map(|n| format!("({n})")),
        1 => "[()+\\-0-9a-z.]{0,6}",
    ];
    (name, arg).prop_map(|(n, a)| n + &a)
}

fn near_valid_text() -> impl Strategy<Value = String> {
    let token = prop_oneof![12 => valid_token(), 1 => junk_token()];
    let separator = prop_oneof![
        8 => Just(" "),
        3 => prop::sample::select(&["  ", "\t", "\n", " \u{3000}", "\u{a0}", "\u{2028}"][..]),
        1 => Just(""),
    ];
    prop::collection::vec((token, separator), 0..8)
        .prop_map(|parts| parts.into_iter().map(|(t, s)| t + s).collect::<String>())
}

/// An accepted sequence prints as text that parses back to it, as a whole
/// and behavior by behavior.
fn round_trips(text: &str) -> Result<(), TestCaseError> {
    if let Ok(seq) = parse_sequence(text) {
        let printed = format_sequence(&seq);
        let again = parse_sequence(&printed);
        prop_assert_eq!(
            again.as_ref(),
            Ok(&seq),
            "{:?} printed as {:?}",
            text,
            printed
        );
        for b in &seq {
            prop_assert_eq!(b.to_string().parse::<affordance_world::Behavior>(), Ok(*b));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(cases() * 16))]

    #[test]
    fn random_bytes_never_panic_the_parser(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        round_trips(&String::from_utf8_lossy(&bytes))?;
    }

    #[test]
    fn any_text_never_panics_the_parser(text in prop::collection::vec(any::<char>(), 0..80).prop_map(String::from_iter)) {
        round_trips(&text)?;
    }

    #[test]
    fn near_valid_sequences_round_trip(text in near_valid_text()) {
        round_trips(&text)?;
    }
}
