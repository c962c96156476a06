use std::collections::HashSet;

/// Joint names made unique (a repeated name gets `.001`, `.002`, … as Blender does) after
/// `clean` has adapted each to a format's rules; an empty name becomes `joint`.
pub(crate) fn unique_names(names: &[String], clean: impl Fn(&str) -> String) -> Vec<String> {
    let mut seen = HashSet::new();
    names
        .iter()
        .map(|name| {
            let cleaned = clean(name);
            let base = if cleaned.is_empty() { "joint".to_string() } else { cleaned };
            let mut candidate = base.clone();
            let mut k = 1;
            while !seen.insert(candidate.clone()) {
                candidate = format!("{base}.{k:03}");
                k += 1;
            }
            candidate
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn repeats_get_suffixes() {
        let names = ["a", "a", "", "a"].map(String::from);
        assert_eq!(super::unique_names(&names, str::to_owned), ["a", "a.001", "joint", "a.002"]);
    }
}
