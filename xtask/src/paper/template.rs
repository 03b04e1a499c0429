//! Markdown templates: a file of sections, each opened by a line
//! `<!-- NAME -->`, with `{{key}}` placeholders filled in by name.

/// A template file's text (`include_str!`).
#[derive(Clone, Copy)]
pub struct Templates(pub &'static str);

impl Templates {
    /// The text of section `name` (without its opening line). The files
    /// are compiled in; the tests use every section, so a missing one is
    /// a bug of this crate.
    pub fn section(&self, name: &str) -> &'static str {
        let marker = format!("<!-- {name} -->\n");
        let start = self
            .0
            .find(&marker)
            .map(|k| k + marker.len())
            .unwrap_or_else(|| panic!("no template section {name:?}"));
        let rest = &self.0[start..];
        let end = rest.find("\n<!-- ").map_or(rest.len(), |k| k + 1);
        &rest[..end]
    }

    /// Section `name` with its placeholders filled, without the final newline.
    pub fn fill(&self, name: &str, values: &[(&str, String)]) -> String {
        fill(self.section(name), values)
            .trim_end_matches('\n')
            .to_owned()
    }
}

/// `text` with every `{{key}}` of `values` replaced by its value.
pub fn fill(text: &str, values: &[(&str, String)]) -> String {
    let mut out = text.to_owned();
    for (key, value) in values {
        out = out.replace(&format!("{{{{{key}}}}}"), value);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sections_and_placeholders() {
        let t = Templates("<!-- a -->\nhello {{who}}\n<!-- b -->\nsecond\nline\n");
        assert_eq!(t.fill("a", &[("who", "you".into())]), "hello you");
        assert_eq!(t.section("b"), "second\nline\n");
    }
}
