//! `polytube reproduce` does not overwrite a figure's results of another fidelity (the
//! committed standard results under `reproduction/`) unless --overwrite is given.

mod common;
use common::{assert_input_error, ok, polytube};

#[test]
fn results_of_another_fidelity_are_kept_unless_overwrite() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().to_string_lossy().into_owned();
    let summary = d.path().join("fig1").join("summary.json");
    std::fs::create_dir_all(summary.parent().unwrap()).unwrap();
    let standard = r#"{"figure": "fig1", "fidelity": "standard", "results": {}}"#;
    std::fs::write(&summary, standard).unwrap();
    let o = polytube(&["reproduce", "fig1", "--quick", "--out", &out]);
    assert_input_error(&o, "would overwrite results of another fidelity");
    assert_eq!(std::fs::read_to_string(&summary).unwrap(), standard);
    assert_eq!(
        std::fs::read_dir(summary.parent().unwrap())
            .unwrap()
            .count(),
        1
    );
    ok(&polytube(&[
        "reproduce",
        "fig1",
        "--quick",
        "--out",
        &out,
        "--overwrite",
    ]));
    let now = std::fs::read_to_string(&summary).unwrap();
    assert!(now.contains("\"fidelity\": \"quick\""), "{now}");
    // The same fidelity again: done already, no refusal.
    ok(&polytube(&["reproduce", "fig1", "--quick", "--out", &out]));
}
