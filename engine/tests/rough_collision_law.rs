//! Property tests of the rough-sphere collision rule (physics.md section 3;
//! Huthmann & Zippelius, Phys. Rev. E 56, R6275 (1997)) for random inputs:
//! linear momentum is always conserved, so is total angular momentum
//! (orbital about the contact point plus spin), energy is conserved for
//! r = 1 with beta = +-1, and otherwise the energy lost equals the closed
//! form (m_eff / 2) [(1 - r^2) g_n^2 + (1 - beta^2) q/(1+q) g_t^2] with
//! m_eff = 1/2; beta = -1 reproduces the smooth rule bit for bit.

use engine::geometry::vector::{dot, norm2, Vector};
use engine::laws::{rough::spin_cross, CollisionLaw, Rough, Smooth};
use engine::spec::Restitution;
use proptest::prelude::*;

fn unit<const D: usize>(v: Vector<D>) -> Vector<D> {
    let l = norm2(&v).sqrt();
    v.map(|x| x / l)
}

fn energy<const D: usize>(v: &[Vector<D>; 2], w: &[Vec<f64>; 2], q: f64) -> f64 {
    let inertia = q / 4.0;
    0.5 * (norm2(&v[0]) + norm2(&v[1]))
        + 0.5 * inertia * w.iter().flatten().map(|x| x * x).sum::<f64>()
}

/// Angular momentum about the contact point c = 0 (particles at +-e/2):
/// r x v + I w, as 1 (2D) or 3 (3D) components.
fn angular_momentum<const D: usize>(
    e: &Vector<D>,
    v: &[Vector<D>; 2],
    w: &[Vec<f64>; 2],
    q: f64,
) -> Vec<f64> {
    let inertia = q / 4.0;
    let ri = e.map(|x| 0.5 * x);
    let rj = e.map(|x| -0.5 * x);
    let mut out = vec![0.0; if D == 2 { 1 } else { 3 }];
    let mut add = |r: &Vector<D>, v: &Vector<D>| {
        let mut c = [0.0; 3];
        engine::laws::rough::cross_to_spin::<D>(r, v, &mut c);
        for (o, x) in out.iter_mut().zip(c) {
            *o += x;
        }
    };
    add(&ri, &v[0]);
    add(&rj, &v[1]);
    for k in 0..out.len() {
        out[k] += inertia * (w[0][k] + w[1][k]);
    }
    out
}

fn collide<const D: usize>(
    law: &Rough,
    v: &mut [Vector<D>; 2],
    w: &mut [Vec<f64>; 2],
    e: &Vector<D>,
) {
    let [a, b] = v;
    let [wa, wb] = w;
    law.collide(a, b, wa, wb, e);
}

fn check<const D: usize>(
    r: f64,
    beta: f64,
    q: f64,
    e: Vector<D>,
    v: [Vector<D>; 2],
    w: [Vec<f64>; 2],
) {
    let e = unit(e);
    // Make the pair approach along e (e points from j to i).
    let mut v = v;
    let vn = dot(&engine::geometry::vector::sub(&v[0], &v[1]), &e);
    if vn > 0.0 {
        v.swap(0, 1);
    }
    if dot(&engine::geometry::vector::sub(&v[0], &v[1]), &e).abs() < 1e-6 {
        return;
    }
    let law = Rough::new(Restitution::constant(r), beta, q);
    let mut w2 = w.clone();
    let mut v2 = v;
    let (e0, l0) = (energy(&v, &w, q), angular_momentum(&e, &v, &w, q));
    // Contact velocity before.
    let wi = spin_cross::<D>(&w[0], &e);
    let wj = spin_cross::<D>(&w[1], &e);
    let g: Vector<D> = std::array::from_fn(|k| (v[0][k] - 0.5 * wi[k]) - (v[1][k] + 0.5 * wj[k]));
    let gn = dot(&g, &e);
    let gt2 = norm2(&g) - gn * gn;
    collide(&law, &mut v2, &mut w2, &e);
    let (e1, l1) = (energy(&v2, &w2, q), angular_momentum(&e, &v2, &w2, q));
    let scale = 1.0 + e0;
    for k in 0..D {
        assert!(
            (v[0][k] + v[1][k] - v2[0][k] - v2[1][k]).abs() < 1e-12 * scale,
            "momentum"
        );
    }
    for (a, b) in l0.iter().zip(&l1) {
        assert!(
            (a - b).abs() < 1e-12 * scale,
            "angular momentum {l0:?} -> {l1:?}"
        );
    }
    let loss = 0.25 * ((1.0 - r * r) * gn * gn + (1.0 - beta * beta) * q / (1.0 + q) * gt2);
    assert!(
        (e0 - e1 - loss).abs() < 1e-12 * scale,
        "energy loss {} vs closed form {loss}",
        e0 - e1
    );
}

fn vec_strategy<const D: usize>() -> impl Strategy<Value = Vector<D>> {
    proptest::array::uniform(-3.0f64..3.0).prop_map(|a: [f64; 3]| std::array::from_fn(|k| a[k]))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn disks_conserve_what_they_must(r in 0.0f64..=1.0, beta in -1.0f64..=1.0,
        e in vec_strategy::<2>(), v0 in vec_strategy::<2>(), v1 in vec_strategy::<2>(),
        w0 in -3.0f64..3.0, w1 in -3.0f64..3.0) {
        prop_assume!(norm2(&e) > 1e-3);
        check::<2>(r, beta, 0.5, e, [v0, v1], [vec![w0], vec![w1]]);
    }

    #[test]
    fn spheres_conserve_what_they_must(r in 0.0f64..=1.0, beta in -1.0f64..=1.0,
        e in vec_strategy::<3>(), v0 in vec_strategy::<3>(), v1 in vec_strategy::<3>(),
        w0 in vec_strategy::<3>(), w1 in vec_strategy::<3>()) {
        prop_assume!(norm2(&e) > 1e-3);
        check::<3>(r, beta, 0.4, e, [v0, v1], [w0.to_vec(), w1.to_vec()]);
    }

    #[test]
    fn elastic_extremes_conserve_energy(beta in prop::sample::select(vec![-1.0, 1.0]),
        e in vec_strategy::<3>(), v0 in vec_strategy::<3>(), v1 in vec_strategy::<3>(),
        w0 in vec_strategy::<3>(), w1 in vec_strategy::<3>()) {
        prop_assume!(norm2(&e) > 1e-3);
        // check() asserts the loss equals the closed form, which is 0 here.
        check::<3>(1.0, beta, 0.4, e, [v0, v1], [w0.to_vec(), w1.to_vec()]);
    }

    #[test]
    fn beta_minus_one_is_the_smooth_law_bit_for_bit(r in 0.0f64..=1.0,
        e in vec_strategy::<3>(), v0 in vec_strategy::<3>(), v1 in vec_strategy::<3>(),
        w0 in vec_strategy::<3>(), w1 in vec_strategy::<3>()) {
        prop_assume!(norm2(&e) > 1e-3);
        let e = unit(e);
        let rough = Rough::new(Restitution::constant(r), -1.0, 0.4);
        let smooth = Smooth::new(Restitution::constant(r));
        let (mut a, mut b) = (v0, v1);
        let (mut c, mut d) = (v0, v1);
        let (mut wa, mut wb) = (w0.to_vec(), w1.to_vec());
        rough.collide(&mut a, &mut b, &mut wa, &mut wb, &e);
        CollisionLaw::<3>::collide(&smooth, &mut c, &mut d, &mut [], &mut [], &e);
        prop_assert_eq!(a.map(f64::to_bits), c.map(f64::to_bits));
        prop_assert_eq!(b.map(f64::to_bits), d.map(f64::to_bits));
        prop_assert_eq!(wa, w0.to_vec());
    }
}
