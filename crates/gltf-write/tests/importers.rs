//! The whole pipeline's `.glb` for every dev mesh of `../shared/data` (and the fixtures),
//! static, with the demo bend and (bipeds) the walk clip, through `../shared/gltf/check-gltf`: the Khronos
//! glTF-Validator, check-gltf's structural checks (IBMs against the default pose, weight
//! sums, pygltflib), three.js's GLTFLoader with posing, Assimp, Blender 3.4 and Blender 5
//! (bpy) when installed.
//!
//! Which clients must be present is check-gltf's `CHECK_GLTF_REQUIRE` (set by `.ci/run`):
//! a required client that is missing fails the run. Without check-gltf the test fails when
//! `MESHRIG_REQUIRE_DATA=1` or `CHECK_GLTF_REQUIRE` is set, and is skipped otherwise.

mod common;

use std::path::PathBuf;
use std::process::Command;

use gltf_write::Options;

#[test]
fn every_dev_mesh_loads_skinned_in_every_gltf_importer() {
    let Some(check) =
        test_data::checker("CHECK_GLTF", "../shared/gltf/check-gltf", "CHECK_GLTF_REQUIRE")
    else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("gltf-importers-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut meshes = test_data::dev_meshes();
    for f in ["bob_small.ply", "spot_control_mesh.obj", "hand_lowres.obj"] {
        meshes.push(test_data::fixture(f));
    }
    let variants = [
        ("static", Options::default()),
        ("anim", Options { demo: Some(rig_geom::clip::Demo::Bend), ..Default::default() }),
        ("walk", Options { demo: Some(rig_geom::clip::Demo::Walk), ..Default::default() }),
    ];
    let mut files: Vec<Vec<PathBuf>> = vec![Vec::new(); variants.len()];
    for path in &meshes {
        let stem = path.file_stem().unwrap().to_string_lossy().to_string();
        let rig = common::rig_of(path);
        let biped =
            rig.skeleton.report.body.as_ref().is_some_and(|b| b.kind == rig_ir::BodyKind::Biped);
        for (v, (tag, options)) in variants.iter().enumerate() {
            if *tag == "walk" && !biped {
                continue;
            }
            let out = dir.join(format!("{stem}.{tag}.glb"));
            std::fs::write(&out, common::glb_of(&rig, options)).unwrap();
            files[v].push(out);
        }
    }
    // One check-gltf per variant, in parallel.
    let children: Vec<_> = variants
        .iter()
        .zip(&files)
        .map(|((tag, _), files)| {
            let count = files.len();
            let child = Command::new("python3")
                .arg(&check)
                .args(files)
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .expect("cannot run python3 check-gltf");
            (tag, count, child)
        })
        .collect();
    let mut failed = Vec::new();
    for (tag, count, child) in children {
        let o = child.wait_with_output().unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        let passed = out.matches("=> PASS").count();
        eprintln!("{tag}: {passed} of {count} files pass (exit {:?})", o.status.code());
        if !o.status.success() || passed != count || count == 0 {
            failed.push(format!("{tag}:\n{out}\n{}", String::from_utf8_lossy(&o.stderr)));
        }
    }
    assert!(failed.is_empty(), "check-gltf failed:\n{}", failed.join("\n"));
    std::fs::remove_dir_all(&dir).unwrap();
}
