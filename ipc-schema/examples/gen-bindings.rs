//! Rewrites the checked-in C header and Python module from the wire types
//! (`ipc_schema::bindings`).

fn main() -> std::io::Result<()> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for (path, contents) in ipc_schema::bindings::files() {
        std::fs::write(dir.join(path), contents)?;
        println!("wrote {}", dir.join(path).display());
    }
    Ok(())
}
