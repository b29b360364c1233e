//! Per-chunk output buffers of the parallel queries.

/// Number of query particles handled by one parallel task. Fixed, so that the work split, and
/// hence the output, never depends on the thread count. Small enough that a small scene still
/// makes many tasks: with 1024 the default dam-break's 4,800 fluid particles were five tasks,
/// three on one thread and two on the other; with 256 its search took 1.05–1.24 ms a step on
/// 2 threads against 1.26–1.29 ms (four alternate runs each, 2026-12-17).
pub(crate) const CHUNK: usize = 256;

/// One query chunk's output buffers, one per target set searched directly.
#[derive(Debug, Default)]
pub(crate) struct ChunkSet {
    pub(crate) buffers: Vec<ChunkBuffer>,
}

#[derive(Debug, Default)]
pub(crate) struct ChunkBuffer {
    pub(crate) counts: Vec<u32>,
    /// The chunk's neighbours are `indices[..used]`; the rest is scratch space.
    pub(crate) indices: Vec<u32>,
    pub(crate) used: usize,
}
