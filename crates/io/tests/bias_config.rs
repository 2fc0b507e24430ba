//! The `[bias]` table: absent means off (and is not written back), present it is read,
//! validated with one-line errors naming the key, written back and read again;
//! `kind = "none"` is off; `--set bias.…` works.

use polytube_core::bias::{BiasKind, BiasParams};
use polytube_io::config::RunConfig;

#[test]
fn no_table_is_no_bias_and_is_not_written() {
    let c = RunConfig::from_str("[dynamics]\nT = 2.0\n", "config.toml").unwrap();
    assert_eq!(c.bias, None);
    assert!(!c.to_toml_string().unwrap().contains("bias"));
}

#[test]
fn a_table_is_read_written_and_read_back() {
    let c = RunConfig::from_str(
        "[bias]\nkind = \"umbrella\"\nk = 250.0\nphi0 = 0.125\n",
        "config.toml",
    )
    .unwrap();
    assert_eq!(c.bias, Some(BiasParams::umbrella(250.0, 0.125)));
    let text = c.to_toml_string().unwrap();
    assert!(text.contains("[bias]"), "{text}");
    assert_eq!(RunConfig::from_str(&text, "back.toml").unwrap(), c);
    // kind defaults to umbrella; an integer k is taken as a number.
    let d = RunConfig::from_str("[bias]\nk = 3\n", "c.toml").unwrap();
    assert_eq!(d.bias.unwrap().kind, BiasKind::Umbrella);
}

#[test]
fn set_and_none() {
    let c =
        RunConfig::resolve_text(None, Some("wobble"), &["bias.k=100", "bias.phi0=0.3"]).unwrap();
    assert_eq!(c.bias, Some(BiasParams::umbrella(100.0, 0.3)));
    let off =
        RunConfig::resolve_text(None, Some("wobble"), &["bias.k=100", "bias.kind=none"]).unwrap();
    assert_eq!(off.bias, None);
    assert_eq!(
        off,
        RunConfig::resolve_text(None, Some("wobble"), &[] as &[&str]).unwrap()
    );
}

#[test]
fn bad_values_are_one_line_errors_naming_the_key() {
    for (text, want) in [
        ("[bias]\nk = -1.0\n", "bias.k"),
        ("[bias]\nk = nan\n", "bias.k"),
        ("[bias]\nphi0 = inf\n", "bias.phi0"),
        ("[bias]\nkind = \"metad\"\n", "bias.kind"),
        ("[bias]\nsigma = 1.0\n", "sigma"),
        ("[bias]\nk = \"stiff\"\n", "bias.k"),
    ] {
        let e = RunConfig::from_str(text, "config.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{text:?}: {e}");
        assert!(e.starts_with("config.toml:"), "{text:?}: {e}");
        assert!(!e.contains('\n'), "{e}");
    }
}
