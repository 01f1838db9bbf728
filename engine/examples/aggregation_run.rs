//! A 3D ballistic-aggregation run from N particles down to S:
//! `cargo run --release --example aggregation_run -- 100000 0.2 1e4 1` (N, phi, t_max, seed).
use engine::spec::*;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: f64 = a.get(1).map_or(1e5, |s| s.parse().unwrap());
    let phi: f64 = a.get(2).map_or(0.2, |s| s.parse().unwrap());
    let t_max: f64 = a.get(3).map_or(1e4, |s| s.parse().unwrap());
    let seed: u64 = a.get(4).map_or(1, |s| s.parse().unwrap());
    let side = (n * std::f64::consts::PI / 6.0 / phi).cbrt();
    let spec = SceneSpec::Aggregation(AggregationSpec {
        gas: GasSpec { dim: 3, side, phi },
        rotation: false,
        q: 0.4,
        k0: None,
        grid: SampleGrid {
            t_max,
            t_first: 0.01,
            samples: 40,
        },
        max_collisions: None,
        extras: Extras::default(),
    });
    let t0 = std::time::Instant::now();
    let o = engine::run(&spec, seed, &engine::output::Silent).unwrap();
    println!(
        "N={} merges={} events={} {:.1}s stop {:?}",
        o.n_particles,
        o.collisions,
        o.events,
        t0.elapsed().as_secs_f64(),
        o.stop
    );
    for (k, t) in o.time.iter().enumerate() {
        println!(
            "{t:.4e} T={:.4e} S={} Mmax={}",
            o.series("T").unwrap()[k],
            o.series("S").unwrap()[k],
            o.series("M_max").unwrap()[k]
        );
    }
}
