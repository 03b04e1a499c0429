//! "Did you mean ...?" for unknown variable and item names.

/// Up to three candidates close to `name`: same name ignoring case, one
/// containing the other (when of similar length), or a small edit distance.
pub(crate) fn suggest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Vec<String> {
    let lower = name.to_lowercase();
    let limit = (name.chars().count() / 3).max(2);
    let mut scored: Vec<(usize, usize, &str)> = candidates
        .filter_map(|c| {
            let cl = c.to_lowercase();
            let d = if cl == lower {
                0
            } else if contains_similar(&lower, &cl) {
                1
            } else {
                let d = levenshtein(&lower, &cl);
                if d > limit {
                    return None;
                }
                d + 1
            };
            Some((d, c.len().abs_diff(name.len()), c))
        })
        .collect();
    scored.sort();
    scored
        .into_iter()
        .take(3)
        .map(|(_, _, c)| c.to_owned())
        .collect()
}

/// One name contains the other, and the shorter is not a tiny fragment.
fn contains_similar(a: &str, b: &str) -> bool {
    let (short, long) = if a.len() <= b.len() { (a, b) } else { (b, a) };
    short.len() >= 2 && short.len() * 2 >= long.len() && long.contains(short)
}

fn levenshtein(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.iter().enumerate() {
        cur[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_close_names() {
        let names = ["rms_x", "x", "v", "damping", "Damping2"];
        assert_eq!(suggest("rms", names.iter().copied()), vec!["rms_x"]);
        assert_eq!(suggest("dampign", names.iter().copied())[0], "damping");
        assert!(suggest("zzzzzzzz", names.iter().copied()).is_empty());
        assert_eq!(levenshtein("kitten", "sitting"), 3);
    }
}
