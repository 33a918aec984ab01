//! `cargo xtask bench`: criterion benches, then a size series over real meshes: each
//! stage binary's wall time and peak memory (the stage's own `VmHWM` report).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use crate::{build_release, existing_stages, root, run_ok};

pub fn run(quick: bool) -> Result<(), String> {
    if !quick {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        run_ok(
            Command::new(cargo).current_dir(root()).args(["bench", "-p", "benches"]),
            "cargo bench",
        )?;
    }
    let stages = existing_stages();
    let mut packages = stages.clone();
    packages.push("gltf-write");
    let bin = build_release(&packages)?;
    let data = std::env::var_os("MESHRIG_DATA")
        .map_or_else(|| root().join("../shared/data"), PathBuf::from);
    let mut meshes: Vec<PathBuf> = ["bob_small.ply", "spot_triangulated.obj", "cat_lowres.obj"]
        .iter()
        .map(|m| root().join("fixtures").join(m))
        .collect();
    // wuson (51 parts) times the watertight proxy; the others are clean.
    for m in ["wuson.obj", "armadillo_29k.obj", "koala_100k.obj", "koala_1600k_subdiv.ply.gz"] {
        let p = data.join("meshes").join(m);
        if p.is_file() {
            meshes.push(p);
        } else {
            eprintln!("xtask: {} not found, left out of the series", p.display());
        }
    }
    let tmp = std::env::temp_dir().join(format!("meshrig-bench-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).map_err(|e| e.to_string())?;
    println!("| mesh | stage | wall s | peak MiB | output MiB |");
    println!("|---|---|---:|---:|---:|");
    for mesh in &meshes {
        let mut input = mesh.clone();
        for stage in &stages {
            let out = tmp.join(format!("{stage}.bin"));
            let (secs, peak) = time_stage(&bin.join(stage), &input, &out)?;
            let size =
                std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0) as f64 / (1 << 20) as f64;
            let name = mesh.file_name().unwrap().to_string_lossy();
            let peak = peak.map_or_else(|| "?".to_string(), |p| format!("{p:.0}"));
            println!("| {name} | {stage} | {secs:.2} | {peak} | {size:.1} |");
            if *stage == "skinweights" {
                // The other writer, on the same rig.
                let glb = tmp.join("gltf-write.glb");
                let (secs, peak) = time_stage(&bin.join("gltf-write"), &out, &glb)?;
                let size =
                    std::fs::metadata(&glb).map(|m| m.len()).unwrap_or(0) as f64 / (1 << 20) as f64;
                let peak = peak.map_or_else(|| "?".to_string(), |p| format!("{p:.0}"));
                println!("| {name} | gltf-write | {secs:.2} | {peak} | {size:.1} |");
            }
            input = out;
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    Ok(())
}

/// Runs one stage; returns wall seconds and the peak memory it reported.
fn time_stage(bin: &Path, input: &Path, out: &Path) -> Result<(f64, Option<f64>), String> {
    let start = Instant::now();
    let o = Command::new(bin).arg(input).arg("-o").arg(out).output().map_err(|e| e.to_string())?;
    let secs = start.elapsed().as_secs_f64();
    let err = String::from_utf8_lossy(&o.stderr);
    if !o.status.success() {
        return Err(format!("{} failed on {}: {err}", bin.display(), input.display()));
    }
    let peak = err
        .lines()
        .rev()
        .find_map(|l| l.split("peak memory ").nth(1))
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok());
    Ok((secs, peak))
}
