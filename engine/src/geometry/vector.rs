//! Small vector algebra on `[f64; D]`. Plain arrays keep particle arrays
//! compact (structure of arrays, no padding) and let the compiler unroll
//! every loop for D = 2 and D = 3.

/// A point or displacement in D dimensions.
pub type Vector<const D: usize> = [f64; D];

#[inline(always)]
pub fn dot<const D: usize>(a: &Vector<D>, b: &Vector<D>) -> f64 {
    let mut s = 0.0;
    for k in 0..D {
        s += a[k] * b[k];
    }
    s
}

#[inline(always)]
pub fn norm2<const D: usize>(a: &Vector<D>) -> f64 {
    dot(a, a)
}

#[inline(always)]
pub fn sub<const D: usize>(a: &Vector<D>, b: &Vector<D>) -> Vector<D> {
    let mut c = [0.0; D];
    for k in 0..D {
        c[k] = a[k] - b[k];
    }
    c
}

#[inline(always)]
pub fn add<const D: usize>(a: &Vector<D>, b: &Vector<D>) -> Vector<D> {
    let mut c = [0.0; D];
    for k in 0..D {
        c[k] = a[k] + b[k];
    }
    c
}

/// `a + s * b`
#[inline(always)]
pub fn add_scaled<const D: usize>(a: &Vector<D>, s: f64, b: &Vector<D>) -> Vector<D> {
    let mut c = [0.0; D];
    for k in 0..D {
        c[k] = a[k] + s * b[k];
    }
    c
}

#[inline(always)]
pub fn scale<const D: usize>(s: f64, a: &Vector<D>) -> Vector<D> {
    let mut c = [0.0; D];
    for k in 0..D {
        c[k] = s * a[k];
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn algebra() {
        let a = [1.0, 2.0, 3.0];
        let b = [-1.0, 0.5, 2.0];
        assert_eq!(dot(&a, &b), -1.0 + 1.0 + 6.0);
        assert_eq!(add_scaled(&a, 2.0, &b), [-1.0, 3.0, 7.0]);
        assert_eq!(sub(&a, &b), [2.0, 1.5, 1.0]);
        assert_eq!(norm2(&[3.0, 4.0]), 25.0);
    }
}
