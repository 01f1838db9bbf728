//! Collision laws: *what* happens when two hard particles touch. The event
//! loop (`edmd`) decides *when*; it is generic over [`CollisionLaw`] so the
//! chosen law is inlined into the hot path (one `match` in `scenes` picks it).

pub mod rough;
pub mod smooth;
pub mod sticky;

pub use rough::Rough;
pub use smooth::Smooth;
pub use sticky::Sticky;

use crate::geometry::vector::Vector;

/// A binary, instantaneous collision rule for equal unit-mass, unit-diameter
/// particles.
pub trait CollisionLaw<const D: usize>: Sync + Send {
    /// Whether particles carry angular velocity (allocated only if true).
    const NEEDS_SPIN: bool;
    /// Whether colliding particles merge (ballistic aggregation) instead of
    /// bouncing; `collide` is then never called and the event loop merges.
    const STICKY: bool = false;

    /// Applies the collision of particles i and j at contact. `e` is the unit
    /// vector from j to i; the pair is approaching: `(v_i - v_j) . e < 0`.
    /// Spins hold `spin_components(D)` values each, or are empty.
    fn collide(
        &self,
        vi: &mut Vector<D>,
        vj: &mut Vector<D>,
        wi: &mut [f64],
        wj: &mut [f64],
        e: &Vector<D>,
    );

    /// True if the law can dissipate at arbitrarily small normal speed.
    fn allows_collapse(&self) -> bool;
}
