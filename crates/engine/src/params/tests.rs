//! Tests of loading, overriding, listing and validating [`Params`].

use super::*;

const NAMED: &str = "floorplan_localizer:
  ros__parameters:
    chunk:
      max_views: 4
    floorplan.resolution: 0.05
";

#[test]
fn named_section_and_flattening() {
    let p = Params::from_yaml_str(NAMED, "floorplan_localizer").unwrap();
    assert_eq!(p.chunk.max_views, 4);
    assert_eq!(p.floorplan.resolution, 0.05);
    assert_eq!(p.frames, FrameParams::default());
}

#[test]
fn wildcard_and_namespaced_sections() {
    let text = "/**:
  ros__parameters:
    use_sim_time: true
    random_seed: 1
/robot1/floorplan_localizer:
  ros__parameters:
    random_seed: 2
";
    let robot = Params::from_yaml_str(text, "/robot1/floorplan_localizer").unwrap();
    assert!(robot.use_sim_time);
    assert_eq!(robot.random_seed, 2);
    let root = Params::from_yaml_str(text, "floorplan_localizer").unwrap();
    assert!(root.use_sim_time);
    assert_eq!(root.random_seed, 1);
}

#[test]
fn overrides_of_each_type() {
    let mut p = Params::default();
    p.apply_override("use_sim_time:=true").unwrap();
    p.apply_override("chunk.max_views:=3").unwrap();
    p.apply_override("floorplan.resolution:=0.05").unwrap();
    p.apply_override("floorplan.resolution:=1").unwrap(); // integer widened to double
    p.apply_override("floorplan.origin:=[1.0, 2.0, 0.0]")
        .unwrap();
    p.apply_override("frames.map:=world").unwrap();
    p.apply_override("reconstruction.backend:=pi3").unwrap();
    p.apply_override("topics.image:='123'").unwrap();
    p.apply_override("floorplan.path:=").unwrap();
    assert!(p.use_sim_time);
    assert_eq!(p.chunk.max_views, 3);
    assert_eq!(p.floorplan.resolution, 1.0);
    assert_eq!(p.floorplan.origin, [1.0, 2.0, 0.0]);
    assert_eq!(p.frames.map, "world");
    assert_eq!(p.reconstruction.backend, ReconstructionBackend::Pi3);
    assert_eq!(p.topics.image, "123");
    assert_eq!(p.floorplan.path, "");
}

#[test]
fn unknown_names_come_with_a_suggestion() {
    let err = Params::default()
        .apply_override("chunk.max_view:=3")
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "unknown parameter `chunk.max_view`; did you mean `chunk.max_views`?"
    );
    let err = Params::default()
        .apply_override("bogus_thing:=1")
        .unwrap_err();
    assert_eq!(
        err,
        ParamsError::UnknownParameter {
            name: "bogus_thing".into(),
            suggestion: None
        }
    );
    let in_file = "/**:\n  ros__parameters:\n    ransac:\n      treshold_px: 3.0\n";
    let err = Params::from_yaml_str(in_file, "floorplan_localizer").unwrap_err();
    assert!(
        err.to_string()
            .ends_with("did you mean `ransac.threshold_px`?"),
        "{err}"
    );
}

#[test]
fn type_errors_name_parameter_type_and_value() {
    let mut p = Params::default();
    let err = p.apply_override("chunk.max_views:=ten").unwrap_err();
    assert_eq!(
        err.to_string(),
        "parameter `chunk.max_views` expects integer (>= 0), got string \"ten\""
    );
    let err = p.apply_override("chunk.max_views:=-1").unwrap_err();
    assert!(matches!(err, ParamsError::WrongType { .. }), "{err}");
    let err = p
        .apply_override("reconstruction.backend:=colmap")
        .unwrap_err();
    assert!(err.to_string().contains("depth | pi3 | vggt"), "{err}");
    let err = p
        .apply_override("floorplan.origin:=[1.0, 2.0]")
        .unwrap_err();
    assert!(err.to_string().contains("3 values"), "{err}");
    let err = p.apply_override("use_sim_time:=1").unwrap_err();
    assert!(
        err.to_string().contains("expects bool, got integer 1"),
        "{err}"
    );
    let err = p.apply_override("frames.map:=3").unwrap_err();
    assert!(matches!(err, ParamsError::WrongType { .. }));
    assert!(matches!(
        p.apply_override("chunk.max_views=3"),
        Err(ParamsError::BadOverride { .. })
    ));
    assert!(matches!(
        p.apply_override("chunk.max_views:={a: 1}"),
        Err(ParamsError::BadOverride { .. })
    ));
    // Nothing was changed by the failed overrides.
    assert_eq!(p, Params::default());
}

fn invalid_name(overrides: &[&str]) -> String {
    let mut p = Params::default();
    for o in overrides {
        p.apply_override(o).unwrap();
    }
    match p.validate() {
        Err(ParamsError::Invalid { name, .. }) => name,
        other => panic!("{overrides:?}: expected Invalid, got {other:?}"),
    }
}

#[test]
fn defaults_validate() {
    Params::default().validate().unwrap();
}

#[test]
fn range_rules() {
    assert_eq!(invalid_name(&["chunk.max_views:=0"]), "chunk.max_views");
    assert_eq!(invalid_name(&["chunk.max_views:=151"]), "chunk.max_views");
    assert_eq!(
        invalid_name(&["floorplan.resolution:=-0.1"]),
        "floorplan.resolution"
    );
    assert_eq!(
        invalid_name(&["chunk.min_rotation_deg:=181"]),
        "chunk.min_rotation_deg"
    );
    assert_eq!(
        invalid_name(&["ransac.confidence:=1.0"]),
        "ransac.confidence"
    );
    assert_eq!(invalid_name(&["density.gamma:=0"]), "density.gamma");
    assert_eq!(
        invalid_name(&["tf.buffer_duration_s:=0"]),
        "tf.buffer_duration_s"
    );
    assert_eq!(
        invalid_name(&["alignment.min_score:=1.5"]),
        "alignment.min_score"
    );
    assert_eq!(
        invalid_name(&["topics.image:=camera//image"]),
        "topics.image"
    );
    assert_eq!(invalid_name(&["frames.odom:=map"]), "frames.odom");
    assert_eq!(invalid_name(&["frames.map:=''"]), "frames.map");
    let mut p = Params::default();
    p.apply_override("chunk.max_views:=150").unwrap();
    p.validate().unwrap();
}

#[test]
fn cross_field_rules() {
    assert_eq!(
        invalid_name(&["alignment.known_scale:=true"]),
        "alignment.known_scale"
    );
    assert_eq!(
        invalid_name(&[
            "alignment.known_scale:=true",
            "floorplan.resolution:=0.05",
            "reconstruction.backend:=pi3",
            "reconstruction.model_path:=pi3.onnx",
        ]),
        "alignment.known_scale"
    );
    assert_eq!(
        invalid_name(&["reconstruction.backend:=vggt"]),
        "reconstruction.model_path"
    );
    assert_eq!(
        invalid_name(&["matcher.backend:=learned"]),
        "matcher.model_path"
    );
    assert_eq!(
        invalid_name(&["gravity.source:=geocalib"]),
        "gravity.model_path"
    );
    assert_eq!(
        invalid_name(&["density.height_percentile_min:=90"]),
        "density.height_percentile_max"
    );
    let mut ok = Params::default();
    ok.apply_override("alignment.known_scale:=true").unwrap();
    ok.apply_override("floorplan.resolution:=0.05").unwrap();
    ok.validate().unwrap();
    let mut p = Params::default();
    p.alignment.known_scale = true;
    let err = p.validate().unwrap_err();
    assert_eq!(
        err.to_string(),
        "parameter `alignment.known_scale` = true is invalid: a known scale needs floorplan.resolution > 0"
    );
}

#[test]
fn descriptors_list_every_parameter_once() {
    let all = Params::descriptors();
    let mut names: Vec<&str> = all.iter().map(|d| d.name.as_str()).collect();
    let count = names.len();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), count);
    assert!(count >= 35, "{count}");
    let max_views = all.iter().find(|d| d.name == "chunk.max_views").unwrap();
    assert_eq!(max_views.default, ParamValue::Integer(10));
    assert_eq!(max_views.type_name, "integer (>= 0)");
    assert!(!max_views.doc.is_empty());
    let ransac = all
        .iter()
        .find(|d| d.name == "ransac.threshold_px")
        .unwrap();
    assert_eq!(ransac.default, ParamValue::Double(20.48));
    for d in &all {
        assert!(!d.doc.is_empty() && !d.doc.starts_with(' '), "{}", d.name);
        assert_eq!(Params::default().get(&d.name).unwrap(), d.default);
    }
}

#[test]
fn to_yaml_reads_back() {
    let mut p = Params::default();
    p.apply_override("reconstruction.backend:=pi3").unwrap();
    p.apply_override("floorplan.origin:=[1.5, -2.0, 0.25]")
        .unwrap();
    p.apply_override("topics.image:=\"true\"").unwrap();
    let text = p.to_yaml("floorplan_localizer");
    let back = Params::from_yaml_str(&text, "floorplan_localizer").unwrap();
    assert_eq!(back, p);
}

#[test]
fn serde_denies_unknown_fields_and_round_trips() {
    let p = Params::default();
    let json = serde_json::to_string(&p).unwrap();
    let back: Params = serde_json::from_str(&json).unwrap();
    assert_eq!(back, p);
    let bad = r#"{"chunk": {"max_view": 3}}"#;
    assert!(serde_json::from_str::<Params>(bad).is_err());
    let partial: Params = serde_json::from_str(r#"{"chunk": {"max_views": 3}}"#).unwrap();
    assert_eq!(partial.chunk.max_views, 3);
    assert_eq!(partial.chunk.min_rotation_deg, 10.0);
}

#[test]
fn wall_colours_are_checked_at_load_and_name_the_bad_colour() {
    let mut p = Params::default();
    p.apply_override("floorplan.wall_colours:=\"#00ff00, #ff0000\"")
        .unwrap();
    assert_eq!(p.floorplan.wall_colours, "#00ff00, #ff0000");
    p.validate().unwrap();
    p.apply_override("floorplan.wall_colours:=green").unwrap();
    let err = p.validate().unwrap_err().to_string();
    assert!(
        err.contains("floorplan.wall_colours") && err.contains("green"),
        "{err}"
    );
}
