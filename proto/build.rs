//! Compiles `affordance/v1/simulator.proto` with protox (pure Rust, no
//! system protoc) and writes its descriptor set for gRPC reflection.

use prost::Message;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let file = "affordance/v1/simulator.proto";
    println!("cargo:rerun-if-changed={file}");
    let fds = protox::compile([file], ["."])?;
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR")?);
    // compile_fds does not write the descriptor set itself.
    std::fs::write(out.join("affordance_descriptor.bin"), fds.encode_to_vec())?;
    tonic_prost_build::configure()
        .build_server(true)
        .build_client(true)
        // Frames as shared buffers: a response kept for a retry costs no copy.
        .bytes(".affordance.v1.Image.data")
        .compile_fds(fds)?;
    Ok(())
}
