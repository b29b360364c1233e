//! The command's errors, and the flag that mends each.

use springsph_io::OutputError;
use springsph_scenes::SceneError;

/// What can stop a command.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CliError {
    /// From the scene library.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// From the files.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A flag's value the command cannot use.
    #[error("{0}")]
    Usage(String),
}

impl CliError {
    /// The output error behind this one, if it is one (directly or through a sink).
    fn output(&self) -> Option<&OutputError> {
        match self {
            Self::Output(e) => Some(e),
            Self::Scene(SceneError::Sink(e)) => e.downcast_ref::<OutputError>(),
            _ => None,
        }
    }

    /// Which flag to pass, where a flag mends the error.
    pub fn hint(&self) -> Option<String> {
        if let Some(e) = self.output() {
            return match e {
                OutputError::FinishedRunExists(_) => {
                    Some("pass --force to replace it, or --out another folder".into())
                }
                OutputError::InterruptedRunExists(dir) => Some(format!(
                    "`springsph resume {}` continues it; pass --force to replace it, or --out another folder",
                    dir.display()
                )),
                _ => None,
            };
        }
        match self {
            Self::Scene(SceneError::InvalidOption { option, .. }) => match *option {
                "threads" => Some("pass --threads 1 or more".into()),
                "checkpoint_every" => {
                    Some("pass --checkpoint-every a positive number of seconds".into())
                }
                _ => None,
            },
            Self::Scene(SceneError::UnknownScene { .. }) => {
                Some("`springsph list` lists them; a path ending in .toml runs a scene file".into())
            }
            Self::Scene(SceneError::MalformedOverride(_)) => {
                Some("pass --set key.path=value".into())
            }
            _ => None,
        }
    }

    /// The one line the command prints: the error, then the flag that mends it.
    pub fn line(&self) -> String {
        match self.hint() {
            Some(hint) => format!("{self}; {hint}"),
            None => self.to_string(),
        }
    }
}
