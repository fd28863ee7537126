//! Encoding, neighbourhood, archive, hypervolume and the annealer (MODEL.md §6). No I/O.
