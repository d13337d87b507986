use std::path::PathBuf;

use super::*;
use crate::io::Location;
use crate::io::read_listener::tests::Heard;
use crate::model::labels::class_id::*;
use crate::model::{ExtraProperty, LabelClass, LabelSet, LabelSource, PointCloud, ScalarArray};

fn temp(name: &str) -> PathBuf {
    crate::testing::scratch::dir("las").join(name)
}

/// A small cloud at UTM zone 50N magnitudes with every label column filled.
fn sample_cloud(n: usize) -> (Vec<[f64; 3]>, PointCloud) {
    let world: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let t = i as f64 * 0.731;
            [451_234.567 + t, 4_412_345.678 - 0.5 * t, 812.345 + 0.01 * t]
        })
        .collect();
    let mut cloud = PointCloud::from_world_positions(&world);
    let classes = [STONE, LICHEN, MERLON, UNLABELED, GLASS];
    cloud.labels.class = (0..n).map(|i| classes[i % classes.len()]).collect();
    cloud.labels.instance = (0..n)
        .map(|i| if i % 5 == 2 { 70_000 + i as u32 } else { 0 })
        .collect();
    cloud.labels.source = (0..n)
        .map(|i| LabelSource::from_u8((i % 4) as u8).unwrap())
        .collect();
    cloud.labels.confidence = (0..n).map(|i| i as f32 / n as f32).collect();
    cloud.colors = Some((0..n).map(|i| [i as u8, 255 - i as u8, 7]).collect());
    cloud.extras.push(ExtraProperty {
        name: "intensity".to_owned(),
        values: ScalarArray::U16((0..n).map(|i| 1000 + i as u16).collect()),
    });
    cloud.extras.push(ExtraProperty {
        name: "scalar_distance".to_owned(),
        values: ScalarArray::F32((0..n).map(|i| -(i as f32) * 0.5).collect()),
    });
    (world, cloud)
}

fn assert_same_cloud(world: &[[f64; 3]], written: &PointCloud, back: &PointCloud) {
    assert_eq!(back.len(), world.len());
    for (i, p) in world.iter().enumerate() {
        let q = back.world_position(i);
        for a in 0..3 {
            // 1 mm quantisation rounds to within 0.5 mm; f32 offsets add < 0.1 mm here.
            assert!(
                (q[a] - p[a]).abs() < 1e-3,
                "point {i} axis {a}: {} vs {}",
                q[a],
                p[a]
            );
        }
    }
    assert_eq!(back.labels, written.labels);
    assert_eq!(back.colors, written.colors);
    assert_eq!(back.extras, written.extras);
}

#[test]
fn las_round_trip_keeps_labels_colours_extras_and_millimetres() {
    let (world, cloud) = sample_cloud(50);
    let path = temp("round.las");
    let labels = LabelSet::heritage_default();
    write_las(&path, &cloud, &labels).unwrap();

    // Check the bytes against LAS 1.4 R15 Tables 3, 7 and 8: format 7 is the 30 bytes of
    // format 6 plus RGB = 36, then instance 4 + source 1 + confidence 4 and the f32 extra
    // (intensity is the native field): 36 + 9 + 4 = 49.
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..4], b"LASF");
    assert_eq!((bytes[24], bytes[25]), (1, 4));
    assert_eq!(bytes[104], 7);
    assert_eq!(u16::from_le_bytes([bytes[105], bytes[106]]), 49);
    let f64_at = |at: usize| f64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
    assert_eq!(f64_at(131), 0.001);
    assert_eq!(f64_at(155), cloud.origin.x);
    let start = u32::from_le_bytes(bytes[96..100].try_into().unwrap()) as usize;
    let record = |i: usize| &bytes[start + 49 * i..start + 49 * (i + 1)];
    // Point 1 is lichen (ASPRS 64), point 0 stone (6), point 2 a merlon (68) with instance 70002.
    assert_eq!([record(0)[16], record(1)[16], record(2)[16]], [6, 64, 68]);
    assert_eq!(
        u32::from_le_bytes(record(2)[36..40].try_into().unwrap()),
        70_002
    );
    // Intensity is the native field at byte 12; colour 8-bit 1 → 16-bit 257 at byte 30.
    assert_eq!(u16::from_le_bytes([record(1)[12], record(1)[13]]), 1001);
    assert_eq!(u16::from_le_bytes([record(1)[30], record(1)[31]]), 257);

    let back = read_las(&path, &labels).unwrap();
    assert_same_cloud(&world, &cloud, &back);
}

#[test]
fn laz_round_trip_is_compressed_and_lossless() {
    let (world, mut cloud) = sample_cloud(300);
    cloud.colors = None;
    let path = temp("round.laz");
    let labels = LabelSet::heritage_default();
    write_las(&path, &cloud, &labels).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    // LASzip marks compression in bit 7 of the point format byte (format 6 here).
    assert_eq!(bytes[104], 0x80 | 6);
    let back = read_las(&path, &labels).unwrap();
    assert_same_cloud(&world, &cloud, &back);
}

#[test]
fn foreign_codes_read_as_unlabeled_and_are_written_back() {
    let (_, mut cloud) = sample_cloud(10);
    let survey = LabelSet {
        classes: vec![LabelClass {
            id: 300,
            name: "ground".to_owned(),
            color: [100, 80, 60],
            asprs_code: 2,
            is_object: false,
        }],
    };
    cloud.labels.class = vec![300; 10];
    cloud.extras.clear();
    let path = temp("survey.las");
    write_las(&path, &cloud, &survey).unwrap();

    let heritage = LabelSet::heritage_default();
    let back = read_las(&path, &heritage).unwrap();
    assert_eq!(back.labels.class, vec![UNLABELED; 10]);
    assert_eq!(back.extras[0].name, "classification");
    assert_eq!(back.extras[0].values, ScalarArray::U8(vec![2; 10]));

    let again = temp("survey-again.las");
    let mut relabeled = back.clone();
    relabeled.labels.class[0] = LICHEN;
    write_las(&again, &relabeled, &heritage).unwrap();
    let survey_view = read_las(&again, &survey).unwrap();
    let mut expected = vec![300; 10];
    expected[0] = UNLABELED; // lichen (64) is not a survey class
    assert_eq!(survey_view.labels.class, expected);
}

#[test]
fn unknown_class_and_overlap_code_are_refused() {
    let (_, mut cloud) = sample_cloud(5);
    let mut labels = LabelSet::heritage_default();
    cloud.labels.class[3] = 999;
    let err = write_las(&temp("bad.las"), &cloud, &labels).unwrap_err();
    assert!(err.reason.contains("999"), "{err}");
    cloud.labels.class[3] = LICHEN;
    labels.classes[2].asprs_code = 12;
    let err = write_las(&temp("bad.las"), &cloud, &labels).unwrap_err();
    assert!(err.reason.contains("12"), "{err}");
    assert!(!temp("bad.las").exists());
}

#[test]
fn wrong_signature_is_reported_at_byte_zero() {
    let path = temp("not-las.las");
    let mut bytes = b"PLY\nformat binary_little_endian 1.0\n".to_vec();
    bytes.resize(400, 0);
    std::fs::write(&path, bytes).unwrap();
    let err = read_las(&path, &LabelSet::heritage_default()).unwrap_err();
    assert_eq!(err.location, Location::Byte(0));
    assert!(err.reason.contains("LASF"), "{err}");
    assert_eq!(err.path, path);
}

#[test]
fn truncated_files_and_unknown_versions_are_errors() {
    let (_, cloud) = sample_cloud(20);
    let good = temp("whole.las");
    write_las(&good, &cloud, &LabelSet::heritage_default()).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let labels = LabelSet::heritage_default();

    let short_header = temp("short-header.las");
    std::fs::write(&short_header, &bytes[..200]).unwrap();
    let err = read_las(&short_header, &labels).unwrap_err();
    assert_eq!(err.location, Location::Byte(200));
    assert!(err.reason.contains("header"), "{err}");

    let short_points = temp("short-points.las");
    let cut = bytes.len() - 30;
    std::fs::write(&short_points, &bytes[..cut]).unwrap();
    let err = read_las(&short_points, &labels).unwrap_err();
    assert_eq!(err.location, Location::Byte(cut as u64));
    assert!(err.reason.contains("20 records"), "{err}");

    let future = temp("future.las");
    let mut patched = bytes.clone();
    patched[25] = 5;
    std::fs::write(&future, patched).unwrap();
    let err = read_las(&future, &labels).unwrap_err();
    assert_eq!(err.location, Location::Byte(24));
    assert!(err.reason.contains("1.5"), "{err}");
}

#[test]
fn truncated_laz_is_an_error_not_a_panic() {
    let (_, cloud) = sample_cloud(2000);
    let good = temp("whole.laz");
    write_las(&good, &cloud, &LabelSet::heritage_default()).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let cut = temp("cut.laz");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let err = read_las(&cut, &LabelSet::heritage_default()).unwrap_err();
    assert!(err.reason.contains("truncated or corrupt"), "{err}");
}

/// A LAZ header promising a trillion points in a few kilobytes is refused at the count's
/// byte before anything is allocated for them.
#[test]
fn an_impossible_laz_point_count_is_refused_before_allocating() {
    let (_, cloud) = sample_cloud(2000);
    let good = temp("count.laz");
    write_las(&good, &cloud, &LabelSet::heritage_default()).unwrap();
    let mut bytes = std::fs::read(&good).unwrap();
    // LAS 1.4: the legacy count at 107 is 0 for point format 6+, the 64-bit one at 247.
    bytes[107..111].copy_from_slice(&0u32.to_le_bytes());
    bytes[247..255].copy_from_slice(&1_000_000_000_000u64.to_le_bytes());
    let bad = temp("count-bad.laz");
    std::fs::write(&bad, &bytes).unwrap();
    let err = read_las(&bad, &LabelSet::heritage_default()).unwrap_err();
    assert!(err.reason.contains("1000000000000 points"), "{err}");
    assert!(err.to_string().contains("247"), "{err}");
    assert!(read_las(&good, &LabelSet::heritage_default()).is_ok());
}

#[test]
fn eight_bit_colours_in_sixteen_bit_fields_are_detected() {
    let (world, mut cloud) = sample_cloud(3);
    cloud.colors = Some(vec![[10, 20, 30], [255, 0, 1], [0, 0, 0]]);
    let path = temp("colours.las");
    write_las(&path, &cloud, &LabelSet::heritage_default()).unwrap();
    // Rewrite the 16-bit colours as raw 8-bit values, as some writers do.
    let mut bytes = std::fs::read(&path).unwrap();
    let start = u32::from_le_bytes(bytes[96..100].try_into().unwrap()) as usize;
    let rec = u16::from_le_bytes([bytes[105], bytes[106]]) as usize;
    for (i, c) in [[10u16, 20, 30], [255, 0, 1], [0, 0, 0]].iter().enumerate() {
        for (k, v) in c.iter().enumerate() {
            let at = start + rec * i + 30 + 2 * k;
            bytes[at..at + 2].copy_from_slice(&v.to_le_bytes());
        }
    }
    std::fs::write(&path, bytes).unwrap();
    let back = read_las(&path, &LabelSet::heritage_default()).unwrap();
    assert_eq!(back.colors, cloud.colors);
    assert_eq!(back.len(), world.len());
}

#[test]
fn reads_a_las_1_2_file_written_by_laspy() {
    // Written by scripts/make_las_fixture.py (laspy 2.7): format 3, scale 0.01, offsets
    // (500000, 4400000, 0), codes 2 6 3 1, 16-bit colours, a u32 `instance` extra dimension.
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/laspy-1.2-format3.las");
    let cloud = read_las(&path, &LabelSet::heritage_default()).unwrap();
    let world = [
        [500001.25, 4400001.11, 100.01],
        [500002.50, 4400002.22, 100.02],
        [500003.75, 4400003.33, 100.03],
        [500010.00, 4400004.44, 100.04],
    ];
    for (i, p) in world.iter().enumerate() {
        let q = cloud.world_position(i);
        for a in 0..3 {
            assert!((q[a] - p[a]).abs() < 1e-5, "point {i} axis {a}: {}", q[a]);
        }
    }
    // Bounding-box centre (500005.625, 4400002.775, 100.025) rounded to metres.
    assert_eq!(
        cloud.origin,
        nalgebra::Vector3::new(500006.0, 4400003.0, 100.0)
    );
    assert_eq!(
        cloud.labels.class,
        [UNLABELED, STONE, VEGETATION, UNLABELED]
    );
    assert_eq!(cloud.labels.instance, [0, 0, 0, 123_456]);
    // 16-bit → 8-bit as round(v / 257): 32896 = 128 × 257, 771 = 3 × 257.
    assert_eq!(
        cloud.colors,
        Some(vec![[255, 0, 0], [0, 255, 0], [128, 128, 128], [1, 2, 3]])
    );
    let extras: Vec<_> = cloud
        .extras
        .iter()
        .map(|e| (e.name.as_str(), &e.values))
        .collect();
    assert_eq!(
        extras,
        [
            ("classification", &ScalarArray::U8(vec![2, 6, 3, 1])),
            ("intensity", &ScalarArray::U16(vec![10, 20, 30, 40])),
        ]
    );
}

/// LAS and LAZ read in batches give the one-batch cloud, the progress rising after every
/// batch to 1.
#[test]
fn batches_give_the_same_cloud_with_rising_progress() {
    let (_, cloud) = sample_cloud(300);
    let labels = LabelSet::heritage_default();
    for name in ["batches.las", "batches.laz"] {
        let path = temp(name);
        write_las(&path, &cloud, &labels).unwrap();
        let whole = read::read_in_batches(&path, &labels, 1 << 20, &mut |_| {}).unwrap();
        let mut heard = Vec::new();
        let batched = read::read_in_batches(&path, &labels, 7, &mut |f| heard.push(f)).unwrap();
        assert_eq!(batched, whole, "{name}");
        assert_eq!(heard.len(), 300usize.div_ceil(7), "{name}");
        assert!(heard.windows(2).all(|w| w[0] < w[1]), "{name}: {heard:?}");
        assert_eq!(heard.last(), Some(&1.0), "{name}");
    }
}

/// The preview sample is every stride-th point of the file, whatever the batches, with
/// its colours: what the app draws while a large LAZ is still being decompressed.
#[test]
fn batches_hand_over_every_stride_th_point_for_a_preview() {
    let (_, cloud) = sample_cloud(300);
    let labels = LabelSet::heritage_default();
    for name in ["preview.las", "preview.laz"] {
        let path = temp(name);
        write_las(&path, &cloud, &labels).unwrap();
        let read = read_las(&path, &labels).unwrap();
        let mut heard = Heard {
            budget: 40,
            ..Heard::default()
        };
        read::read_in_batches(&path, &labels, 7, &mut heard).unwrap();
        let stride = 300usize.div_ceil(40);
        let expected: Vec<usize> = (0..300).step_by(stride).collect();
        assert_eq!(heard.world.len(), expected.len(), "{name}");
        for (p, &i) in heard.world.iter().zip(&expected) {
            let gap = (nalgebra::Vector3::from(*p) - read.world_position(i)).amax();
            assert!(gap < 1e-4, "{name} point {i}: {p:?}");
        }
        let colors = heard.colors.expect("the file has colours");
        let truth = read.colors.as_ref().unwrap();
        assert!(
            expected.iter().zip(&colors).all(|(&i, c)| *c == truth[i]),
            "{name}"
        );
    }
}
