//! The C kernel `hpis_ck.c`: the speed limit the .fmu is measured against (S2 only). It lives
//! outside the repository and is optional: `--kernel PATH`, else `$HPIS_CK_SRC`, else
//! `../shared/bench/hpis_ck.c` beside the repository when it exists. Without it the report
//! leaves its rows out.

use super::phase::{Phase, measure, shown};
use super::results::{distinct_steps, max_rel};
use super::{ACCURACY, KERNEL_DT0_MS, KERNEL_MULTS, KERNEL_REPS};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The kernel's default place, relative to the repository root.
pub const DEFAULT_SOURCE: &str = "../shared/bench/hpis_ck.c";

/// The kernel's source: `flag`, else `$HPIS_CK_SRC`, else the default when it exists. A path
/// given explicitly must exist (a typo should not quietly drop the kernel's rows).
pub fn source(flag: Option<&Path>, root: &Path) -> Result<Option<PathBuf>, String> {
    let given = flag
        .map(Path::to_path_buf)
        .or_else(|| std::env::var_os("HPIS_CK_SRC").map(PathBuf::from));
    match given {
        Some(p) if p.is_file() => Ok(Some(p)),
        Some(p) => Err(format!(
            "the C kernel {} (from --kernel or HPIS_CK_SRC) is not a file",
            p.display()
        )),
        None => Ok(Some(root.join(DEFAULT_SOURCE)).filter(|p| p.is_file())),
    }
}

/// The source as the report shows it: relative to the root if inside it, the default as
/// written, any other place as `$HPIS_CK_SRC` (no report names a path outside the repository).
fn shown_source(src: &Path, root: &Path) -> String {
    if let Ok(rel) = src.strip_prefix(root) {
        if rel.starts_with("..") {
            if rel == Path::new(DEFAULT_SOURCE) {
                return DEFAULT_SOURCE.into();
            }
        } else {
            return rel.display().to_string();
        }
    }
    "$HPIS_CK_SRC".into()
}

/// Compiles the kernel into `out_dir`; returns the binary and the command as the report shows
/// it.
pub fn compile(src: &Path, root: &Path, out_dir: &Path) -> Result<(PathBuf, String), String> {
    let exe = out_dir.join("hpis_ck");
    let mut gcc = Command::new("gcc");
    gcc.args(["-O2", "-march=x86-64", "-o"])
        .arg(&exe)
        .arg(src)
        .arg("-lm");
    let src_s = src.to_string_lossy().into_owned();
    let command = shown(&gcc, root).replace(&src_s, &shown_source(src, root));
    crate::run(&mut gcc)?;
    Ok((exe, command))
}

/// Runs the compiled kernel for `t` simulated seconds (every variant, every step of
/// `KERNEL_MULTS`), keeps its output in `out_dir/kernel.txt` and checks it.
pub fn run(
    phases: &mut Vec<Phase>,
    root: &Path,
    exe: &Path,
    out_dir: &Path,
    t: f64,
) -> Result<Kernel, String> {
    let t_arg = format!("{t}");
    let text = measure(
        phases,
        root,
        "C kernel",
        Command::new(exe).args([
            t_arg.as_str(),
            KERNEL_REPS,
            "1",
            "all",
            KERNEL_DT0_MS,
            KERNEL_MULTS,
        ]),
        true,
    )?;
    std::fs::write(out_dir.join("kernel.txt"), &text).map_err(|e| e.to_string())?;
    let kernel = Kernel::parse(&text, t);
    kernel.check(
        KERNEL_DT0_MS
            .parse()
            .map_err(|e| format!("{KERNEL_DT0_MS}: {e}"))?,
        KERNEL_MULTS,
    )?;
    Ok(kernel)
}

/// One line of the kernel's table: a variant at a step.
#[derive(Clone, Debug)]
pub struct KernelRow {
    pub variant: usize,
    pub h_ms: f64,
    pub cpu: f64,
    pub rms: [f64; 6],
    pub maxrel: f64,
}

/// The kernel's output.
#[derive(Default, Debug)]
pub struct Kernel {
    pub t: f64,
    pub road_gen_cpu: f64,
    pub road_samples: f64,
    pub names: BTreeMap<usize, String>,
    pub rows: Vec<KernelRow>,
}

impl Kernel {
    /// Parses the kernel's printed tables.
    pub fn parse(text: &str, t: f64) -> Kernel {
        let mut k = Kernel {
            t,
            ..Kernel::default()
        };
        let mut variant = None;
        for line in text.lines() {
            let l = line.trim();
            if l.starts_with("# HPIS") {
                // "... road gen 0.0319 s CPU for 2401443 samples (13.3 ns/sample)"
                if let Some(rest) = l.split("road gen ").nth(1) {
                    let w: Vec<&str> = rest.split_whitespace().collect();
                    k.road_gen_cpu = w.first().and_then(|x| x.parse().ok()).unwrap_or(0.0);
                    k.road_samples = w.get(4).and_then(|x| x.parse().ok()).unwrap_or(0.0);
                }
            } else if let Some(rest) = l.strip_prefix("## variant ") {
                if let Some((n, name)) = rest.split_once(':') {
                    let n: usize = n.trim().parse().unwrap_or(99);
                    let name = name.split("(cpu_s").next().unwrap_or("").trim().to_string();
                    k.names.insert(n, name);
                    variant = Some(n);
                }
            } else if l.starts_with("## ") {
                variant = None;
            } else if let Some(rest) = l.strip_prefix("RMS v") {
                // "RMS v5 h_ms=5.000 r0 .. r5": full precision
                let w: Vec<&str> = rest.split_whitespace().collect();
                let (Some(v), Some(h)) = (
                    w.first().and_then(|x| x.parse::<usize>().ok()),
                    w.get(1)
                        .and_then(|x| x.strip_prefix("h_ms="))
                        .and_then(|x| x.parse::<f64>().ok()),
                ) else {
                    continue;
                };
                let vals: Vec<f64> = w[2..].iter().filter_map(|x| x.parse().ok()).collect();
                if let (Ok(rms), Some(row)) = (
                    <[f64; 6]>::try_from(vals),
                    k.rows
                        .iter_mut()
                        .find(|r| r.variant == v && (r.h_ms - h).abs() < 1e-9),
                ) {
                    row.rms = rms;
                }
            } else if let Some(v) = variant {
                let parts: Vec<&str> = l.split('|').collect();
                if parts.len() < 3 {
                    continue;
                }
                let left: Vec<f64> = parts[0]
                    .split_whitespace()
                    .filter_map(|x| x.parse().ok())
                    .collect();
                let mid: Vec<f64> = parts[1]
                    .split_whitespace()
                    .filter_map(|x| x.parse().ok())
                    .collect();
                let right: Option<f64> = parts[2]
                    .split_whitespace()
                    .next()
                    .and_then(|x| x.parse().ok());
                if left.len() >= 3
                    && let (Ok(rms), Some(maxrel)) = (<[f64; 6]>::try_from(mid), right)
                {
                    k.rows.push(KernelRow {
                        variant: v,
                        h_ms: left[0],
                        cpu: left[2],
                        rms,
                        maxrel,
                    });
                }
            }
        }
        // The accuracy column is the printed maxrel; recompute it from the full-precision RMS
        // against the variant's own finest step.
        let rows = k.rows.clone();
        for r in &mut k.rows {
            if let Some(fine) = rows
                .iter()
                .filter(|f| f.variant == r.variant)
                .min_by(|a, b| a.h_ms.total_cmp(&b.h_ms))
            {
                r.maxrel = max_rel(&r.rms, &fine.rms).0;
            }
        }
        k
    }

    /// The largest relative difference of an exact variant's (1 to 5) RMS values from variant
    /// 0's at the same step.
    pub fn variant_spread(&self) -> f64 {
        self.rows
            .iter()
            .filter(|r| (1..=5).contains(&r.variant))
            .filter_map(|r| self.row(0, r.h_ms).map(|b| max_rel(&r.rms, &b.rms).0))
            .fold(0.0, |m, d| if d.is_nan() || d > m { d } else { m })
    }

    /// Its steps [ms] (those of variant 0, which every run has).
    pub fn steps_ms(&self) -> Vec<f64> {
        distinct_steps(self.rows.iter().filter(|r| r.variant == 0).map(|r| r.h_ms))
    }

    /// Every requested step, and nothing else, came out for every variant (the kernel takes at
    /// most `NSUB` = 8 multiples and drops the others silently).
    fn check(&self, dt0_ms: f64, mults: &str) -> Result<(), String> {
        let want: Vec<f64> = distinct_steps(
            mults
                .split(',')
                .filter_map(|m| m.trim().parse::<f64>().ok()),
        )
        .into_iter()
        .map(|m| m * dt0_ms)
        .collect();
        if self.names.is_empty() {
            return Err("the C kernel's output has no variant table".into());
        }
        for v in self.names.keys() {
            let got = distinct_steps(self.rows.iter().filter(|r| r.variant == *v).map(|r| r.h_ms));
            let same =
                got.len() == want.len() && got.iter().zip(&want).all(|(a, b)| (a - b).abs() < 1e-6);
            if !same {
                return Err(format!(
                    "the C kernel's variant {v} reports the steps {got:?} ms, not the requested \
                     {want:?} ms (it takes at most 8 multiples: NSUB in hpis_ck.c)"
                ));
            }
        }
        Ok(())
    }

    /// The row of `variant` at step `h_ms`.
    pub fn row(&self, variant: usize, h_ms: f64) -> Option<&KernelRow> {
        self.rows
            .iter()
            .find(|r| r.variant == variant && (r.h_ms - h_ms).abs() < 1e-9)
    }

    /// Simulated seconds per CPU second of the timed loop.
    pub fn rate(&self, r: &KernelRow) -> f64 {
        self.t / r.cpu
    }

    /// The rate with the road's generation (done once, outside the kernel's timed loop)
    /// charged to the run: every step size needs the same fine road for the same realisation.
    pub fn rate_with_road(&self, r: &KernelRow) -> f64 {
        self.t / (r.cpu + self.road_gen_cpu)
    }

    /// The coarsest step of `variant` whose six RMS values are all within `ACCURACY`.
    pub fn coarsest(&self, variant: usize) -> Option<&KernelRow> {
        self.rows
            .iter()
            .filter(|r| r.variant == variant && r.maxrel < ACCURACY)
            .max_by(|a, b| a.h_ms.total_cmp(&b.h_ms))
    }

    /// The finest step of `variant` (its reference).
    pub fn finest(&self, variant: usize) -> Option<&KernelRow> {
        self.rows
            .iter()
            .filter(|r| r.variant == variant)
            .min_by(|a, b| a.h_ms.total_cmp(&b.h_ms))
    }

    /// The fastest exact variant (1..=5; 0 is plain pow, 6 a linear model, not the same one).
    pub fn best_variant(&self) -> usize {
        (0..=5)
            .filter_map(|v| self.coarsest(v).map(|r| (v, r.cpu / r.h_ms)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(5, |(v, _)| v)
    }
}

// ------------------------------------------------------------------------------- callgrind

#[cfg(test)]
mod tests {
    use super::{DEFAULT_SOURCE, shown_source, source};
    use std::path::Path;

    #[test]
    fn a_kernel_given_must_exist() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let here = root.join("src/bench/kernel.rs");
        assert_eq!(source(Some(&here), root), Ok(Some(here.clone())));
        let err = source(Some(&root.join("no/such/hpis_ck.c")), root).unwrap_err();
        assert!(err.contains("no/such/hpis_ck.c"), "{err}");
    }

    #[test]
    fn the_report_names_no_path_outside_the_repository() {
        let root = Path::new("/r/main");
        assert_eq!(
            shown_source(&root.join(DEFAULT_SOURCE), root),
            DEFAULT_SOURCE
        );
        assert_eq!(shown_source(&root.join("c/hpis_ck.c"), root), "c/hpis_ck.c");
        assert_eq!(
            shown_source(&root.join("../x/hpis_ck.c"), root),
            "$HPIS_CK_SRC"
        );
        assert_eq!(
            shown_source(Path::new("/elsewhere/hpis_ck.c"), root),
            "$HPIS_CK_SRC"
        );
    }
}
