//! The `skeletonize` binary's usage errors: bad option values exit 2 naming the option,
//! before any input is read.

use std::process::Command;

#[test]
fn bad_option_values_are_usage_errors() {
    for (args, want) in [
        (
            &["--symmetry", "nan"][..],
            "skeletonize: error: --symmetry NaN: must be a finite number, 0 or more",
        ),
        (
            &["--max-bone=-1"][..],
            "skeletonize: error: --max-bone -1: must be a finite number, 0 or more",
        ),
        (
            &["--tip-persistence", "inf"][..],
            "skeletonize: error: --tip-persistence inf: must be a finite number, 0 or more",
        ),
        (&["--joints", "0"][..], "skeletonize: error: --joints 0: must be at least 1"),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_skeletonize"))
            .args(args)
            .arg("/nonexistent/input")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim(), want, "{args:?}");
    }
}
