//! Frames that claim more than they hold are refused before anything of that size is
//! allocated (issue: a 16-byte frame claiming a 7 GB string aborted every stage).

use rig_ir::{decode_frame, PayloadKind, FORMAT_VERSION, MAGIC};

/// Peak virtual memory of this process in KiB (Linux `VmPeak`).
fn vm_peak_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    s.lines().find(|l| l.starts_with("VmPeak:"))?.split_whitespace().nth(1)?.parse().ok()
}

#[test]
fn a_frame_claiming_a_huge_string_is_refused_without_allocating_it() {
    let before = vm_peak_kib();
    for kind in PayloadKind::ALL {
        // Every payload starts with the source mesh's name: a varint length of 7e9.
        let mut frame = MAGIC.to_vec();
        frame.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        frame.push(kind as u8);
        frame.push(0xfd);
        frame.extend_from_slice(&7_000_000_000u64.to_le_bytes());
        assert_eq!(frame.len(), 16);
        let e = decode_frame(&frame).unwrap_err().to_string();
        assert!(e.contains("ends early"), "{kind:?}: {e}");
        // The same with the length just past what is there.
        let mut short = frame[..7].to_vec();
        short.extend_from_slice(&[5, b'a', b'b']);
        let e = decode_frame(&short).unwrap_err().to_string();
        assert!(e.contains("ends early"), "{kind:?}: {e}");
    }
    if let (Some(a), Some(b)) = (before, vm_peak_kib()) {
        // 7 GB per kind would show here even where the allocation "succeeds" lazily.
        assert!(b - a < 1 << 20, "peak virtual memory grew by {} MiB", (b - a) >> 10);
    }
}
