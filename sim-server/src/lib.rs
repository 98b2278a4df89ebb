//! The simulated world of binding-affordances: a CRS A251-like arm on a
//! table, one of the paper's seven objects, tactile sensors and an overhead
//! camera, and the exploratory behaviors as motor schemas, on rapier3d.
//!
//! The world (`catalogue`, `behavior`, `robot`, `scene`, `world`,
//! `observation`) knows nothing of the network; `sessions` holds many worlds,
//! `service` translates gRPC to them, `server` serves it, and the
//! `sim-server` binary wires that to its flags.
//!
//! ```
//! use sim_server::{ObjectKind, World};
//! let mut world = World::new(ObjectKind::Stick, 7, 0, None).unwrap();
//! let result = world.step_action(8).unwrap(); // touch-object(0)
//! assert!(result.trajectory.len() >= 2);
//! ```

pub mod behavior;
pub mod catalogue;
pub mod math;
pub mod observation;
pub mod render;
pub mod robot;
pub mod scene;
pub mod server;
pub mod service;
pub mod sessions;
pub mod text;
pub mod world;

pub use behavior::{ACTIONS, Behavior, BehaviorError, BehaviorKind, parse_sequence};
pub use catalogue::{CATALOGUE, ObjectKind};
pub use observation::{FLAT_LEN, Observation};
pub use render::{Camera, CameraView, Image, RenderError};
pub use world::{
    Outcome, Placement, Sample, StepResult, TrueState, World, WorldError, hand_frame_spread,
};
