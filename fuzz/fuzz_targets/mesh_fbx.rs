//! The Fbx reader on arbitrary bytes: an error or a mesh, never a panic, a hang or an
//! allocation beyond the input limit.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    mesh_io::set_max_decompressed_bytes(64 << 20);
    let _ = mesh_io::load_scene(data, "fuzz", None, Some(mesh_io::Format::Fbx), None);
});
