//! Per-chunk output buffers of the parallel queries.

/// Number of query particles handled by one parallel task. Fixed, so that the work split, and
/// hence the output, never depends on the thread count.
pub(crate) const CHUNK: usize = 1024;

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
