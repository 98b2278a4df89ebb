//! The simulation server of binding-affordances: the world of the
//! `affordance-world` crate served over gRPC. `sessions` holds many worlds, `service` translates
//! gRPC to them, `server` serves it, `metrics` counts what it does, and the `sim-server` binary wires that
//! to its flags.
//!
//! ```
//! use affordance_world::{ObjectKind, World, WorldConfig};
//! let mut world = World::new(WorldConfig::new(ObjectKind::Stick).seed(7)).unwrap();
//! let result = world.step_action(8).unwrap(); // touch-object(0)
//! assert!(result.trajectory.len() >= 2);
//! ```

// The world, from its own crate, under the paths it always had here.
pub mod connections;
pub mod metrics;
pub mod server;
pub mod service;
pub mod sessions;
