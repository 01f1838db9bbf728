//! Ensemble HDF5 files in the documented layout (issue 3):
//! /points/<id>/{time, <obs>/mean, <obs>/stderr, <obs>/realizations} with
//! the parameters in `params_json` and/or attributes. Round trip through
//! the writer, and files written by "another code" (attributes only, no
//! realizations, fixed-length strings).

mod common;

use std::collections::BTreeMap;

use common::tmp;
use hdf5_metno as hdf5;
use sweep::fss::reader::{layout, read_file, read_files, write_file};
use sweep::fss::synthetic::{generate, SyntheticSpec};

#[test]
fn round_trip_preserves_every_number_and_parameter() {
    let mut spec = SyntheticSpec::new(1.0, 1.5);
    spec.n_seeds = 5;
    spec.params.insert("scene".into(), "free_cooling".into());
    spec.params.insert("phi".into(), "0.1".into());
    spec.params.insert("r0".into(), "0.9".into());
    let series = generate(&spec);
    let points: Vec<_> = series
        .iter()
        .map(|s| (format!("p{}", s.l), s.clone()))
        .collect();
    let scratch = tmp("rt");
    let path = scratch.path().join("ens.h5");
    write_file(&path, "T", &points).unwrap();
    let (back, skipped) = read_file(&path, "T").unwrap();
    assert!(skipped.is_empty());
    assert_eq!(back.len(), series.len());
    let mut back = back;
    back.sort_by(|a, b| a.l.total_cmp(&b.l));
    for (a, b) in series.iter().zip(&back) {
        assert_eq!(a.l, b.l);
        assert_eq!(a.time, b.time);
        assert_eq!(a.mean, b.mean);
        assert_eq!(a.stderr, b.stderr);
        assert_eq!(a.realizations, b.realizations);
        assert_eq!(a.params, b.params);
        assert!(b.source.contains("/points/p"), "{}", b.source);
    }
    // Another observable is reported as missing, not an error.
    let (none, skipped) = read_file(&path, "K").unwrap();
    assert!(none.is_empty());
    assert_eq!(skipped.len(), series.len());
}

#[test]
fn files_from_other_codes_attributes_only_and_no_realizations() {
    let scratch = tmp("other");
    let path = scratch.path().join("other.h5");
    {
        let f = hdf5::File::create(&path).unwrap();
        let points = f.create_group(layout::POINTS).unwrap();
        for (i, l) in [10.0f64, 20.0, 40.0].iter().enumerate() {
            let g = points.create_group(&format!("run{i}")).unwrap();
            // L as an integer attribute, phi as a float, the scene as a
            // fixed-length ASCII string: no params_json at all.
            g.new_attr::<i64>()
                .create("L")
                .unwrap()
                .write_scalar(&(*l as i64))
                .unwrap();
            g.new_attr::<f64>()
                .create("phi")
                .unwrap()
                .write_scalar(&0.25)
                .unwrap();
            let scene = hdf5::types::FixedAscii::<16>::from_ascii("cooling").unwrap();
            g.new_attr::<hdf5::types::FixedAscii<16>>()
                .create("scene")
                .unwrap()
                .write_scalar(&scene)
                .unwrap();
            let time: Vec<f64> = (1..=20).map(|k| k as f64).collect();
            let mean: Vec<f64> = time.iter().map(|t| 1.0 / t).collect();
            let stderr: Vec<f64> = mean.iter().map(|m| 0.01 * m).collect();
            g.new_dataset_builder()
                .with_data(&time)
                .create(layout::TIME)
                .unwrap();
            let o = g.create_group("E").unwrap();
            o.new_dataset_builder()
                .with_data(&mean)
                .create(layout::MEAN)
                .unwrap();
            o.new_dataset_builder()
                .with_data(&stderr)
                .create(layout::STDERR)
                .unwrap();
        }
    }
    let (s, _) = read_files(&[path], "E").unwrap();
    assert_eq!(s.len(), 3);
    assert_eq!(s[0].l, 10.0);
    assert_eq!(s[0].params["phi"], "0.25");
    assert_eq!(s[0].params["scene"], "cooling");
    assert_eq!(s[0].params["L"], "10");
    assert!(s[0].realizations.is_empty());
    assert_eq!(s[2].mean[1], 0.5);
}

#[test]
fn params_json_wins_and_numbers_are_normalised() {
    let scratch = tmp("json");
    let path = scratch.path().join("j.h5");
    {
        let f = hdf5::File::create(&path).unwrap();
        let g = f.create_group("points/a").unwrap();
        let json: hdf5::types::VarLenUnicode =
            r#"{"L": 16.0, "r0": 0.90, "scene": "free_cooling", "dim": 2}"#
                .parse()
                .unwrap();
        g.new_attr::<hdf5::types::VarLenUnicode>()
            .create(layout::PARAMS_JSON)
            .unwrap()
            .write_scalar(&json)
            .unwrap();
        // A conflicting attribute: params_json wins; an extra one is added.
        g.new_attr::<f64>()
            .create("r0")
            .unwrap()
            .write_scalar(&0.5)
            .unwrap();
        g.new_attr::<f64>()
            .create("delta")
            .unwrap()
            .write_scalar(&1e-4)
            .unwrap();
        g.new_dataset_builder()
            .with_data(&[1.0, 2.0])
            .create("time")
            .unwrap();
        let o = g.create_group("T").unwrap();
        o.new_dataset::<f64>()
            .shape((2, 2))
            .create("realizations")
            .unwrap()
            .write_raw(&[1.0, 0.5, 3.0, 1.5])
            .unwrap();
    }
    let (s, _) = read_file(&path, "T").unwrap();
    let p: &BTreeMap<String, String> = &s[0].params;
    assert_eq!(p["L"], "16");
    assert_eq!(p["r0"], "0.9");
    assert_eq!(p["dim"], "2");
    assert_eq!(p["delta"], "0.0001");
    // mean and stderr computed from the realizations when absent.
    assert_eq!(s[0].mean, vec![2.0, 1.0]);
    assert!((s[0].stderr[0] - 1.0).abs() < 1e-12);
}

#[test]
fn malformed_files_get_messages_naming_the_problem() {
    let scratch = tmp("bad");
    let dir = scratch.path();
    let not_h5 = dir.join("x.h5");
    std::fs::write(&not_h5, "hello").unwrap();
    let e = read_file(&not_h5, "T").unwrap_err().to_string();
    assert!(e.contains("x.h5") && e.contains("HDF5"), "{e}");

    let no_points = dir.join("np.h5");
    hdf5::File::create(&no_points)
        .unwrap()
        .create_group("other")
        .unwrap();
    let e = read_file(&no_points, "T").unwrap_err().to_string();
    assert!(e.contains("/points"), "{e}");

    let no_l = dir.join("nl.h5");
    {
        let f = hdf5::File::create(&no_l).unwrap();
        let g = f.create_group("points/a").unwrap();
        g.new_dataset_builder()
            .with_data(&[1.0, 2.0])
            .create("time")
            .unwrap();
        let o = g.create_group("T").unwrap();
        o.new_dataset_builder()
            .with_data(&[1.0, 2.0])
            .create("mean")
            .unwrap();
        o.new_dataset_builder()
            .with_data(&[0.1, 0.2])
            .create("stderr")
            .unwrap();
    }
    let e = read_file(&no_l, "T").unwrap_err().to_string();
    assert!(e.contains("parameter L"), "{e}");
}
