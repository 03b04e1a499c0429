//! Vehicle presets: `presets/NAME.toml`, one `NAME = VALUE` line per FMU
//! parameter (a TOML subset: `#` comments, numbers, quoted strings for
//! enumeration items). The FMU's defaults (docs/MODEL.md §5) are the empty
//! preset `default`; `paper` is written by `cargo xtask calibrate`.

use std::path::{Path, PathBuf};

/// The empty preset: the FMU's own start values.
pub const DEFAULT: &str = "default";

/// Names the study sets itself besides the tuned ones; a preset may not set them.
const SET_BY_STUDY: [&str; 6] = [
    "layout",
    "speed",
    "seed",
    "road_class",
    "road_source",
    "t_settle",
];

/// Every name a preset may not set (the study's own and the tuned ones).
pub fn reserved() -> Vec<&'static str> {
    SET_BY_STUDY
        .into_iter()
        .chain(super::cases::TUNED.iter().map(|t| t.name))
        .collect()
}

#[derive(Debug, Clone, PartialEq)]
pub struct Preset {
    /// The file stem (`default`, `paper`, ...).
    pub name: String,
    /// `NAME`, `VALUE` (unquoted), in file order.
    pub values: Vec<(String, String)>,
    /// The file's leading comment block (the preset's description).
    pub description: String,
    pub path: Option<PathBuf>,
}

impl Preset {
    /// The FMU's defaults (no overrides).
    pub fn fmu_defaults() -> Preset {
        Preset {
            name: DEFAULT.into(),
            values: Vec::new(),
            description: "The FMU's own defaults (docs/MODEL.md §5)".into(),
            path: None,
        }
    }

    /// `NAME=VALUE` strings as the optimiser's `--set` takes them.
    pub fn sets(&self) -> Vec<String> {
        self.values
            .iter()
            .map(|(n, v)| format!("{n}={v}"))
            .collect()
    }
}

/// Parse a preset file's text.
pub fn parse(name: &str, text: &str) -> Result<Preset, String> {
    let mut values: Vec<(String, String)> = Vec::new();
    let mut description = Vec::new();
    let mut in_header = true;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() {
            in_header = false;
            continue;
        }
        if let Some(c) = line.strip_prefix('#') {
            // The description is the header's first paragraph.
            if in_header {
                if c.trim().is_empty() {
                    in_header = false;
                } else {
                    description.push(c.trim().to_owned());
                }
            }
            continue;
        }
        in_header = false;
        let line = strip_comment(line);
        let (n, v) = line.split_once('=').ok_or_else(|| {
            format!(
                "preset {name}, line {}: write NAME = VALUE, got {raw:?}",
                i + 1
            )
        })?;
        let (n, v) = (n.trim(), v.trim());
        if n.is_empty() || !n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(format!("preset {name}, line {}: bad name {n:?}", i + 1));
        }
        let v = match v.strip_prefix('"') {
            Some(rest) => rest
                .strip_suffix('"')
                .ok_or_else(|| format!("preset {name}, line {}: unclosed string", i + 1))?,
            None => v,
        };
        if v.is_empty() {
            return Err(format!("preset {name}, line {}: {n} has no value", i + 1));
        }
        let reserved = reserved();
        if reserved.contains(&n) {
            return Err(format!(
                "preset {name}, line {}: {n} is set by the study itself (reserved: {})",
                i + 1,
                reserved.join(", ")
            ));
        }
        if values.iter().any(|(m, _)| m == n) {
            return Err(format!("preset {name}, line {}: {n} is given twice", i + 1));
        }
        values.push((n.to_owned(), v.to_owned()));
    }
    Ok(Preset {
        name: name.to_owned(),
        values,
        description: description.join(" ").trim().to_owned(),
        path: None,
    })
}

/// `line` without a trailing `# comment` (a `#` inside quotes is kept).
fn strip_comment(line: &str) -> &str {
    let mut quoted = false;
    for (k, c) in line.char_indices() {
        match c {
            '"' => quoted = !quoted,
            '#' if !quoted => return line[..k].trim(),
            _ => {}
        }
    }
    line
}

/// Every `presets/*.toml` under `dir`, `default` first (added if there is
/// no file for it), then by name.
pub fn load_all(dir: &Path) -> Result<Vec<Preset>, String> {
    let mut presets = Vec::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let path = e.path();
            if path.extension().and_then(|s| s.to_str()) != Some("toml") {
                continue;
            }
            let name = path
                .file_stem()
                .and_then(|s| s.to_str())
                .ok_or_else(|| format!("{}: bad file name", path.display()))?
                .to_owned();
            let text =
                std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            let mut p = parse(&name, &text)?;
            p.path = Some(path);
            presets.push(p);
        }
    }
    if !presets.iter().any(|p| p.name == DEFAULT) {
        presets.push(Preset::fmu_defaults());
    }
    presets.sort_by(|a, b| (a.name != DEFAULT, &a.name).cmp(&(b.name != DEFAULT, &b.name)));
    Ok(presets)
}

/// The text of a preset file: a comment header, then the values.
pub fn render(header: &[String], values: &[(String, String)]) -> String {
    let mut s = String::new();
    for h in header {
        if h.is_empty() {
            s.push_str("#\n");
        } else {
            s.push_str(&format!("# {h}\n"));
        }
    }
    s.push('\n');
    for (n, v) in values {
        let numeric = v.parse::<f64>().is_ok() || v == "true" || v == "false";
        if numeric {
            s.push_str(&format!("{n} = {v}\n"));
        } else {
            s.push_str(&format!("{n} = \"{v}\"\n"));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_values_comments_and_strings() {
        let p = parse(
            "paper",
            "# The paper preset.\n# Second line.\n\nJ = 30000 # kg m2\nrear_track = \"same\"\nm1=600\n",
        )
        .unwrap();
        assert_eq!(p.description, "The paper preset. Second line.");
        assert_eq!(p.sets(), vec!["J=30000", "rear_track=same", "m1=600"]);
    }

    #[test]
    fn refuses_reserved_duplicates_and_garbage() {
        assert!(
            parse("x", "layout = \"S1\"\n")
                .unwrap_err()
                .contains("reserved")
        );
        assert!(
            parse("x", "m1 = 1\nm1 = 2\n")
                .unwrap_err()
                .contains("twice")
        );
        assert!(parse("x", "m1\n").unwrap_err().contains("NAME = VALUE"));
        assert!(parse("x", "m1 = \"a\n").unwrap_err().contains("unclosed"));
    }

    #[test]
    fn render_round_trips() {
        let values = vec![
            ("m1".to_string(), "612.5".to_string()),
            ("rear_track".to_string(), "same".to_string()),
        ];
        let text = render(&["Header".into(), String::new(), "more".into()], &values);
        let p = parse("t", &text).unwrap();
        assert_eq!(p.values, values);
        assert_eq!(p.description, "Header");
    }

    #[test]
    fn default_comes_first() {
        let dir = std::env::temp_dir().join(format!("xtask-presets-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("paper.toml"), "m1 = 600\n").unwrap();
        std::fs::write(dir.join("aaa.toml"), "m2 = 600\n").unwrap();
        let all = load_all(&dir).unwrap();
        let names: Vec<&str> = all.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, vec!["default", "aaa", "paper"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
