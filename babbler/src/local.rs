//! The learner's environment as a world in this process, no server
//! between: for studies that vary the world's constants
//! ([`affordance_world::World::set_constants`]), which no session exposes.
//! A session's Step gives the learner the same samples (the trajectory's
//! flat observations) and outcome.

use affordance_world::{Behavior, World};

use crate::learner::{Env, EnvError, StepData};

/// One world as the learner's [`Env`].
pub struct WorldEnv {
    /// The world.
    pub world: World,
}

impl Env for WorldEnv {
    fn step(&mut self, behavior: Behavior) -> Result<StepData, EnvError> {
        let r = self
            .world
            .step(behavior)
            .map_err(|e| EnvError::Other(e.to_string()))?;
        let corner_count = r.last().observation.corner_count;
        Ok(StepData {
            samples: r.trajectory.iter().map(|s| s.observation.flat()).collect(),
            corner_count,
            out_of_reach: r.object_out_of_reach,
            outcome: Some(r.outcome),
            session_lost: false,
        })
    }

    fn new_placement(&mut self) -> Result<(), EnvError> {
        self.world
            .reset(None, None, None)
            .map_err(|e| EnvError::Other(e.to_string()))
    }

    fn sim_time(&self) -> f64 {
        self.world.sim_time()
    }
}
