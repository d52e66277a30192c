//! The checked-in bindings are what the wire types generate, and C and Python
//! accept them (their static assertions check every size and offset).

use std::path::Path;
use std::process::Command;

use ipc_schema::bindings::{REGENERATE, files};

fn dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn checked_in_bindings_are_current() {
    for (path, generated) in files() {
        let checked_in = std::fs::read_to_string(dir().join(path)).unwrap_or_default();
        assert!(
            checked_in == generated,
            "ipc-schema/{path} is stale: regenerate it with `{REGENERATE}`"
        );
    }
}

/// Runs `program args…` if it is installed; `None` when it is not.
fn run(program: &str, args: &[&str]) -> Option<std::process::Output> {
    Command::new(program)
        .args(args)
        .current_dir(dir())
        .output()
        .ok()
}

#[test]
fn c_compiler_accepts_the_header() {
    let Some(out) = run(
        "cc",
        &[
            "-std=c11",
            "-Wall",
            "-Werror",
            "-fsyntax-only",
            "-x",
            "c",
            "bindings/fleetlab.h",
        ],
    ) else {
        eprintln!("skipped: no C compiler (cc)");
        return;
    };
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn python_accepts_the_module() {
    let Some(out) = run(
        "python3",
        &[
            "-c",
            "import sys; sys.path.insert(0, 'bindings'); import fleetlab_types",
        ],
    ) else {
        eprintln!("skipped: no python3");
        return;
    };
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
