//! Which `.rrd` entities hold the tree's (and the rejected edges') chunks.
//!
//! The scene tracker cuts the tree into chunks of [`super::scene::TREE_CHUNK`] edges. One entity per chunk
//! (`chunk_NNNNN`) grows the entity count with the tree, and Rerun's file footer (its RRD
//! manifest, a dense table of chunks by entity-component column) then grows with the product
//! of the two: at 10^6 iterations it was most of the sink's 400 MB. So chunks are grouped into
//! blocks of [`BLOCK_CHUNKS`]:
//!
//! - a chunk of the block that is filling is drawn in one of [`BLOCK_CHUNKS`] reused slot
//!   entities, `PREFIX/slot_NN`;
//! - when the next block starts, the finished block is sent once as `PREFIX/block_NNNN` (all
//!   its edges) and the slots are cleared, at the same iteration;
//! - a chunk of a finished block that changes later (RRT*'s rewiring, pruning) splits its
//!   block back into chunk entities `PREFIX/chunk_NNNNN` (the block entity is cleared; the
//!   other chunks are rebuilt by the caller, from the scene tracker), so a rewire re-sends 64
//!   edges, not a block's 4,096. Only the filling block's chunks are kept here.
//!
//! At every iteration the slots, blocks, split chunks and `fresh` together are the whole tree.

use super::scene::Chunk;

/// Chunks per block.
pub const BLOCK_CHUNKS: usize = 64;

/// One update to draw: the entity and its whole contents (empty: cleared).
#[derive(Debug, Clone, PartialEq)]
pub struct Draw {
    /// Entity path.
    pub entity: String,
    /// Its contents.
    pub chunk: Chunk,
}

/// Maps chunk updates to slot, block and split-chunk entities.
#[derive(Debug)]
pub struct Blocks {
    prefix: &'static str,
    /// Latest contents of the filling block's chunks, by index (earlier ones are emptied
    /// when their block is sent; a split rebuilds them).
    chunks: Vec<Chunk>,
    /// The block that is filling.
    filling: usize,
    /// Per finished block: whether it was split back into chunk entities.
    split: Vec<bool>,
}

impl Blocks {
    /// Entities under `prefix` (e.g. `world/tree`).
    pub fn new(prefix: &'static str) -> Self {
        Blocks { prefix, chunks: Vec::new(), filling: 0, split: Vec::new() }
    }

    /// What to draw for a chunk that changed, appended to `out`; `rebuild` gives a chunk of
    /// a finished block as it stands (to split the block).
    pub fn update(&mut self, c: &Chunk, out: &mut Vec<Draw>, rebuild: &dyn Fn(usize) -> Chunk) {
        let block = c.index / BLOCK_CHUNKS;
        while self.filling < block {
            self.finish_block(out);
        }
        if self.chunks.len() <= c.index {
            self.chunks.resize_with(c.index + 1, Chunk::default);
        }
        if block == self.filling {
            self.chunks[c.index] = c.clone();
            out.push(Draw { entity: self.slot_name(c.index % BLOCK_CHUNKS), chunk: c.clone() });
        } else if self.split[block] {
            out.push(Draw { entity: self.chunk_name(c.index), chunk: c.clone() });
        } else {
            self.split[block] = true;
            out.push(Draw { entity: self.block_name(block), chunk: Chunk::default() });
            for k in block * BLOCK_CHUNKS..(block + 1) * BLOCK_CHUNKS {
                let chunk = if k == c.index { c.clone() } else { rebuild(k) };
                out.push(Draw { entity: self.chunk_name(k), chunk });
            }
        }
    }

    /// Sends the filling block whole and clears the slots.
    fn finish_block(&mut self, out: &mut Vec<Draw>) {
        let block = self.filling;
        let mut merged = Chunk { index: block, ..Chunk::default() };
        let end = ((block + 1) * BLOCK_CHUNKS).min(self.chunks.len());
        let mut used = [false; BLOCK_CHUNKS];
        let filled = self.chunks.get_mut(block * BLOCK_CHUNKS..end).unwrap_or_default();
        for (slot, c) in filled.iter_mut().enumerate() {
            used[slot] = c.index == block * BLOCK_CHUNKS + slot;
            let c = std::mem::take(c);
            merged.segments.extend_from_slice(&c.segments);
            merged.points.extend_from_slice(&c.points);
            merged.goal_segments.extend_from_slice(&c.goal_segments);
            merged.goal_points.extend_from_slice(&c.goal_points);
        }
        out.push(Draw { entity: self.block_name(block), chunk: merged });
        for slot in (0..BLOCK_CHUNKS).filter(|&slot| used[slot]) {
            out.push(Draw { entity: self.slot_name(slot), chunk: Chunk::default() });
        }
        self.split.push(false);
        self.filling += 1;
    }

    fn slot_name(&self, slot: usize) -> String {
        format!("{}/slot_{slot:02}", self.prefix)
    }

    fn block_name(&self, block: usize) -> String {
        format!("{}/block_{block:04}", self.prefix)
    }

    fn chunk_name(&self, index: usize) -> String {
        format!("{}/chunk_{index:05}", self.prefix)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn chunk(index: usize, edges: usize) -> Chunk {
        let seg = |k: usize| [[index as f64, k as f64], [index as f64, k as f64 + 0.5]];
        Chunk {
            index,
            segments: (0..edges).map(seg).collect(),
            points: vec![[index as f64, 0.0]; edges],
            ..Chunk::default()
        }
    }

    /// Applies draws to a map of entity contents and returns every drawn segment.
    fn apply(state: &mut BTreeMap<String, Chunk>, draws: Vec<Draw>) -> Vec<[[f64; 2]; 2]> {
        for d in draws {
            state.insert(d.entity, d.chunk);
        }
        let mut all: Vec<_> = state.values().flat_map(|c| c.segments.clone()).collect();
        all.sort_by(|a, b| a.partial_cmp(b).unwrap());
        all
    }

    #[test]
    fn slots_blocks_and_split_chunks_always_draw_the_whole_tree_once() {
        let mut blocks = Blocks::new("world/tree");
        let mut state = BTreeMap::new();
        let mut truth: BTreeMap<usize, Chunk> = BTreeMap::new();
        // Three blocks' worth of chunks filling in order, each sent at 8 and 64 edges.
        for index in 0..(BLOCK_CHUNKS * 3 + 5) {
            for edges in [8, 64] {
                let c = chunk(index, edges);
                truth.insert(index, c.clone());
                let mut out = Vec::new();
                let rebuild = |k: usize| truth.get(&k).cloned().unwrap_or_default();
                blocks.update(&c, &mut out, &rebuild);
                let want = apply(
                    &mut BTreeMap::new(),
                    truth.values().map(|c| Draw { entity: c.index.to_string(), chunk: c.clone() }).collect(),
                );
                assert_eq!(apply(&mut state, out), want, "chunk {index} at {edges} edges");
            }
        }
        // The entity count stays bounded: slots, one entity a block.
        assert!(state.len() <= BLOCK_CHUNKS + 4, "{} entities", state.len());
        // A rewire in a finished block splits it into chunk entities; the tree is still whole.
        let mut rewired = chunk(3, 64);
        rewired.segments[0] = [[9.0, 9.0], [9.5, 9.5]];
        truth.insert(3, rewired.clone());
        let mut out = Vec::new();
        let rebuild = |k: usize| truth.get(&k).cloned().unwrap_or_default();
        blocks.update(&rewired, &mut out, &rebuild);
        assert_eq!(out.len(), 1 + BLOCK_CHUNKS);
        let want = apply(
            &mut BTreeMap::new(),
            truth.values().map(|c| Draw { entity: c.index.to_string(), chunk: c.clone() }).collect(),
        );
        assert_eq!(apply(&mut state, out), want);
        // A second change in the split block re-sends only its chunk.
        let mut out = Vec::new();
        blocks.update(&chunk(5, 64), &mut out, &|_| Chunk::default());
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].entity, "world/tree/chunk_00005");
    }
}
