//! The gRPC API of binding-affordances (`affordance.v1`), compiled for Rust.
//!
//! The contract is `affordance/v1/simulator.proto` beside this crate; this
//! crate holds the generated messages, the `Simulator` server trait and
//! client, the descriptor set that reflection serves, and [`connect`]: how
//! a client reaches a server; with the feature `world`, [`convert`]: the
//! messages to the world's types and back.

pub mod connect;
#[cfg(feature = "world")]
pub mod convert;

/// The `affordance.v1` package.
#[allow(missing_docs)] // The generated code carries the .proto's comments, not all items have one.
pub mod v1 {
    tonic::include_proto!("affordance.v1");
}

/// The encoded file descriptor set of `affordance.v1`, for gRPC reflection.
pub const FILE_DESCRIPTOR_SET: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/affordance_descriptor.bin"));

#[cfg(test)]
mod tests {
    use super::v1;
    use prost::Message;

    #[test]
    fn messages_round_trip_and_enums_start_unspecified() {
        let req = v1::StepRequest {
            session_id: "s".into(),
            action: Some(v1::step_request::Action::Discrete(13)),
            include_trajectory: true,
            frames: None,
            request_id: 7,
        };
        let back = v1::StepRequest::decode(req.encode_to_vec().as_slice()).unwrap();
        assert_eq!(back, req);
        assert_eq!(v1::BehaviorKind::Unspecified as i32, 0);
        assert_eq!(v1::BehaviorKind::CloseGripper as i32, 9);
        assert_eq!(v1::Outcome::Blocked as i32, 4);
        assert!(!super::FILE_DESCRIPTOR_SET.is_empty());
    }
}
