//! Collisions per second of elastic spheres: `cargo run --release --example throughput -- 3 100000 0.2 2000000`
//! (dim, N, phi, collisions). `sweep bench` is the user-facing version.
use engine::spec::{LawSpec, Restitution};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let dim: usize = a.get(1).map_or(3, |s| s.parse().unwrap());
    let n: usize = a.get(2).map_or(100_000, |s| s.parse().unwrap());
    let phi: f64 = a.get(3).map_or(0.2, |s| s.parse().unwrap());
    let c: u64 = a.get(4).map_or(2_000_000, |s| s.parse().unwrap());
    let r: f64 = a.get(5).map_or(1.0, |s| s.parse().unwrap());
    let law = LawSpec::Smooth(Restitution {
        r0: r,
        delta: 1e-4,
        sigma: f64::INFINITY,
    });
    let rep = engine::bench::run(dim, n, phi, law, c).unwrap();
    println!(
        "dim {dim} N {n} phi {phi} r {r}: {} collisions in {:.3} s = {:.0}/s (setup {:.2} s, events/coll {:.2}, crossings/coll {:.2}, state {} B/particle)",
        rep.collisions,
        rep.seconds,
        rep.collisions_per_second(),
        rep.setup_seconds,
        rep.events as f64 / rep.collisions as f64,
        rep.crossings as f64 / rep.collisions as f64,
        rep.state_bytes_per_particle
    );
}
