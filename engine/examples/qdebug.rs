use engine::spec::*;
fn main() {
    let phi = 0.05;
    let n = 2000usize;
    let side = (n as f64 * std::f64::consts::PI / 4.0 / phi).sqrt();
    let spec = SceneSpec::FreeCooling(FreeCoolingSpec {
        gas: GasSpec { dim: 2, side, phi },
        law: LawSpec::Smooth(Restitution::constant(1.0)),
        k0: None,
        grid: SampleGrid {
            t_max: 200.0,
            t_first: 2.0,
            samples: 4,
        },
        max_collisions: None,
        extras: Extras::default(),
    });
    let t0 = std::time::Instant::now();
    let o = engine::run(&spec, 0, &engine::output::Silent).unwrap();
    println!(
        "{} collisions {:.2}s {:?}",
        o.collisions,
        t0.elapsed().as_secs_f64(),
        o.series("collisions_per_particle")
    );
}
