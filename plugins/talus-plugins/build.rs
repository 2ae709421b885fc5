//! Writes `link()` from this crate's own `[dependencies]`: every dependency is a plugin crate
//! that exposes `pub fn link()`, and calling it keeps the crate (and its `inventory`
//! registrations) in the final binary. Adding a plugin is then one dependency line.

use std::fmt::Write as _;
use std::path::PathBuf;

fn main() {
    let dir = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let manifest_path = dir.join("Cargo.toml");
    println!("cargo::rerun-if-changed={}", manifest_path.display());
    let text = std::fs::read_to_string(&manifest_path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", manifest_path.display()));
    let manifest: toml::Table = text
        .parse()
        .unwrap_or_else(|e| panic!("{}: {e}", manifest_path.display()));
    let deps = manifest
        .get("dependencies")
        .and_then(|d| d.as_table())
        .expect("talus-plugins lists its plugins under [dependencies]");
    let mut code = String::from(
        "/// Makes sure every plugin crate is linked; call it once before reading the registries.\n\
         pub fn link() {\n",
    );
    // A table iterates in key order: the generated calls do not depend on the manifest's order.
    for name in deps.keys() {
        writeln!(code, "    {}::link();", name.replace('-', "_")).expect("writing to a String");
    }
    code.push_str("}\n");
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("set by cargo")).join("link.rs");
    std::fs::write(&out, code).unwrap_or_else(|e| panic!("cannot write {}: {e}", out.display()));
}
