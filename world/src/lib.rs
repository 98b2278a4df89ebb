//! The simulated world of binding-affordances, as a pure library: a CRS
//! A251-like arm on a table, one of the paper's seven objects, tactile
//! sensors and an overhead camera, and the exploratory behaviors as motor
//! schemas, on rapier3d. It knows nothing of the network: no tonic, no
//! tokio. `sim-server` serves it over gRPC.
//!
//! ```
//! use affordance_world::{ObjectKind, World, WorldConfig};
//! let mut world = World::new(WorldConfig::new(ObjectKind::Stick).seed(7)).unwrap();
//! let result = world.step_action(8).unwrap(); // touch-object(0)
//! assert!(result.trajectory.len() >= 2);
//! ```

pub mod behavior;
pub mod catalogue;
pub mod materials;
pub mod math;
pub mod objects_file;
pub mod observation;
pub mod render;
pub mod robot;
pub mod scene;
pub mod squeeze;
pub mod text;
pub mod world;

pub use behavior::{ACTIONS, Behavior, BehaviorError, BehaviorKind, HOLDING_CYCLE, parse_sequence};
pub use catalogue::{CATALOGUE, Catalogue, ObjectKind};
pub use objects_file::{ObjectsFileError, load_objects_files, parse_objects};
pub use observation::{FLAT_LEN, Observation};
pub use render::{Camera, CameraView, Image, RenderError};
pub use world::{
    MAX_STATE_BEHAVIORS, MAX_STATE_BYTES, Outcome, Placement, STATE_FORMAT, Sample, StateError,
    StepResult, TrueState, World, WorldConfig, WorldError, hand_frame_spread,
};
