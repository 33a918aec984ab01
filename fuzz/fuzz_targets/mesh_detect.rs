//! Format detection and gzip on arbitrary bytes (any reader may be picked).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    mesh_io::set_max_decompressed_bytes(64 << 20);
    let _ = mesh_io::load_scene(data, "fuzz", None, None, None);
});
