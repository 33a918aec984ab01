//! The frame decoder (header, bincode payload of every kind, validation) on arbitrary
//! bytes; a frame that decodes encodes again, and decoding and encoding that gives the
//! same bytes (compared as bytes: a report may hold a NaN, which is not equal to itself).
#![no_main]

fn encode(frame: &rig_ir::Frame) -> Vec<u8> {
    match frame {
        rig_ir::Frame::SourceMesh(x) => rig_ir::encode_frame(x.as_ref()),
        rig_ir::Frame::MeshGraph(x) => rig_ir::encode_frame(x.as_ref()),
        rig_ir::Frame::Contracted(x) => rig_ir::encode_frame(x.as_ref()),
        rig_ir::Frame::Skeleton(x) => rig_ir::encode_frame(x.as_ref()),
        rig_ir::Frame::Rig(x) => rig_ir::encode_frame(x.as_ref()),
    }
    .expect("a decoded frame encodes")
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Ok(frame) = rig_ir::decode_frame(data) {
        let once = encode(&frame);
        let again = rig_ir::decode_frame(&once).expect("an encoded frame decodes");
        assert_eq!(encode(&again), once);
    }
});
