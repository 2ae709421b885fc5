//! docs/plugins.md followed literally: the code it shows is the code of the example observer,
//! its one registration line is how every shipped plugin is registered, and every plugin crate
//! so registered is in the `talus` binary. (The example observer's physics is checked by
//! tests/body_identity.rs, the template law's by tests/law_conformance.rs.)

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The fenced blocks of `lang` in a markdown text, with the list indentation (3 spaces) removed.
fn blocks(text: &str, lang: &str) -> Vec<String> {
    let (mut out, mut current): (Vec<String>, Option<String>) = (Vec::new(), None);
    for line in text.lines() {
        let body = line.strip_prefix("   ").unwrap_or(line);
        let fence = body.trim_end();
        match current.take() {
            None if fence == format!("```{lang}") => current = Some(String::new()),
            None => {}
            Some(b) if fence == "```" => out.push(b),
            Some(mut b) => {
                b.push_str(body);
                b.push('\n');
                current = Some(b);
            }
        }
    }
    out
}

#[test]
fn the_observer_code_shown_is_the_example_crate_code() {
    let doc = read(&root().join("docs/plugins.md"));
    let source = read(&root().join("plugins/obs-body-dissipation/src/lib.rs"));
    let shown = blocks(&doc, "rust");
    assert_eq!(shown.len(), 2, "the after_step body and the registration");
    for b in &shown {
        assert!(source.contains(b.as_str()), "not in the crate:\n{b}");
    }
}

#[test]
fn every_plugin_is_registered_by_its_one_line_and_linked() {
    let doc = read(&root().join("docs/plugins.md"));
    assert!(doc.contains("talus-obs-myobs = { path = \"../obs-myobs\" }"));
    let manifest = read(&root().join("Cargo.toml"));
    // Members by glob (the Python package, python/, is listed after them).
    assert!(
        manifest.contains("members = [\"crates/*\", \"plugins/*\""),
        "workspace members by glob"
    );
    let links = read(&root().join("plugins/talus-plugins/Cargo.toml"));
    let listing = Command::new(env!("CARGO_BIN_EXE_talus"))
        .arg("plugins")
        .output()
        .expect("talus plugins runs");
    assert!(listing.status.success());
    let listing = String::from_utf8_lossy(&listing.stdout).to_string();
    let mut plugins = 0;
    for entry in std::fs::read_dir(root().join("plugins")).expect("plugins/") {
        let dir = entry.expect("entry").path();
        let folder = dir.file_name().unwrap().to_string_lossy().to_string();
        if folder == "talus-plugins" || !dir.join("Cargo.toml").exists() {
            continue;
        }
        let package = read(&dir.join("Cargo.toml"))
            .lines()
            .find_map(|l| {
                l.strip_prefix("name = \"")
                    .map(|n| n.trim_end_matches('"').to_string())
            })
            .expect("a package name");
        let line = format!("{package} = {{ path = \"../{folder}\" }}");
        assert!(links.contains(&line), "talus-plugins lacks `{line}`");
        // Each registration's name is listed by the binary: the crate was linked.
        let source = read(&dir.join("src/lib.rs"));
        for name in source
            .split("inventory::submit!")
            .skip(1)
            .filter_map(|r| r.split("name: \"").nth(1)?.split('"').next())
        {
            assert!(
                listing.contains(&format!("  {name} - ")),
                "`{name}` of {folder} is not in `talus plugins`"
            );
            plugins += 1;
        }
    }
    // Five laws and eight observers are shipped: the walk found their registrations.
    assert!(plugins >= 13, "{plugins} registrations found");
}
