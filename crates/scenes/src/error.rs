//! The scene library's one error type.

/// Errors of scene handling and running. Each says what is wrong; which command-line flag
/// mends it is the command's business.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// No built-in scene of that name.
    #[error("unknown scene `{name}`; built-in scenes: {known}")]
    UnknownScene {
        /// The name asked for.
        name: String,
        /// The built-in names, comma separated.
        known: String,
    },
    /// An override or scene key that does not exist.
    #[error("unknown key `{key}`{}", suggestion.as_ref().map(|s| format!("; did you mean `{s}`?")).unwrap_or_default())]
    UnknownKey {
        /// The key path given.
        key: String,
        /// The nearest valid key, if one is close.
        suggestion: Option<String>,
    },
    /// A malformed override (`key.path=value` expected).
    #[error("malformed override `{0}`: expected key.path=value")]
    MalformedOverride(String),
    /// Scene text that does not parse, or a value of the wrong type.
    #[error("invalid scene: {0}")]
    Invalid(String),
    /// A scene value that breaks its rule ([`crate::Scene::validate`]).
    #[error("invalid value for `{key}` = {value}: {rule}")]
    InvalidValue {
        /// The scene key, e.g. `fluid.particle_spacing`.
        key: String,
        /// The value given.
        value: String,
        /// The rule it breaks.
        rule: String,
    },
    /// A run option out of range (thread count, checkpoint interval).
    #[error("invalid run option `{option}` = {value}: {rule}")]
    InvalidOption {
        /// The option, e.g. `threads`.
        option: &'static str,
        /// The value given.
        value: String,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// The worker thread pool could not be started.
    #[error("thread pool: {0}")]
    ThreadPool(#[source] rayon::ThreadPoolBuildError),
    /// From the fluid solver.
    #[error(transparent)]
    Fluid(#[from] springsph_fluid::FluidError),
    /// From the bodies.
    #[error(transparent)]
    Body(#[from] springsph_softbody::BodyError),
    /// From the coupling.
    #[error(transparent)]
    Coupling(#[from] springsph_coupling::CouplingError),
    /// The simulation blew up: a non-finite value or a particle faster than the scene allows.
    #[error("the simulation blew up in step {step} (t = {time:.6} s): {kind} particle {id} reached {what}; {saved}")]
    BlowUp {
        /// The step that failed (1-based).
        step: u64,
        /// Simulated time before that step (s).
        time: f64,
        /// `fluid` or `body`.
        kind: &'static str,
        /// The particle's stable id.
        id: u32,
        /// Which quantity went wrong, and how.
        what: String,
        /// Where the output sinks saved the last good state.
        saved: String,
    },
    /// An output sink (files, pictures, progress) failed; the source says how.
    #[error(transparent)]
    Sink(Box<dyn std::error::Error + Send + Sync>),
}
