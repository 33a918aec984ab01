//! The whole pipeline's `.dae` for every dev mesh of `../shared/data` (and the fixtures)
//! through `../shared/collada/check-dae`: the official XSD, check-dae's consistency checks
//! and the real importers (Assimp, pycollada, three.js, OpenCOLLADA, OpenSceneGraph for
//! 1.4.1, Blender when installed).
//!
//! Which importers must be present is check-dae's `CHECK_DAE_REQUIRE` (set by `.ci/run`):
//! a required client that is missing fails the run. Without check-dae the test fails when
//! `MESHRIG_REQUIRE_DATA=1` or `CHECK_DAE_REQUIRE` is set, and is skipped otherwise.

mod common;

use std::path::PathBuf;
use std::process::Command;

use collada_write::{Options, Version};

#[test]
fn every_dev_mesh_loads_skinned_in_every_importer() {
    let Some(check) =
        test_data::checker("CHECK_DAE", "../shared/collada/check-dae", "CHECK_DAE_REQUIRE")
    else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("collada-importers-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut meshes = test_data::dev_meshes();
    for f in ["bob_small.ply", "spot_control_mesh.obj", "hand_lowres.obj"] {
        meshes.push(test_data::fixture(f));
    }
    let variants = [
        ("15", Options::default()),
        ("15anim", Options { demo: Some(rig_geom::clip::Demo::Bend), ..Default::default() }),
        (
            "141anim",
            Options {
                version: Version::V1_4_1,
                demo: Some(rig_geom::clip::Demo::Bend),
                ..Default::default()
            },
        ),
        ("15walk", Options { demo: Some(rig_geom::clip::Demo::Walk), ..Default::default() }),
    ];
    let mut files: Vec<Vec<PathBuf>> = vec![Vec::new(); variants.len()];
    for path in &meshes {
        let stem = path.file_stem().unwrap().to_string_lossy().to_string();
        let rig = common::rig_of(path);
        let biped =
            rig.skeleton.report.body.as_ref().is_some_and(|b| b.kind == rig_ir::BodyKind::Biped);
        for (v, (tag, options)) in variants.iter().enumerate() {
            if *tag == "15walk" && !biped {
                continue;
            }
            let out = dir.join(format!("{stem}.{tag}.dae"));
            std::fs::write(&out, common::dae_of(&rig, options)).unwrap();
            files[v].push(out);
        }
    }
    // One check-dae per variant, in parallel; OpenSceneGraph is required for 1.4.1 when
    // the CI requires clients at all.
    let ci = std::env::var_os("CHECK_DAE_REQUIRE").is_some();
    let children: Vec<_> = variants
        .iter()
        .zip(&files)
        .map(|((tag, options), files)| {
            let mut cmd = Command::new("python3");
            cmd.arg(&check);
            if options.version == Version::V1_4_1 && ci {
                cmd.args(["--require", "osg"]);
            }
            let child = cmd
                .args(files)
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .expect("cannot run python3 check-dae");
            (tag, files.len(), child)
        })
        .collect();
    let mut failed = Vec::new();
    for (tag, count, child) in children {
        let o = child.wait_with_output().unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        let passed = out.matches("=> PASS").count();
        eprintln!("{tag}: {passed} of {count} files pass (exit {:?})", o.status.code());
        if !o.status.success() || count == 0 {
            failed.push(format!("{tag}:\n{out}\n{}", String::from_utf8_lossy(&o.stderr)));
        }
    }
    assert!(failed.is_empty(), "check-dae failed:\n{}", failed.join("\n"));
    std::fs::remove_dir_all(&dir).unwrap();
}
