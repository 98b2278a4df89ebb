//! Everything a request can fail with, and the one status code each
//! becomes.

use super::*;

/// Everything a request can fail with, before it becomes a status.
#[derive(Debug, thiserror::Error)]
pub enum Fault {
    /// The world refused the request.
    #[error(transparent)]
    World(#[from] WorldError),
    /// A world state that cannot be taken or restored.
    #[error(transparent)]
    State(#[from] StateError),
    /// The session registry refused it.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// An object name not in the catalogue.
    #[error(transparent)]
    Object(#[from] UnknownObject),
    /// A Step without an action.
    #[error("the request has no action: set `discrete` (0..=13) or `behavior`")]
    NoAction,
    /// A StepSequence with no behaviors, or more than [`MAX_SEQUENCE`].
    #[error("a sequence has {0} behaviors: give 1 to {MAX_SEQUENCE} (split a longer one)")]
    SequenceLength(usize),
    /// A StepSequence whose trajectories could be too large for a response.
    #[error(
        "with include_trajectory, these behaviors' samples could take up to {mib:.1} MiB at this session's sample_every {every} (each behavior running to its time limit), and a StepSequence carries at most {MAX_SEQUENCE_TRAJECTORY_MIB} MiB of them: split the sequence, leave include_trajectory off, or create the session with a larger sample_every"
    )]
    SequenceTrajectories {
        /// MiB the samples could take at most.
        mib: f64,
        /// The session's sampling interval (physics steps).
        every: u32,
    },
    /// A behavior of a StepSequence that is not valid.
    #[error("behavior {index} of the sequence (from 0): {fault}")]
    InSequence {
        /// Its place in the sequence, from 0.
        index: usize,
        /// What is wrong with it.
        fault: Box<Fault>,
    },
    /// A behavior kind that is unspecified or unknown.
    #[error("behavior kind {0} is not valid: use one of 1..=9 (RESET_ROBOT .. CLOSE_GRIPPER)")]
    Kind(i32),
    /// A picture that cannot be drawn as asked.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// An image format that is not in the enum.
    #[error("image format {0} is not valid: use PNG (1) or RGB (2)")]
    Format(i32),
    /// The server's frame budget is in use.
    #[error(
        "the frames asked for need {need_mib:.1} MiB and the server's frame budget ({budget_mib} MiB, shared by every request and kept response) has {free_mib:.1} MiB free: retry later, ask for fewer or smaller frames, or start the server with a larger --frame-budget-mib"
    )]
    FrameBudget {
        /// MiB the request needs at most.
        need_mib: f64,
        /// MiB free now.
        free_mib: f64,
        /// The whole budget, MiB.
        budget_mib: usize,
    },
    /// Frames that could never fit the server's budget.
    #[error(
        "the frames asked for may need {need_mib:.1} MiB (their most: 240 frames, or 96 MiB) and the server's whole frame budget is {budget_mib} MiB: ask for smaller frames, or start the server with a larger --frame-budget-mib"
    )]
    FrameTooBig {
        /// MiB the request needs at most.
        need_mib: f64,
        /// The whole budget, MiB.
        budget_mib: usize,
    },
    /// A request id that was the session's previous request's, for another
    /// request.
    #[error(
        "request_id {0} was that of the session's previous request, which was another request (a retry must repeat its request exactly): number every Step, StepSequence and Reset of a session anew, upward"
    )]
    ReusedId(u64),
    /// A request id older than the session's last.
    #[error(
        "request_id {given} is older than the session's last request ({last}), so it is not run: number a session's Steps, StepSequences and Resets upward (a retry repeats its request's id)"
    )]
    StaleId {
        /// The id given.
        given: u64,
        /// The session's last.
        last: u64,
    },
    /// A retry of the session's last request whose response was let go.
    #[error(
        "request_id {0} was the session's last request, but its response is no longer kept (a later request or a Restore let it go, or its frames were released after the retry window or for the frame budget): the request ran once; read the session's state with a new request"
    )]
    NotKept(u64),
    /// A bug on the server's side.
    #[error("internal error: {0}")]
    Internal(String),
}

impl From<Fault> for Status {
    fn from(f: Fault) -> Status {
        let message = f.to_string();
        match f {
            Fault::World(WorldError::Diverged) => Status::failed_precondition(message),
            Fault::State(StateError::Invalid(_)) => Status::invalid_argument(message),
            Fault::State(StateError::OtherObject { .. } | StateError::Unavailable(_)) => {
                Status::failed_precondition(message)
            }
            Fault::World(_)
            | Fault::Object(_)
            | Fault::NoAction
            | Fault::Kind(_)
            | Fault::SequenceLength(_)
            | Fault::SequenceTrajectories { .. }
            | Fault::InSequence { .. }
            | Fault::ReusedId(_) => Status::invalid_argument(message),
            Fault::Session(SessionError::Busy(_)) => Status::aborted(message),
            Fault::FrameBudget { .. } | Fault::FrameTooBig { .. } => {
                Status::resource_exhausted(message)
            }
            Fault::Session(SessionError::NotFound(_)) => Status::not_found(message),
            Fault::Session(SessionError::Full(_)) => Status::resource_exhausted(message),
            Fault::Session(SessionError::Broken(_)) | Fault::StaleId { .. } | Fault::NotKept(_) => {
                Status::failed_precondition(message)
            }
            Fault::Session(SessionError::Thread(_)) => Status::resource_exhausted(message),
            Fault::Render(RenderError::Png(_)) | Fault::Internal(_) => Status::internal(message),
            Fault::Render(_) | Fault::Format(_) => Status::invalid_argument(message),
        }
    }
}
