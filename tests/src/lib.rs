//! End-to-end tests across the components; the tests are in `tests/`.
//! This library holds what they share: a server in the test's process on
//! an ephemeral loopback port, and a TCP proxy that can lose a response.
//!
//! The world's own physics tests live beside it, in `world/tests/`.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use affordance_proto::v1;
use affordance_proto::v1::simulator_client::SimulatorClient;
use sim_server::server::{Loopback, ServerConfig};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tonic::transport::Channel;

/// A server on an ephemeral loopback port; stops when dropped.
pub struct TestServer {
    /// Where it listens.
    pub addr: SocketAddr,
    server: Loopback,
}

impl TestServer {
    /// Starts a server with `config`.
    pub async fn start(config: ServerConfig) -> Self {
        let server = Loopback::start(config).await.unwrap();
        TestServer {
            addr: server.addr(),
            server,
        }
    }

    /// Its URL.
    pub fn url(&self) -> String {
        self.server.url()
    }

    /// A client on a new connection.
    pub async fn client(&self) -> SimulatorClient<Channel> {
        SimulatorClient::connect(self.url()).await.unwrap()
    }

    /// Stops it and waits until it has.
    pub async fn shutdown(self) {
        self.server.shutdown().await.unwrap();
    }
}

/// Creates a session for `object` with `seed`.
pub async fn create(
    c: &mut SimulatorClient<Channel>,
    object: &str,
    seed: u64,
) -> v1::CreateSessionResponse {
    c.create_session(v1::CreateSessionRequest {
        object: object.into(),
        seed,
        ..Default::default()
    })
    .await
    .unwrap()
    .into_inner()
}

/// A TCP proxy on an ephemeral loopback port in front of `target`. Armed
/// with [`Proxy::lose_next_response`], it cuts the connection on which the
/// server next sends anything, before the client sees a byte of it: the
/// server has done the work, the client lost the answer.
pub struct Proxy {
    /// Where it listens.
    pub addr: SocketAddr,
    armed: Arc<AtomicBool>,
    cuts: Arc<AtomicUsize>,
    connections: Arc<AtomicUsize>,
    task: tokio::task::JoinHandle<()>,
}

impl Proxy {
    /// Starts a proxy to `target`.
    pub async fn start(target: SocketAddr) -> Self {
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = listener.local_addr().unwrap();
        let armed = Arc::new(AtomicBool::new(false));
        let cuts = Arc::new(AtomicUsize::new(0));
        let connections = Arc::new(AtomicUsize::new(0));
        let (a, c, n) = (
            Arc::clone(&armed),
            Arc::clone(&cuts),
            Arc::clone(&connections),
        );
        let task = tokio::spawn(async move {
            while let Ok((client, _)) = listener.accept().await {
                let Ok(server) = TcpStream::connect(target).await else {
                    continue;
                };
                n.fetch_add(1, Ordering::SeqCst);
                tokio::spawn(relay(client, server, Arc::clone(&a), Arc::clone(&c)));
            }
        });
        Proxy {
            addr,
            armed,
            cuts,
            connections,
            task,
        }
    }

    /// Its URL.
    pub fn url(&self) -> String {
        format!("http://{}", self.addr)
    }

    /// Cuts the connection on which the server next answers.
    pub fn lose_next_response(&self) {
        self.armed.store(true, Ordering::SeqCst);
    }

    /// Connections cut so far.
    pub fn cuts(&self) -> usize {
        self.cuts.load(Ordering::SeqCst)
    }

    /// Connections made so far.
    pub fn connections(&self) -> usize {
        self.connections.load(Ordering::SeqCst)
    }
}

impl Drop for Proxy {
    fn drop(&mut self) {
        self.task.abort();
    }
}

async fn relay(
    client: TcpStream,
    server: TcpStream,
    armed: Arc<AtomicBool>,
    cuts: Arc<AtomicUsize>,
) {
    let _ = client.set_nodelay(true);
    let _ = server.set_nodelay(true);
    let (mut client_read, mut client_write) = client.into_split();
    let (mut server_read, mut server_write) = server.into_split();
    let upstream = tokio::spawn(async move {
        let mut buf = vec![0u8; 64 * 1024];
        while let Ok(n) = client_read.read(&mut buf).await {
            if n == 0 || server_write.write_all(&buf[..n]).await.is_err() {
                break;
            }
        }
    });
    let mut buf = vec![0u8; 64 * 1024];
    while let Ok(n) = server_read.read(&mut buf).await {
        if n == 0 {
            break;
        }
        if armed.swap(false, Ordering::SeqCst) {
            cuts.fetch_add(1, Ordering::SeqCst);
            break;
        }
        if client_write.write_all(&buf[..n]).await.is_err() {
            break;
        }
    }
    // Dropping both halves of both sides closes the connection.
    upstream.abort();
}

/// A minimal client of `grpc.health.v1`, written against the public wire
/// format, so the test does not lean on the server's own health crate.
pub mod health {
    use tonic::codegen::http::uri::PathAndQuery;
    use tonic::transport::Channel;

    /// `grpc.health.v1.HealthCheckRequest`.
    #[derive(Clone, PartialEq, prost::Message)]
    pub struct HealthCheckRequest {
        /// The service asked about ("" for the server).
        #[prost(string, tag = "1")]
        pub service: String,
    }

    /// `grpc.health.v1.HealthCheckResponse`.
    #[derive(Clone, PartialEq, prost::Message)]
    pub struct HealthCheckResponse {
        /// 1: SERVING.
        #[prost(int32, tag = "1")]
        pub status: i32,
    }

    /// A client of `grpc.health.v1.Health`.
    pub struct HealthClient(tonic::client::Grpc<Channel>);

    impl HealthClient {
        /// On `channel`.
        pub fn new(channel: Channel) -> Self {
            HealthClient(tonic::client::Grpc::new(channel))
        }

        /// `Check`.
        pub async fn check(
            &mut self,
            request: HealthCheckRequest,
        ) -> Result<tonic::Response<HealthCheckResponse>, tonic::Status> {
            self.0
                .ready()
                .await
                .map_err(|e| tonic::Status::unavailable(e.to_string()))?;
            let codec = tonic_prost::ProstCodec::default();
            let path = PathAndQuery::from_static("/grpc.health.v1.Health/Check");
            self.0
                .unary(tonic::Request::new(request), path, codec)
                .await
        }
    }
}
