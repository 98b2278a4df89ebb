//! A world's state as bytes, and back (docs/protocol.md's Snapshot and Restore).
//!
//! The world is deterministic: the same object placed the same way, then
//! the same behaviors, give the same world bit for bit (the physics tests'
//! golden digest pins it). So a state is the recipe of the world rather
//! than a dump of rapier's sets: the object (name and a fingerprint of its
//! definition), the sampling interval, the random stream of placements (its
//! seed and position), the last reset (the clock when it began, and the
//! placement it drew) and every behavior since. Restoring builds a world
//! from that recipe and replays the behaviors; the state also carries the
//! clock and a checksum of the observation it was taken at, and a replay
//! that does not come back to both (a world of other physics) is refused.
//! A state is small (tens of bytes per behavior) and restores in the time
//! its behaviors take to simulate (well under the time they took in the
//! first place: no client round trips); both are bounded by
//! [`MAX_STATE_BEHAVIORS`].
//!
//! The format is text, one field per line, floats in their shortest form
//! that reads back to the same bits (so nothing is rounded), ending with a
//! CRC-32 of everything before it:
//!
//! ```text
//! binding-affordances world state 1
//! world 0.1.0 <physics fingerprint>
//! object stick <definition fingerprint>
//! sample_every 10
//! rng <seed> <word position>
//! reset <steps before it> <x> <y> <yaw>
//! b <kind number> <parameter>                 (one per behavior since)
//! now <steps> <observation checksum>
//! crc32 <checksum of the lines above>
//! ```

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{Placement, World, WorldConfig, WorldError};
use crate::behavior::{Behavior, BehaviorKind};
use crate::catalogue::ObjectKind;
use crate::scene;

/// The format's name and version, the state's first line.
pub const STATE_FORMAT: &str = "binding-affordances world state 1";
/// The most behaviors since the last reset a state may carry: a longer
/// episode is reset before it can be snapshotted. Its restore replays at
/// most this many behaviors.
pub const MAX_STATE_BEHAVIORS: usize = 4_000;
/// The largest state in bytes, under a server's 64 KiB request limit with
/// room for the rest of a Restore request. Behaviors of the discrete
/// actions take 7–9 bytes each, so [`MAX_STATE_BEHAVIORS`] of them fit;
/// continuous parameters take up to 26.
pub const MAX_STATE_BYTES: usize = 56 * 1024;

/// What a state needs of the world's past: the last reset and the
/// behaviors since.
#[derive(Clone, Debug, Default)]
pub(super) struct ReplayLog {
    /// The clock (physics steps) when the last reset began.
    pub steps_at_reset: u64,
    /// The placement that reset drew (or was given).
    pub placement: Option<Placement>,
    /// Every behavior run since, in order.
    pub behaviors: Vec<Behavior>,
}

/// Why a state cannot be taken or restored.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum StateError {
    /// Not a state of this format, truncated, corrupt or too large.
    #[error("not a world state this server can read: {0}")]
    Invalid(String),
    /// A state of another object than the world's.
    #[error(
        "the state is of {state}, this session's world holds {world}: restore it into a session of {state}"
    )]
    OtherObject {
        /// The state's object.
        state: String,
        /// The world's.
        world: String,
    },
    /// A state the world cannot take now.
    #[error("{0}")]
    Unavailable(String),
}

fn crc(bytes: &[u8]) -> u32 {
    crc32fast::hash(bytes)
}

/// A fingerprint of the physics a state is replayed with: the integration
/// parameters and the time step. Another fingerprint means another world.
fn physics_fingerprint() -> u32 {
    crc(format!("{:?} {}", scene::integration_parameters(), scene::DT).as_bytes())
}

fn object_fingerprint(kind: ObjectKind) -> u32 {
    crc(format!("{:?}", kind.spec()).as_bytes())
}

fn observation_checksum(world: &World) -> u32 {
    let flat = world.observe().flat();
    let bytes: Vec<u8> = flat
        .iter()
        .flat_map(|v| v.to_bits().to_le_bytes())
        .collect();
    crc(&bytes)
}

impl World {
    /// The world's state as bytes ([`STATE_FORMAT`]); [`World::restore`]
    /// on a world of the same object makes it go on bit for bit as this one
    /// will.
    pub fn snapshot(&self) -> Result<Vec<u8>, StateError> {
        if self.diverged {
            return Err(StateError::Unavailable(
                "the physics of this world diverged; reset it before taking its state".into(),
            ));
        }
        let log = &self.log;
        if log.behaviors.len() > MAX_STATE_BEHAVIORS {
            return Err(StateError::Unavailable(format!(
                "{} behaviors ran since the last reset; a state holds at most {MAX_STATE_BEHAVIORS}: reset first",
                log.behaviors.len()
            )));
        }
        let placement = log
            .placement
            .ok_or_else(|| StateError::Unavailable("the world has not been placed yet".into()))?;
        let mut text = String::with_capacity(256 + 24 * log.behaviors.len());
        let kind = self.object.kind;
        text.push_str(STATE_FORMAT);
        text.push('\n');
        text.push_str(&format!(
            "world {} {:08x}\n",
            env!("CARGO_PKG_VERSION"),
            physics_fingerprint()
        ));
        text.push_str(&format!(
            "object {} {:08x}\n",
            kind.name(),
            object_fingerprint(kind)
        ));
        text.push_str(&format!("sample_every {}\n", self.sample_every));
        text.push_str(&format!("rng {} {}\n", self.seed, self.rng.get_word_pos()));
        text.push_str(&format!(
            "reset {} {:?} {:?} {:?}\n",
            log.steps_at_reset, placement.x, placement.y, placement.yaw
        ));
        for b in &log.behaviors {
            text.push_str(&format!("b {} {:?}\n", b.kind as usize, b.parameter));
        }
        text.push_str(&format!(
            "now {} {:08x}\n",
            self.steps,
            observation_checksum(self)
        ));
        let sum = crc(text.as_bytes());
        text.push_str(&format!("crc32 {sum:08x}\n"));
        if text.len() > MAX_STATE_BYTES {
            return Err(StateError::Unavailable(format!(
                "the state of the {} behaviors since the last reset would take {} bytes, over the {MAX_STATE_BYTES} a state may have: reset first",
                log.behaviors.len(),
                text.len()
            )));
        }
        Ok(text.into_bytes())
    }

    /// Makes this world the one `state` was taken of. A state of another
    /// format, version or physics, truncated or corrupt is
    /// [`StateError::Invalid`], one of another object
    /// [`StateError::OtherObject`]; either way this world is unchanged.
    pub fn restore(&mut self, state: &[u8]) -> Result<(), StateError> {
        let parsed = parse(state)?;
        let kind = self.object.kind;
        if parsed.object != kind.name() {
            return Err(StateError::OtherObject {
                state: parsed.object,
                world: kind.name().into(),
            });
        }
        if parsed.object_fingerprint != object_fingerprint(kind) {
            return Err(StateError::OtherObject {
                state: format!("another definition of {}", parsed.object),
                world: format!("{} as this server defines it", kind.name()),
            });
        }
        let invalid =
            |e: WorldError| StateError::Invalid(format!("its world cannot be rebuilt: {e}"));
        let mut world = World::new(
            WorldConfig::new(kind)
                .seed(parsed.seed)
                .sample_every(parsed.sample_every)
                .placement(Some(parsed.placement)),
        )
        .map_err(invalid)?;
        world.steps = parsed.steps_at_reset;
        world
            .reset(None, None, Some(parsed.placement))
            .map_err(invalid)?;
        for &b in &parsed.behaviors {
            world.step(b).map_err(invalid)?;
        }
        world.seed = parsed.seed;
        world.rng = ChaCha8Rng::seed_from_u64(parsed.seed);
        world.rng.set_word_pos(parsed.word_pos);
        if world.steps != parsed.steps || observation_checksum(&world) != parsed.observation {
            return Err(StateError::Invalid(
                "replayed, it does not come back to the world it was taken of: it was made by a world of other physics".into(),
            ));
        }
        *self = world;
        Ok(())
    }
}

struct Parsed {
    object: String,
    object_fingerprint: u32,
    sample_every: u32,
    seed: u64,
    word_pos: u128,
    steps_at_reset: u64,
    placement: Placement,
    behaviors: Vec<Behavior>,
    steps: u64,
    observation: u32,
}

/// The body of a state (without its checksum line), once its size, its
/// text, its format line and its checksum are checked.
fn checked_body(state: &[u8]) -> Result<&str, StateError> {
    let bad = |m: &str| StateError::Invalid(m.to_string());
    if state.len() > MAX_STATE_BYTES {
        return Err(StateError::Invalid(format!(
            "{} bytes, over the {MAX_STATE_BYTES} a state may have",
            state.len()
        )));
    }
    let text = std::str::from_utf8(state).map_err(|_| bad("it is not text"))?;
    let Some(first) = text.lines().next() else {
        return Err(bad("it is empty"));
    };
    if first != STATE_FORMAT {
        return Err(StateError::Invalid(format!(
            "its first line is not {STATE_FORMAT:?} (another format, or not a state)"
        )));
    }
    let body_end = text
        .rfind("crc32 ")
        .ok_or_else(|| bad("it has no checksum (truncated?)"))?;
    let (body, tail) = text.split_at(body_end);
    let sum = tail
        .strip_prefix("crc32 ")
        .and_then(|t| t.strip_suffix('\n'))
        .and_then(|t| u32::from_str_radix(t, 16).ok())
        .ok_or_else(|| bad("its checksum line is malformed (truncated?)"))?;
    if crc(body.as_bytes()) != sum {
        return Err(bad("its checksum does not match (corrupt or truncated)"));
    }
    Ok(body)
}

fn num(s: &str, what: &str) -> Result<u64, StateError> {
    s.parse()
        .map_err(|_| StateError::Invalid(format!("{what} is not a number")))
}

fn bits(s: &str, what: &str) -> Result<f64, StateError> {
    let v: f64 = s
        .parse()
        .map_err(|_| StateError::Invalid(format!("{what} is not a number")))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(StateError::Invalid(format!("{what} is not finite")))
    }
}

fn hex32(s: &str, what: &str) -> Result<u32, StateError> {
    u32::from_str_radix(s, 16).map_err(|_| StateError::Invalid(format!("{what} is not a checksum")))
}

fn parse(state: &[u8]) -> Result<Parsed, StateError> {
    let bad = |m: &str| StateError::Invalid(m.to_string());
    let body = checked_body(state)?;
    let mut lines = body.lines().skip(1);
    let mut field = |name: &str| -> Result<Vec<&str>, StateError> {
        let line = lines
            .next()
            .ok_or_else(|| StateError::Invalid(format!("the line {name:?} is missing")))?;
        let mut parts = line.split(' ');
        if parts.next() != Some(name) {
            return Err(StateError::Invalid(format!(
                "expected the line {name:?}, found {:?}",
                crate::text::excerpt(line)
            )));
        }
        Ok(parts.collect())
    };
    let world = field("world")?;
    if world.len() != 2 || world[0] != env!("CARGO_PKG_VERSION") {
        return Err(StateError::Invalid(format!(
            "it was made by world version {}, this server runs {}",
            world.first().copied().unwrap_or("?"),
            env!("CARGO_PKG_VERSION")
        )));
    }
    if hex32(world[1], "the physics fingerprint")? != physics_fingerprint() {
        return Err(bad("it was made by a world of other physics settings"));
    }
    let object = field("object")?;
    let [name, fingerprint] = object[..] else {
        return Err(bad("the object line is malformed"));
    };
    let sample_every = field("sample_every")?;
    let [sample_every] = sample_every[..] else {
        return Err(bad("the sample_every line is malformed"));
    };
    let rng = field("rng")?;
    let [seed, word_pos] = rng[..] else {
        return Err(bad("the rng line is malformed"));
    };
    let reset = field("reset")?;
    let [steps_at_reset, x, y, yaw] = reset[..] else {
        return Err(bad("the reset line is malformed"));
    };
    let mut behaviors = Vec::new();
    let mut now = None;
    for line in lines {
        let parts: Vec<&str> = line.split(' ').collect();
        match parts[..] {
            ["b", kind, parameter] if now.is_none() => {
                if behaviors.len() == MAX_STATE_BEHAVIORS {
                    return Err(StateError::Invalid(format!(
                        "it holds more than {MAX_STATE_BEHAVIORS} behaviors"
                    )));
                }
                let kind = num(kind, "a behavior's kind")
                    .ok()
                    .and_then(|k| BehaviorKind::ALL.get(k as usize).copied())
                    .ok_or_else(|| bad("a behavior's kind is unknown"))?;
                let b = Behavior {
                    kind,
                    parameter: bits(parameter, "a behavior's parameter")?,
                };
                b.validate()
                    .map_err(|e| StateError::Invalid(format!("a behavior is invalid: {e}")))?;
                behaviors.push(b);
            }
            ["now", steps, observation] if now.is_none() => {
                now = Some((
                    num(steps, "the clock")?,
                    hex32(observation, "the observation checksum")?,
                ));
            }
            _ => {
                return Err(StateError::Invalid(format!(
                    "an unexpected line {:?}",
                    crate::text::excerpt(line)
                )));
            }
        }
    }
    let (steps, observation) = now.ok_or_else(|| bad("the line \"now\" is missing"))?;
    let sample_every = num(sample_every, "sample_every")?;
    Ok(Parsed {
        object: name.to_string(),
        object_fingerprint: hex32(fingerprint, "the object's fingerprint")?,
        sample_every: u32::try_from(sample_every).map_err(|_| bad("sample_every is too large"))?,
        seed: num(seed, "the seed")?,
        word_pos: word_pos
            .parse()
            .map_err(|_| bad("the random stream's position is not a number"))?,
        steps_at_reset: num(steps_at_reset, "the reset's clock")?,
        placement: Placement {
            x: bits(x, "the placement's x")?,
            y: bits(y, "the placement's y")?,
            yaw: bits(yaw, "the placement's yaw")?,
        },
        behaviors,
        steps,
        observation,
    })
}
