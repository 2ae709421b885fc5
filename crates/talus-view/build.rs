//! Embeds the viewer's script (`viewer/dist/viewer.js`, built by npm) when it exists; without it
//! the crate still builds, and `talus view` says how to build the script. Never runs npm and
//! never reaches the network.
use std::path::{Path, PathBuf};

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let viewer = manifest.join("../../viewer");
    let bundle = viewer.join("dist").join("viewer.js");
    let code = match bundle.canonicalize() {
        Ok(path) if path.is_file() => {
            println!("cargo:rerun-if-changed={}", path.display());
            format!("Some(include_str!({:?}))", path.display().to_string())
        }
        _ => {
            // A path that does not exist would rerun this script at every build; watch the
            // nearest folder that exists instead, where the bundle will appear.
            let watched = [viewer.join("dist"), viewer]
                .into_iter()
                .find(|p| p.is_dir());
            if let Some(dir) = watched {
                println!("cargo:rerun-if-changed={}", dir.display());
            }
            "None".to_string()
        }
    };
    println!("cargo:rerun-if-changed=build.rs");
    let out = Path::new(&std::env::var_os("OUT_DIR").expect("set by cargo")).join("bundle.rs");
    std::fs::write(
        &out,
        format!("/// The viewer script, if it was built.\nconst BUNDLE: Option<&str> = {code};\n"),
    )
    .expect("cannot write the bundle module into OUT_DIR");
}
