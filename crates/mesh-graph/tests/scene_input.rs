//! glTF / GLB and COLLADA input: the dev rigs' own files read with their bind OBJs'
//! counts, and hostile files refused with one line naming the file, exit 1, no output,
//! and no file opened outside the input's folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tmpdir(name: &str) -> PathBuf {
    test_data::scratch_dir("mesh-graph-scene", name)
}

fn run(input: &Path, out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mesh-graph"))
        .arg(input)
        .arg("-o")
        .arg(out)
        .arg("--report-json")
        .arg(out.with_extension("json"))
        .output()
        .unwrap()
}

fn b64(bytes: &[u8]) -> String {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in bytes.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// A one-triangle glTF (positions + u16 indices in one buffer), `edit` applied to its JSON.
fn triangle(edit: impl FnOnce(&mut serde_json::Value)) -> Vec<u8> {
    let mut bin = Vec::new();
    for x in [0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        bin.extend_from_slice(&x.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    let mut doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}", b64(&bin))}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 6}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ]
    });
    edit(&mut doc);
    serde_json::to_vec(&doc).unwrap()
}

fn assert_rejected(dir: &Path, name: &str, content: &[u8], needle: &str) {
    let input = dir.join(name);
    std::fs::write(&input, content).unwrap();
    let out = dir.join("out.graph");
    let o = run(&input, &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{name}: {err}");
    assert_eq!(err.lines().count(), 1, "{name}: {err}");
    assert!(err.contains(name) && err.contains(needle), "{name}: expected `{needle}`: {err}");
    assert!(!out.exists() && !out.with_extension("json").exists(), "{name}: output left");
    std::fs::remove_file(&input).unwrap();
}

fn vertex_lines(obj: &Path) -> Vec<[f64; 3]> {
    std::fs::read_to_string(obj)
        .unwrap()
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// The rigged dev models' own glTF and COLLADA files give the positions and faces of the
/// OBJs they were converted to, in the same order (left.glb, riggedSimple.dae: the same
/// triangles too).
#[test]
fn rigged_gltf_sources_read_as_their_bind_objs() {
    let Some(data) = test_data::shared_data() else {
        assert!(std::env::var("MESHRIG_REQUIRE_DATA").as_deref() != Ok("1"));
        return;
    };
    for (gltf, obj) in [
        ("rigged/webxr_hand_left/left.glb", "rigged/webxr_hand_left/webxr_hand_left_bind.obj"),
        ("rigged/simpleskin/SimpleSkin.gltf", "rigged/simpleskin/simpleskin_bind.obj"),
        ("rigged/riggedsimple/riggedSimple.dae", "rigged/riggedsimple/riggedsimple_bind.obj"),
    ] {
        let mesh = mesh_io::load_path(&data.join(gltf), None).unwrap();
        let obj_path = data.join(obj);
        let obj_path = if obj_path.is_file() {
            obj_path
        } else {
            test_data::fixture("webxr_hand_left_bind.obj")
        };
        let want = mesh_io::load_path(&obj_path, None).unwrap();
        assert_eq!(mesh.format, if gltf.ends_with(".dae") { "dae" } else { "gltf" });
        // glTF is y-up metres; riggedSimple.dae says Z_UP, 1 m.
        assert_eq!(mesh.up_axis, Some(if gltf.ends_with(".dae") { 2 } else { 1 }), "{gltf}");
        assert_eq!(mesh.meters_per_unit, Some(1.0), "{gltf}");
        assert_eq!(mesh.positions.len(), want.positions.len(), "{gltf}");
        assert_eq!(mesh.triangles.len(), want.triangles.len(), "{gltf}");
        let scale = rig_geom_diag(&want.positions);
        let raw = vertex_lines(&obj_path);
        for (k, (a, b)) in mesh.positions.iter().zip(&raw).enumerate() {
            let d = (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt();
            assert!(d <= 1e-5 * scale, "{gltf}: position {k} is {a:?}, the OBJ has {b:?}");
        }
        // SimpleSkin's OBJ splits its quads along the other diagonal.
        if !gltf.ends_with("SimpleSkin.gltf") {
            assert_eq!(mesh.triangles, face_lines(&obj_path), "{gltf}");
        }
    }
}

/// The `f` lines of an OBJ of triangles, 0-based, as written.
fn face_lines(obj: &Path) -> Vec<[u32; 3]> {
    std::fs::read_to_string(obj)
        .unwrap()
        .lines()
        .filter_map(|l| l.strip_prefix("f "))
        .map(|l| {
            let v: Vec<u32> = l
                .split_whitespace()
                .map(|c| c.split('/').next().unwrap().parse::<u32>().unwrap() - 1)
                .collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

fn rig_geom_diag(ps: &[[f64; 3]]) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in ps {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    (0..3).map(|i| (hi[i] - lo[i]).powi(2)).sum::<f64>().sqrt()
}

/// Node transforms are applied (a mirrored node keeps its triangles facing out) and
/// strips and fans become triangles.
#[test]
fn node_transforms_strips_and_fans() {
    let doc = triangle(|d| {
        d["nodes"] = serde_json::json!([
            {"children": [1], "translation": [10, 0, 0]},
            {"mesh": 0, "scale": [-1, 2, 1]}
        ]);
    });
    let m = mesh_io::load_bytes(&doc, "t", None, None).unwrap();
    assert_eq!(m.positions, [[10.0, 0.0, 0.0], [9.0, 0.0, 0.0], [10.0, 2.0, 0.0]]);
    assert_eq!(m.triangles, [[0, 2, 1]], "mirrored: winding flipped");
    for (mode, want) in [(5, vec![[0, 1, 2]]), (6, vec![[1, 2, 0]])] {
        let doc = triangle(|d| d["meshes"][0]["primitives"][0]["mode"] = mode.into());
        let m = mesh_io::load_bytes(&doc, "t", None, None).unwrap();
        assert_eq!(m.triangles, want, "mode {mode}");
    }
}

#[test]
fn hostile_gltf_files_are_refused_cleanly() {
    let d = tmpdir("hostile");
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "oob.gltf",
            triangle(|d| d["accessors"][0]["count"] = 4.into()),
            "4 elements from byte 0 run past buffer view 0",
        ),
        (
            "view.gltf",
            triangle(|d| d["bufferViews"][1]["byteLength"] = 600.into()),
            "runs past buffer 0",
        ),
        ("index.gltf", triangle(|d| d["accessors"][1]["count"] = 2.into()), ""),
        (
            "huge.gltf",
            triangle(|d| {
                d["accessors"][0] = serde_json::json!(
                    {"componentType": 5126, "count": 4_000_000_000u64, "type": "VEC3"});
            }),
            "claims 4000000000 elements without any bytes",
        ),
        (
            "parent.gltf",
            triangle(|d| d["nodes"] = serde_json::json!([{"children": [0], "mesh": 0}])),
            "node 0 is reached twice",
        ),
        (
            "dotdot.gltf",
            triangle(|d| d["buffers"][0]["uri"] = "../secret.bin".into()),
            "is not a plain file name beside the input",
        ),
        (
            "abs.gltf",
            triangle(|d| d["buffers"][0]["uri"] = "/etc/passwd".into()),
            "is not a plain file name beside the input",
        ),
        (
            "url.gltf",
            triangle(|d| d["buffers"][0]["uri"] = "http://example.com/x.bin".into()),
            "is not a plain file name beside the input",
        ),
        (
            "draco.gltf",
            triangle(|d| {
                d["extensionsRequired"] = serde_json::json!(["KHR_draco_mesh_compression"])
            }),
            "needs KHR_draco_mesh_compression",
        ),
        ("json.gltf", b"{\"asset\": {\"version\": \"2.0\"".to_vec(), "glTF: JSON"),
        (
            "lines.gltf",
            triangle(|d| d["meshes"][0]["primitives"][0]["mode"] = 1.into()),
            "only points or lines",
        ),
    ];
    // An index past the vertices: shrink the position accessor instead.
    let mut cases = cases;
    cases[2] = (
        "index.gltf",
        triangle(|d| {
            d["accessors"][0]["count"] = 2.into();
            d["accessors"][0]["max"] = serde_json::json!([1, 0, 0]);
        }),
        "index 2 past its 2 vertices",
    );
    for (name, content, needle) in &cases {
        assert_rejected(&d, name, content, needle);
    }
    // A symlink beside the input that leads out of its folder.
    let outside = tmpdir("outside");
    std::fs::write(outside.join("data.bin"), [0u8; 64]).unwrap();
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(outside.join("data.bin"), d.join("link.bin")).unwrap();
        let doc = triangle(|d| d["buffers"][0]["uri"] = "link.bin".into());
        assert_rejected(&d, "link.gltf", &doc, "leads outside the input's folder");
        std::fs::remove_file(d.join("link.bin")).unwrap();
    }
    // GLB: truncated, and a JSON chunk longer than the file.
    let glb = |json: &[u8], bin: &[u8]| {
        let mut j = json.to_vec();
        while j.len() % 4 != 0 {
            j.push(b' ');
        }
        let mut out = b"glTF".to_vec();
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&((12 + 8 + j.len() + 8 + bin.len()) as u32).to_le_bytes());
        out.extend_from_slice(&(j.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&j);
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(bin);
        out
    };
    let good = glb(&triangle(|_| {}), &[]);
    assert!(mesh_io::load_bytes(&good, "t", None, None).is_ok());
    assert_rejected(&d, "cut.glb", &good[..good.len() * 3 / 5], "GLB file is truncated");
    let mut long = good.clone();
    long[12..16].copy_from_slice(&100_000u32.to_le_bytes());
    assert_rejected(&d, "long.glb", &long, "claims 100000 bytes, past the end of the file");
    let mut v1 = good.clone();
    v1[4] = 1;
    assert_rejected(&d, "v1.glb", &v1, "GLB version 1");
    // An external buffer from standard input cannot be resolved.
    std::fs::write(d.join("tri.bin"), [0u8; 44]).unwrap();
    let doc = triangle(|d| d["buffers"][0]["uri"] = "tri.bin".into());
    let e = mesh_io::load_bytes(&doc, "t", None, None).unwrap_err().to_string();
    assert!(e.contains("only read beside an input file"), "{e}");
    // ... but beside a file it is.
    std::fs::write(d.join("tri.gltf"), &doc).unwrap();
    let m = mesh_io::load_path(&d.join("tri.gltf"), None).unwrap();
    assert_eq!(m.positions.len(), 3);
    std::fs::remove_dir_all(&d).unwrap();
    std::fs::remove_dir_all(&outside).unwrap();
}

/// A COLLADA document around `body` (inside `<library_geometries>`) and `scene`.
fn dae(body: &str, scene: &str) -> Vec<u8> {
    format!(
        r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2008/03/COLLADASchema" version="1.5.0">
<library_geometries>{body}</library_geometries>
<library_visual_scenes><visual_scene id="S">{scene}</visual_scene></library_visual_scenes>
<scene><instance_visual_scene url="#S"/></scene>
</COLLADA>"##
    )
    .into_bytes()
}

/// A quad as a polylist, positions `pos`, vcount `vcount`, indices `p`.
fn quad(pos: &str, count: usize, vcount: &str, p: &str) -> String {
    format!(
        r##"<geometry id="g"><mesh>
<source id="pos"><float_array id="pa" count="{n}">{pos}</float_array>
<technique_common><accessor source="#pa" count="{count}" stride="3"/></technique_common></source>
<vertices id="v"><input semantic="POSITION" source="#pos"/></vertices>
<polylist count="1"><input semantic="VERTEX" source="#v" offset="0"/><vcount>{vcount}</vcount><p>{p}</p></polylist>
</mesh></geometry>"##,
        n = pos.split_whitespace().count()
    )
}

const SQUARE: &str = "0 0 0 1 0 0 1 1 0 0 1 0";

#[test]
fn collada_node_transforms_and_polygons() {
    let node = r##"<node><translate>10 0 0</translate><rotate>0 0 1 90</rotate>
        <node><scale>-1 1 1</scale><instance_geometry url="#g"/></node></node>"##;
    let m =
        mesh_io::load_bytes(&dae(&quad(SQUARE, 4, "4", "0 1 2 3"), node), "q", None, None).unwrap();
    assert_eq!(m.format, "dae");
    assert_eq!(m.polygons.quads, 1);
    // x mirrored, then turned 90° about z, then moved by 10 along x.
    let want = [[10.0, 0.0, 0.0], [10.0, -1.0, 0.0], [9.0, -1.0, 0.0], [9.0, 0.0, 0.0]];
    for (a, b) in m.positions.iter().zip(&want) {
        assert!((0..3).all(|i| (a[i] - b[i]).abs() < 1e-12), "{a:?} vs {b:?}");
    }
    assert_eq!(m.triangles, [[3, 2, 1], [3, 1, 0]], "mirrored: winding reversed");
}

#[test]
fn hostile_collada_documents_are_refused_cleanly() {
    let d = tmpdir("hostile-dae");
    let ok =
        dae(&quad(SQUARE, 4, "4", "0 1 2 3"), r##"<node><instance_geometry url="#g"/></node>"##);
    assert!(mesh_io::load_bytes(&ok, "q", None, None).is_ok());
    let deep =
        format!("<COLLADA>{}{}</COLLADA>", "<node>".repeat(20_000), "</node>".repeat(20_000));
    let dtd = String::from_utf8(ok.clone())
        .unwrap()
        .replace("<COLLADA ", "<!DOCTYPE COLLADA [<!ENTITY a \"aaaaaaaaaa\">]>\n<COLLADA ");
    let inst = |url: &str| format!(r#"<node><instance_geometry url="{url}"/></node>"#);
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("deep.dae", deep.into_bytes(), "nested deeper than 256 levels"),
        ("dtd.dae", dtd.into_bytes(), "COLLADA: XML: "),
        (
            "index.dae",
            dae(&quad(SQUARE, 4, "4", "0 1 2 7"), &inst("#g")),
            "vertex index 7, but the source has 4",
        ),
        (
            "count.dae",
            dae(&quad(SQUARE, 9, "4", "0 1 2 3"), &inst("#g")),
            "accessor count 9 needs more than the 12 numbers present",
        ),
        (
            "vcount.dae",
            dae(&quad(SQUARE, 4, "5", "0 1 2 3"), &inst("#g")),
            "<vcount> adds up to 5, <p> holds 4 corners",
        ),
        (
            "missing.dae",
            dae(&quad(SQUARE, 4, "4", "0 1 2 3"), &inst("#nothing")),
            "geometry \"#nothing\" does not exist",
        ),
        (
            "external.dae",
            dae(&quad(SQUARE, 4, "4", "0 1 2 3"), &inst("other.dae#g")),
            "only references inside the document are read",
        ),
        (
            "nan.dae",
            dae(&quad("0 0 0 1 0 0 1 nan 0 0 1 0", 4, "4", "0 1 2 3"), &inst("#g")),
            "non-finite",
        ),
    ];
    for (name, content, needle) in &cases {
        assert_rejected(&d, name, content, needle);
    }
    // An <instance_node> that instances itself.
    let looped = String::from_utf8(dae(&quad(SQUARE, 4, "4", "0 1 2 3"), "")).unwrap().replace(
        "<library_visual_scenes>",
        r##"<library_nodes><node id="n"><instance_node url="#n"/></node></library_nodes><library_visual_scenes>"##,
    ).replace(r#"<visual_scene id="S">"#, r##"<visual_scene id="S"><node><instance_node url="#n"/></node>"##);
    assert_rejected(&d, "loop.dae", looped.as_bytes(), "an <instance_node> loop?");
    std::fs::remove_dir_all(&d).unwrap();
}

/// Whether CI said Blender must be there (it drives the glTF/COLLADA importer checks).
fn blender_required() -> bool {
    ["CHECK_GLTF_REQUIRE", "CHECK_DAE_REQUIRE"]
        .iter()
        .any(|v| std::env::var(v).is_ok_and(|s| s.split(',').any(|c| c.trim() == "blender")))
}

/// FBX files Blender 3.4 exports from two fixtures (binary FBX 7.4, in centimetres with
/// a 100× node scale, y up) read with the fixtures' counts, polygon shapes and points.
#[test]
fn fbx_files_exported_by_blender_read_as_their_meshes() {
    let blender = std::env::var_os("BLENDER").unwrap_or_else(|| "blender".into());
    let found = Command::new(&blender).arg("--version").output().is_ok_and(|o| o.status.success());
    if !found {
        assert!(!blender_required(), "Blender is required (CHECK_*_REQUIRE) but not found");
        eprintln!("blender not found: skipping");
        return;
    }
    let d = tmpdir("fbx");
    let script = d.join("to_fbx.py");
    std::fs::write(
        &script,
        r#"import bpy, sys
args = sys.argv[sys.argv.index("--") + 1:]
for src, dst in zip(args[::2], args[1::2]):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.obj(filepath=src)
    bpy.ops.export_scene.fbx(filepath=dst, axis_forward='-Z', axis_up='Y')
"#,
    )
    .unwrap();
    let meshes = ["spot_control_mesh.obj", "cat_lowres.obj"];
    let mut cmd = Command::new(&blender);
    cmd.args(["-b", "--factory-startup", "--python"]).arg(&script).arg("--");
    for m in meshes {
        cmd.arg(test_data::fixture(m)).arg(d.join(m).with_extension("fbx"));
    }
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "blender: {}", String::from_utf8_lossy(&o.stderr));
    for m in meshes {
        let fbx = d.join(m).with_extension("fbx");
        let mesh = mesh_io::load_path(&fbx, None).unwrap();
        let want = mesh_io::load_path(&test_data::fixture(m), None).unwrap();
        assert_eq!(mesh.format, "fbx");
        assert_eq!(mesh.triangles.len(), want.triangles.len(), "{m}");
        assert_eq!(mesh.positions.len(), want.positions.len(), "{m}");
        assert_eq!(mesh.polygons, want.polygons, "{m}");
        assert_eq!(mesh.uv_corners.is_empty(), want.uv_corners.is_empty(), "{m}");
        assert_eq!((mesh.up_axis, mesh.meters_per_unit), (Some(1), Some(0.01)), "{m}");
        // Blender renumbers the vertices: compare the sorted points, in metres.
        let sorted = |ps: Vec<[f64; 3]>| {
            let mut ps = ps;
            ps.sort_by(|a, b| {
                a.iter().zip(b).fold(std::cmp::Ordering::Equal, |o, (x, y)| o.then(x.total_cmp(y)))
            });
            ps
        };
        let got = sorted(mesh.positions.iter().map(|p| p.map(|x| 0.01 * x)).collect());
        let want_pts = sorted(want.positions.clone());
        let tol = 1e-5 * rig_geom_diag(&want.positions);
        let worst = got
            .iter()
            .zip(&want_pts)
            .map(|(a, b)| (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt())
            .fold(0.0, f64::max);
        assert!(worst <= tol, "{m}: points differ by up to {worst}");
        // And it rigs: the whole graph stage accepts it as one piece.
        let g = mesh_graph::run(mesh, &Default::default()).unwrap();
        assert_eq!(g.report.graph_components_after, 1, "{m}");
    }
    // A truncated copy and garbage after the magic: one line, exit 1, no output.
    let bytes = std::fs::read(d.join("cat_lowres.fbx")).unwrap();
    assert_rejected(&d, "cut.fbx", &bytes[..bytes.len() / 2], "FBX: ");
    let mut bad = b"Kaydara FBX Binary  \0".to_vec();
    bad.extend_from_slice(&[0xff; 200]);
    assert_rejected(&d, "bad.fbx", &bad, "FBX: ");
    std::fs::remove_dir_all(&d).unwrap();
}

/// An ASCII FBX (hand-written: a tetrahedron, z up, in metres).
#[test]
fn an_ascii_fbx_reads_with_its_axes() {
    let text = r#"; FBX 7.3.0 project file
FBXHeaderExtension:  {
	FBXHeaderVersion: 1003
	FBXVersion: 7300
}
GlobalSettings:  {
	Version: 1000
	Properties70:  {
		P: "UpAxis", "int", "Integer", "",2
		P: "UpAxisSign", "int", "Integer", "",1
		P: "FrontAxis", "int", "Integer", "",1
		P: "FrontAxisSign", "int", "Integer", "",-1
		P: "CoordAxis", "int", "Integer", "",0
		P: "CoordAxisSign", "int", "Integer", "",1
		P: "UnitScaleFactor", "double", "Number", "",100
	}
}
Objects:  {
	Geometry: 1000, "Geometry::tet", "Mesh" {
		Vertices: *12 {
			a: 0,0,0,1,0,0,0,1,0,0,0,1
		}
		PolygonVertexIndex: *12 {
			a: 0,2,-2,0,1,-4,0,3,-3,1,2,-4
		}
	}
	Model: 2000, "Model::tet", "Mesh" {
		Version: 232
	}
}
Connections:  {
	C: "OO",2000,0
	C: "OO",1000,2000
}
"#;
    let m = mesh_io::load_bytes(text.as_bytes(), "tet", None, None).unwrap();
    assert_eq!(m.format, "fbx");
    assert_eq!(m.positions, [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    assert_eq!(m.triangles, [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]);
    assert_eq!((m.up_axis, m.meters_per_unit), (Some(2), Some(1.0)));
}

/// `--object NAME` rigs one object of a file: an OBJ group, a glTF node; positions keep
/// the file's order; `--report` lists the objects; an unknown name lists them too.
#[test]
fn one_object_of_a_scene_can_be_picked() {
    let obj = "o tet\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n\
               o box\nv 5 0 0\nv 6 0 0\nv 6 1 0\nv 5 1 0\nv 5 0 1\nv 6 0 1\nv 6 1 1\nv 5 1 1\n\
               f 5 8 7 6\nf 9 10 11 12\nf 5 6 10 9\nf 6 7 11 10\nf 7 8 12 11\nf 8 5 9 12\n";
    let scene = mesh_io::load_scene(obj.as_bytes(), "two", None, None, None).unwrap();
    let names: Vec<(&str, usize)> =
        scene.objects.iter().map(|o| (o.name.as_str(), o.triangles.len())).collect();
    assert_eq!(names, [("tet", 4), ("box", 12)]);
    let boxed = scene.clone().only("box").unwrap();
    assert_eq!(boxed.triangles.len(), 12);
    assert_eq!(boxed.positions.len(), 8);
    assert_eq!(boxed.positions[0], [5.0, 0.0, 0.0]);
    assert_eq!(boxed.positions[7], [5.0, 1.0, 1.0]);
    assert!(boxed.triangles.iter().flatten().all(|&v| v < 8));
    assert_eq!(scene.clone().only("tet").unwrap().positions.len(), 4);
    let e = scene.only("cone").unwrap_err().to_string();
    assert!(e.contains(r#"no object called "cone" (the file has: tet, box)"#), "{e}");

    // glTF: the same mesh under two named nodes, one moved.
    let doc = triangle(|d| {
        d["scenes"][0]["nodes"] = serde_json::json!([0, 1]);
        d["nodes"] = serde_json::json!([
            {"name": "left", "mesh": 0},
            {"name": "right", "mesh": 0, "translation": [3, 0, 0]}
        ]);
    });
    let scene = mesh_io::load_scene(&doc, "t", None, None, None).unwrap();
    assert_eq!(scene.objects.len(), 2);
    let right = scene.only("right").unwrap();
    assert_eq!(right.positions, [[3.0, 0.0, 0.0], [4.0, 0.0, 0.0], [3.0, 1.0, 0.0]]);

    // The binary: --report lists, --object picks, an unknown name fails naming the file.
    let d = tmpdir("object");
    let input = d.join("two.obj");
    std::fs::write(&input, obj).unwrap();
    let out = d.join("box.graph");
    let o = Command::new(env!("CARGO_BIN_EXE_mesh-graph"))
        .arg(&input)
        .args(["--object", "box", "--report", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("holds 2 objects") && err.contains(r#""box": 12 triangles"#), "{err}");
    let g: rig_ir::MeshGraph = rig_ir::decode_payload(&std::fs::read(&out).unwrap()).unwrap();
    assert_eq!(g.source.triangles.len(), 12);
    assert_eq!(g.source.name, "two-box");
    std::fs::remove_file(&out).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_mesh-graph"))
        .arg(&input)
        .args(["--object", "cone", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("two.obj") && err.contains("no object called \"cone\""), "{err}");
    assert!(!out.exists());
    std::fs::remove_dir_all(&d).unwrap();
}
