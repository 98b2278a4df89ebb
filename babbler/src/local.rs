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

#[cfg(test)]
mod tests {
    use super::*;
    use affordance_world::{ObjectKind, WorldConfig, parse_sequence};

    #[test]
    fn a_world_in_process_gives_the_learner_what_a_session_does() {
        let mut env = WorldEnv {
            world: World::new(WorldConfig::new(ObjectKind::Stick).seed(3)).unwrap(),
        };
        let start = env.sim_time();
        let touch = parse_sequence("touch-object(0)").unwrap()[0];
        let d = env.step(touch).unwrap();
        assert!(d.samples.len() >= 2 && d.samples.iter().all(|s| s.len() == 149));
        assert_eq!(d.corner_count, ObjectKind::Stick.corner_count());
        assert!(d.outcome.is_some() && !d.out_of_reach && !d.session_lost);
        assert!(env.sim_time() > start);
        let before = d.samples[0][77..80].to_vec();
        env.new_placement().unwrap();
        let h0 = env
            .step(Behavior::simple(affordance_world::BehaviorKind::ResetRobot))
            .unwrap();
        assert_ne!(h0.samples[0][77..80], before[..], "a new placement");
    }
}
