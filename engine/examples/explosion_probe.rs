use engine::spec::*;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let side: f64 = a[1].parse().unwrap();
    let r: f64 = a[2].parse().unwrap();
    let t_max: f64 = a[3].parse().unwrap();
    let spec = SceneSpec::Explosion(ExplosionSpec {
        gas: GasSpec {
            dim: 2,
            side,
            phi: 0.2,
        },
        v0: 1.0,
        restitution: Restitution {
            r0: r,
            delta: 1e-4,
            sigma: f64::INFINITY,
        },
        grid: SampleGrid {
            t_max,
            t_first: 1.0,
            samples: 25,
        },
        max_collisions: None,
    });
    let t0 = std::time::Instant::now();
    let o = engine::run(&spec, 1, &engine::output::Silent).unwrap();
    println!(
        "N={} coll={} {:.2}s stop {:?} notes {:?}",
        o.n_particles,
        o.collisions,
        t0.elapsed().as_secs_f64(),
        o.stop,
        o.notes
    );
    for (k, t) in o.time.iter().enumerate() {
        println!(
            "{t:.3e} R={:.3} Na={} E={:.4} Pr={:.4}",
            o.series("R").unwrap()[k],
            o.series("Na").unwrap()[k],
            o.series("E").unwrap()[k],
            o.series("Pr").unwrap()[k]
        );
    }
}
