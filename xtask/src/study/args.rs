//! A small `--name value` / `--flag` argument reader for the study tasks.

use std::path::PathBuf;

pub struct Args {
    task: String,
    rest: Vec<String>,
}

impl Args {
    pub fn new(args: &[String], task: &str) -> Result<Args, String> {
        Ok(Args {
            task: task.to_owned(),
            rest: args.to_vec(),
        })
    }

    /// Every value of a repeatable `--name value` (or `--name=value`).
    pub fn values(&mut self, name: &str) -> Result<Vec<String>, String> {
        let mut out = Vec::new();
        let mut i = 0;
        while i < self.rest.len() {
            let a = &self.rest[i];
            if a == name {
                let v = self
                    .rest
                    .get(i + 1)
                    .cloned()
                    .ok_or_else(|| format!("{} {name}: needs a value", self.task))?;
                out.push(v);
                self.rest.drain(i..i + 2);
            } else if let Some(v) = a.strip_prefix(&format!("{name}=")) {
                out.push(v.to_owned());
                self.rest.remove(i);
            } else {
                i += 1;
            }
        }
        Ok(out)
    }

    /// The value of `--name value`, if given (at most once).
    pub fn value(&mut self, name: &str) -> Result<Option<String>, String> {
        let mut v = self.values(name)?;
        if v.len() > 1 {
            return Err(format!("{} {name}: given twice", self.task));
        }
        Ok(v.pop())
    }

    pub fn parse<T: std::str::FromStr>(&mut self, name: &str) -> Result<Option<T>, String> {
        match self.value(name)? {
            None => Ok(None),
            Some(v) => v
                .parse()
                .map(Some)
                .map_err(|_| format!("{} {name}: cannot read {v:?}", self.task)),
        }
    }

    pub fn path(&mut self, name: &str) -> Result<Option<PathBuf>, String> {
        Ok(self.value(name)?.map(PathBuf::from))
    }

    /// Whether `--flag` is given.
    pub fn flag(&mut self, name: &str) -> bool {
        let before = self.rest.len();
        self.rest.retain(|a| a != name);
        self.rest.len() != before
    }

    /// Refuse anything left over.
    pub fn finish(self) -> Result<(), String> {
        match self.rest.first() {
            None => Ok(()),
            Some(a) => Err(format!("{}: unknown argument {a:?}", self.task)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(s: &[&str]) -> Vec<String> {
        s.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn reads_values_flags_and_refuses_leftovers() {
        let mut a = Args::new(
            &v(&["--preset", "a", "--fresh", "--preset=b", "--budget", "7"]),
            "t",
        )
        .unwrap();
        assert_eq!(a.values("--preset").unwrap(), vec!["a", "b"]);
        assert!(a.flag("--fresh"));
        assert!(!a.flag("--fresh"));
        assert_eq!(a.parse::<usize>("--budget").unwrap(), Some(7));
        a.finish().unwrap();
        let mut b = Args::new(&v(&["--budget", "x", "--what"]), "t").unwrap();
        assert!(b.parse::<usize>("--budget").is_err());
        assert!(b.finish().unwrap_err().contains("--what"));
        let mut c = Args::new(&v(&["--out"]), "t").unwrap();
        assert!(c.path("--out").is_err());
    }
}
