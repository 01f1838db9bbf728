//! Geometry shared by every scene: fixed-size vectors over a const generic
//! dimension `D`, the periodic box (minimum image, wrapping) and the cell grid
//! that makes neighbour search O(1).

pub mod cells;
pub mod periodic;
pub mod vector;

pub use cells::CellGrid;
pub use periodic::PeriodicBox;
pub use vector::Vector;
