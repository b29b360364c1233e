//! The neighbour search's error type.

/// Errors of the neighbour search.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SearchError {
    /// The search radius must be finite and strictly positive.
    #[error("search radius must be finite and > 0 m, got {0}")]
    InvalidRadius(f32),
    /// A position had a NaN or infinite coordinate.
    #[error("position {index} of point set {set} is not finite: {position:?}")]
    NonFinitePosition {
        /// The point set.
        set: usize,
        /// Index of the particle in its set.
        index: usize,
        /// The offending position.
        position: [f32; 3],
    },
    /// `update` got a different number of position slices than there are sets.
    #[error("expected positions for {expected} point sets, got {found}")]
    SetCountMismatch {
        /// Number of sets added.
        expected: usize,
        /// Number of slices given.
        found: usize,
    },
    /// The Verlet skin must be 0 or finite and at least 10⁻³ of the radius.
    #[error("search skin must be 0 or finite and >= 1e-3 x the radius {radius} m, got {skin}")]
    InvalidSkin {
        /// The skin asked for (m).
        skin: f32,
        /// The search radius (m).
        radius: f32,
    },
    /// A set id that this search did not hand out.
    #[error("unknown point set {0}")]
    UnknownSet(usize),
    /// Neighbours of a pair of sets that was not enabled (or not yet updated) were asked for.
    #[error("set {query} does not search set {target} (call enable_search and update first)")]
    PairNotSearched {
        /// The querying set.
        query: usize,
        /// The target set.
        target: usize,
    },
    /// A pair filter or permutation was made for a different number of particles.
    #[error("size mismatch: expected {expected} particles, got {found}")]
    SizeMismatch {
        /// The number of particles expected.
        expected: usize,
        /// The number found.
        found: usize,
    },
    /// A pair-filter entry names a particle outside its set.
    #[error("pair ({i}, {j}) names a particle outside a set of {len}")]
    PairOutOfRange {
        /// First particle of the pair.
        i: usize,
        /// Second particle of the pair.
        j: usize,
        /// Size of the set.
        len: usize,
    },
    /// Malformed CSR arrays (offsets not starting at 0, decreasing, or not ending at the
    /// number of indices).
    #[error("malformed CSR arrays: {0}")]
    MalformedCsr(&'static str),
    /// A permutation array that is not a permutation of `0..n`.
    #[error("not a permutation: index {0} is out of range or repeated")]
    NotAPermutation(usize),
    /// More particles in one set than 32-bit indices can address.
    #[error("a point set holds {0} particles; at most {max} are supported", max = u32::MAX)]
    TooManyParticles(usize),
    /// The cloud spans, or lies, more than 2⁵² cells from the world origin along an axis: the
    /// radius is too small for the extent.
    #[error("the point cloud reaches {extent} m, more than 2^52 cells of {radius} m")]
    DomainTooLarge {
        /// Largest extent of the bounding box (m).
        extent: f64,
        /// The search radius (m).
        radius: f32,
    },
}
