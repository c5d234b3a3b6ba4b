//! The library's errors and whose move each calls for. Every error type of the library says it itself, with a
//! match over its variants, so a new variant cannot be added without deciding it; the
//! command line turns the answer into its exit code ([`Blame::exit_code`]).

use crate::io::OutputError;
use crate::mesh::MeshError;
use crate::post::PostError;
use crate::run::RunError;
use crate::scene::SceneError;
use crate::solve::SolveError;
use crate::solve::checkpoint::CheckpointError;

/// Who has to act on an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Blame {
    /// The input is wrong (a scene, an option, a data file, a run directory): the message
    /// names the file, the field, the value and what is allowed. Exit code 2.
    Input,
    /// The run itself failed (a numerical event, a full disk, a lost file): exit code 1.
    Run,
    /// The test hook `--abort-at-step` stopped the run as a kill would: exit code 3.
    Aborted,
    /// A signal stopped the run (it wrote a checkpoint): exit code 128 + the signal's
    /// number, as the shell reports a process the signal killed (143 for SIGTERM, 130 for
    /// SIGINT).
    Stopped(i32),
}

impl Blame {
    pub fn exit_code(self) -> u8 {
        match self {
            Blame::Input => 2,
            Blame::Run => 1,
            Blame::Aborted => 3,
            Blame::Stopped(signal) => (128 + signal).clamp(0, 255) as u8,
        }
    }
}

/// Any error of a command: the errors of each stage, and the thread pool's.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error(transparent)]
    Run(#[from] RunError),
    #[error(transparent)]
    Post(#[from] PostError),
    /// A benchmark's run stopped on a numerical event.
    #[error(transparent)]
    Solve(#[from] SolveError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error("cannot start the thread pool: {0}")]
    Threads(#[from] rayon::ThreadPoolBuildError),
    /// `-o` names a place icemill cannot write (checked before any work): the user's
    /// choice, so input (exit 2).
    #[error("-o {path}: {message}; choose another `-o`")]
    OutputPlace { path: String, message: String },
    #[error("cannot catch SIGTERM and SIGINT: {0}")]
    Signals(#[source] std::io::Error),
    /// A study could not start a case's process.
    #[error("{}: cannot start a study case: {source}", exe.display())]
    Spawn {
        exe: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// `icemill run`: the solve finished (its results are whole), its post did not.
    #[error(
        "{}: the run finished and its results are intact; only its post-processing failed: {source}. Post it again with `icemill post {}` (other options if they were the cause)",
        dir.display(),
        dir.display()
    )]
    PostAfterRun {
        dir: std::path::PathBuf,
        #[source]
        source: PostError,
    },
    /// Some cases of a study failed; the others are aggregated.
    #[error("cases failed: {} (see their run.log and stderr.txt)", .0.join(", "))]
    CasesFailed(Vec<String>),
    /// A signal stopped a study: its running cases wrote checkpoints.
    #[error(
        "{}: stopped by {}: {}; the same study command again keeps the finished cases and resumes the stopped ones from their checkpoints",
        dir.display(),
        crate::run::signal_name(*signal),
        stopped_cases(stopped, failed, not_started)
    )]
    StudyStopped {
        signal: i32,
        dir: std::path::PathBuf,
        stopped: Vec<String>,
        failed: Vec<String>,
        not_started: Vec<String>,
    },
}

/// What a stopped study's cases were left as, for its message.
fn stopped_cases(stopped: &[String], failed: &[String], not_started: &[String]) -> String {
    let mut parts = Vec::new();
    for (list, what) in [
        (stopped, "stopped with a checkpoint"),
        (failed, "failed"),
        (not_started, "not started"),
    ] {
        if !list.is_empty() {
            parts.push(format!("{what}: {}", list.join(", ")));
        }
    }
    if parts.is_empty() {
        "no case was running".into()
    } else {
        parts.join("; ")
    }
}

impl Error {
    pub fn blame(&self) -> Blame {
        match self {
            Error::Scene(_) | Error::Mesh(_) | Error::OutputPlace { .. } => Blame::Input,
            Error::Run(e) => e.blame(),
            Error::Post(e) | Error::PostAfterRun { source: e, .. } => e.blame(),
            Error::Output(_)
            | Error::Solve(_)
            | Error::Threads(_)
            | Error::Signals(_)
            | Error::Spawn { .. }
            | Error::CasesFailed(_) => Blame::Run,
            Error::StudyStopped { signal, .. } => Blame::Stopped(*signal),
        }
    }
}

impl RunError {
    pub fn blame(&self) -> Blame {
        match self {
            RunError::Scene(_) | RunError::Mesh(_) | RunError::Contact(_) => Blame::Input,
            RunError::Resume { .. } | RunError::OtherScene { .. } => Blame::Input,
            // Another writer on the directory: the user's `-o`.
            RunError::Lock(crate::io::LockError::Busy { .. }) => Blame::Input,
            RunError::Lock(crate::io::LockError::Io { .. }) => Blame::Run,
            RunError::Checkpoint(e) => e.blame(),
            RunError::Output(_) | RunError::Solve { .. } => Blame::Run,
            RunError::Aborted { .. } => Blame::Aborted,
            RunError::Stopped { signal, .. } => Blame::Stopped(*signal),
        }
    }
}

impl CheckpointError {
    pub fn blame(&self) -> Blame {
        match self {
            // The run directory given to `--resume` is the input.
            CheckpointError::Corrupt { .. }
            | CheckpointError::Checksum { .. }
            | CheckpointError::Version { .. }
            | CheckpointError::Mismatch { .. } => Blame::Input,
            // A directory where the checkpoint should be is the run directory's fault.
            CheckpointError::Read { source, .. }
                if source.kind() == std::io::ErrorKind::IsADirectory =>
            {
                Blame::Input
            }
            CheckpointError::Read { .. } => Blame::Run,
        }
    }
}

impl PostError {
    pub fn blame(&self) -> Blame {
        match self {
            // Read: a file the user named, directly (`--measured`) or by its run directory.
            PostError::Scene(_)
            | PostError::Read { .. }
            | PostError::Table { .. }
            | PostError::Option(_)
            | PostError::Mesh(_)
            | PostError::Filter { .. } => Blame::Input,
            PostError::Output(_) => Blame::Run,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scene_error_wrapped_by_a_run_is_still_the_users() {
        // `#[error(transparent)]` hides the wrapped error from a source chain, so a
        // downcast of the chain would miss it: the blame goes through the variants.
        let scene = SceneError::Override {
            arg: "mesh.size=0".into(),
            message: "must be positive".into(),
        };
        let e = Error::from(RunError::from(scene));
        assert_eq!(e.blame(), Blame::Input);
        assert_eq!(e.blame().exit_code(), 2);
        let aborted = Error::from(RunError::Aborted { step: 7 });
        assert_eq!(aborted.blame().exit_code(), 3);
        let disk = Error::from(OutputError::Io {
            path: "out/x".into(),
            source: std::io::Error::other("disk full"),
        });
        assert_eq!(disk.blame().exit_code(), 1);
    }
}
