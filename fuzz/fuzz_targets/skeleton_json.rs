//! `skinweights --skeleton x.json` on arbitrary bytes.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = mesh_io::skeleton_file::read_bytes(data, "json");
});
