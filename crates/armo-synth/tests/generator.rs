//! The generator's promises, checked for every category over many seeds.

use std::collections::BTreeSet;

use armo_geom::VoxelGrid;
use armo_synth::{Category, RigDensity, SampleStream, Style, StyleMix, StyleWeights, SynthConfig, generate};

const SEEDS: u64 = 12;

#[test]
fn every_category_makes_valid_single_rooted_rigs_with_joints_inside() {
    let config = SynthConfig::dense_smooth();
    for category in Category::ALL {
        let (mut inside, mut total) = (0usize, 0usize);
        let mut joint_counts = BTreeSet::new();
        let mut kinds = BTreeSet::new();
        for seed in 0..SEEDS {
            let sample = generate(category, seed, &config);
            let model = &sample.model;
            model.validate().unwrap_or_else(|e| panic!("{}: {e}", sample.id));
            let rig = model.rig.as_ref().unwrap();
            assert_eq!(rig.skeleton.roots().len(), 1, "{}", sample.id);
            assert_eq!(rig.skin.unweighted_count(), 0, "{}", sample.id);
            assert!(rig.skin.max_influences() <= 4);
            let n = rig.skeleton.len();
            assert!((2..=100).contains(&n), "{}: {n} joints", sample.id);
            let t = model.mesh.triangles.len();
            assert!((500..=50_000).contains(&t), "{}: {t} triangles", sample.id);
            joint_counts.insert(n);
            kinds.insert(sample.kind);
            // Inside: the joint's voxel (64 along the longest side) or a neighbour is solid.
            let grid = VoxelGrid::solid(&model.mesh, 64);
            for &p in &rig.skeleton.positions {
                total += 1;
                let [x, y, z] = grid.voxel_of(p);
                let near = (-1i64..=1).any(|dz| {
                    (-1i64..=1).any(|dy| {
                        (-1i64..=1).any(|dx| {
                            let c = [x as i64 + dx, y as i64 + dy, z as i64 + dz];
                            (0..3).all(|a| c[a] >= 0 && (c[a] as usize) < grid.dims[a])
                                && grid.is_solid(grid.index(c.map(|v| v as usize)))
                        })
                    })
                });
                inside += near as usize;
            }
        }
        let share = inside as f64 / total as f64;
        assert!(share >= 0.95, "{}: only {:.1}% of joints inside", category.as_str(), 100.0 * share);
        assert!(joint_counts.len() >= 3, "{}: joint counts {joint_counts:?} do not vary", category.as_str());
        // Categories with several builders must show more than one of them.
        if matches!(category, Category::Animal | Category::Marine | Category::Plant | Category::Other) {
            assert!(kinds.len() >= 2, "{}: only {kinds:?}", category.as_str());
        }
    }
}

#[test]
fn joint_counts_span_the_range_and_kinds_vary() {
    let config = SynthConfig::dense_smooth();
    let samples: Vec<_> = SampleStream::new(Category::ALL.to_vec(), 0, config).take(160).collect();
    let counts: Vec<usize> = samples.iter().map(|s| s.model.skeleton().unwrap().len()).collect();
    assert!(*counts.iter().min().unwrap() <= 12, "{counts:?}");
    assert!(*counts.iter().max().unwrap() >= 60, "{counts:?}");
    let kinds: BTreeSet<&str> = samples.iter().map(|s| s.kind).collect();
    assert!(kinds.len() >= 15, "{kinds:?}");
    // The stream is class-balanced.
    for c in Category::ALL {
        assert_eq!(samples.iter().filter(|s| s.category == c).count(), 20);
    }
}

#[test]
fn same_seed_same_sample() {
    let config = SynthConfig::default();
    for category in Category::ALL {
        let (a, b) = (generate(category, 7, &config), generate(category, 7, &config));
        assert_eq!(a.model, b.model, "{}", category.as_str());
        assert_ne!(a.model, generate(category, 8, &config).model);
    }
}

#[test]
fn exported_samples_pass_gltf_validator() {
    let dir = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for (k, category) in Category::ALL.into_iter().enumerate() {
        for (seed, style) in [(0, Style::Smooth), (1, Style::Lowpoly), (2, Style::Faceted), (3, Style::Mix)] {
            let config = SynthConfig { style, ..SynthConfig::default() };
            let sample = generate(category, seed + 100 * k as u64, &config);
            let path = dir.path().join(format!("{}_{}.glb", sample.id, style.as_str()));
            armo_io::write_model(&sample.model, &path).unwrap();
            files.push(path);
        }
    }
    for report in armo_testkit::check_glbs_with_js(&files) {
        assert_eq!(report["errors"], 0, "{report}");
        assert_eq!(report["skinnedMeshes"], 1, "{report}");
    }
}

#[test]
fn lowpoly_style_is_box_built_rigid_and_deterministic_in_every_category() {
    let config = SynthConfig { style: Style::Lowpoly, rigs: RigDensity::Dense, ..SynthConfig::default() };
    for category in Category::ALL {
        let mut triangles = Vec::new();
        for seed in 0..SEEDS {
            let sample = generate(category, seed, &config);
            let model = &sample.model;
            model.validate().unwrap_or_else(|e| panic!("{}: {e}", sample.id));
            assert_eq!(sample.style, Style::Lowpoly);
            let rig = model.rig.as_ref().unwrap();
            // The same skeleton as the smooth sample of this seed: style is drawn after the builder.
            let smooth = armo_synth::generate_skeleton(category, seed, &config).skeleton;
            assert_eq!(rig.skeleton, smooth, "{}", sample.id);
            // Rigid: one joint per vertex, weight 1.
            assert!(rig.skin.influences.iter().all(|l| l.len() == 1 && l[0].weight == 1.0), "{}", sample.id);
            // Flat shading: split vertices, none shared between triangles of different planes.
            let normals = model.mesh.normals.as_ref().expect("face normals");
            assert_eq!(normals.len(), model.mesh.vertex_count());
            assert_eq!(model.mesh.vertex_count() % 4, 0, "{}: whole faces", sample.id);
            triangles.push(model.mesh.triangles.len());
            let again = generate(category, seed, &config);
            assert_eq!(again.model.mesh.positions, model.mesh.positions, "{}: deterministic", sample.id);
        }
        triangles.sort();
        let median = triangles[triangles.len() / 2];
        assert!((8..=1500).contains(&median), "{}: median {median} triangles", category.as_str());
    }
}

#[test]
fn mix_style_gives_every_style_and_its_weights_are_obeyed() {
    let config = SynthConfig::default();
    let styles: BTreeSet<&str> =
        SampleStream::new(Category::ALL.to_vec(), 0, config).take(48).map(|s| s.style.as_str()).collect();
    assert_eq!(styles, BTreeSet::from(["faceted", "lowpoly", "smooth"]));
    let only_faceted = StyleWeights { smooth: 0.0, lowpoly: 0.0, faceted: 1.0 };
    let config = SynthConfig { mix: StyleMix::Same(only_faceted), ..SynthConfig::default() };
    assert!(SampleStream::new(Category::ALL.to_vec(), 0, config).take(16).all(|s| s.style == Style::Faceted));
}

#[test]
fn faceted_style_is_flat_mid_poly_and_keeps_the_smooth_weights_in_every_category() {
    let config = SynthConfig { style: Style::Faceted, ..SynthConfig::default() };
    for category in Category::ALL {
        let mut blended = 0;
        for seed in 0..4 {
            let sample = generate(category, seed, &config);
            let model = &sample.model;
            model.validate().unwrap_or_else(|e| panic!("{}: {e}", sample.id));
            assert_eq!(sample.style, Style::Faceted);
            let t = model.mesh.triangles.len();
            assert!((100..=3000).contains(&t), "{}: {t} triangles", sample.id);
            // Flat: three vertices of its own per triangle.
            assert_eq!(model.mesh.vertex_count(), 3 * t, "{}", sample.id);
            let rig = model.rig.as_ref().unwrap();
            assert_eq!(rig.skin.unweighted_count(), 0, "{}", sample.id);
            blended += rig.skin.influences.iter().any(|l| l.len() > 1) as usize;
            assert_eq!(generate(category, seed, &config).model, *model, "{}: deterministic", sample.id);
        }
        // Blended weights survive (a sample thinned to one weighted joint is rigid).
        assert!(blended >= 2, "{}: {blended} of 4 samples blend joints", category.as_str());
    }
}

/// Medians of a category's counts.
fn median(mut values: Vec<usize>) -> usize {
    values.sort_unstable();
    values[values.len() / 2]
}

#[test]
fn the_default_data_is_within_a_factor_of_two_of_the_real_models_medians_in_every_category() {
    let manifest = armo_testkit::shared_manifest();
    let config = SynthConfig::default();
    for category in Category::ALL {
        let real: Vec<_> = manifest.entries.iter().filter(|e| e.category == category.as_str()).collect();
        let real_joints = median(real.iter().map(|e| e.joints).collect()) as f64;
        let real_triangles = median(real.iter().map(|e| e.triangles).collect()) as f64;
        let samples: Vec<_> = (0..48).map(|seed| generate(category, seed, &config)).collect();
        for s in &samples {
            s.model.validate().unwrap_or_else(|e| panic!("{}: {e}", s.id));
            let rig = s.model.rig.as_ref().unwrap();
            assert_eq!(rig.skeleton.roots().len(), 1, "{}", s.id);
            assert_eq!(rig.skin.unweighted_count(), 0, "{}", s.id);
        }
        let joints = median(samples.iter().map(|s| s.model.skeleton().unwrap().len()).collect()) as f64;
        let triangles = median(samples.iter().map(|s| s.model.mesh.triangles.len()).collect()) as f64;
        let name = category.as_str();
        assert!(
            (0.5..=2.0).contains(&(joints / real_joints)),
            "{name}: {joints} joints vs real {real_joints}"
        );
        assert!(
            (0.5..=2.0).contains(&(triangles / real_triangles)),
            "{name}: {triangles} triangles vs real {real_triangles}"
        );
    }
}

#[test]
fn sparse_rigs_are_thinner_than_dense_and_symmetric_creatures_stay_symmetric() {
    let dense = SynthConfig::dense_smooth();
    let sparse = SynthConfig { rigs: RigDensity::Sparse, ..dense.clone() };
    let count = |config: &SynthConfig| -> usize {
        (0..24).map(|seed| armo_synth::generate_skeleton(Category::Animal, seed, config).skeleton.len()).sum()
    };
    assert!(count(&sparse) * 2 < count(&dense), "sparse {} vs dense {}", count(&sparse), count(&dense));
    // Quadrupeds and birds are built mirror-symmetric, their sides named "-1" and "1" (ear-1,
    // ear1); thinning drops mirrored joints in pairs.
    let mut helpers = 0;
    for category in [Category::Animal, Category::Bird] {
        for seed in 0..32 {
            let s = armo_synth::generate_skeleton(category, seed, &sparse).skeleton;
            helpers += s.names.iter().filter(|n| *n == "master" || *n == "ik_target").count();
            for name in s.names.iter().filter(|n| n.contains("-1")) {
                let other = name.replacen("-1", "1", 1);
                assert!(
                    s.names.contains(&other),
                    "{}/{seed}: {name} without {other}: {:?}",
                    category.as_str(),
                    s.names
                );
            }
        }
    }
    assert!((1..=20).contains(&helpers), "{helpers} helper joints in 64 rigs");
}

#[test]
fn the_default_data_passes_the_dataset_builders_filters() {
    // The builder drops rigs with zero-length bones or a single joint that moves vertices
    // (`armo dataset build`); the data armo trains on must not need that. 64 samples per
    // category over every style.
    let config = SynthConfig::default();
    let filters = armo_dataset::build::Filters::default();
    for category in Category::ALL {
        for seed in 0..64 {
            let sample = generate(category, seed, &config);
            let mut outcome = armo_dataset::build::Outcome::new("", &sample.id);
            if let Err((code, detail)) = armo_dataset::build::check(&sample.model, &filters, &mut outcome) {
                panic!("{} ({}): {code}: {detail}", sample.id, sample.kind);
            }
        }
    }
}
