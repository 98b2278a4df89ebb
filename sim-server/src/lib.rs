//! The simulation server of binding-affordances: the world of the
//! `affordance-world` crate (re-exported here under its module paths)
//! served over gRPC. `sessions` holds many worlds, `service` translates
//! gRPC to them, `server` serves it, and the `sim-server` binary wires that
//! to its flags.
//!
//! ```
//! use sim_server::{ObjectKind, World};
//! let mut world = World::new(ObjectKind::Stick, 7, 0, None).unwrap();
//! let result = world.step_action(8).unwrap(); // touch-object(0)
//! assert!(result.trajectory.len() >= 2);
//! ```

// The world, from its own crate, under the paths it always had here.
pub use affordance_world::{
    behavior, catalogue, math, observation, render, robot, scene, text, world,
};

pub mod server;
pub mod service;
pub mod sessions;

pub use behavior::{ACTIONS, Behavior, BehaviorError, BehaviorKind, parse_sequence};
pub use catalogue::{CATALOGUE, ObjectKind};
pub use observation::{FLAT_LEN, Observation};
pub use render::{Camera, CameraView, Image, RenderError};
pub use world::{
    Outcome, Placement, Sample, StepResult, TrueState, World, WorldError, hand_frame_spread,
};
