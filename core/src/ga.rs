//! The compact genetic algorithm (MODEL.md 6). Being written.
