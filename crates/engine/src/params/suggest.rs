//! "Did you mean" for unknown parameter names: the known name at the smallest Levenshtein
//! distance (as cargo and clap suggest subcommands), offered only when it is close.

/// The Levenshtein distance between `a` and `b` (insertions, deletions, substitutions).
pub fn edit_distance(a: &str, b: &str) -> usize {
    strsim::levenshtein(a, b)
}

/// The distance from `given` to `known`, also trying `known` without its group when `given`
/// has no group (`max_views` is close to `chunk.max_views`).
fn distance_to(given: &str, known: &str) -> usize {
    let full = edit_distance(given, known);
    match (given.contains('.'), known.rsplit_once('.')) {
        (false, Some((_, field))) => full.min(edit_distance(given, field)),
        _ => full,
    }
}

/// The known name closest to `given`, when at most a third of its length (and at least 2
/// edits) away; ties go to the earlier name.
pub fn closest<'a>(given: &str, known: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (given.chars().count() / 3).max(2);
    known
        .into_iter()
        .map(|name| (distance_to(given, name), name))
        .filter(|(distance, _)| *distance <= limit)
        .min_by_key(|(distance, _)| *distance)
        .map(|(_, name)| name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("chunk.max_view", "chunk.max_views"), 1);
        assert_eq!(edit_distance("same", "same"), 0);
    }

    #[test]
    fn suggests_only_close_names() {
        let known = ["chunk.max_views", "chunk.min_rotation_deg", "random_seed"];
        assert_eq!(closest("chunk.max_view", known), Some("chunk.max_views"));
        assert_eq!(closest("max_views", known), Some("chunk.max_views"));
        assert_eq!(closest("random_sed", known), Some("random_seed"));
        assert_eq!(closest("totally_different_name", known), None);
    }
}
