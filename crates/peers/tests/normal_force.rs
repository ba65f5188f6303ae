//! No peer runs the Hertzian normal spring (`contact.normal = "hertz"`) as granshear does: each
//! refuses such a scene in its `check_scene` (what `granshear deck` and `external` ask), naming
//! the field, the value and why. The linear scene otherwise identical is accepted.

use granshear_peers::{Code, PeerError};
use granshear_scene::Scene;

/// A scene `code` runs (LIGGGHTS: the walls driver and spring-only sliding; no tangential
/// dashpot, for Yade) with the normal spring `normal`.
fn scene(code: Code, normal: &str) -> Scene {
    let (sliding, driver) = if code == Code::Liggghts {
        ("spring-only", "walls")
    } else {
        ("spring-and-dashpot", "lees-edwards")
    };
    Scene::from_toml_str(
        &format!(
            "name = \"normal\"\n[particles]\ncount = 2000\n[contact]\nnormal = \"{normal}\"\nen = 1.0\nsliding = \"{sliding}\"\ntangential_damping = false\n[preparation]\nnu0 = 0.5\nmu0 = 0.5\nnu = 0.6\n[shear]\nrate = 1e-3\nstrain = 0.05\ndriver = \"{driver}\"\n"
        ),
        "normal.toml",
    )
    .unwrap()
}

#[test]
fn every_peer_refuses_the_hertzian_spring_naming_the_field() {
    let mut seen = Vec::new();
    for &code in Code::all() {
        code.check(&scene(code, "linear"))
            .unwrap_or_else(|e| panic!("{code} refused the linear scene: {e}"));
        let e = code.check(&scene(code, "hertz")).unwrap_err();
        match &e {
            PeerError::Convention { field, value, .. } => {
                assert_eq!(field, "contact.normal", "{code}: {e}");
                assert_eq!(value, "\"hertz\"", "{code}: {e}");
            }
            other => panic!("{code}: not a convention refusal: {other}"),
        }
        let text = e.to_string();
        assert!(
            text.contains("contact.normal") && text.contains("another contact law"),
            "{code}: {text}"
        );
        let deck = granshear_peers::deck::input_script(
            &scene(code, "hertz"),
            code,
            granshear_peers::StartMode::Specimen,
        )
        .unwrap_err()
        .to_string();
        assert!(deck.contains("contact.normal"), "{code}: {deck}");
        seen.push(code.name());
    }
    assert!(seen.contains(&"lammps") && seen.contains(&"liggghts") && seen.contains(&"yade"));
}
