//! The generator's promises, checked for every category over many seeds.

use std::collections::BTreeSet;

use armo_geom::VoxelGrid;
use armo_synth::{Category, SampleStream, Style, SynthConfig, generate};

const SEEDS: u64 = 12;

#[test]
fn every_category_makes_valid_single_rooted_rigs_with_joints_inside() {
    let config = SynthConfig::default();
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
    let config = SynthConfig::default();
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
        for (seed, style) in [(0, Style::Smooth), (1, Style::Smooth), (2, Style::Lowpoly)] {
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
    let config = SynthConfig { style: Style::Lowpoly, ..SynthConfig::default() };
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
fn mix_style_gives_both_styles() {
    let config = SynthConfig { style: Style::Mix, ..SynthConfig::default() };
    let styles: BTreeSet<&str> =
        SampleStream::new(Category::ALL.to_vec(), 0, config).take(24).map(|s| s.style.as_str()).collect();
    assert_eq!(styles.len(), 2, "{styles:?}");
}
