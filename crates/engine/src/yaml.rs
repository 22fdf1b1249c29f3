//! YAML text from outside (params files, `-p` values, rosbag2 `metadata.yaml`, map_server
//! floorplan YAML), parsed with alias replay bounded by the text's own length. Non-finite
//! numbers (`.nan`, `.inf`) reach the caller as their canonical strings, so a parameter set to
//! one is refused by its name, not by a line and column.
//!
//! An alias (`*name`) replays the events of its anchor, so a few hundred bytes of nested
//! aliases can stand for 10^9 values (an "alias bomb"). `serde-saphyr` caps replay at a fixed
//! million events by default; here the cap is the number of bytes in the text, so what an
//! alias expands to is never more than the file could spell out without aliases.

use serde::de::DeserializeOwned;

/// Parser options whose alias replay is capped at `text.len()` events.
pub fn bounded_options(text: &str) -> serde_saphyr::Options {
    serde_saphyr::options! {
        alias_limits: serde_saphyr::alias_limits! {
            max_total_replayed_events: text.len(),
        },
        reject_non_finite_typeless_float: false,
    }
}

/// Parses `text` with [`bounded_options`].
pub fn from_str_bounded<T: DeserializeOwned>(text: &str) -> Result<T, serde_saphyr::Error> {
    serde_saphyr::from_str_with_options(text, bounded_options(text))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    /// `levels` levels of ten aliases each over a list of ten strings.
    fn alias_bomb(levels: usize) -> String {
        let mut yaml = String::from("l0: &l0 [x, x, x, x, x, x, x, x, x, x]\n");
        for level in 1..levels {
            let items = vec![format!("*l{}", level - 1); 10].join(", ");
            yaml.push_str(&format!("l{level}: &l{level} [{items}]\n"));
        }
        yaml
    }

    #[test]
    fn aliases_expand_up_to_the_text_length() {
        let small: BTreeMap<String, Vec<String>> =
            from_str_bounded("a: &a [x, y]\nb: *a\nc: *a\n").unwrap();
        assert_eq!(small["c"], ["x", "y"]);
        // 10^3 values from about 200 bytes: more replayed events than bytes.
        let bomb = alias_bomb(3);
        assert!(from_str_bounded::<BTreeMap<String, serde_json::Value>>(&bomb).is_err());
        assert!(serde_saphyr::from_str::<BTreeMap<String, serde_json::Value>>(&bomb).is_ok());
    }
}
