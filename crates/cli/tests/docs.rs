//! The configuration example of README.md is valid (the docs are tested as code, as
//! lumol's `tests/docs.rs` does; the example sweep plan is tested in `tests/sweep.rs`).

use polytube_io::config::RunConfig;

#[test]
fn the_readme_config_example_parses_and_validates() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
    let start = readme.find("```toml\n").expect("a toml block in README.md") + 8;
    let end = start + readme[start..].find("```").unwrap();
    let cfg = RunConfig::from_str(&readme[start..end], "README.md").unwrap();
    cfg.validate().unwrap();
    assert_eq!(cfg.model.n, 20);
    assert_eq!(cfg.dynamics.clamp_rings, 2);
    assert_eq!(cfg.dynamics.initial, polytube_core::InitialShape::Arc);
}
